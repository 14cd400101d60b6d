// Which triangles of a model lie on closed, consistently wound surfaces that
// face outwards: the triangles whose back faces the renderer may cull when the
// camera is outside them (the renderer's back-face culling, internal to the
// render module).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "datnav/assets/scene.h"

namespace datnav::render {

// The model's triangles split into runs of consecutive triangles of one part
// (in index order), each a run of one connected surface or of several small
// ones, with whether back-face culling keeps its image.
struct TriangleRun {
  std::uint32_t first = 0;  // first triangle of the run in its part
  std::uint32_t count = 0;  // triangles
  // Every triangle of the run lies on a connected surface that is closed
  // (each edge, by vertex position, used once in each direction by two
  // triangles, and by no others), encloses a positive volume with counter-
  // clockwise triangles seen from outside, and is not a double-sided sheet:
  // seen from outside it, the surface's back faces are hidden by its front.
  bool closed = false;
  // Model frame, metres: the bounds of every closed surface the run's
  // triangles lie on (whole surfaces, also their triangles in other runs and
  // parts); empty unless closed. A camera outside it is outside them all.
  Eigen::AlignedBox3f surface_bounds;
};

// Runs of each part of `model` (parts in order), covering every triangle.
// Fewer, bigger runs (each switch of the culling state is another draw): a
// closed run shorter than `min_run` triangles next to a run that is not
// closed is counted as not closed (drawing both sides is always right), and a
// run shorter than `min_run` takes the next run of the same kind. Degenerate
// triangles (two equal corners) draw nothing: they join the run they are in.
std::vector<std::vector<TriangleRun>> closed_surface_runs(const Model& model,
                                                          std::uint32_t min_run = 32);

}  // namespace datnav::render
