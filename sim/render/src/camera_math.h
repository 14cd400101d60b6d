// The renderer's camera matrices and frustum test (internal to datnav_render).
#pragma once

#include <Eigen/Geometry>

#include "datnav/render/renderer.h"

namespace datnav::render {

// The world-to-camera matrix of a camera frame (OpenGL: looking down -z).
Eigen::Matrix4f view_matrix(const CameraFrame& c);

// Standard GL projections with y negated, so that GL's bottom-up read-back
// order yields rows top to bottom without a copy (winding is unused).
Eigen::Matrix4f perspective(float vertical_fov_deg, float aspect, float n, float f);
Eigen::Matrix4f orthographic(float half_w, float half_h, float n, float f);

// Gribb-Hartmann frustum planes; a box is outside when it lies fully behind one.
bool box_outside(const Eigen::Matrix4f& view_proj, const Eigen::AlignedBox3f& box);

}  // namespace datnav::render
