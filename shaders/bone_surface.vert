// One instance per bone: the unit cylinder (y from 0 to 1, radius 1) is
// stretched from the bone's start to its end and narrowed towards the end.

in vec3 in_position;
in vec3 in_normal;
in vec3 in_start;
in vec3 in_end;
in float in_radius;
in vec3 in_color;

uniform float u_end_radius_ratio;  // bone radius at its end over that at its start

// World position and normal of this vertex, metres.
void surface(out vec3 world, out vec3 normal) {
    vec3 axis = in_end - in_start;
    float len = length(axis);
    vec3 y = len > 1e-6 ? axis / len : vec3(0.0, 1.0, 0.0);
    vec3 helper = abs(y.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 x = normalize(cross(helper, y));
    vec3 z = cross(x, y);
    mat3 basis = mat3(x, y, z);
    float radius = (len > 1e-6 ? in_radius : 0.0) * mix(1.0, u_end_radius_ratio, in_position.y);
    vec3 local = vec3(in_position.x * radius, in_position.y * len, in_position.z * radius);
    world = in_start + basis * local;
    normal = basis * in_normal;
}

// How squarely the surface with ``normal`` faces ``light`` across the bone:
// 1 on the line facing the light, 0 on the outline seen from the light.
float light_facing(vec3 normal, vec3 light) {
    vec3 axis = in_end - in_start;
    float along = length(axis) > 1e-6 ? dot(normalize(axis), light) : 0.0;
    return clamp(dot(normal, light) / sqrt(max(1.0 - along * along, 1e-4)), -1.0, 1.0);
}
