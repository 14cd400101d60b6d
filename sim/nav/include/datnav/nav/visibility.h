// Geometric (ray-based) object visibility.
//
// An object is visible from a pose when at least one of its surface sample
// points is inside the camera frustum and a Bullet ray from the camera towards
// it first hits the object itself, at a point within visibility_distance of the
// camera. The renderer adds a pixel-based test that is checked against this one.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "datnav/assets/scene.h"
#include "datnav/nav/motion.h"
#include "datnav/nav/nav_graph.h"
#include "datnav/nav/physics.h"

namespace datnav {

struct VisibilityConfig {
  // Area-weighted surface points (plus the box centre). 48 rather than fewer:
  // with 24 the pixel test found visible corners of large objects that no
  // sample reached (the renderer issue's agreement study).
  int samples_per_object = 48;
  // Shrink the frustum by about half a pixel (300 px over 90 degrees) each
  // side: a face lying exactly in the view's edge plane covers no pixel.
  float frustum_margin_deg = 0.15f;
};

// Camera frame of a pose: right-handed, x right, y up, looking along `forward`.
struct CameraFrame {
  Eigen::Vector3f position;
  Eigen::Vector3f forward;
  Eigen::Vector3f right;
  Eigen::Vector3f up;
};
CameraFrame camera_frame(const AgentPose& pose, const ProtocolConfig& config);

class VisibilityOracle {
 public:
  VisibilityOracle(const Scene& scene, const ProtocolConfig& protocol,
                   const VisibilityConfig& config = {});

  bool is_visible(const PhysicsWorld& world, const AgentPose& pose, int object) const;
  // Indices of all visible objects, ascending.
  std::vector<int> visible_objects(const PhysicsWorld& world, const AgentPose& pose) const;
  // goal[state] = 1 where some object of `category` is visible.
  std::vector<std::uint8_t> states_seeing(const PhysicsWorld& world, const NavGraph& graph,
                                          const std::string& category) const;
  const std::vector<Eigen::Vector3f>& samples(int object) const { return samples_[object]; }

 private:
  const Scene* scene_;
  ProtocolConfig protocol_;
  VisibilityConfig config_;
  std::vector<std::vector<Eigen::Vector3f>> samples_;  // world-space points per object
  std::vector<float> radius_;                          // bounding-sphere radius per object
  std::vector<Eigen::Vector3f> centre_;
};

}  // namespace datnav
