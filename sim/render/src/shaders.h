// The GLSL programs of the renderer (internal to datnav_render).
#pragma once

namespace datnav::render {

// Program variants (Impl::Variant), since llvmpipe's cost per triangle and per
// fragment grows with the varyings and outputs: untextured (colour: 3
// varyings), TEXTURED (colour + uv: 5), CUTOUT (textures with alpha: alpha
// too, and a discard, which costs llvmpipe its early depth test), INSTANCE
// (the flat instance id and the second colour attachment; left out when the
// frame reads no instance mask), INSTANCE_IN_ALPHA (instead of INSTANCE where
// the scene has at most kMaxAlphaObjects objects: the id as the colour's alpha,
// so one attachment is written and read back instead of two), NO_RGB (with
// INSTANCE_IN_ALPHA, a frame that reads no RGB: no colour computed, unless a
// cut-out needs the texel's alpha). Lighting per vertex: normals turned towards
// the viewer (meshes from the wild have inconsistent winding; all vertices of
// a flat face agree), ambient + directional + hemispheric light. Texture alpha
// below 0.5 is a cut-out. Every variant computes the same colour, depth and id.
inline constexpr const char* kVertexShader = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec4 a_color;
layout(location = 4) in int a_instance;
uniform mat4 u_view_proj;
uniform vec3 u_eye;
uniform vec3 u_view_dir;
uniform int u_orthographic;
uniform vec3 u_light_dir;
uniform float u_ambient;
#if defined(CUTOUT)
out vec4 v_color;
#elif COLOUR
out vec3 v_color;
#endif
#ifdef TEXTURED
out vec2 v_uv;
#endif
#ifdef INSTANCE
flat out int v_instance;
#endif
#ifdef INSTANCE_IN_ALPHA
flat out float v_instance_code;
#endif
void main() {
  gl_Position = u_view_proj * vec4(a_position, 1.0);
#if COLOUR
  vec3 to_eye = u_orthographic != 0 ? -u_view_dir : u_eye - a_position;
  vec3 n = dot(a_normal, to_eye) < 0.0 ? -a_normal : a_normal;
  float directional = max(dot(n, u_light_dir), 0.0);
  float hemispheric = 0.5 + 0.5 * n.y;
  float light = u_ambient + (1.0 - u_ambient) * (0.6 * directional + 0.4 * hemispheric);
#ifdef CUTOUT
  v_color = vec4(a_color.rgb * light, a_color.a);
#else
  v_color = a_color.rgb * light;
#endif
#endif
#ifdef TEXTURED
  v_uv = vec2(a_uv.x, 1.0 - a_uv.y);
#endif
#ifdef INSTANCE
  v_instance = a_instance;
#endif
#ifdef INSTANCE_IN_ALPHA
  // Code id + 2 (architecture -2 -> 0, background -1 -> 1), a quarter step
  // above the unorm8 value so that rounding and truncation both give the code.
  v_instance_code = (float(a_instance) + 2.25) / 255.0;
#endif
}
)";

inline constexpr const char* kFragmentShader = R"(
layout(location = 0) out vec4 o_color;
#ifdef INSTANCE
flat in int v_instance;
layout(location = 1) out int o_instance;
#endif
#ifdef INSTANCE_IN_ALPHA
flat in float v_instance_code;
#define ALPHA v_instance_code
#else
#define ALPHA 1.0
#endif
#if defined(CUTOUT)
in vec4 v_color;
#elif COLOUR
in vec3 v_color;
#endif
#ifdef TEXTURED
uniform sampler2D u_texture;
in vec2 v_uv;
#endif
void main() {
#if defined(CUTOUT)
  vec4 c = v_color * texture(u_texture, v_uv);
  if (c.a < 0.5) discard;
  o_color = vec4(c.rgb, ALPHA);
#elif defined(TEXTURED)
  o_color = vec4(v_color * texture(u_texture, v_uv).rgb, ALPHA);
#elif COLOUR
  o_color = vec4(v_color, ALPHA);
#else
  o_color = vec4(0.0, 0.0, 0.0, ALPHA);
#endif
#ifdef INSTANCE
  o_instance = v_instance;
#endif
}
)";

inline constexpr const char* kBareVertexShader = R"(
layout(location = 0) in vec3 a_position;
uniform mat4 u_view_proj;
void main() { gl_Position = u_view_proj * vec4(a_position, 1.0); }
)";
inline constexpr const char* kBareFragmentShader = R"(
layout(location = 0) out vec4 o_color;
void main() { o_color = vec4(0.8, 0.8, 0.8, 1.0); }
)";
// The textured bare loop's shaders: position and uv in, the texel out (the
// CUTOUT define adds the alpha test the scene's textures with alpha need).
inline constexpr const char* kBareTexturedVertexShader = R"(
layout(location = 0) in vec3 a_position;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_view_proj;
out vec2 v_uv;
void main() {
  gl_Position = u_view_proj * vec4(a_position, 1.0);
  v_uv = vec2(a_uv.x, 1.0 - a_uv.y);
}
)";
inline constexpr const char* kBareTexturedFragmentShader = R"(
layout(location = 0) out vec4 o_color;
uniform sampler2D u_texture;
in vec2 v_uv;
void main() {
#ifdef CUTOUT
  vec4 c = texture(u_texture, v_uv);
  if (c.a < 0.5) discard;
  o_color = c;
#else
  o_color = texture(u_texture, v_uv);
#endif
}
)";

}  // namespace datnav::render
