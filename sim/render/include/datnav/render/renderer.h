// First-person RGB, depth and instance sensors and top-down maps, rendered
// headlessly through EGL + OpenGL 3.3 core (renderer internals behind a pimpl).
//
// Camera: camera_frame() of visibility.h, so rendering and the ray-based
// visibility share one convention; pixel (u, v), row v from the top, looks
// along forward + ((2(u + 0.5) / W - 1) tan_h) right + ((1 - 2(v + 0.5) / H) tan_v) up,
// with tan_v = tan(vertical_fov / 2) and tan_h = (W / H) tan_v.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

#include "datnav/assets/scene.h"
#include "datnav/base/expected.h"
#include "datnav/nav/motion.h"
#include "datnav/nav/visibility.h"
#include "datnav/render/egl_context.h"

namespace datnav {

// Instance mask values besides object indices (Scene::objects, >= 0).
inline constexpr std::int32_t kInstanceBackground = -1;    // nothing drawn
inline constexpr std::int32_t kInstanceArchitecture = -2;  // floor, walls, ceiling, ...

// Which buffers render() reads back (drawing is the same for all).
enum Sensor : unsigned {
  kSensorRgb = 1u,
  kSensorDepth = 2u,
  kSensorInstance = 4u,
  kSensorAll = 7u
};

struct RenderConfig {
  int width = 300;   // pixels
  int height = 300;  // pixels
  // The agent's images are square: the image size is their side, in pixels
  // (the --size / --render-size / image_size of the commands and configs).
  void set_image_size(int side_px) { width = height = side_px; }
  float near_m = 0.02f;
  float far_m = 40.0f;
  bool cull = true;  // skip objects and architecture pieces outside the view frustum
  // Skip the back faces of closed, outward-wound surfaces (each edge shared by
  // two triangles, wound counter-clockwise seen from outside; not cut-out
  // textures) where the camera is outside them and the near plane does not cut
  // them: they lie behind their front faces, so far fewer fragments are
  // shaded. Opt-in, since the image is not bit for bit the same: about 1 pixel
  // in 10^5 differs, along silhouettes where a back face won the depth test by
  // rounding, or where a mesh passes through itself, which changed 1 or 2 of
  // 200 learned-agent records (docs/rendering.md).
  // Never in top-down maps.
  bool cull_back_faces = false;
  float ambient = 0.4f;  // light = ambient + (1 - ambient) (0.6 directional + 0.4 hemispheric)
  Eigen::Vector3f light_direction{0.35f, 1.0f, 0.25f};  // towards the light, world frame
  Eigen::Vector3f clear_color{0.0f, 0.0f, 0.0f};        // background RGB in [0, 1]
  EglContextConfig egl;
  // Finish the rasteriser after the draws and time each stage of a frame
  // (RenderStats' *_ms); for benchmarks and profiling, a little slower.
  bool time_stages = false;
};

// One rendered view. Rows top to bottom; buffers not requested stay empty.
struct Frame {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;       // width * height * 3
  std::vector<float> depth;            // width * height, metres along the view axis; 0: nothing
  std::vector<std::int32_t> instance;  // width * height: object index or kInstance*
  float vertical_fov_deg = 0;          // of the camera that rendered it (0: orthographic)

  std::int32_t instance_at(int u, int v) const { return instance[std::size_t(v) * width + u]; }
  float depth_at(int u, int v) const { return depth[std::size_t(v) * width + u]; }
};

struct RenderStats {
  int draw_calls = 0;
  int index_ranges = 0;                   // index ranges of those draws (a multi-draw has several)
  std::size_t triangles = 0;              // submitted to GL in the last frame
  int objects_drawn = 0;                  // scene objects not culled
  std::size_t face_culled_triangles = 0;  // of `triangles`, drawn with back faces culled
  // With RenderConfig::time_stages, wall time of the last frame's stages, ms
  // (0 otherwise, and for buffers not read back):
  double submit_ms = 0;         // clears, uniforms, culling and the draw calls issued
  double raster_ms = 0;         // the rasteriser finishing the frame (glFinish)
  double read_rgb_ms = 0;       // colour read back as RGB bytes
  double read_instance_ms = 0;  // instance ids read back
  double read_depth_ms = 0;     // depth read back and turned into metres
};

struct TopDownConfig {
  float pixels_per_metre = 50.0f;
  float cut_height = 2.0f;  // geometry above this height (m, world y) is cut away (ceiling)
  float margin_m = 0.25f;   // around the framed box
  // World (x, z) box to frame, m; empty (the default): the scene's bounds.
  // map_region(world) (world.h) frames what the agent can reach.
  Eigen::AlignedBox2f region;
  int max_pixels = 4096;  // per side; pixels_per_metre shrinks to fit
};

// A top-down orthographic render: image x = world +x, image rows = world +z,
// so the map is unmirrored seen from above with north (-z) up.
struct TopDownMap {
  Frame frame;                   // rgb + instance; depth = metres below cut_height
  Eigen::Vector2f origin{0, 0};  // world (x, z) of the top-left image corner, m
  float metres_per_pixel = 0.02f;
  Eigen::Vector2f pixel_of(float x, float z) const {
    return {(x - origin.x()) / metres_per_pixel, (z - origin.y()) / metres_per_pixel};
  }
};

// Owns an EGL context and the scene's geometry uploaded once; `scene` must
// outlive it. Used by one thread at a time: creation leaves the context current
// nowhere, the first render makes it current on the calling thread, and
// release() frees it before another thread takes over. Move-only.
class Renderer {
 public:
  static Expected<Renderer> create(const Scene& scene, const RenderConfig& config = {});

  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  ~Renderer();

  // First-person view of a pose (camera height, horizon and vertical field of
  // view from `protocol`). The frame is reused by the next call.
  const Frame& render(const AgentPose& pose, const ProtocolConfig& protocol,
                      unsigned sensors = kSensorAll);
  const Frame& render(const CameraFrame& camera, float vertical_fov_deg,
                      unsigned sensors = kSensorAll);
  TopDownMap render_top_down(const TopDownConfig& config = {});

  // Moves an object (model -> world), e.g. to PhysicsWorld::object_transform()
  // after physics moved a dynamic object; objects start at Scene::objects' transforms.
  void set_object_transform(int object, const Eigen::Affine3f& model_to_world);

  // Benchmark references ("bare GL loops"), both over the triangles the last
  // render() drew, at its size, then the RGB read-back (glReadPixels as RGB):
  // kUntextured: one draw, a constant-colour shader, no materials;
  // kTextured: one draw per texture (its triangles concatenated), one bind
  // each of the renderer's own texture objects (same mipmaps and filtering),
  // a shader that outputs the texel (with the alpha cut-out for textures that
  // have alpha), untextured triangles in one constant-colour draw.
  // Leaves the frame's RGB buffer overwritten.
  enum class BareLoop { kUntextured, kTextured };
  void render_bare(const CameraFrame& camera, float vertical_fov_deg,
                   BareLoop loop = BareLoop::kUntextured);

  const RenderStats& stats() const;
  const RenderConfig& config() const;
  const EglContextInfo& context_info() const;
  std::size_t scene_triangles() const;
  void release();  // frees the context from the calling thread

 private:
  struct Impl;
  explicit Renderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Ray of pixel centre (u, v) in the camera frame convention above (unit length).
Eigen::Vector3f pixel_ray(const CameraFrame& camera, float vertical_fov_deg, int width, int height,
                          float u, float v);

}  // namespace datnav
