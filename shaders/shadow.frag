#version 330 core
// The character's shadow on the floor, drawn over it with a MIN blend: each
// pixel is the floor under it with part of the sun taken away, so overlapping
// parts never darken twice. The shadow fades in from the outline of each part
// (where its surface turns edge-on to the light), over more of its width for
// parts high above the floor: sharp where a foot touches the floor, soft
// under a raised hand.

#include "lighting.frag"
#include "floor_color.frag"

in vec3 v_world;
in float v_facing;
in float v_height;

out vec4 f_color;

const float CONTACT_EDGE = 0.35;  // light_facing() over which the shadow fades in, at the floor
const float HIGH_EDGE = 0.8;  // the same from SOFT_HEIGHT up
const float SOFT_HEIGHT = 1.2;  // metres

void main() {
    float edge = mix(CONTACT_EDGE, HIGH_EDGE, clamp(v_height / SOFT_HEIGHT, 0.0, 1.0));
    float sunlight = 1.0 - smoothstep(0.0, edge, abs(v_facing));
    f_color = vec4(floor_color(v_world.xz, sunlight, floor_fade(v_world.xz)), 1.0);
}
