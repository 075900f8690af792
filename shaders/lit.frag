// Bones and joints (appended to lighting.frag).

in vec3 v_world;
in vec3 v_normal;
in vec3 v_color;
in vec4 v_light_clip;

out vec4 f_color;

void main() {
    f_color = vec4(to_srgb(shade(v_color, v_world, v_normal, v_light_clip, 48.0, 0.35)), 1.0);
}
