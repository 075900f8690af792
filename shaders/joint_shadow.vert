#version 330 core
#include "joint_surface.vert"
#include "floor_shadow.vert"
