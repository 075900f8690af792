#version 330 core
// One instance per bone: the unit cylinder (y from 0 to 1, radius 1) is
// stretched from the bone's start to its end and narrowed towards the end.

in vec3 in_position;
in vec3 in_normal;
in vec3 in_start;
in vec3 in_end;
in float in_radius;
in vec3 in_color;

uniform mat4 u_view_projection;
uniform mat4 u_light_view_projection;
uniform float u_end_radius_ratio;  // bone radius at its end over that at its start

out vec3 v_world;
out vec3 v_normal;
out vec3 v_color;
out vec4 v_light_clip;  // position in the shadow map's clip space

const float NORMAL_OFFSET = 0.01;  // metres; keeps surfaces from shadowing themselves

void main() {
    vec3 axis = in_end - in_start;
    float len = length(axis);
    vec3 y = len > 1e-6 ? axis / len : vec3(0.0, 1.0, 0.0);
    vec3 helper = abs(y.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 x = normalize(cross(helper, y));
    vec3 z = cross(x, y);
    mat3 basis = mat3(x, y, z);
    float radius = (len > 1e-6 ? in_radius : 0.0) * mix(1.0, u_end_radius_ratio, in_position.y);
    vec3 local = vec3(in_position.x * radius, in_position.y * len, in_position.z * radius);
    v_world = in_start + basis * local;
    v_normal = basis * in_normal;
    v_color = in_color;
    v_light_clip = u_light_view_projection * vec4(v_world + v_normal * NORMAL_OFFSET, 1.0);
    gl_Position = u_view_projection * vec4(v_world, 1.0);
}
