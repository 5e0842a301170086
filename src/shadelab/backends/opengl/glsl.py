"""The OpenGL backend's shaders: SCENE.md's lighting in GLSL 3.30, written once for both methods.

`phong`: world P and N are interpolated and lit per fragment; `gouraud`: lit per vertex, clamped there to
[0, 1], colour interpolated. `interpolation` perspective -> `smooth` varyings, affine -> `noperspective`.
Every fragment also writes its primitive's index + 1 (gl_PrimitiveID), low 16 bits in the colour's alpha and
high 16 bits in the normal's (blending is off, so they arrive exact), from which the backend counts the
triangles that own a pixel (`FrameStats.triangles_drawn`, as the software backend does) — unless only the
colour is asked for (`COLOR_ONLY`): then the fragment writes its colour alone, into an 8-bit target.
"""
from __future__ import annotations


_COMMON = """
vec3 safe_normalize(vec3 v) {
    float d = dot(v, v);
    return d > 0.0 ? v / sqrt(d) : vec3(0.0);
}

uniform vec3 u_eye;          // local viewer: V = normalize(eye - P)
uniform vec3 u_view_dir;     // infinite viewer: V = -forward (unit)
uniform int u_local_viewer;
uniform vec3 u_ambient;   // ambient (RGB)
uniform vec3 u_color;
uniform float u_ka;
uniform float u_kd;
uniform float u_ks;
uniform float u_shininess;
#if NL > 0
uniform vec4 u_light[NL];        // xyz: point position (w = 1) or unit L = -normalize(direction) (w = 0)
uniform vec3 u_light_color[NL];
#endif

vec3 shade(vec3 P, vec3 Nin) {
    vec3 N = safe_normalize(Nin);
    vec3 V = u_local_viewer != 0 ? safe_normalize(u_eye - P) : u_view_dir;
    vec3 c = u_ka * u_ambient * u_color;
#if NL > 0
    for (int i = 0; i < NL; ++i) {
        vec4 lv = u_light[i];
        vec3 L = lv.w > 0.5 ? safe_normalize(lv.xyz - P) : lv.xyz;
        float ndl = dot(N, L);
        float spec = 0.0;
        if (ndl > 0.0) {
            if (u_shininess == 0.0) {
                spec = 1.0;                       // pow(x, 0) is undefined in GLSL for x <= 0
            } else {
                float ndh = dot(N, safe_normalize(L + V));
                spec = ndh > 0.0 ? pow(ndh, u_shininess) : 0.0;
            }
        }
        c += u_light_color[i] * (u_kd * u_color * max(ndl, 0.0) + u_ks * spec);
    }
#endif
    return c;
}
"""

_VERTEX = """#version 330 core
#define NL {nl}
{common}
in vec3 in_pos;
in vec3 in_normal;
uniform mat4 u_mvp;          // P·V·M
uniform mat4 u_model;
uniform mat3 u_normal_matrix;
uniform vec2 u_clip_scale;   // (2^-kx, -2^-ky): guard band and row 0 at the top
#ifdef PHONG
{interp} out vec3 v_world;
{interp} out vec3 v_normal;
#else
{interp} out vec3 v_color;
#endif
void main() {
    vec4 clip = u_mvp * vec4(in_pos, 1.0);
    gl_Position = vec4(clip.x * u_clip_scale.x, clip.y * u_clip_scale.y, clip.z, clip.w);
    vec3 P = (u_model * vec4(in_pos, 1.0)).xyz;
    vec3 N = safe_normalize(u_normal_matrix * in_normal);
#ifdef PHONG
    v_world = P;
    v_normal = N;
#else
    v_color = clamp(shade(P, N), 0.0, 1.0);
#endif
}
"""

_FRAGMENT = """#version 330 core
#define NL {nl}
{common}
#if defined(PHONG) && defined(COLOR_ONLY)
{interp} in vec3 v_world;
{interp} in vec3 v_normal;
layout(location = 0) out vec4 f_color;
void main() {
    f_color = vec4(shade(v_world, v_normal), 1.0);
}
#elif defined(COLOR_ONLY)
{interp} in vec3 v_color;
layout(location = 0) out vec4 f_color;
void main() {
    f_color = vec4(v_color, 1.0);
}
#elif defined(PHONG)
{interp} in vec3 v_world;
{interp} in vec3 v_normal;
layout(location = 0) out vec4 f_color;
layout(location = 1) out vec4 f_normal;
void main() {
    int id = gl_PrimitiveID + 1;
    f_color = vec4(shade(v_world, v_normal), float(id & 65535));
    f_normal = vec4(safe_normalize(v_normal), float(id >> 16));
}
#else
{interp} in vec3 v_color;
layout(location = 0) out vec4 f_color;
layout(location = 1) out vec4 f_normal;
void main() {
    int id = gl_PrimitiveID + 1;
    f_color = vec4(v_color, float(id & 65535));
    f_normal = vec4(0.0, 0.0, 0.0, float(id >> 16));
}
#endif
"""


def shader_sources(method: str, interpolation: str, n_lights: int, color_only: bool = False) -> tuple[str, str]:
    """(vertex, fragment) sources; `color_only`: the fragment shader writes the colour alone (the frame a
    user who wants a picture draws), without the normal attachment and the primitive index."""
    interp = "noperspective" if interpolation == "affine" else "smooth"
    common = _COMMON
    vs, fs = (src.replace("{nl}", str(n_lights)).replace("{common}", common).replace("{interp}", interp)
              for src in (_VERTEX, _FRAGMENT))
    if method == "phong":
        vs = vs.replace("#define NL", "#define PHONG\n#define NL", 1)
        fs = fs.replace("#define NL", "#define PHONG\n#define NL", 1)
    if color_only:
        fs = fs.replace("#define NL", "#define COLOR_ONLY\n#define NL", 1)
    return vs, fs


