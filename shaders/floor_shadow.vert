// The shadow pass of an instanced mesh (after its *_surface.vert, which
// defines surface() and light_facing()): each
// vertex slides along the light onto the floor plane, which is exact for a
// flat floor and a distant sun.

uniform mat4 u_view_projection;
uniform vec3 u_light_direction;  // unit vector towards the light
uniform float u_floor_height;

out vec3 v_world;  // on the floor
out float v_facing;  // light_facing() of the casting point
out float v_height;  // of the casting point above the floor, metres

void main() {
    vec3 world, normal;
    surface(world, normal);
    v_facing = light_facing(normal, u_light_direction);
    v_height = max(world.y - u_floor_height, 0.0);
    v_world = world - u_light_direction * (v_height / u_light_direction.y);
    v_world.y = u_floor_height;
    gl_Position = u_view_projection * vec4(v_world, 1.0);
}
