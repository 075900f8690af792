// The floor's look, shared by the floor pass and the shadow pass so that a
// shadow pixel is exactly the floor pixel under it with less sun (needs
// lighting.frag first).

uniform vec2 u_floor_center;  // xz, metres
uniform float u_floor_extent;  // metres from the centre to where the floor has faded out
uniform float u_grid_strength;  // 0 hides the grid
uniform float u_viewport_height;  // pixels

const vec3 FLOOR_COLOR = vec3(0.33, 0.35, 0.38);
const vec3 LINE_COLOR = vec3(0.20, 0.22, 0.25);

// Coverage of grid lines of the given spacing and width, in [0, 1].
float grid(vec2 xz, float spacing, float width) {
    vec2 cell = xz / spacing;
    vec2 distance_to_line = abs(fract(cell - 0.5) - 0.5) / fwidth(cell);
    float line = min(distance_to_line.x, distance_to_line.y);
    return 1.0 - clamp(line - width + 0.5, 0.0, 1.0);
}

// 1 near the character, falling to 0 where the floor has faded into the sky.
float floor_fade(vec2 xz) {
    return 1.0 - smoothstep(0.55, 1.0, length(xz - u_floor_center) / u_floor_extent);
}

// Display colour of the floor point ``xz`` with a metre grid, lit by the sky
// and the fraction ``sunlight`` of the sun, mixed into the sky by ``fade``.
vec3 floor_color(vec2 xz, float sunlight, float fade) {
    float lines = max(grid(xz, 1.0, 1.2), 0.5 * grid(xz, 0.25, 0.8));
    vec3 albedo = mix(FLOOR_COLOR, LINE_COLOR, lines * u_grid_strength);
    vec3 color = albedo * (SKY_AMBIENT + u_light_direction.y * sunlight * SUN_COLOR);
    return mix(sky(gl_FragCoord.y / u_viewport_height), to_srgb(color), fade);
}
