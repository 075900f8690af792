#version 330 core
// A square of the floor plane y = u_floor_height centred under the character.

in vec2 in_corner;  // in [-1, 1]^2

uniform mat4 u_view_projection;
uniform vec2 u_floor_center;
uniform float u_floor_extent;
uniform float u_floor_height;

out vec2 v_xz;  // world position on the floor, metres

void main() {
    v_xz = u_floor_center + in_corner * u_floor_extent;
    gl_Position = u_view_projection * vec4(v_xz.x, u_floor_height, v_xz.y, 1.0);
}
