#include "datnav/nav/visibility.h"
#include "datnav/base/random.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace datnav {
namespace {

constexpr float kDegToRad = float(M_PI) / 180.0f;

constexpr auto splitmix = splitmix64;  // datnav/base/random.h
float unit_float(std::uint64_t key) { return float(splitmix(key) >> 40) / float(1 << 24); }

// Area-weighted points on an object's surface, world frame, deterministic.
std::vector<Eigen::Vector3f> surface_samples(const Scene& scene, int object, int count) {
  const SceneObject& o = scene.objects[object];
  const Model& model = scene.models[o.model];
  std::vector<Eigen::Vector3f> a, b, c;
  std::vector<double> cumulative;
  double total = 0;
  for (const auto& part : model.parts) {
    for (std::size_t i = 0; i + 2 < part.indices.size(); i += 3) {
      a.push_back(o.transform * part.positions[part.indices[i]]);
      b.push_back(o.transform * part.positions[part.indices[i + 1]]);
      c.push_back(o.transform * part.positions[part.indices[i + 2]]);
      total += 0.5 * double((b.back() - a.back()).cross(c.back() - a.back()).norm());
      cumulative.push_back(total);
    }
  }
  std::vector<Eigen::Vector3f> points;
  points.push_back(o.world_bounds.center());
  if (total <= 0) return points;
  for (int k = 0; k < count; ++k) {
    const std::uint64_t key = (std::uint64_t(object) << 32) | std::uint64_t(k) * 3;
    // Stratified in area so small counts still cover the whole surface.
    const double target = (k + unit_float(key)) / count * total;
    const std::size_t t = std::min<std::size_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), target) - cumulative.begin(),
        cumulative.size() - 1);
    float u = unit_float(key + 1);
    float v = unit_float(key + 2);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    points.push_back(a[t] + u * (b[t] - a[t]) + v * (c[t] - a[t]));
  }
  return points;
}

// What the ray from a camera position to each surface sample of one object
// hit: 1 the object, 0 something else or nothing, -1 not cast yet. The ray
// depends only on the camera position and the sample, so every heading and
// horizon at a grid position shares it (states_seeing).
using SampleRays = std::vector<std::int8_t>;

// is_visible() for one object's samples, casting only the rays `rays` does not
// know yet (every ray when it is null).
bool visible_from(const PhysicsWorld& world, const CameraFrame& cam, const ProtocolConfig& protocol,
                  const VisibilityConfig& config, const std::vector<Eigen::Vector3f>& samples,
                  const Eigen::Vector3f& centre, float radius, int object, SampleRays* rays) {
  const float max_distance = protocol.visibility_distance;
  if ((centre - cam.position).norm() - radius > max_distance) return false;
  const float half_v = 0.5f * protocol.vertical_fov_deg * kDegToRad;
  const float half_h = std::atan(protocol.aspect * std::tan(half_v));
  const float margin = config.frustum_margin_deg * kDegToRad;
  const float tan_v = std::tan(half_v - margin);
  const float tan_h = std::tan(half_h - margin);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const Eigen::Vector3f& p = samples[k];
    const Eigen::Vector3f d = p - cam.position;
    const float depth = d.dot(cam.forward);
    if (depth <= 1e-3f) continue;
    if (std::abs(d.dot(cam.right)) > depth * tan_h || std::abs(d.dot(cam.up)) > depth * tan_v)
      continue;
    if (rays && (*rays)[k] >= 0) {
      if ((*rays)[k] == 1) return true;
      continue;
    }
    // Rays stop at the success radius, so a hit on the object is within it.
    const float length = d.norm();
    const Eigen::Vector3f end =
        cam.position + d * (std::min(length + 0.02f, max_distance) / length);
    const auto hit = world.ray_cast(cam.position, end);
    const bool seen = hit && hit->object == object;
    if (rays) (*rays)[k] = seen ? 1 : 0;
    if (seen) return true;
  }
  return false;
}

}  // namespace

CameraFrame camera_frame(const AgentPose& pose, const ProtocolConfig& config) {
  const float yaw = pose.rotation * kDegToRad;
  const float pitch = pose.horizon * kDegToRad;  // positive looks down
  CameraFrame frame;
  frame.position = camera_position(pose, config);
  frame.forward = {std::sin(yaw) * std::cos(pitch), -std::sin(pitch),
                   std::cos(yaw) * std::cos(pitch)};
  frame.right = {-std::cos(yaw), 0.0f, std::sin(yaw)};  // forward x world-up
  frame.up = frame.right.cross(frame.forward);
  return frame;
}

VisibilityOracle::VisibilityOracle(const Scene& scene, const ProtocolConfig& protocol,
                                   const VisibilityConfig& config)
    : scene_(&scene), protocol_(protocol), config_(config) {
  for (int i = 0; i < static_cast<int>(scene.objects.size()); ++i) {
    samples_.push_back(surface_samples(scene, i, config.samples_per_object));
    const Eigen::AlignedBox3f& box = scene.objects[i].world_bounds;
    centre_.push_back(box.center());
    radius_.push_back(0.5f * box.sizes().norm());
  }
}

bool VisibilityOracle::is_visible(const PhysicsWorld& world, const AgentPose& pose,
                                  int object) const {
  return visible_from(world, camera_frame(pose, protocol_), protocol_, config_, samples_[object],
                      centre_[object], radius_[object], object, nullptr);
}

std::vector<int> VisibilityOracle::visible_objects(const PhysicsWorld& world,
                                                   const AgentPose& pose) const {
  std::vector<int> out;
  for (int i = 0; i < static_cast<int>(samples_.size()); ++i) {
    if (is_visible(world, pose, i)) out.push_back(i);
  }
  return out;
}

std::vector<std::uint8_t> VisibilityOracle::states_seeing(const PhysicsWorld& world,
                                                          const NavGraph& graph,
                                                          const std::string& category) const {
  std::vector<std::uint8_t> goal(graph.state_count(), 0);
  std::vector<int> candidates;
  for (int i = 0; i < static_cast<int>(scene_->objects.size()); ++i) {
    if (scene_->objects[i].category == category) candidates.push_back(i);
  }
  if (candidates.empty()) return goal;
  const int per_position = graph.rotations() * graph.horizons();
  for (int p = 0; p < graph.position_count(); ++p) {
    const AgentPose base = graph.pose(p * per_position);
    const Eigen::Vector3f eye = camera_position(base, protocol_);
    std::vector<int> near;
    for (int o : candidates) {
      if ((centre_[o] - eye).norm() - radius_[o] <= protocol_.visibility_distance)
        near.push_back(o);
    }
    if (near.empty()) continue;
    std::vector<SampleRays> rays(near.size());
    for (std::size_t i = 0; i < near.size(); ++i) rays[i].assign(samples_[near[i]].size(), -1);
    for (int k = 0; k < per_position; ++k) {
      const int state = p * per_position + k;
      const CameraFrame cam = camera_frame(graph.pose(state), protocol_);
      for (std::size_t i = 0; i < near.size(); ++i) {
        const int o = near[i];
        if (visible_from(world, cam, protocol_, config_, samples_[o], centre_[o], radius_[o], o,
                         &rays[i])) {
          goal[state] = 1;
          break;
        }
      }
    }
  }
  return goal;
}

}  // namespace datnav
