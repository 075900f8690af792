// One instance per joint: the unit sphere moved to the joint and scaled.

in vec3 in_position;
in vec3 in_normal;
in vec3 in_center;
in float in_radius;
in vec3 in_color;

// World position and normal of this vertex, metres.
void surface(out vec3 world, out vec3 normal) {
    world = in_center + in_position * in_radius;
    normal = in_normal;
}

// How squarely the surface with ``normal`` faces ``light``: 1 at the point
// facing the light, 0 on the outline seen from the light.
float light_facing(vec3 normal, vec3 light) {
    return dot(normal, light);
}
