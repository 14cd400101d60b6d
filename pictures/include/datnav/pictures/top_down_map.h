// A scene's top-down map for reading the scene (`datnav topdown`): an
// orthographic render with the ceiling cut away, the reachable grid positions
// (green dots) and the objects' boxes (targets orange, with their category
// names, the others blue).
#pragma once

#include <string>

#include "datnav/base/expected.h"
#include "datnav/nav/world.h"
#include "datnav/pictures/trajectory_figure.h"

namespace datnav {

struct TopDownPictureConfig {
  float pixels_per_metre = 50;
  float cut_height = 2.0f;      // geometry above this height is cut away, m
  bool labels = true;           // the targets' category names
  std::string device = "auto";  // EGL device (renderer.h)
};

struct TopDownPicture {
  Picture picture;
  float metres_per_pixel = 0;
  float origin_x = 0, origin_z = 0;  // world (x, z) of the top-left corner, m
};

// Renders and draws the map of `world`; fails when no renderer can be made.
Expected<TopDownPicture> draw_top_down_map(const World& world, const TopDownPictureConfig& config);

}  // namespace datnav
