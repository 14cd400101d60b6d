#include "datnav/render/pixel_visibility.h"

#include <algorithm>
#include <cmath>

namespace datnav {

namespace {

std::vector<ObjectPixels> count_pixels(const Frame& frame, int object_count, bool distances,
                                       float max_distance_m) {
  std::vector<ObjectPixels> out(std::max(object_count, 0));
  if (frame.instance.empty()) return out;
  const bool have_depth = distances && !frame.depth.empty();
  const float tan_v = std::tan(0.5f * frame.vertical_fov_deg * float(M_PI) / 180.0f);
  const float tan_h = tan_v * float(frame.width) / float(frame.height);
  for (int v = 0; v < frame.height; ++v) {
    const float y = (1.0f - 2.0f * (v + 0.5f) / frame.height) * tan_v;
    for (int u = 0; u < frame.width; ++u) {
      const std::size_t i = std::size_t(v) * frame.width + u;
      const int id = frame.instance[i];
      if (id < 0 || id >= object_count) continue;
      ObjectPixels& o = out[id];
      if (o.pixels == 0) {
        o.x0 = u, o.y0 = v, o.x1 = u + 1, o.y1 = v + 1;
      } else {
        o.x0 = std::min(o.x0, u), o.y0 = std::min(o.y0, v);
        o.x1 = std::max(o.x1, u + 1), o.y1 = std::max(o.y1, v + 1);
      }
      ++o.pixels;
      if (have_depth) {
        // Planar depth -> distance along the pixel's ray.
        const float x = (2.0f * (u + 0.5f) / frame.width - 1.0f) * tan_h;
        const float distance = frame.depth[i] * std::sqrt(1.0f + x * x + y * y);
        if (distance <= max_distance_m) ++o.near_pixels;
      }
    }
  }
  return out;
}

}  // namespace

std::vector<ObjectPixels> count_object_pixels(const Frame& frame, int object_count,
                                              float max_distance_m) {
  return count_pixels(frame, object_count, true, max_distance_m);
}

std::vector<ObjectPixels> count_object_pixels(const Frame& frame, int object_count) {
  return count_pixels(frame, object_count, false, 0.0f);
}

std::vector<int> pixel_visible_objects(const Frame& frame, int object_count,
                                       const PixelVisibilityConfig& config) {
  const auto counts = count_object_pixels(frame, object_count, config.max_distance_m);
  std::vector<int> out;
  for (int i = 0; i < object_count; ++i) {
    if (counts[i].near_pixels >= std::max(config.min_pixels, 1)) out.push_back(i);
  }
  return out;
}

VisibilityAgreement compare_with_ray_visibility(const World& world, Renderer& renderer,
                                                const PixelVisibilityConfig& config, int stride,
                                                int max_examples) {
  VisibilityAgreement result;
  const Scene& scene = *world.scene;
  const int objects = int(scene.objects.size());
  int ray_examples = 0, pixel_examples = 0;
  for (int s = 0; s < world.graph.state_count(); s += std::max(stride, 1)) {
    const AgentPose pose = world.graph.pose(s);
    const Eigen::Vector3f eye = camera_position(pose, world.protocol);
    const Frame& frame = renderer.render(pose, world.protocol, kSensorDepth | kSensorInstance);
    const auto counts = count_object_pixels(frame, objects, config.max_distance_m);
    ++result.states;
    for (int o = 0; o < objects; ++o) {
      const Eigen::AlignedBox3f& box = scene.objects[o].world_bounds;
      if ((box.center() - eye).norm() - 0.5f * box.sizes().norm() > config.max_distance_m) continue;
      ++result.pairs;
      const bool ray = world.visibility.is_visible(world.physics, pose, o);
      const bool pixel = counts[o].near_pixels >= std::max(config.min_pixels, 1);
      if (ray && pixel) ++result.both;
      if (ray == pixel) continue;
      int& shown = ray ? ray_examples : pixel_examples;
      (ray ? result.ray_only : result.pixel_only)++;
      if (shown++ < max_examples)
        result.examples.push_back({state_key(pose, world.protocol), o, ray, counts[o].near_pixels});
    }
  }
  return result;
}

}  // namespace datnav
