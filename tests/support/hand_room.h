// The test room built in code, with every expected number worked out by hand.
//
// Interior x, z in [0, 4] m, walls 0.1 m thick and 2.5 m high, no ceiling.
//   Obstacle box (Shelf): x, z in [1.75, 2.25], height 1.0 m.
//   Bowl (dynamic): 0.2 x 0.1 x 0.2 m on top of the box, centred at (2, 1.05, 2).
//   GarbageCan: x in [1.85, 2.15], z in [2.25, 2.5], height 0.4 m, behind the box.
// With the 0.2 m capsule, grid cells (0.25 m) are free when their centre is at
// least 0.2 m from every obstacle footprint: 15 x 15 = 225 cells inside the
// walls, minus 3 x 3 under the box (x, z in {1.75, 2.0, 2.25}) and 3 more for
// the can (x in {1.75, 2.0, 2.25}, z = 2.5): 213 reachable positions.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "datnav/assets/scene.h"
#include "datnav/nav/motion.h"

namespace datnav::testing {

struct Rect {
  float x0, z0, x1, z1;
  float distance(float x, float z) const {
    const float dx = std::max({x0 - x, 0.0f, x - x1});
    const float dz = std::max({z0 - z, 0.0f, z - z1});
    return std::hypot(dx, dz);
  }
};

// A pose on the 0.25 m grid at (x, z) metres.
inline AgentPose at(float x, float z, int rotation, int horizon = 0) {
  AgentPose p;
  p.ix = static_cast<int>(std::lround(x / 0.25f));
  p.iz = static_cast<int>(std::lround(z / 0.25f));
  p.rotation = rotation;
  p.horizon = horizon;
  return p;
}

inline const std::vector<Rect>& hand_room_footprints() {
  static const std::vector<Rect> rects = {{1.75f, 1.75f, 2.25f, 2.25f},
                                          {1.85f, 2.25f, 2.15f, 2.5f}};
  return rects;
}

inline Scene make_hand_room() {
  Scene scene;
  scene.name = "hand_room";
  scene.source = "<hand room>";
  scene.room_type = "bedroom";
  Material grey;
  grey.base_color = {0.6f, 0.6f, 0.6f, 1};
  scene.materials.push_back(grey);
  auto add_box = [&](Eigen::Vector3f min, Eigen::Vector3f max) {
    scene.models.push_back(make_box_model(max - min, (min + max) / 2, 0));
    return static_cast<int>(scene.models.size()) - 1;
  };
  auto architecture = [&](Eigen::Vector3f min, Eigen::Vector3f max) {
    ArchitecturePiece piece;
    piece.model = add_box(min, max);
    scene.architecture.push_back(piece);
  };
  architecture({-0.1f, -0.1f, -0.1f}, {4.1f, 0.0f, 4.1f});  // floor, top at y = 0
  architecture({-0.1f, 0.0f, -0.1f}, {0.0f, 2.5f, 4.1f});   // west wall, x < 0
  architecture({4.0f, 0.0f, -0.1f}, {4.1f, 2.5f, 4.1f});    // east wall, x > 4
  architecture({0.0f, 0.0f, -0.1f}, {4.0f, 2.5f, 0.0f});    // south wall, z < 0
  architecture({0.0f, 0.0f, 4.0f}, {4.0f, 2.5f, 4.1f});     // north wall, z > 4
  auto object = [&](const char* id, const char* category, Eigen::Vector3f min, Eigen::Vector3f max,
                    bool is_static, int parent) {
    SceneObject o;
    o.id = id;
    o.category = category;
    o.model = add_box(min, max);
    o.is_static = is_static;
    o.parent = parent;
    scene.objects.push_back(o);
  };
  object("Shelf_0", "Shelf", {1.75f, 0.0f, 1.75f}, {2.25f, 1.0f, 2.25f}, true, -1);
  object("Bowl_0", "Bowl", {1.9f, 1.0f, 1.9f}, {2.1f, 1.1f, 2.1f}, false, 0);
  object("GarbageCan_0", "GarbageCan", {1.85f, 0.0f, 2.25f}, {2.15f, 0.4f, 2.5f}, true, -1);
  scene.agent_start = Eigen::Vector2f(1.0f, 1.0f);
  scene.compute_bounds();
  return scene;
}

}  // namespace datnav::testing
