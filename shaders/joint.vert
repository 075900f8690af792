#version 330 core
#include "joint_surface.vert"
#include "lit_surface.vert"
