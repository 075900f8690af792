#version 330 core
// A square of the floor plane y = u_floor_height centred under the character.

in vec2 in_corner;  // in [-1, 1]^2

uniform mat4 u_view_projection;
uniform mat4 u_light_view_projection;
uniform vec2 u_floor_center;
uniform float u_floor_extent;
uniform float u_floor_height;

out vec3 v_world;
out vec4 v_light_clip;  // position in the shadow map's clip space

void main() {
    vec2 xz = u_floor_center + in_corner * u_floor_extent;
    v_world = vec3(xz.x, u_floor_height, xz.y);
    v_light_clip = u_light_view_projection * vec4(v_world + vec3(0.0, 0.01, 0.0), 1.0);
    gl_Position = u_view_projection * vec4(v_world, 1.0);
}
