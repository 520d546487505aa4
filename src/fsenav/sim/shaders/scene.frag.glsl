#version 330 core
// fsenav scene fragment shader: procedural surface pattern, Lambert shading with a key light,
// a weak fill light and a hemisphere ambient term, gamma encoding; also writes optical-axis
// depth (metres) and the instance id to two more colour attachments.

uniform vec3 u_eye;
uniform vec3 u_key_dir;      // unit vector towards the key light
uniform vec3 u_key_color;    // key colour times intensity, linear RGB
uniform vec3 u_fill_dir;     // unit vector towards the fill light
uniform vec3 u_fill_color;
uniform float u_ambient;
uniform float u_ceiling_m;   // wall height, for the height falloff

in vec3 v_world;
in vec3 v_normal;
in float v_depth;
flat in vec3 v_color;
flat in vec3 v_color2;
flat in int v_kind;
flat in float v_scale;
flat in int v_instance;

layout(location = 0) out vec4 out_color;
layout(location = 1) out float out_depth;
layout(location = 2) out int out_instance;

// Pseudo-random value in [0, 1) for an integer lattice point (any cheap scrambling will do).
float lattice_hash(vec2 cell) {
    vec2 q = fract(cell * vec2(0.1379, 0.2473) + vec2(0.319, 0.581));
    q += dot(q, q.yx + 23.17);
    return fract((q.x + 0.7) * (q.y + 0.3) * 11.37);
}

// Smoothly interpolated lattice noise in [0, 1).
float value_noise(vec2 p) {
    vec2 cell = floor(p);
    vec2 f = p - cell;
    vec2 w = f * f * (3.0 - 2.0 * f);
    float a = lattice_hash(cell);
    float b = lattice_hash(cell + vec2(1.0, 0.0));
    float c = lattice_hash(cell + vec2(0.0, 1.0));
    float d = lattice_hash(cell + vec2(1.0, 1.0));
    return mix(mix(a, b, w.x), mix(c, d, w.x), w.y);
}

// In-plane coordinates: the two world axes other than the normal's dominant one.
vec2 plane_coords(vec3 p, vec3 n) {
    vec3 an = abs(n);
    if (an.y >= an.x && an.y >= an.z) return p.xz;
    if (an.x >= an.z) return vec2(p.z, p.y);
    return p.xy;
}

vec3 tiles(vec2 uv, float s) {
    vec2 f = fract(uv / s);
    float grout = 0.012 / s;
    float edge = min(min(f.x, 1.0 - f.x), min(f.y, 1.0 - f.y));
    float tint = 0.94 + 0.08 * lattice_hash(floor(uv / s));
    return edge < grout ? v_color2 : v_color * tint;
}

vec3 planks(vec2 uv, float s) {
    float board = floor(uv.y / s);
    float board_len = 8.0 * s;
    float along = uv.x + board_len * lattice_hash(vec2(board, 7.0));
    float piece = floor(along / board_len);
    float across = fract(uv.y / s);
    vec3 base = mix(v_color, v_color2, lattice_hash(vec2(board, piece)));
    float grain = value_noise(vec2(along * 3.0 / s, uv.y * 60.0 / s));
    float gap = (across < 0.03 || fract(along / board_len) < 0.004) ? 0.6 : 1.0;
    return base * (0.88 + 0.24 * grain) * gap;
}

vec3 noise_mix(vec2 uv, float s) {
    float n = 0.65 * value_noise(uv / s) + 0.35 * value_noise(uv * 4.1 / s);
    return mix(v_color, v_color2, n);
}

vec3 stripes(vec2 uv, float s) {
    return fract(0.5 * uv.x / s) < 0.5 ? v_color : v_color2;
}

vec3 albedo(vec3 n) {
    if (v_kind == 0) return v_color;
    vec2 uv = plane_coords(v_world, n);
    if (v_kind == 1) return tiles(uv, v_scale);
    if (v_kind == 2) return planks(uv, v_scale);
    if (v_kind == 3) return noise_mix(uv, v_scale);
    if (v_kind == 4) return stripes(uv, v_scale);
    return v_color;
}

void main() {
    vec3 n = normalize(gl_FrontFacing ? v_normal : -v_normal);
    vec3 light = u_key_color * max(dot(n, u_key_dir), 0.0)
               + u_fill_color * max(dot(n, u_fill_dir), 0.0)
               + vec3(u_ambient * (0.85 + 0.15 * n.y));
    // Mild falloffs: surfaces near the floor and far from the viewer are a little darker.
    float height = clamp(v_world.y / u_ceiling_m, 0.0, 1.0);
    float falloff = (0.82 + 0.18 * sqrt(height)) / (1.0 + 0.025 * v_depth);
    vec3 linear_rgb = albedo(n) * light * falloff;
    out_color = vec4(sqrt(clamp(linear_rgb, 0.0, 1.0)), 1.0);
    out_depth = v_depth;
    out_instance = v_instance;
}
