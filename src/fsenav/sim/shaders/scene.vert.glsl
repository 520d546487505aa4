#version 330 core
// fsenav scene vertex shader: world-space attributes in, clip position plus the values the
// fragment stage needs (world position, normal, appearance, optical-axis depth) out.

uniform mat4 u_view_proj;   // world -> clip
uniform vec3 u_eye;         // camera centre, world metres
uniform vec3 u_forward;     // unit optical axis, world frame

in vec3 in_pos;
in vec3 in_normal;
in vec3 in_color;
in vec3 in_color2;
in vec2 in_pattern;         // (pattern kind, pattern scale in metres)
in int in_instance;

out vec3 v_world;
out vec3 v_normal;
out float v_depth;
flat out vec3 v_color;
flat out vec3 v_color2;
flat out int v_kind;
flat out float v_scale;
flat out int v_instance;

void main() {
    v_world = in_pos;
    v_normal = in_normal;
    v_depth = dot(in_pos - u_eye, u_forward);
    v_color = in_color;
    v_color2 = in_color2;
    v_kind = int(in_pattern.x + 0.5);
    v_scale = max(in_pattern.y, 1e-3);
    v_instance = in_instance;
    gl_Position = u_view_proj * vec4(in_pos, 1.0);
}
