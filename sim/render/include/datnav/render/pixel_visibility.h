// Pixel-based object visibility from the instance sensor, and its check
// against the ray-based VisibilityOracle (visibility.h).
//
// An object is visible when at least `min_pixels` pixels of its instance mask
// are within `max_distance_m` (straight-line distance from the camera to the
// surface seen through the pixel, the oracle's "ray hit within 1.5 m").
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "datnav/nav/world.h"
#include "datnav/render/renderer.h"

namespace datnav {

struct PixelVisibilityConfig {
  int min_pixels = 1;           // N: pixels of the mask needed (at the frame's resolution)
  float max_distance_m = 1.5f;  // success radius (ProtocolConfig::visibility_distance)
};

struct ObjectPixels {
  int pixels = 0;       // mask pixels in the image
  int near_pixels = 0;  // of which within max_distance_m (needs the depth sensor)
  // Pixel bounding box, xyxy with exclusive max (x1 = last column + 1); empty when pixels == 0.
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

// Per object of the scene (object_count entries), from a perspective frame with
// instance (and, for near_pixels, depth) buffers.
std::vector<ObjectPixels> count_object_pixels(const Frame& frame, int object_count,
                                              float max_distance_m);
// The same without the distances: pixels and boxes only, near_pixels 0 (what
// the rule detector and the frame's truth need; the depth is not read).
std::vector<ObjectPixels> count_object_pixels(const Frame& frame, int object_count);

// Indices of the visible objects, ascending.
std::vector<int> pixel_visible_objects(const Frame& frame, int object_count,
                                       const PixelVisibilityConfig& config = {});

// One (state, object) pair where the two tests disagree.
struct VisibilityDisagreement {
  std::string state;  // state key "x|z|rotation|horizon"
  int object = -1;
  bool ray_visible = false;
  int near_pixels = 0;
};

// Agreement over every reachable state of a world (or every `stride`-th) and
// every object within reach (bounding sphere inside max_distance_m).
struct VisibilityAgreement {
  long states = 0;
  long pairs = 0;                                // (state, object) pairs compared
  long both = 0;                                 // visible by both tests
  long ray_only = 0;                             // ray test says visible, pixel test not
  long pixel_only = 0;                           // pixel test says visible, ray test not
  std::vector<VisibilityDisagreement> examples;  // the first ones of each kind
  double agreement() const { return pairs ? 1.0 - double(ray_only + pixel_only) / pairs : 1.0; }
  // Agreement restricted to pairs where at least one test says visible.
  double positive_agreement() const {
    const long any = both + ray_only + pixel_only;
    return any ? double(both) / any : 1.0;
  }
};

VisibilityAgreement compare_with_ray_visibility(const World& world, Renderer& renderer,
                                                const PixelVisibilityConfig& config = {},
                                                int stride = 1, int max_examples = 20);

}  // namespace datnav
