// Closed-surface analysis for back-face culling: vertices welded by exact
// position, directed edges matched with their reverses, triangles joined into
// connected surfaces (union-find) and each surface's signed volume.
#include "closed_surface.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include "datnav/base/hash.h"

namespace datnav::render {
namespace {

constexpr std::uint32_t kNone = ~0u;

struct PositionKey {
  std::array<std::uint32_t, 3> bits;
  bool operator==(const PositionKey&) const = default;
};
struct PositionHash {
  std::size_t operator()(const PositionKey& k) const {
    return std::size_t(fnv1a64_words(k.bits, kKeyHashBasis));
  }
};

PositionKey key_of(const Eigen::Vector3f& p) {
  PositionKey k;
  for (int i = 0; i < 3; ++i) {
    const float v = p[i] + 0.0f;  // -0 and +0 are one position
    std::memcpy(&k.bits[i], &v, sizeof(v));
  }
  return k;
}

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) { return (std::uint64_t(a) << 32) | b; }

// A triangle's corners as welded position ids, rotated to start at the least
// (so a triangle and its rotations have one key, and its reverse another).
std::array<std::uint32_t, 3> canonical(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  if (b < a && b < c) return {b, c, a};
  if (c < a && c < b) return {c, a, b};
  return {a, b, c};
}
struct TripleHash {
  std::size_t operator()(const std::array<std::uint32_t, 3>& t) const {
    return std::size_t((std::uint64_t(t[0]) * 0x9E3779B97F4A7C15ull) ^
                       (std::uint64_t(t[1]) * 0xC2B2AE3D27D4EB4Full) ^ t[2]);
  }
};

std::uint32_t find(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// One model's analysis, step by step: welded corners, matched edges,
// surfaces joined across them, each surface's volume and bounds, then each
// part's runs.
class SurfaceAnalysis {
 public:
  explicit SurfaceAnalysis(const Model& model) : model_(model) {
    weld();
    match_edges();
    join_surfaces();
    measure_surfaces();
  }
  std::vector<TriangleRun> part_runs(std::size_t p, std::uint32_t min_run);

 private:
  struct Surface {
    bool bad = false;
    double volume = 0;  // signed, six times, about the surface's first corner
    Eigen::Vector3d origin;
    bool has_origin = false;
    Eigen::AlignedBox3f bounds;
  };
  void weld();
  void match_edges();
  void join_surfaces();
  void measure_surfaces();
  bool degenerate(std::uint32_t t) const {
    const auto& c = corners_[t];
    return c[0] == c[1] || c[1] == c[2] || c[2] == c[0];
  }
  bool closed(const Surface& s) const {
    if (s.bad) return false;
    const double side = double(s.bounds.sizes().maxCoeff());
    return s.volume / 6.0 > 1e-6 * side * side * side;
  }

  const Model& model_;
  std::vector<Eigen::Vector3d> welded_;
  std::vector<std::array<std::uint32_t, 3>> corners_;
  std::vector<std::uint32_t> part_first_;  // first triangle of each part
  std::uint32_t n_ = 0;
  // Directed edges -> the triangle using them (kNone: used more than once).
  std::unordered_map<std::uint64_t, std::uint32_t> edges_;
  std::unordered_set<std::array<std::uint32_t, 3>, TripleHash> triangles_;
  std::vector<std::uint32_t> parent_;
  std::vector<char> bad_;
  std::unordered_map<std::uint32_t, Surface> surfaces_;
};

// Welded corners of every triangle of every part, in order.
void SurfaceAnalysis::weld() {
  std::unordered_map<PositionKey, std::uint32_t, PositionHash> ids;
  for (const MeshPart& part : model_.parts) {
    part_first_.push_back(std::uint32_t(corners_.size()));
    for (std::size_t t = 0; t + 2 < part.indices.size(); t += 3) {
      std::array<std::uint32_t, 3> c{};
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t index = part.indices[t + k];
        const Eigen::Vector3f p =
            index < part.positions.size() ? part.positions[index] : Eigen::Vector3f::Zero();
        const auto [it, added] = ids.emplace(key_of(p), std::uint32_t(welded_.size()));
        if (added) welded_.push_back(p.cast<double>());
        c[k] = it->second;
      }
      corners_.push_back(c);
    }
  }
  n_ = std::uint32_t(corners_.size());
}

void SurfaceAnalysis::match_edges() {
  edges_.reserve(std::size_t(n_) * 3);
  triangles_.reserve(n_);
  for (std::uint32_t t = 0; t < n_; ++t) {
    if (degenerate(t)) continue;
    const auto& c = corners_[t];
    for (int k = 0; k < 3; ++k) {
      const auto [it, added] = edges_.emplace(edge_key(c[k], c[(k + 1) % 3]), t);
      if (!added) it->second = kNone;
    }
    triangles_.insert(canonical(c[0], c[1], c[2]));
  }
}

// Surfaces: triangles joined across matched edges; a surface with an open,
// over-used or double-sided triangle is not closed.
void SurfaceAnalysis::join_surfaces() {
  parent_.resize(n_);
  std::iota(parent_.begin(), parent_.end(), 0u);
  bad_.assign(n_, 0);
  for (std::uint32_t t = 0; t < n_; ++t) {
    if (degenerate(t)) continue;
    const auto& c = corners_[t];
    if (triangles_.count(canonical(c[0], c[2], c[1]))) bad_[t] = 1;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = c[k], b = c[(k + 1) % 3];
      const auto forward = edges_.find(edge_key(a, b));
      const auto reverse = edges_.find(edge_key(b, a));
      if (forward->second == kNone || reverse == edges_.end() || reverse->second == kNone) {
        bad_[t] = 1;
        continue;
      }
      const std::uint32_t x = find(parent_, t), y = find(parent_, reverse->second);
      if (x != y) parent_[std::max(x, y)] = std::min(x, y);
    }
  }
}

void SurfaceAnalysis::measure_surfaces() {
  for (std::uint32_t t = 0; t < n_; ++t) {
    if (degenerate(t)) continue;
    Surface& s = surfaces_[find(parent_, t)];
    const auto& c = corners_[t];
    if (!s.has_origin) {
      s.origin = welded_[c[0]];
      s.has_origin = true;
    }
    s.bad = s.bad || bad_[t];
    const Eigen::Vector3d p0 = welded_[c[0]] - s.origin, p1 = welded_[c[1]] - s.origin,
                          p2 = welded_[c[2]] - s.origin;
    s.volume += p0.dot(p1.cross(p2));
    for (int k = 0; k < 3; ++k) s.bounds.extend(welded_[c[k]].cast<float>());
  }
}

// Runs of part p: a new run where the surface changes (degenerate triangles
// join the run they are in), then short runs merged.
std::vector<TriangleRun> SurfaceAnalysis::part_runs(std::size_t p, std::uint32_t min_run) {
  const std::uint32_t first = part_first_[p];
  const std::uint32_t count = std::uint32_t(model_.parts[p].indices.size() / 3);
  std::vector<TriangleRun> raw;
  std::uint32_t surface_of_run = kNone;
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint32_t t = first + i;
    const bool skip = degenerate(t);
    const std::uint32_t root = skip ? kNone : find(parent_, t);
    if (raw.empty() || (!skip && root != surface_of_run && surface_of_run != kNone)) {
      const bool is_closed = !skip && closed(surfaces_[root]);
      TriangleRun run;
      run.first = i;
      run.closed = skip || is_closed;
      if (!skip && is_closed) run.surface_bounds = surfaces_[root].bounds;
      raw.push_back(run);
      surface_of_run = root;
    } else if (surface_of_run == kNone && !skip) {
      // The run so far holds only degenerate triangles: it takes this surface.
      surface_of_run = root;
      raw.back().closed = closed(surfaces_[root]);
      if (raw.back().closed) raw.back().surface_bounds = surfaces_[root].bounds;
    }
    ++raw.back().count;
  }
  // A short closed run between runs that are not closed is drawn with them
  // (both sides, as always correct): fewer switches of the culling state.
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const bool open_before = i > 0 && !raw[i - 1].closed;
    const bool open_after = i + 1 < raw.size() && !raw[i + 1].closed;
    if (raw[i].closed && raw[i].count < min_run && (open_before || open_after)) {
      raw[i].closed = false;
      raw[i].surface_bounds.setEmpty();
    }
  }
  std::vector<TriangleRun> runs;
  for (const TriangleRun& r : raw) {
    if (!runs.empty()) {
      TriangleRun& last = runs.back();
      if (last.closed == r.closed && last.count < min_run) {
        last.count += r.count;
        last.surface_bounds.extend(r.surface_bounds);
        continue;
      }
    }
    runs.push_back(r);
  }
  return runs;
}

}  // namespace

std::vector<std::vector<TriangleRun>> closed_surface_runs(const Model& model,
                                                          std::uint32_t min_run) {
  SurfaceAnalysis analysis(model);
  std::vector<std::vector<TriangleRun>> runs(model.parts.size());
  for (std::size_t p = 0; p < model.parts.size(); ++p) runs[p] = analysis.part_runs(p, min_run);
  return runs;
}

}  // namespace datnav::render
