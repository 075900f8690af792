#version 330 core
// Bones, joints and markers.

#include "lighting.frag"

in vec3 v_world;
in vec3 v_normal;
in vec3 v_color;

out vec4 f_color;

void main() {
    f_color = vec4(to_srgb(shade(v_color, v_world, v_normal, 48.0, 0.35)), 1.0);
}
