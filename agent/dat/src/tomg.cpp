#include "datnav/dat/tomg.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <numeric>

namespace datnav::dat {
namespace {

float radians(float degrees) { return degrees * std::numbers::pi_v<float> / 180.0f; }

}  // namespace

std::array<float, kNodeValues> TomgNode::values() const {
  return {box[0], box[1], box[2], box[3], confidence, x, z, rotation, horizon};
}

Tomg::Tomg(int length, float confidence_threshold, TomgKeep keep, int feature_values)
    : length_(length),
      threshold_(confidence_threshold),
      feature_values_(feature_values),
      keep_(keep) {
  assert(length > 0 && feature_values >= 0);
}

bool Tomg::observe(const TomgNode& node) {
  if (!(node.confidence > threshold_)) return false;
  nodes_.push_back(node);
  // Latest-in-path never needs more than L nodes; nearest-in-space keeps them
  // all, because a node far now may be the nearest later.
  if (keep_ == TomgKeep::LatestInPath && static_cast<int>(nodes_.size()) > length_) {
    nodes_.erase(nodes_.begin());
  }
  return true;
}

std::vector<TomgNode> Tomg::kept(const TomgPose& current) const {
  const int n = static_cast<int>(nodes_.size());
  if (n <= length_) return nodes_;
  if (keep_ == TomgKeep::LatestInPath) return {nodes_.end() - length_, nodes_.end()};
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  auto distance2 = [&](int i) {
    const float dx = nodes_[i].x - current.x, dz = nodes_[i].z - current.z;
    return dx * dx + dz * dz;
  };
  // Nearest first; among equally near nodes the more recent one wins.
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const float da = distance2(a), db = distance2(b);
    return da != db ? da < db : a > b;
  });
  order.resize(length_);
  std::sort(order.begin(), order.end());  // back to visit order
  std::vector<TomgNode> out;
  out.reserve(length_);
  for (int i : order) out.push_back(nodes_[i]);
  return out;
}

std::vector<float> Tomg::features(const TomgPose& current, bool egocentric, int* valid) const {
  const auto nodes = kept(current);
  const std::size_t width = static_cast<std::size_t>(kEgoValues + feature_values_);
  std::vector<float> out(static_cast<std::size_t>(length_) * width, 0.0f);
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    auto row = egocentric ? egocentric_features(nodes[i], current) : start_frame_features(nodes[i]);
    const auto at = out.begin() + static_cast<std::ptrdiff_t>(i * width);
    if (feature_values_ > 0) {
      std::fill(row.begin(), row.begin() + 5, 0.0f);  // box and confidence: not stored
      const auto& f = nodes[i].feature;
      assert(static_cast<int>(f.size()) == feature_values_);
      std::copy_n(f.begin(),
                  std::min<std::size_t>(f.size(), static_cast<std::size_t>(feature_values_)),
                  at + kEgoValues);
    }
    std::copy(row.begin(), row.end(), at);
  }
  if (valid) *valid = static_cast<int>(nodes.size());
  return out;
}

std::array<float, kEgoValues> egocentric_features(const TomgNode& node, const TomgPose& current) {
  const float rotation = radians(node.rotation - current.rotation);
  const float horizon = radians(node.horizon - current.horizon);
  return {node.box[0],        node.box[1],        node.box[2],        node.box[3],
          node.confidence,    node.x - current.x, node.z - current.z, std::sin(rotation),
          std::cos(rotation), std::sin(horizon),  std::cos(horizon)};
}

std::array<float, kEgoValues> start_frame_features(const TomgNode& node) {
  const float rotation = radians(node.rotation), horizon = radians(node.horizon);
  return {node.box[0],      node.box[1], node.box[2],        node.box[3],        node.confidence,
          node.x,           node.z,      std::sin(rotation), std::cos(rotation), std::sin(horizon),
          std::cos(horizon)};
}

int conv_source_node(int centre, int tap, int dilation, int valid, bool circle) {
  if (centre < 0 || centre >= valid) return -1;
  const int source = centre + tap * dilation;
  if (circle) return ((source % valid) + valid) % valid;
  return source >= 0 && source < valid ? source : -1;
}

}  // namespace datnav::dat
