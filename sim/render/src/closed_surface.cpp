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

}  // namespace

std::vector<std::vector<TriangleRun>> closed_surface_runs(const Model& model,
                                                          std::uint32_t min_run) {
  // Welded corners of every triangle of every part, in order.
  std::unordered_map<PositionKey, std::uint32_t, PositionHash> ids;
  std::vector<Eigen::Vector3d> welded;
  std::vector<std::array<std::uint32_t, 3>> corners;
  std::vector<std::uint32_t> part_first;  // first triangle of each part
  for (const MeshPart& part : model.parts) {
    part_first.push_back(std::uint32_t(corners.size()));
    for (std::size_t t = 0; t + 2 < part.indices.size(); t += 3) {
      std::array<std::uint32_t, 3> c{};
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t index = part.indices[t + k];
        const Eigen::Vector3f p =
            index < part.positions.size() ? part.positions[index] : Eigen::Vector3f::Zero();
        const auto [it, added] = ids.emplace(key_of(p), std::uint32_t(welded.size()));
        if (added) welded.push_back(p.cast<double>());
        c[k] = it->second;
      }
      corners.push_back(c);
    }
  }
  const std::uint32_t n = std::uint32_t(corners.size());
  auto degenerate = [&](std::uint32_t t) {
    const auto& c = corners[t];
    return c[0] == c[1] || c[1] == c[2] || c[2] == c[0];
  };
  // Directed edges -> the triangle using them (kNone: used more than once).
  std::unordered_map<std::uint64_t, std::uint32_t> edges;
  edges.reserve(std::size_t(n) * 3);
  std::unordered_set<std::array<std::uint32_t, 3>, TripleHash> triangles;
  triangles.reserve(n);
  for (std::uint32_t t = 0; t < n; ++t) {
    if (degenerate(t)) continue;
    const auto& c = corners[t];
    for (int k = 0; k < 3; ++k) {
      const auto [it, added] = edges.emplace(edge_key(c[k], c[(k + 1) % 3]), t);
      if (!added) it->second = kNone;
    }
    triangles.insert(canonical(c[0], c[1], c[2]));
  }
  // Surfaces: triangles joined across matched edges; a surface with an open,
  // over-used or double-sided triangle is not closed.
  std::vector<std::uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<char> bad(n, 0);
  for (std::uint32_t t = 0; t < n; ++t) {
    if (degenerate(t)) continue;
    const auto& c = corners[t];
    if (triangles.count(canonical(c[0], c[2], c[1]))) bad[t] = 1;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = c[k], b = c[(k + 1) % 3];
      const auto forward = edges.find(edge_key(a, b));
      const auto reverse = edges.find(edge_key(b, a));
      if (forward->second == kNone || reverse == edges.end() || reverse->second == kNone) {
        bad[t] = 1;
        continue;
      }
      const std::uint32_t x = find(parent, t), y = find(parent, reverse->second);
      if (x != y) parent[std::max(x, y)] = std::min(x, y);
    }
  }
  struct Surface {
    bool bad = false;
    double volume = 0;  // signed, six times, about the surface's first corner
    Eigen::Vector3d origin;
    bool has_origin = false;
    Eigen::AlignedBox3f bounds;
  };
  std::unordered_map<std::uint32_t, Surface> surfaces;
  for (std::uint32_t t = 0; t < n; ++t) {
    if (degenerate(t)) continue;
    Surface& s = surfaces[find(parent, t)];
    const auto& c = corners[t];
    if (!s.has_origin) {
      s.origin = welded[c[0]];
      s.has_origin = true;
    }
    s.bad = s.bad || bad[t];
    const Eigen::Vector3d p0 = welded[c[0]] - s.origin, p1 = welded[c[1]] - s.origin,
                          p2 = welded[c[2]] - s.origin;
    s.volume += p0.dot(p1.cross(p2));
    for (int k = 0; k < 3; ++k) s.bounds.extend(welded[c[k]].cast<float>());
  }
  auto closed = [&](const Surface& s) {
    if (s.bad) return false;
    const double side = double(s.bounds.sizes().maxCoeff());
    return s.volume / 6.0 > 1e-6 * side * side * side;
  };

  // Runs of each part: a new run where the surface changes (degenerate
  // triangles join the run they are in), then short runs merged.
  std::vector<std::vector<TriangleRun>> runs(model.parts.size());
  for (std::size_t p = 0; p < model.parts.size(); ++p) {
    const std::uint32_t first = part_first[p];
    const std::uint32_t count = std::uint32_t(model.parts[p].indices.size() / 3);
    std::vector<TriangleRun> raw;
    std::uint32_t surface_of_run = kNone;
    for (std::uint32_t i = 0; i < count; ++i) {
      const std::uint32_t t = first + i;
      const bool skip = degenerate(t);
      const std::uint32_t root = skip ? kNone : find(parent, t);
      if (raw.empty() || (!skip && root != surface_of_run && surface_of_run != kNone)) {
        const bool is_closed = !skip && closed(surfaces[root]);
        TriangleRun run;
        run.first = i;
        run.closed = skip || is_closed;
        if (!skip && is_closed) run.surface_bounds = surfaces[root].bounds;
        raw.push_back(run);
        surface_of_run = root;
      } else if (surface_of_run == kNone && !skip) {
        // The run so far holds only degenerate triangles: it takes this surface.
        surface_of_run = root;
        raw.back().closed = closed(surfaces[root]);
        if (raw.back().closed) raw.back().surface_bounds = surfaces[root].bounds;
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
    for (const TriangleRun& r : raw) {
      if (!runs[p].empty()) {
        TriangleRun& last = runs[p].back();
        if (last.closed == r.closed && last.count < min_run) {
          last.count += r.count;
          last.surface_bounds.extend(r.surface_bounds);
          continue;
        }
      }
      runs[p].push_back(r);
    }
  }
  return runs;
}

}  // namespace datnav::render
