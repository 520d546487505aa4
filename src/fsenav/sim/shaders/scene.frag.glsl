#version 330 core
// fsenav scene fragment shader: the procedural pattern (fsenav.sim.scene.Pattern) mixes the two
// surface colours, the interpolated vertex lighting shades it, sqrt() gamma-encodes it (gamma 2).
// Also writes optical-axis depth (metres) and the instance id to two more colour attachments.
//
// A CPU rasteriser runs every branch of divergent code, so all patterns share one noise
// evaluation and one cell hash, and the pattern kind only selects between cheap results.

in vec2 v_uv;
in vec3 v_light;
in float v_depth;
flat in vec3 v_color;
flat in vec3 v_color2;
flat in int v_kind;
flat in float v_scale;
flat in int v_instance;

layout(location = 0) out vec4 out_color;
layout(location = 1) out float out_depth;
layout(location = 2) out int out_instance;

const int FLAT = 0;
const int TILES = 1;
const int PLANKS = 2;
const int NOISE = 3;
const int STRIPES = 4;
const float BOARD_LENGTH = 8.0;  // plank length in plank widths

// Pseudo-random value in [0, 1) for a lattice point (any cheap scrambling will do).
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

void main() {
    bool planks = v_kind == PLANKS;
    // Planks: rows of boards along u, each row shifted by a random fraction of a board.
    float row = floor(v_uv.y);
    float along = v_uv.x + (planks ? BOARD_LENGTH * lattice_hash(vec2(row, 7.0)) : 0.0);
    vec2 g = planks ? vec2(along / BOARD_LENGTH, v_uv.y) : v_uv;
    vec2 cell = floor(g);
    vec2 f = g - cell;
    float cell_rand = lattice_hash(cell);
    // Planks get grain streaks along the board; other patterns soft blotches.
    float n = value_noise(planks ? vec2(3.0 * along, 60.0 * v_uv.y) : v_uv);

    float edge = min(min(f.x, 1.0 - f.x), min(f.y, 1.0 - f.y));
    bool grout = edge < 0.012 / v_scale;
    float seam = (f.y < 0.03 || f.x < 0.004) ? 0.6 : 1.0;

    float t = 0.0;      // 0 = colour, 1 = colour2
    float shade = 1.0;  // multiplier on the mixed colour
    if (v_kind == TILES) {
        t = grout ? 1.0 : 0.0;
        shade = grout ? 1.0 : 0.94 + 0.08 * cell_rand;
    } else if (planks) {
        t = cell_rand;
        shade = (0.88 + 0.24 * n) * seam;
    } else if (v_kind == NOISE) {
        t = n;
    } else if (v_kind == STRIPES) {
        t = fract(0.5 * v_uv.x) < 0.5 ? 0.0 : 1.0;
    }
    vec3 linear_rgb = mix(v_color, v_color2, t) * (shade * v_light);
    out_color = vec4(sqrt(clamp(linear_rgb, 0.0, 1.0)), 1.0);
    out_depth = v_depth;
    out_instance = v_instance;
}
