#version 330 core
#include "bone_surface.vert"
#include "floor_shadow.vert"
