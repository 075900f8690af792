// The colour pass of an instanced mesh (after its *_surface.vert, which
// defines surface() and in_color).

uniform mat4 u_view_projection;

out vec3 v_world;
out vec3 v_normal;
out vec3 v_color;

void main() {
    surface(v_world, v_normal);
    v_color = in_color;
    gl_Position = u_view_projection * vec4(v_world, 1.0);
}
