// Bullet collision world of a scene (the mutable physics state).
//
// Architecture and static objects become static triangle meshes; dynamic
// (small) objects become convex hulls with mass; the agent is a capsule swept
// through the world for MoveAhead. Bullet types stay behind the pimpl.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <vector>

#include "datnav/assets/scene.h"
#include "datnav/base/expected.h"
#include "datnav/base/protocol.h"

namespace datnav {

struct PhysicsConfig {
  float dynamic_density = 400.0f;  // kg/m^3 of dynamic objects' convex hulls
  float min_dynamic_mass = 0.05f;  // kg
  float hull_margin = 0.002f;      // Bullet collision margin of convex hulls, m
};

struct RayHit {
  float fraction = 1.0f;  // along the ray, 0..1
  Eigen::Vector3f point{0, 0, 0};
  // The surface's own normal (triangle winding for meshes, outward for hulls),
  // not flipped towards the ray: a ceiling seen from above still faces down.
  Eigen::Vector3f normal{0, 0, 0};
  int object = -1;  // Scene::objects index, or -1 for architecture
};

class PhysicsWorld {
 public:
  // Fails (message naming the scene) on degenerate geometry.
  static Expected<PhysicsWorld> build(const Scene& scene, const AgentBody& body,
                                      const PhysicsConfig& config = {});
  PhysicsWorld(PhysicsWorld&&) noexcept;
  PhysicsWorld& operator=(PhysicsWorld&&) noexcept;
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;
  ~PhysicsWorld();

  const AgentBody& body() const;
  // Bounds of all collision geometry, world frame, m.
  Eigen::AlignedBox3f bounds() const;

  // True when the agent capsule standing on `floor` (world point, m) touches nothing.
  bool capsule_fits(const Eigen::Vector3f& floor) const;
  // True when the capsule can be swept from standing on `from` to standing on
  // `to` without touching anything.
  bool capsule_sweep_free(const Eigen::Vector3f& from, const Eigen::Vector3f& to) const;
  // Closest hit along the segment, or nullopt.
  std::optional<RayHit> ray_cast(const Eigen::Vector3f& from, const Eigen::Vector3f& to) const;
  // Every hit along the segment, sorted by fraction.
  std::vector<RayHit> ray_cast_all(const Eigen::Vector3f& from, const Eigen::Vector3f& to) const;

  // Rigid-body simulation of the dynamic objects (static geometry stays put).
  void simulate(float seconds, float time_step = 1.0f / 240.0f);
  // Current world transform of a scene object (dynamic ones move when simulated).
  Eigen::Affine3f object_transform(int object) const;
  // Largest linear speed among dynamic objects, m/s (0 when none).
  float max_dynamic_speed() const;
  // Number of contact points with penetration deeper than `depth` (m) between
  // distinct bodies, after a collision pass.
  int count_penetrations(float depth) const;

 private:
  struct Impl;
  explicit PhysicsWorld(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace datnav
