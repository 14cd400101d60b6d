// Benchmark protocol constants as one plain config struct (docs/design.md defaults,
// which follow the DAT code on AI2-THOR). Units: metres and degrees.
#pragma once

#include <string>
#include <vector>

namespace datnav {

struct AgentBody {
  float radius = 0.2f;         // capsule radius, m
  float height = 1.8f;         // capsule height from the floor, m
  float step_height = 0.1f;    // the capsule starts this far above the floor, so
                               // floor bumps and thin rugs below it do not block, m
  float camera_height = 1.5f;  // eye above the floor, m
};

struct ProtocolConfig {
  float grid_size = 0.25f;            // MoveAhead step along each axis, m
  int rotate_step_deg = 45;           // RotateLeft / RotateRight; must divide 360
  int look_step_deg = 30;             // LookUp / LookDown
  int horizon_min_deg = 0;            // allowed horizons: min, min + step, ..., max
  int horizon_max_deg = 30;           // positive looks down
  float max_floor_slope_deg = 30.0f;  // steeper surfaces are not floor
  float vertical_fov_deg = 90.0f;
  float aspect = 1.0f;               // image width / height
  float visibility_distance = 1.5f;  // success radius from the camera, m
  AgentBody body;

  int rotation_count() const { return 360 / rotate_step_deg; }
  int horizon_count() const { return (horizon_max_deg - horizon_min_deg) / look_step_deg + 1; }
  // Empty when consistent, else a message naming the bad field.
  std::string validate() const;
};

}  // namespace datnav
