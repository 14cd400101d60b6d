#include "camera_math.h"

#include <cmath>

namespace datnav::render {

constexpr float kDegToRad = float(M_PI) / 180.0f;

Eigen::Matrix4f view_matrix(const CameraFrame& c) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.block<1, 3>(0, 0) = c.right.transpose();
  m.block<1, 3>(1, 0) = c.up.transpose();
  m.block<1, 3>(2, 0) = -c.forward.transpose();
  m(0, 3) = -c.right.dot(c.position);
  m(1, 3) = -c.up.dot(c.position);
  m(2, 3) = c.forward.dot(c.position);
  return m;
}

// Standard GL projections with y negated, so that GL's bottom-up read-back
// order yields rows top to bottom without a copy (winding is unused).
Eigen::Matrix4f perspective(float vertical_fov_deg, float aspect, float n, float f) {
  const float t = 1.0f / std::tan(0.5f * vertical_fov_deg * kDegToRad);
  Eigen::Matrix4f m = Eigen::Matrix4f::Zero();
  m(0, 0) = t / aspect;
  m(1, 1) = -t;
  m(2, 2) = -(f + n) / (f - n);
  m(2, 3) = -2.0f * f * n / (f - n);
  m(3, 2) = -1.0f;
  return m;
}

Eigen::Matrix4f orthographic(float half_w, float half_h, float n, float f) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m(0, 0) = 1.0f / half_w;
  m(1, 1) = -1.0f / half_h;
  m(2, 2) = -2.0f / (f - n);
  m(2, 3) = -(f + n) / (f - n);
  return m;
}

// Gribb-Hartmann frustum planes; a box is outside when it lies fully behind one.
bool box_outside(const Eigen::Matrix4f& view_proj, const Eigen::AlignedBox3f& box) {
  for (int i = 0; i < 3; ++i) {
    for (float s : {1.0f, -1.0f}) {
      const Eigen::Vector4f plane = view_proj.row(3) + s * view_proj.row(i);
      Eigen::Vector3f p;
      for (int k = 0; k < 3; ++k) p[k] = plane[k] >= 0 ? box.max()[k] : box.min()[k];
      if (plane.head<3>().dot(p) + plane[3] < 0) return true;
    }
  }
  return false;
}

}  // namespace datnav::render
