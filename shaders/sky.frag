#version 330 core
// The backdrop: a vertical sky gradient behind everything, drawn last.

#include "lighting.frag"

in float v_height;

out vec4 f_color;

void main() {
    f_color = vec4(sky(v_height), 1.0);
}
