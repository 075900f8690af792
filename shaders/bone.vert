#version 330 core
#include "bone_surface.vert"
#include "lit_surface.vert"
