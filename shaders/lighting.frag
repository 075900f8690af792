// Shared lighting, included by the fragment shaders: sky(), shade() and to_srgb().

uniform vec3 u_light_direction;  // unit vector towards the light
uniform vec3 u_eye;

const vec3 SUN_COLOR = vec3(1.0, 0.95, 0.85);
const vec3 SKY_AMBIENT = vec3(0.30, 0.36, 0.45);
const vec3 GROUND_AMBIENT = vec3(0.16, 0.14, 0.12);
const vec3 SKY_HORIZON = vec3(0.78, 0.82, 0.87);  // display colours of the backdrop
const vec3 SKY_ZENITH = vec3(0.26, 0.36, 0.52);

// The backdrop's display colour at a height on screen (0 bottom, 1 top).
vec3 sky(float screen_height) {
    return mix(SKY_HORIZON, SKY_ZENITH, smoothstep(0.0, 1.0, screen_height));
}

// Hemisphere ambient plus a Blinn-Phong sun; returns linear colour.
vec3 shade(vec3 albedo, vec3 world, vec3 normal, float shininess, float specular) {
    vec3 n = normalize(normal);
    vec3 v = normalize(u_eye - world);
    if (dot(n, v) < 0.0) {
        n = -n;
    }
    vec3 l = u_light_direction;
    float sun = max(dot(n, l), 0.0);
    vec3 ambient = mix(GROUND_AMBIENT, SKY_AMBIENT, 0.5 + 0.5 * n.y);
    vec3 h = normalize(l + v);
    float highlight = pow(max(dot(n, h), 0.0), shininess) * specular * sun;
    float rim = pow(1.0 - max(dot(n, v), 0.0), 3.0) * 0.15;
    return albedo * (ambient + sun * SUN_COLOR) + highlight * SUN_COLOR + rim * SKY_AMBIENT;
}

// Linear to display colour (gamma 2, close to sRGB and cheap).
vec3 to_srgb(vec3 linear) {
    return sqrt(clamp(linear, 0.0, 1.0));
}
