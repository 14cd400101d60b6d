// The target-oriented memory graph (TOMG, paper section "Navigation Thinking")
// and its egocentric coordinate transform (paper eq. 5). Plain C++, no LibTorch:
// the agent keeps the graph, the network reads the L x 11 features it produces.
#pragma once

#include <array>
#include <vector>

#include "datnav/dat/config.h"

namespace datnav::dat {

// One visited target-visible node: 9 values. Position and angles are relative
// to the episode start (the start is the origin, its heading the z axis).
struct TomgNode {
  std::array<float, 4> box{0, 0, 0, 0};  // target box x0, y0, x1, y1 normalised by image size
  float confidence = 0;                  // target confidence
  float x = 0, z = 0;                    // metres, relative to the start
  float rotation = 0, horizon = 0;       // degrees; rotation relative to the start heading
  // What an object or image memory stores at the node instead of the box and
  // confidence (DatConfig::memory_feature); empty for the TOMG.
  std::vector<float> feature;
  std::array<float, kNodeValues> values() const;
};

// The agent's current pose in the same start frame.
struct TomgPose {
  float x = 0, z = 0;
  float rotation = 0, horizon = 0;  // degrees
};

class Tomg {
 public:
  // feature_values: the length of every node's `feature` (0 for the TOMG).
  Tomg(int length, float confidence_threshold, TomgKeep keep, int feature_values = 0);

  void clear() { nodes_.clear(); }
  // Adds `node` when its confidence exceeds the threshold (cf); returns whether it did.
  bool observe(const TomgNode& node);

  // Every target-visible node seen so far, in visit order.
  const std::vector<TomgNode>& visited() const { return nodes_; }
  // The at most L nodes kept for the current pose, in visit order.
  std::vector<TomgNode> kept(const TomgPose& current) const;
  // L x 11 features (row-major), the valid rows first, zero-filled after them;
  // `valid` receives the number of valid rows. egocentric=false gives the
  // start-frame features of the "w/o Egocentric" ablation (same 11-value layout).
  // With feature values F > 0 a row is 11 + F: the 11 with the box and
  // confidence zeroed (the node does not store them), then the node's feature.
  std::vector<float> features(const TomgPose& current, bool egocentric, int* valid) const;

  int length() const { return length_; }

 private:
  int length_;
  float threshold_;
  int feature_values_ = 0;
  TomgKeep keep_;
  std::vector<TomgNode> nodes_;
};

// Paper eq. 5: box 4, confidence, x - x_c, z - z_c, sin and cos of the rotation
// difference, sin and cos of the horizon difference (angles in radians inside).
std::array<float, kEgoValues> egocentric_features(const TomgNode& node, const TomgPose& current);
// The same layout in the start frame (no transform): x, z, sin/cos of rotation and horizon.
std::array<float, kEgoValues> start_frame_features(const TomgNode& node);

// Source node of tap `tap` (-1, 0, +1) of a dilation-`dilation` temporal
// convolution centred on node `centre`, over a sequence whose first `valid`
// nodes are real. Circle padding wraps over the valid nodes only:
// (centre + tap * dilation) mod valid; zero padding returns -1 outside
// [0, valid). Returns -1 for a centre that is not valid.
int conv_source_node(int centre, int tap, int dilation, int valid, bool circle);

}  // namespace datnav::dat
