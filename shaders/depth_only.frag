#version 330 core
// Depth only: puts back the floor's depth under a backdrop copied from the cache.

void main() {
}
