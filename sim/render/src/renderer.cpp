// Renderer: the scene uploaded once into one vertex and one index buffer,
// grouped by texture so a frame is one multi-draw per texture, with per-object
// frustum culling and back-face culling of closed surfaces (closed_surface.h);
// render targets colour (RGBA8, instance ids in its alpha in scenes of up to
// 254 objects), instance (R32I, for bigger scenes) and depth.
#include "datnav/render/renderer.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>

#include "camera_math.h"
#include "closed_surface.h"
#include "gl_api.h"
#include "pixel_loops.h"
#include "shaders.h"

namespace datnav {
namespace {

using namespace render;  // pixel_loops.h, shaders.h

constexpr float kDegToRad = float(M_PI) / 180.0f;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point& since) {
  const auto now = Clock::now();
  const double ms = std::chrono::duration<double, std::milli>(now - since).count();
  since = now;
  return ms;
}

struct Vertex {
  float position[3];
  float normal[3];
  float uv[2];
  std::uint8_t color[4];
  std::int32_t instance;
};
static_assert(sizeof(Vertex) == 40);

// A contiguous index range of one object (or architecture piece) and texture:
// one run of closed_surface_runs() in one part.
struct Item {
  int object = -1;  // Scene::objects index, -1 for an architecture piece
  GLsizei count = 0;
  std::size_t offset_bytes = 0;
  Eigen::AlignedBox3f box;  // world frame, of the range's triangles (frustum culling)
  // Back-face culling: the run's triangles lie on closed outward surfaces
  // (TriangleRun::closed) and the owner's transform keeps their winding.
  bool closed = false;
  bool closed_model = false;          // TriangleRun::closed, whatever the transform
  Eigen::AlignedBox3f surface_model;  // TriangleRun::surface_bounds, model frame
  Eigen::AlignedBox3f surface_box;    // the same in the world frame (bounds of its corners)
};

// The world-frame bounds of a model-frame box.
Eigen::AlignedBox3f transformed_box(const Eigen::AlignedBox3f& box, const Eigen::Affine3f& t) {
  Eigen::AlignedBox3f out;
  if (box.isEmpty()) return out;
  for (int corner = 0; corner < 8; ++corner)
    out.extend(t * box.corner(Eigen::AlignedBox3f::CornerType(corner)));
  return out;
}

struct Group {
  int texture = -1;     // Scene::textures index or -1
  bool cutout = false;  // texture or vertex alpha below 1 somewhere: the CUTOUT variant
  GLuint gl_texture = 0;
  std::vector<Item> items;
};

std::uint8_t unorm8(float v) { return std::uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255)); }

}  // namespace

Eigen::Vector3f pixel_ray(const CameraFrame& camera, float vertical_fov_deg, int width, int height,
                          float u, float v) {
  const float tan_v = std::tan(0.5f * vertical_fov_deg * kDegToRad);
  const float tan_h = tan_v * float(width) / float(height);
  const float x = (2.0f * (u + 0.5f) / float(width) - 1.0f) * tan_h;
  const float y = (1.0f - 2.0f * (v + 0.5f) / float(height)) * tan_v;
  return (camera.forward + x * camera.right + y * camera.up).normalized();
}

struct Renderer::Impl {
  EglContext context;
  render::Gl gl;
  RenderConfig config;
  const Scene* scene = nullptr;
  std::size_t scene_triangles = 0;
  GLuint vao = 0, vbo = 0, ibo = 0;
  // Shader variants, indexed by Variant bits (untextured CUTOUT is unused).
  enum Variant { kTextured = 1, kCutout = 2, kInstance = 4, kNoRgb = 8, kVariants = 16 };
  // Instance ids as the colour's alpha (scenes of up to kMaxAlphaObjects
  // objects), else in their own R32I attachment.
  bool instance_in_alpha = false;
  struct Program {
    GLuint id = 0;
    GLint view_proj = -1, eye = -1, view_dir = -1, orthographic = -1, light_dir = -1, ambient = -1,
          texture = -1;
    int uniforms_frame = -1;  // frame whose uniforms it holds
  };
  Program programs[kVariants];
  int frame_serial = 0;
  // The bare loops' programs: constant colour, and texel only (opaque, cut-out).
  struct BareProgram {
    GLuint id = 0;
    GLint view_proj = -1;
  };
  BareProgram bare_program, bare_textured[2];
  GLuint fbo = 0, rb_color = 0, rb_instance = 0, rb_depth = 0;
  int fbo_width = 0, fbo_height = 0;
  int draw_mask = 3;  // bit 0: colour attachment written, bit 1: instance attachment
  std::vector<Group> groups;
  // Where each object's vertices and index ranges live, to move it
  // (set_object_transform).
  struct Span {
    std::size_t first_vertex = 0;
    const MeshPart* part = nullptr;
  };
  std::vector<std::vector<Span>> object_spans;
  std::vector<std::vector<std::pair<int, int>>> object_items;  // (group, item)
  bool face_culling_on = false;                                // GL_CULL_FACE as last set
  std::vector<Vertex> vertices;                                // CPU copy of the vertex buffer
  Frame frame;
  RenderStats stats;
  std::vector<std::uint8_t> rgba_scratch;  // RGB read back as RGBA
  std::vector<GLsizei> counts;
  std::vector<const void*> offsets;
  std::vector<std::uint32_t> indices;  // CPU copy, for the bare loop's index buffer
  // The index ranges the last frame drew, in drawing order (for the bare loops).
  struct DrawnRange {
    int group = 0;
    std::size_t offset_bytes = 0;
    GLsizei count = 0;
    bool operator==(const DrawnRange&) const = default;
  };
  std::vector<DrawnRange> last_drawn, bare_ranges;
  // The bare loops' index buffer: bare_ranges concatenated, so the untextured
  // loop draws it whole and the textured one one segment per group.
  struct BareSegment {
    int group = 0;
    std::size_t offset_bytes = 0;  // in bare_ibo
    GLsizei count = 0;
  };
  std::vector<BareSegment> bare_segments;
  GLuint bare_ibo = 0;
  GLsizei bare_count = 0;
  std::vector<char> drawn;

  explicit Impl(EglContext ctx) : context(std::move(ctx)) {}

  std::string compile(const char* header, const char* vs, const char* fs, GLuint& out) {
    auto stage = [&](GLenum type, const char* src, GLuint& shader) -> std::string {
      shader = gl.CreateShader(type);
      const char* sources[] = {header, src};
      gl.ShaderSource(shader, 2, sources, nullptr);
      gl.CompileShader(shader);
      GLint ok = 0;
      gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
      if (ok) return "";
      char log[2048] = {0};
      gl.GetShaderInfoLog(shader, sizeof(log) - 1, nullptr, log);
      return std::string("shader compilation failed: ") + log;
    };
    GLuint v = 0, f = 0;
    if (auto e = stage(GL_VERTEX_SHADER, vs, v); !e.empty()) return e;
    if (auto e = stage(GL_FRAGMENT_SHADER, fs, f); !e.empty()) return e;
    out = gl.CreateProgram();
    gl.AttachShader(out, v);
    gl.AttachShader(out, f);
    gl.LinkProgram(out);
    gl.DeleteShader(v);
    gl.DeleteShader(f);
    GLint ok = 0;
    gl.GetProgramiv(out, GL_LINK_STATUS, &ok);
    if (ok) return "";
    char log[2048] = {0};
    gl.GetProgramInfoLog(out, sizeof(log) - 1, nullptr, log);
    return std::string("shader link failed: ") + log;
  }

  void upload_textures() {
    for (Group& g : groups) {
      if (g.texture < 0) continue;
      const Texture& t = scene->textures[g.texture];
      gl.GenTextures(1, &g.gl_texture);
      gl.BindTexture(GL_TEXTURE_2D, g.gl_texture);
      gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
      gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, t.width, t.height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                    t.rgba.data());
      gl.GenerateMipmap(GL_TEXTURE_2D);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_NEAREST);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    }
  }

  // Writes the world position and normal of vertex k of `part`; returns the position.
  static Eigen::Vector3f place_vertex(Vertex& v, const MeshPart& part, std::size_t k,
                                      const Eigen::Affine3f& transform,
                                      const Eigen::Matrix3f& normal_matrix) {
    Eigen::Vector3f p = transform * part.positions[k];
    Eigen::Vector3f n = k < part.normals.size() ? Eigen::Vector3f(normal_matrix * part.normals[k])
                                                : Eigen::Vector3f::UnitY();
    if (n.squaredNorm() > 0) n.normalize();
    std::memcpy(v.position, p.data(), sizeof(v.position));
    std::memcpy(v.normal, n.data(), sizeof(v.normal));
    return p;
  }

  void move_object(int object, const Eigen::Affine3f& transform) {
    const Eigen::Matrix3f normal_matrix = transform.linear().inverse().transpose();
    for (const Span& s : object_spans[object]) {
      for (std::size_t k = 0; k < s.part->positions.size(); ++k)
        place_vertex(vertices[s.first_vertex + k], *s.part, k, transform, normal_matrix);
      gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
      gl.BufferSubData(GL_ARRAY_BUFFER, GLintptr(s.first_vertex * sizeof(Vertex)),
                       GLsizeiptr(s.part->positions.size() * sizeof(Vertex)),
                       vertices.data() + s.first_vertex);
    }
    const bool keeps_winding = transform.linear().determinant() > 0;
    for (const auto& [gi, ii] : object_items[object]) {
      Item& item = groups[gi].items[ii];
      set_item_bounds(item, transform, keeps_winding);
    }
  }

  // An item's boxes from its triangles' world vertices and its surfaces' model bounds.
  void set_item_bounds(Item& item, const Eigen::Affine3f& transform, bool keeps_winding) {
    item.box.setEmpty();
    const std::size_t first = item.offset_bytes / sizeof(std::uint32_t);
    for (std::size_t i = first; i < first + std::size_t(item.count); ++i)
      item.box.extend(Eigen::Vector3f(vertices[indices[i]].position));
    item.closed = item.closed_model && keeps_winding;
    item.surface_box =
        item.closed ? transformed_box(item.surface_model, transform) : Eigen::AlignedBox3f();
  }

  // Vertices in world space (the scene is immutable; set_object_transform moves one), grouped by
  // texture, then by owner, so each (owner, texture) pair is one index range.
  void upload_geometry() {
    struct Owner {
      int object;
      int model;
      Eigen::Affine3f transform;
    };
    std::vector<Owner> owners;
    for (const auto& a : scene->architecture) owners.push_back({-1, a.model, a.transform});
    for (int i = 0; i < int(scene->objects.size()); ++i)
      owners.push_back({i, scene->objects[i].model, scene->objects[i].transform});
    auto texture_of = [&](const MeshPart& part) {
      if (part.material < 0 || part.uvs.size() != part.positions.size()) return -1;
      const int t = scene->materials[part.material].texture;
      return (t >= 0 && t < int(scene->textures.size()) && scene->textures[t].width > 0) ? t : -1;
    };
    // Closed surfaces of each model used (back-face culling).
    std::vector<std::vector<std::vector<render::TriangleRun>>> runs(scene->models.size());
    for (const Owner& o : owners)
      if (runs[o.model].empty() && config.cull_back_faces)
        runs[o.model] = render::closed_surface_runs(scene->models[o.model]);
    std::map<int, int> group_of;  // texture -> group index, -1 first
    for (const Owner& o : owners) {
      for (const auto& part : scene->models[o.model].parts) {
        const int t = texture_of(part);
        if (!group_of.count(t)) group_of[t] = 0;
      }
    }
    for (auto& [t, index] : group_of) {
      index = int(groups.size());
      Group g;
      g.texture = t;
      // Opaque textures (every texel's alpha 1) never cut out: no discard.
      if (t >= 0) {
        const std::vector<std::uint8_t>& rgba = scene->textures[t].rgba;
        for (std::size_t i = 3; i < rgba.size() && !g.cutout; i += 4) g.cutout = rgba[i] < 255;
      }
      groups.push_back(std::move(g));
    }
    vertices.clear();
    indices.clear();
    object_spans.assign(scene->objects.size(), {});
    object_items.assign(scene->objects.size(), {});
    for (int gi = 0; gi < int(groups.size()); ++gi) {
      Group& g = groups[gi];
      for (const Owner& o : owners) {
        const Eigen::Matrix3f normal_matrix = o.transform.linear().inverse().transpose();
        const bool keeps_winding = o.transform.linear().determinant() > 0;
        const auto& parts = scene->models[o.model].parts;
        for (std::size_t pi = 0; pi < parts.size(); ++pi) {
          const MeshPart& part = parts[pi];
          if (texture_of(part) != g.texture) continue;
          const Eigen::Vector4f color = part.material >= 0
                                            ? scene->materials[part.material].base_color
                                            : Eigen::Vector4f(0.8f, 0.8f, 0.8f, 1.0f);
          const std::uint32_t base = std::uint32_t(vertices.size());
          if (o.object >= 0) object_spans[o.object].push_back({base, &part});
          for (std::size_t k = 0; k < part.positions.size(); ++k) {
            Vertex v{};
            place_vertex(v, part, k, o.transform, normal_matrix);
            if (k < part.uvs.size()) {
              v.uv[0] = part.uvs[k].x();
              v.uv[1] = part.uvs[k].y();
            }
            for (int c = 0; c < 4; ++c) v.color[c] = unorm8(color[c]);
            if (v.color[3] < 255) g.cutout = true;
            v.instance = o.object >= 0 ? o.object : kInstanceArchitecture;
            vertices.push_back(v);
          }
          // One item per run of the part (one run of all its triangles without
          // back-face culling).
          std::vector<render::TriangleRun> part_runs =
              config.cull_back_faces ? runs[o.model][pi] : std::vector<render::TriangleRun>{};
          if (part_runs.empty())
            part_runs.push_back({0, std::uint32_t(part.indices.size() / 3), false, {}});
          for (const render::TriangleRun& run : part_runs) {
            if (run.count == 0) continue;
            Item item;
            item.object = o.object;
            item.offset_bytes = indices.size() * sizeof(std::uint32_t);
            item.count = GLsizei(run.count * 3);
            for (std::size_t i = std::size_t(run.first) * 3;
                 i < std::size_t(run.first + run.count) * 3; ++i)
              indices.push_back(base + part.indices[i]);
            // Through a cut-out texture's holes the back faces show.
            item.closed_model = run.closed && !g.cutout;
            item.surface_model = run.surface_bounds;
            set_item_bounds(item, o.transform, keeps_winding);
            if (o.object >= 0) object_items[o.object].push_back({gi, int(g.items.size())});
            g.items.push_back(item);
          }
        }
      }
    }
    scene_triangles = indices.size() / 3;
    gl.GenVertexArrays(1, &vao);
    gl.BindVertexArray(vao);
    gl.GenBuffers(1, &vbo);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(Vertex)), vertices.data(),
                  GL_STATIC_DRAW);
    gl.GenBuffers(1, &ibo);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
    gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(indices.size() * sizeof(std::uint32_t)),
                  indices.data(), GL_STATIC_DRAW);
    const GLsizei stride = sizeof(Vertex);
    gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride,
                           reinterpret_cast<void*>(offsetof(Vertex, position)));
    gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                           reinterpret_cast<void*>(offsetof(Vertex, normal)));
    gl.VertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride,
                           reinterpret_cast<void*>(offsetof(Vertex, uv)));
    gl.VertexAttribPointer(3, 4, GL_UNSIGNED_BYTE, GL_TRUE, stride,
                           reinterpret_cast<void*>(offsetof(Vertex, color)));
    gl.VertexAttribIPointer(4, 1, GL_INT, stride,
                            reinterpret_cast<void*>(offsetof(Vertex, instance)));
    for (GLuint a = 0; a < 5; ++a) gl.EnableVertexAttribArray(a);
  }

  std::string ensure_framebuffer(int width, int height) {
    if (fbo && width == fbo_width && height == fbo_height) return "";
    if (fbo) {
      gl.DeleteFramebuffers(1, &fbo);
      GLuint rbs[] = {rb_color, rb_instance, rb_depth};
      gl.DeleteRenderbuffers(3, rbs);
    }
    gl.GenFramebuffers(1, &fbo);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    auto attach = [&](GLuint& rb, GLenum format, GLenum attachment) {
      gl.GenRenderbuffers(1, &rb);
      gl.BindRenderbuffer(GL_RENDERBUFFER, rb);
      gl.RenderbufferStorage(GL_RENDERBUFFER, format, width, height);
      gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, attachment, GL_RENDERBUFFER, rb);
    };
    attach(rb_color, GL_RGBA8, GL_COLOR_ATTACHMENT0);
    attach(rb_instance, GL_R32I, GL_COLOR_ATTACHMENT1);
    attach(rb_depth, GL_DEPTH_COMPONENT32F, GL_DEPTH_ATTACHMENT);
    const GLenum buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    gl.DrawBuffers(2, buffers);
    if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      return "framebuffer " + std::to_string(width) + "x" + std::to_string(height) + " incomplete";
    fbo_width = width;
    fbo_height = height;
    draw_mask = 3;
    return "";
  }

  void set_face_culling(bool on) {
    if (on == face_culling_on) return;
    if (on)
      gl.Enable(GL_CULL_FACE);
    else
      gl.Disable(GL_CULL_FACE);
    face_culling_on = on;
  }

  void set_draw_mask(int mask) {
    if (mask == draw_mask) return;
    const GLenum buffers[] = {(mask & 1) ? GLenum(GL_COLOR_ATTACHMENT0) : GLenum(GL_NONE),
                              (mask & 2) ? GLenum(GL_COLOR_ATTACHMENT1) : GLenum(GL_NONE)};
    gl.DrawBuffers(2, buffers);
    draw_mask = mask;
  }

  // Draws the scene and reads back the requested buffers into `frame`.
  // face_guard_m: back faces of closed surfaces are culled where the camera is
  // further than this from them (0: never).
  void draw(const Eigen::Matrix4f& view_proj, const CameraFrame& camera, bool ortho, int width,
            int height, unsigned sensors, float near_m, float far_m, float face_guard_m) {
    auto stage_start = Clock::now();
    const bool ok = context.make_current();
    assert(ok && "renderer used from two threads at once");
    (void)ok;
    const std::string fb = ensure_framebuffer(width, height);
    assert(fb.empty());
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl.Viewport(0, 0, width, height);
    const bool draw_rgb = sensors & kSensorRgb, draw_instance = sensors & kSensorInstance;
    // Attachments no sensor reads are not written (less fill work on llvmpipe).
    if (instance_in_alpha)
      set_draw_mask(draw_rgb || draw_instance ? 1 : 0);
    else
      set_draw_mask((draw_rgb ? 1 : 0) | (draw_instance ? 2 : 0));
    const float clear[] = {config.clear_color.x(), config.clear_color.y(), config.clear_color.z(),
                           instance_in_alpha ? kBackgroundAlpha : 1.0f};
    const GLint clear_instance[] = {kInstanceBackground, 0, 0, 0};
    const float clear_depth = 1.0f;
    // Buffers no sensor reads are neither drawn nor cleared.
    if (draw_rgb || (instance_in_alpha && draw_instance)) gl.ClearBufferfv(GL_COLOR, 0, clear);
    if (draw_instance && !instance_in_alpha) gl.ClearBufferiv(GL_COLOR, 1, clear_instance);
    gl.ClearBufferfv(GL_DEPTH, 0, &clear_depth);
    const Eigen::Vector3f light = config.light_direction.normalized();
    ++frame_serial;
    const int instance_bit =
        draw_instance ? kInstance | (instance_in_alpha && !draw_rgb ? kNoRgb : 0) : 0;
    int bound = -1;
    gl.BindVertexArray(vao);
    stats = {};
    drawn.assign(scene->objects.size(), 0);
    last_drawn.clear();
    for (int gi = 0; gi < int(groups.size()); ++gi) {
      const Group& g = groups[gi];
      bool group_started = false;
      bool batch_culls = false;
      counts.clear();
      offsets.clear();
      // One multi-draw per batch: the group's visible items in index order,
      // a new batch where back-face culling turns on or off.
      auto flush = [&] {
        if (counts.empty()) return;
        if (!group_started) {
          group_started = true;
          const int variant =
              (g.texture >= 0 ? kTextured | (g.cutout ? kCutout : 0) : 0) | instance_bit;
          if (variant != bound) {
            Program& p = programs[bound = variant];
            gl.UseProgram(p.id);
            if (p.uniforms_frame != frame_serial) {  // uniforms set once a frame, where used
              p.uniforms_frame = frame_serial;
              gl.UniformMatrix4fv(p.view_proj, 1, GL_FALSE, view_proj.data());
              gl.Uniform3fv(p.eye, 1, camera.position.data());
              gl.Uniform3fv(p.view_dir, 1, camera.forward.data());
              gl.Uniform1i(p.orthographic, ortho ? 1 : 0);
              gl.Uniform3fv(p.light_dir, 1, light.data());
              gl.Uniform1f(p.ambient, config.ambient);
            }
          }
          if (g.texture >= 0) gl.BindTexture(GL_TEXTURE_2D, g.gl_texture);
        }
        set_face_culling(batch_culls);
        gl.MultiDrawElements(GL_TRIANGLES, counts.data(), GL_UNSIGNED_INT, offsets.data(),
                             GLsizei(counts.size()));
        ++stats.draw_calls;
        stats.index_ranges += int(counts.size());
        counts.clear();
        offsets.clear();
      };
      for (const Item& item : g.items) {
        if (config.cull && box_outside(view_proj, item.box)) continue;
        // Back faces of closed surfaces are hidden from a camera outside them
        // whose near plane does not cut them (so never in top-down maps,
        // whose near plane is the cut).
        const bool culls = face_guard_m > 0 && item.closed &&
                           item.surface_box.exteriorDistance(camera.position) > face_guard_m;
        if (culls != batch_culls) {
          flush();
          batch_culls = culls;
        }
        // Items that follow each other in the index buffer are one range (fewer
        // sub-draws for the driver; the same triangles in the same order).
        if (!offsets.empty() && reinterpret_cast<std::size_t>(offsets.back()) +
                                        std::size_t(counts.back()) * sizeof(std::uint32_t) ==
                                    item.offset_bytes) {
          counts.back() += item.count;
        } else {
          counts.push_back(item.count);
          offsets.push_back(reinterpret_cast<const void*>(item.offset_bytes));
        }
        last_drawn.push_back({gi, item.offset_bytes, item.count});
        stats.triangles += std::size_t(item.count) / 3;
        if (culls) stats.face_culled_triangles += std::size_t(item.count) / 3;
        if (item.object >= 0) drawn[item.object] = 1;
      }
      flush();
    }
    stats.objects_drawn = int(std::count(drawn.begin(), drawn.end(), 1));
    if (config.time_stages) {
      stats.submit_ms = ms_since(stage_start);
      gl.Finish();
      stats.raster_ms = ms_since(stage_start);
    }
    read_back(width, height, sensors, ortho, near_m, far_m, stage_start);
  }

  void read_back(int width, int height, unsigned sensors, bool ortho, float n, float f,
                 Clock::time_point stage_start) {
    const bool timed = config.time_stages;
    const std::size_t pixels = std::size_t(width) * height;
    frame.width = width;
    frame.height = height;
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    const bool rgba_read =
        (sensors & kSensorRgb) || (instance_in_alpha && (sensors & kSensorInstance));
    if (rgba_read) {
      rgba_scratch.resize(pixels * 4);
      gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
      gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba_scratch.data());
    }
    if (sensors & kSensorRgb) {
      frame.rgb.resize(pixels * 3);
      rgba_to_rgb(rgba_scratch.data(), frame.rgb.data(), pixels);
      if (timed) stats.read_rgb_ms = ms_since(stage_start);
    } else {
      frame.rgb.clear();
    }
    if (sensors & kSensorInstance) {
      frame.instance.resize(pixels);
      if (instance_in_alpha) {
        alpha_to_instance(rgba_scratch.data(), frame.instance.data(), pixels);
      } else {
        gl.ReadBuffer(GL_COLOR_ATTACHMENT1);
        gl.ReadPixels(0, 0, width, height, GL_RED_INTEGER, GL_INT, frame.instance.data());
      }
      if (timed) stats.read_instance_ms = ms_since(stage_start);
    } else {
      frame.instance.clear();
    }
    if (sensors & kSensorDepth) {
      frame.depth.resize(pixels);
      gl.ReadPixels(0, 0, width, height, GL_DEPTH_COMPONENT, GL_FLOAT, frame.depth.data());
      if (ortho)
        orthographic_depth_to_metres(frame.depth.data(), pixels, n, f);
      else
        perspective_depth_to_metres(frame.depth.data(), pixels, n, f);
      if (timed) stats.read_depth_ms = ms_since(stage_start);
    } else {
      frame.depth.clear();
    }
  }
};

Expected<Renderer> Renderer::create(const Scene& scene, const RenderConfig& config) {
  if (config.width < 1 || config.height < 1 || config.width > 8192 || config.height > 8192)
    return make_error("renderer", "image size must be 1..8192 pixels per side");
  if (!(config.near_m > 0) || !(config.far_m > config.near_m))
    return make_error("renderer", "need 0 < near_m < far_m");
  auto context = EglContext::create(config.egl);
  if (!context) return context.error();
  auto impl = std::make_unique<Impl>(std::move(*context));
  impl->config = config;
  impl->scene = &scene;
  if (!impl->context.make_current())
    return make_error("renderer", "eglMakeCurrent failed on the creating thread");
  if (const std::string missing = impl->gl.load(impl->context); !missing.empty())
    return make_error("renderer", "OpenGL entry point " + missing + " not found");
  Impl& r = *impl;
  r.instance_in_alpha = scene.objects.size() <= std::size_t(kMaxAlphaObjects);
  for (int variant = 0; variant < Impl::kVariants; ++variant) {
    if ((variant & Impl::kCutout) && !(variant & Impl::kTextured)) continue;
    if ((variant & Impl::kNoRgb) && !((variant & Impl::kInstance) && r.instance_in_alpha)) continue;
    Impl::Program& p = r.programs[variant];
    std::string header = "#version 330 core\n";
    // NO_RGB computes no colour (COLOUR 0), and so samples no texture, unless a
    // cut-out needs the texel's alpha.
    const bool colour = !(variant & Impl::kNoRgb) || (variant & Impl::kCutout);
    header += colour ? "#define COLOUR 1\n" : "#define COLOUR 0\n";
    if ((variant & Impl::kTextured) && colour) header += "#define TEXTURED 1\n";
    if (variant & Impl::kCutout) header += "#define CUTOUT 1\n";
    if (variant & Impl::kInstance)
      header += r.instance_in_alpha ? "#define INSTANCE_IN_ALPHA 1\n" : "#define INSTANCE 1\n";
    if (variant & Impl::kNoRgb) header += "#define NO_RGB 1\n";
    if (auto e = r.compile(header.c_str(), kVertexShader, kFragmentShader, p.id); !e.empty())
      return make_error("renderer", e);
    p.view_proj = r.gl.GetUniformLocation(p.id, "u_view_proj");
    p.eye = r.gl.GetUniformLocation(p.id, "u_eye");
    p.view_dir = r.gl.GetUniformLocation(p.id, "u_view_dir");
    p.orthographic = r.gl.GetUniformLocation(p.id, "u_orthographic");
    p.light_dir = r.gl.GetUniformLocation(p.id, "u_light_dir");
    p.ambient = r.gl.GetUniformLocation(p.id, "u_ambient");
    p.texture = r.gl.GetUniformLocation(p.id, "u_texture");
    r.gl.UseProgram(p.id);
    if (p.texture >= 0) r.gl.Uniform1i(p.texture, 0);
  }
  if (auto e = r.compile("#version 330 core\n", kBareVertexShader, kBareFragmentShader,
                         r.bare_program.id);
      !e.empty())
    return make_error("renderer", e);
  r.bare_program.view_proj = r.gl.GetUniformLocation(r.bare_program.id, "u_view_proj");
  for (int cutout = 0; cutout < 2; ++cutout) {
    Impl::BareProgram& p = r.bare_textured[cutout];
    const char* header = cutout ? "#version 330 core\n#define CUTOUT 1\n" : "#version 330 core\n";
    if (auto e = r.compile(header, kBareTexturedVertexShader, kBareTexturedFragmentShader, p.id);
        !e.empty())
      return make_error("renderer", e);
    p.view_proj = r.gl.GetUniformLocation(p.id, "u_view_proj");
    r.gl.UseProgram(p.id);
    r.gl.Uniform1i(r.gl.GetUniformLocation(p.id, "u_texture"), 0);
  }
  r.gl.ActiveTexture(GL_TEXTURE0);
  r.gl.Enable(GL_DEPTH_TEST);
  r.gl.DepthFunc(GL_LESS);
  r.gl.Disable(GL_CULL_FACE);
  // The projections negate y (rows top to bottom), which mirrors the winding:
  // triangles counter-clockwise seen from outside are clockwise on screen.
  r.gl.FrontFace(GL_CW);
  r.gl.CullFace(GL_BACK);
  r.gl.Disable(GL_DITHER);
  r.upload_geometry();
  r.upload_textures();
  if (auto e = r.ensure_framebuffer(config.width, config.height); !e.empty())
    return make_error("renderer", e);
  if (const GLenum error = r.gl.GetError(); error != GL_NO_ERROR)
    return make_error("renderer", "OpenGL error " + std::to_string(error) + " during set-up");
  r.context.release_current();  // any thread may render first
  return Renderer(std::move(impl));
}

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;
Renderer::~Renderer() = default;  // destroying the context frees its GL objects

const Frame& Renderer::render(const AgentPose& pose, const ProtocolConfig& protocol,
                              unsigned sensors) {
  return render(camera_frame(pose, protocol), protocol.vertical_fov_deg, sensors);
}

const Frame& Renderer::render(const CameraFrame& camera, float vertical_fov_deg, unsigned sensors) {
  Impl& r = *impl_;
  const RenderConfig& c = r.config;
  const Eigen::Matrix4f view_proj =
      perspective(vertical_fov_deg, float(c.width) / float(c.height), c.near_m, c.far_m) *
      view_matrix(camera);
  // The near plane's corners lie near_m * sqrt(1 + tan_h^2 + tan_v^2) from the
  // eye (a little more, for rounding): a surface further away is not cut.
  const float tan_v = std::tan(0.5f * vertical_fov_deg * kDegToRad);
  const float tan_h = tan_v * float(c.width) / float(c.height);
  const float guard =
      c.cull_back_faces ? 1.01f * c.near_m * std::sqrt(1.0f + tan_h * tan_h + tan_v * tan_v) + 1e-4f
                        : 0.0f;
  r.draw(view_proj, camera, false, c.width, c.height, sensors, c.near_m, c.far_m, guard);
  r.frame.vertical_fov_deg = vertical_fov_deg;
  return r.frame;
}

TopDownMap Renderer::render_top_down(const TopDownConfig& config) {
  Impl& r = *impl_;
  const Eigen::AlignedBox3f& b = r.scene->bounds;
  Eigen::AlignedBox2f box(Eigen::Vector2f(b.min().x(), b.min().z()),
                          Eigen::Vector2f(b.max().x(), b.max().z()));
  if (!config.region.isEmpty()) box = config.region;
  const float x0 = box.min().x() - config.margin_m, x1 = box.max().x() + config.margin_m;
  const float z0 = box.min().y() - config.margin_m, z1 = box.max().y() + config.margin_m;
  float ppm = config.pixels_per_metre;
  ppm = std::min({ppm, float(config.max_pixels) / (x1 - x0), float(config.max_pixels) / (z1 - z0)});
  const int width = std::max(1, int(std::ceil((x1 - x0) * ppm)));
  const int height = std::max(1, int(std::ceil((z1 - z0) * ppm)));
  TopDownMap map;
  map.metres_per_pixel = 1.0f / ppm;
  map.origin = {x0, z0};
  const float half_w = 0.5f * width * map.metres_per_pixel;
  const float half_h = 0.5f * height * map.metres_per_pixel;
  CameraFrame camera;
  camera.position = {x0 + half_w, config.cut_height, z0 + half_h};
  camera.forward = {0, -1, 0};
  camera.right = {1, 0, 0};
  camera.up = {0, 0, -1};  // image rows grow with +z
  const float far_m = std::max(0.1f, config.cut_height - b.min().y() + 1.0f);
  const Eigen::Matrix4f view_proj = orthographic(half_w, half_h, 0.0f, far_m) * view_matrix(camera);
  r.draw(view_proj, camera, true, width, height, kSensorAll, 0.0f, far_m, 0.0f);
  r.frame.vertical_fov_deg = 0;
  map.frame = r.frame;
  return map;
}

void Renderer::render_bare(const CameraFrame& camera, float vertical_fov_deg, BareLoop loop) {
  Impl& r = *impl_;
  const RenderConfig& c = r.config;
  auto stage_start = Clock::now();
  r.context.make_current();
  r.gl.BindVertexArray(r.vao);
  if (!r.bare_ibo || r.bare_ranges != r.last_drawn) {
    // The last frame's index ranges, concatenated so that one draw covers them
    // (or, textured, one draw each group's run of them).
    std::vector<std::uint32_t> merged;
    r.bare_segments.clear();
    for (const Impl::DrawnRange& d : r.last_drawn) {
      if (r.bare_segments.empty() || r.bare_segments.back().group != d.group)
        r.bare_segments.push_back({d.group, merged.size() * sizeof(std::uint32_t), 0});
      const auto* first = r.indices.data() + d.offset_bytes / sizeof(std::uint32_t);
      merged.insert(merged.end(), first, first + d.count);
      r.bare_segments.back().count += d.count;
    }
    if (!r.bare_ibo) r.gl.GenBuffers(1, &r.bare_ibo);
    r.gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, r.bare_ibo);
    r.gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(merged.size() * sizeof(std::uint32_t)),
                    merged.data(), GL_STATIC_DRAW);
    r.bare_ranges = r.last_drawn;
    r.bare_count = GLsizei(merged.size());
  }
  r.gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, r.bare_ibo);
  r.gl.BindFramebuffer(GL_FRAMEBUFFER, r.fbo);
  r.set_draw_mask(1);
  r.set_face_culling(false);  // a bare loop draws both sides
  r.gl.Viewport(0, 0, r.fbo_width, r.fbo_height);
  const float clear[] = {0, 0, 0, 1};
  const float clear_depth = 1.0f;
  r.gl.ClearBufferfv(GL_COLOR, 0, clear);
  r.gl.ClearBufferfv(GL_DEPTH, 0, &clear_depth);
  const Eigen::Matrix4f view_proj =
      perspective(vertical_fov_deg, float(c.width) / float(c.height), c.near_m, c.far_m) *
      view_matrix(camera);
  r.stats = {};
  r.stats.triangles = std::size_t(r.bare_count) / 3;
  if (loop == BareLoop::kUntextured) {
    r.gl.UseProgram(r.bare_program.id);
    r.gl.UniformMatrix4fv(r.bare_program.view_proj, 1, GL_FALSE, view_proj.data());
    r.gl.DrawElements(GL_TRIANGLES, r.bare_count, GL_UNSIGNED_INT, nullptr);
    r.stats.draw_calls = 1;
    r.stats.index_ranges = 1;
  } else {
    // One draw per group: a bind of its texture (with the renderer's filtering
    // and mipmaps, the same texture object) and, where the program changes, a
    // use and the matrix.
    const Impl::BareProgram* bound = nullptr;
    for (const Impl::BareSegment& s : r.bare_segments) {
      const Group& g = r.groups[s.group];
      const Impl::BareProgram* p =
          g.texture < 0 ? &r.bare_program : &r.bare_textured[g.cutout ? 1 : 0];
      if (p != bound) {
        bound = p;
        r.gl.UseProgram(p->id);
        r.gl.UniformMatrix4fv(p->view_proj, 1, GL_FALSE, view_proj.data());
      }
      if (g.texture >= 0) r.gl.BindTexture(GL_TEXTURE_2D, g.gl_texture);
      r.gl.DrawElements(GL_TRIANGLES, s.count, GL_UNSIGNED_INT,
                        reinterpret_cast<const void*>(s.offset_bytes));
      ++r.stats.draw_calls;
      ++r.stats.index_ranges;
    }
  }
  if (c.time_stages) {
    r.stats.submit_ms = ms_since(stage_start);
    r.gl.Finish();
    r.stats.raster_ms = ms_since(stage_start);
  }
  r.frame.rgb.resize(std::size_t(r.fbo_width) * r.fbo_height * 3);
  r.gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  r.gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  r.gl.ReadPixels(0, 0, r.fbo_width, r.fbo_height, GL_RGB, GL_UNSIGNED_BYTE, r.frame.rgb.data());
  if (c.time_stages) r.stats.read_rgb_ms = ms_since(stage_start);
  // The scene's index buffer is the one the VAO keeps for render().
  r.gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, r.ibo);
}

void Renderer::set_object_transform(int object, const Eigen::Affine3f& model_to_world) {
  assert(object >= 0 && object < int(impl_->object_spans.size()));
  impl_->context.make_current();
  impl_->move_object(object, model_to_world);
}

const RenderStats& Renderer::stats() const { return impl_->stats; }
const RenderConfig& Renderer::config() const { return impl_->config; }
const EglContextInfo& Renderer::context_info() const { return impl_->context.info(); }
std::size_t Renderer::scene_triangles() const { return impl_->scene_triangles; }
void Renderer::release() { impl_->context.release_current(); }

}  // namespace datnav
