// The backdrop: a vertical sky gradient behind everything (appended to
// lighting.frag; drawn last, only where nothing else is).

in float v_height;

out vec4 f_color;

void main() {
    f_color = vec4(sky(v_height), 1.0);
}
