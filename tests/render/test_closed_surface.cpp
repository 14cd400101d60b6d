#include "closed_surface.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "datnav/assets/mesh_import.h"

namespace datnav::render {
namespace {

// make_box_model's faces are wound counter-clockwise seen from outside.
Model box(const Eigen::Vector3f& size = {1, 1, 1}, const Eigen::Vector3f& centre = {0, 0, 0}) {
  return make_box_model(size, centre, 0);
}

// The part's triangles in the other winding.
void reverse_winding(MeshPart& part) {
  for (std::size_t t = 0; t + 2 < part.indices.size(); t += 3)
    std::swap(part.indices[t + 1], part.indices[t + 2]);
}

// `extra`'s vertices and triangles appended to `part`.
void append(MeshPart& part, const MeshPart& extra) {
  const auto base = std::uint32_t(part.positions.size());
  part.positions.insert(part.positions.end(), extra.positions.begin(), extra.positions.end());
  part.normals.insert(part.normals.end(), extra.normals.begin(), extra.normals.end());
  part.uvs.insert(part.uvs.end(), extra.uvs.begin(), extra.uvs.end());
  for (std::uint32_t i : extra.indices) part.indices.push_back(base + i);
}

TEST(ClosedSurface, ABoxIsOneClosedRunWithItsBounds) {
  const Model m = box({2, 1, 0.5f}, {1, 2, 3});
  const auto runs = closed_surface_runs(m);
  ASSERT_EQ(runs.size(), 1u);
  ASSERT_EQ(runs[0].size(), 1u);
  EXPECT_EQ(runs[0][0].first, 0u);
  EXPECT_EQ(runs[0][0].count, 12u);
  EXPECT_TRUE(runs[0][0].closed);
  EXPECT_TRUE(runs[0][0].surface_bounds.min().isApprox(Eigen::Vector3f(0, 1.5f, 2.75f)));
  EXPECT_TRUE(runs[0][0].surface_bounds.max().isApprox(Eigen::Vector3f(2, 2.5f, 3.25f)));
}

TEST(ClosedSurface, AnInsideOutBoxIsNotClosedOutwards) {
  Model m = box();
  reverse_winding(m.parts[0]);
  const auto runs = closed_surface_runs(m);
  ASSERT_EQ(runs[0].size(), 1u);
  EXPECT_FALSE(runs[0][0].closed);
  EXPECT_TRUE(runs[0][0].surface_bounds.isEmpty());
}

TEST(ClosedSurface, ABoxWithoutOneFaceIsOpen) {
  Model m = box();
  m.parts[0].indices.resize(m.parts[0].indices.size() - 6);  // the +z face's two triangles
  const auto runs = closed_surface_runs(m);
  ASSERT_EQ(runs[0].size(), 1u);
  EXPECT_EQ(runs[0][0].count, 10u);
  EXPECT_FALSE(runs[0][0].closed);
}

TEST(ClosedSurface, ADoubleSidedSheetIsNotClosed) {
  // A quad and the same quad wound the other way: every edge is matched, but
  // it encloses nothing and either side may be seen.
  Model m;
  MeshPart part;
  part.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  part.normals.assign(4, Eigen::Vector3f::UnitZ());
  part.indices = {0, 1, 2, 0, 2, 3, 0, 2, 1, 0, 3, 2};
  m.parts.push_back(part);
  const auto runs = closed_surface_runs(m);
  ASSERT_EQ(runs[0].size(), 1u);
  EXPECT_FALSE(runs[0][0].closed);
}

TEST(ClosedSurface, EachSurfaceOfAPartIsJudgedAlone) {
  // An outward box, then an inside-out one, in one part: two runs.
  Model m = box({1, 1, 1}, {0, 0, 0});
  Model inverted = box({1, 1, 1}, {5, 0, 0});
  reverse_winding(inverted.parts[0]);
  append(m.parts[0], inverted.parts[0]);
  const auto runs = closed_surface_runs(m, 1);
  ASSERT_EQ(runs[0].size(), 2u);
  EXPECT_TRUE(runs[0][0].closed);
  EXPECT_FALSE(runs[0][1].closed);
  EXPECT_EQ(runs[0][0].count + runs[0][1].count, 24u);
  EXPECT_FLOAT_EQ(runs[0][0].surface_bounds.max().x(), 0.5f);  // the first box only
  // A closed run shorter than min_run beside one that is not closed is not
  // culled (drawn with it, both sides), so the two make one run.
  const auto demoted = closed_surface_runs(m, 13);
  ASSERT_EQ(demoted[0].size(), 1u);
  EXPECT_EQ(demoted[0][0].count, 24u);
  EXPECT_FALSE(demoted[0][0].closed);
  EXPECT_TRUE(demoted[0][0].surface_bounds.isEmpty());
  // At 12 triangles the box is long enough to keep.
  EXPECT_EQ(closed_surface_runs(m, 12)[0].size(), 2u);
}

TEST(ClosedSurface, ASurfaceMaySpanParts) {
  // A box whose +x face (triangles 0 and 1) has another material: neither
  // part is closed alone, the two together are.
  const Model whole = box();
  Model m;
  MeshPart a = whole.parts[0], b = whole.parts[0];
  a.indices.assign(whole.parts[0].indices.begin() + 6, whole.parts[0].indices.end());
  b.indices.assign(whole.parts[0].indices.begin(), whole.parts[0].indices.begin() + 6);
  b.material = 1;
  m.parts = {a, b};
  const auto runs = closed_surface_runs(m);
  ASSERT_EQ(runs.size(), 2u);
  ASSERT_EQ(runs[0].size(), 1u);
  ASSERT_EQ(runs[1].size(), 1u);
  EXPECT_TRUE(runs[0][0].closed);
  EXPECT_TRUE(runs[1][0].closed);
  EXPECT_EQ(runs[0][0].count, 10u);
  EXPECT_EQ(runs[1][0].count, 2u);
  // Each part's run carries the whole box's bounds, not just its own faces'.
  EXPECT_FLOAT_EQ(runs[1][0].surface_bounds.min().x(), -0.5f);
  EXPECT_FLOAT_EQ(runs[1][0].surface_bounds.max().x(), 0.5f);
}

TEST(ClosedSurface, AnEdgeOfMoreThanTwoTrianglesIsNotClosed) {
  // Two unit boxes sharing a face: the shared face's edges are used by both
  // boxes in the same direction.
  Model m = box({1, 1, 1}, {0, 0, 0});
  append(m.parts[0], box({1, 1, 1}, {1, 0, 0}).parts[0]);
  const auto runs = closed_surface_runs(m);
  for (const TriangleRun& r : runs[0]) EXPECT_FALSE(r.closed);
  // Apart, both are closed.
  Model apart = box({1, 1, 1}, {0, 0, 0});
  append(apart.parts[0], box({1, 1, 1}, {3, 0, 0}).parts[0]);
  const auto split = closed_surface_runs(apart);
  ASSERT_EQ(split[0].size(), 1u);  // merged: each box is shorter than 32 triangles
  EXPECT_TRUE(split[0][0].closed);
  EXPECT_FLOAT_EQ(split[0][0].surface_bounds.max().x(), 3.5f);
}

TEST(ClosedSurface, DegenerateTrianglesDoNotOpenASurface) {
  Model m = box();
  MeshPart& p = m.parts[0];
  p.indices.insert(p.indices.begin() + 6, {0, 0, 1});  // two equal corners
  const auto runs = closed_surface_runs(m);
  ASSERT_EQ(runs[0].size(), 1u);
  EXPECT_EQ(runs[0][0].count, 13u);
  EXPECT_TRUE(runs[0][0].closed);
}

TEST(ClosedSurface, ShortRunsAreMergedAndLongOnesKept) {
  Model m = box({1, 1, 1}, {0, 0, 0});
  for (int i = 1; i < 6; ++i) append(m.parts[0], box({1, 1, 1}, {3.0f * i, 0, 0}).parts[0]);
  const auto each = closed_surface_runs(m, 1);
  ASSERT_EQ(each[0].size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(each[0][i].first, 12u * i);
    EXPECT_EQ(each[0][i].count, 12u);
    EXPECT_TRUE(each[0][i].closed);
    EXPECT_FLOAT_EQ(each[0][i].surface_bounds.min().x(), 3.0f * i - 0.5f);
  }
  // With min_run 24 two boxes make a run: 0+1, 2+3, 4+5.
  const auto pairs = closed_surface_runs(m, 24);
  ASSERT_EQ(pairs[0].size(), 3u);
  EXPECT_EQ(pairs[0][1].first, 24u);
  EXPECT_EQ(pairs[0][1].count, 24u);
  EXPECT_FLOAT_EQ(pairs[0][1].surface_bounds.min().x(), 5.5f);
  EXPECT_FLOAT_EQ(pairs[0][1].surface_bounds.max().x(), 9.5f);
}

// Independent check on real meshes: every triangle of a closed run has, for
// each edge, exactly one triangle of its model with the reverse edge and none
// with the same edge (found by a linear scan over positions), and the run's
// triangles lie inside its surface bounds; the runs cover each part in order.
void check_model(const Model& m, const std::string& name) {
  const auto runs = closed_surface_runs(m);
  ASSERT_EQ(runs.size(), m.parts.size()) << name;
  struct Tri {
    Eigen::Vector3f p[3];
  };
  std::vector<Tri> all;
  for (const MeshPart& part : m.parts)
    for (std::size_t t = 0; t + 2 < part.indices.size(); t += 3)
      all.push_back({{part.positions[part.indices[t]], part.positions[part.indices[t + 1]],
                      part.positions[part.indices[t + 2]]}});
  std::size_t closed = 0, base = 0;
  for (std::size_t pi = 0; pi < m.parts.size(); ++pi) {
    std::uint32_t next = 0;
    for (const TriangleRun& r : runs[pi]) {
      EXPECT_EQ(r.first, next) << name;
      next += r.count;
      if (!r.closed) continue;
      for (std::uint32_t i = r.first; i < r.first + r.count; ++i) {
        const Tri& t = all[base + i];
        if (t.p[0] == t.p[1] || t.p[1] == t.p[2] || t.p[2] == t.p[0]) continue;
        ++closed;
        for (int k = 0; k < 3; ++k) {
          EXPECT_TRUE(r.surface_bounds.contains(t.p[k])) << name;
          const Eigen::Vector3f a = t.p[k], b = t.p[(k + 1) % 3];
          int same = 0, reverse = 0;
          for (const Tri& o : all)
            for (int j = 0; j < 3; ++j) {
              same += o.p[j] == a && o.p[(j + 1) % 3] == b;
              reverse += o.p[j] == b && o.p[(j + 1) % 3] == a;
            }
          EXPECT_EQ(same, 1) << name << " triangle " << i;
          EXPECT_EQ(reverse, 1) << name << " triangle " << i;
        }
      }
    }
    EXPECT_EQ(next, m.parts[pi].indices.size() / 3) << name;
    base += m.parts[pi].indices.size() / 3;
  }
  ::testing::Test::RecordProperty(name + "_closed_triangles", int(closed));
}

TEST(ClosedSurface, RealMeshesAgreeWithAnEdgeByEdgeCheck) {
  int models = 0;
  for (const char* file : {"chair.glb", "kitchen_counter.glb"}) {
    const std::string path = std::string(DATNAV_SHARED_DIR) + "/assets/" + file;
    auto imported = import_mesh(path, ImportOptions{});
    ASSERT_TRUE(imported) << imported.error().message;
    check_model(imported->model, file);
    ++models;
  }
  EXPECT_EQ(models, 2);
}

}  // namespace
}  // namespace datnav::render
