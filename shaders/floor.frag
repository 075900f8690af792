#version 330 core
// The floor in full sun: a metre grid fading into the sky with distance.

#include "lighting.frag"
#include "floor_color.frag"

in vec2 v_xz;

out vec4 f_color;

void main() {
    f_color = vec4(floor_color(v_xz, 1.0, floor_fade(v_xz)), 1.0);
}
