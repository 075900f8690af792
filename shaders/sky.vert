#version 330 core
// A full-screen triangle made from gl_VertexID; no vertex buffer. It lies at
// the far end of the depth range so that the depth test keeps only the pixels
// nothing else covered.

out float v_height;  // 0 at the bottom of the screen, 1 at the top

void main() {
    vec2 corner = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    v_height = corner.y;
    gl_Position = vec4(corner * 2.0 - 1.0, 0.99999, 1.0);
}
