// The floor with an anti-aliased metre grid, fading into the sky with
// distance (appended to lighting.frag).

in vec3 v_world;
in vec4 v_light_clip;

uniform vec2 u_floor_center;
uniform float u_floor_extent;
uniform float u_grid_strength;  // 0 hides the grid
uniform float u_viewport_height;  // pixels

out vec4 f_color;

const vec3 FLOOR_COLOR = vec3(0.33, 0.35, 0.38);
const vec3 LINE_COLOR = vec3(0.20, 0.22, 0.25);

// Coverage of grid lines of the given spacing and width, in [0, 1].
float grid(vec2 xz, float spacing, float width) {
    vec2 cell = xz / spacing;
    vec2 distance_to_line = abs(fract(cell - 0.5) - 0.5) / fwidth(cell);
    float line = min(distance_to_line.x, distance_to_line.y);
    return 1.0 - clamp(line - width + 0.5, 0.0, 1.0);
}

void main() {
    float lines = max(grid(v_world.xz, 1.0, 1.2), 0.5 * grid(v_world.xz, 0.25, 0.8));
    vec3 albedo = mix(FLOOR_COLOR, LINE_COLOR, lines * u_grid_strength);
    float sun = u_light_direction.y * shadow_factor(v_light_clip);
    vec3 color = albedo * (SKY_AMBIENT + sun * SUN_COLOR);
    float fade = 1.0 - smoothstep(0.55, 1.0, length(v_world.xz - u_floor_center) / u_floor_extent);
    f_color = vec4(mix(sky(gl_FragCoord.y / u_viewport_height), to_srgb(color), fade), 1.0);
}
