#version 330 core
// fsenav scene vertex shader. Everything that is affine in the world position or constant over
// a flat face is done here, per vertex, to keep the fragment stage cheap on a CPU rasteriser:
// pattern coordinates, optical-axis depth, and the Lambert lighting.

uniform mat4 u_view_proj;   // world -> clip
uniform vec3 u_eye;         // camera centre, world metres
uniform vec3 u_forward;     // unit optical axis, world frame
uniform vec3 u_key_dir;     // unit vector towards the key light
uniform vec3 u_key_color;   // key colour times intensity, linear RGB
uniform vec3 u_fill_dir;    // unit vector towards the fill light
uniform vec3 u_fill_color;  // fill colour times intensity, linear RGB
uniform float u_ambient;    // ambient intensity
uniform float u_ceiling_m;  // wall height, metres, for the height falloff

in vec3 in_pos;
in vec3 in_normal;
in vec3 in_color;
in vec3 in_color2;
in vec2 in_pattern;         // (pattern kind, pattern scale in metres)
in int in_instance;

out vec2 v_uv;              // in-plane coordinates in units of the pattern scale
out vec3 v_light;           // incoming light times falloff, linear RGB
out float v_depth;          // distance along the optical axis, metres
flat out vec3 v_color;
flat out vec3 v_color2;
flat out int v_kind;
flat out float v_scale;
flat out int v_instance;

// The two world axes spanning the surface: those other than the normal's dominant axis.
vec2 plane_coords(vec3 p, vec3 n) {
    vec3 an = abs(n);
    if (an.y >= an.x && an.y >= an.z) return p.xz;
    if (an.x >= an.z) return vec2(p.z, p.y);
    return p.xy;
}

void main() {
    vec3 n = normalize(in_normal);
    v_scale = max(in_pattern.y, 1e-3);
    v_uv = plane_coords(in_pos, n) / v_scale;
    v_depth = dot(in_pos - u_eye, u_forward);
    vec3 light = u_key_color * max(dot(n, u_key_dir), 0.0)
               + u_fill_color * max(dot(n, u_fill_dir), 0.0)
               + vec3(u_ambient * (0.85 + 0.15 * n.y));
    // Mild falloffs: surfaces near the floor and far from the viewer are a little darker.
    float height = clamp(in_pos.y / u_ceiling_m, 0.0, 1.0);
    v_light = light * (0.84 + 0.16 * height) / (1.0 + 0.03 * max(v_depth, 0.0));
    v_color = in_color;
    v_color2 = in_color2;
    v_kind = int(in_pattern.x + 0.5);
    v_instance = in_instance;
    gl_Position = u_view_proj * vec4(in_pos, 1.0);
}
