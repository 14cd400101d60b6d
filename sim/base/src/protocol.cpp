#include "datnav/base/protocol.h"

#include <cmath>

namespace datnav {

std::string ProtocolConfig::validate() const {
  if (!(grid_size > 0.01f && grid_size < 10.0f)) return "grid_size must be in (0.01, 10) m";
  if (rotate_step_deg <= 0 || 360 % rotate_step_deg != 0) {
    return "rotate_step_deg must be a positive divisor of 360";
  }
  if (rotate_step_deg % 45 != 0) {
    return "rotate_step_deg must be a multiple of 45 (MoveAhead needs grid headings)";
  }
  if (look_step_deg <= 0) return "look_step_deg must be positive";
  if (horizon_max_deg < horizon_min_deg ||
      (horizon_max_deg - horizon_min_deg) % look_step_deg != 0) {
    return "horizon_max_deg - horizon_min_deg must be a non-negative multiple of look_step_deg";
  }
  if (horizon_min_deg < -90 || horizon_max_deg > 90) return "horizons must lie in [-90, 90]";
  if (!(vertical_fov_deg > 1 && vertical_fov_deg < 179))
    return "vertical_fov_deg must be in (1, 179)";
  if (!(aspect > 0)) return "aspect must be positive";
  if (!(visibility_distance > 0)) return "visibility_distance must be positive";
  if (!(body.radius > 0) || !(body.height > 2 * body.radius + body.step_height)) {
    return "agent body: height must exceed 2 * radius + step_height";
  }
  if (!(body.camera_height > 0 && body.camera_height <= body.height)) {
    return "agent body: camera_height must be in (0, height]";
  }
  return {};
}

}  // namespace datnav
