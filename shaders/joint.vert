#version 330 core
// One instance per joint: the unit sphere moved to the joint and scaled.

in vec3 in_position;
in vec3 in_normal;
in vec3 in_center;
in float in_radius;
in vec3 in_color;

uniform mat4 u_view_projection;
uniform mat4 u_light_view_projection;

out vec3 v_world;
out vec3 v_normal;
out vec3 v_color;
out vec4 v_light_clip;  // position in the shadow map's clip space

const float NORMAL_OFFSET = 0.01;  // metres; keeps surfaces from shadowing themselves

void main() {
    v_world = in_center + in_position * in_radius;
    v_normal = in_normal;
    v_color = in_color;
    v_light_clip = u_light_view_projection * vec4(v_world + v_normal * NORMAL_OFFSET, 1.0);
    gl_Position = u_view_projection * vec4(v_world, 1.0);
}
