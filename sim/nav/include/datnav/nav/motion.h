// Agent pose, the action set and one step of agent motion.
//
// Conventions (docs/design.md): yaw `rotation` in degrees with heading
// (sin yaw, cos yaw) in (x, z), so yaw 0 moves along +z and yaw 90 along +x;
// `horizon` is the camera pitch in degrees, positive looks down.
// The world is right-handed and y-up, so increasing yaw turns the agent to its
// LEFT when seen through its camera (which renders the world unmirrored).
// RotateRight therefore subtracts rotate_step and RotateLeft adds it; this is
// the one place datnav departs from DESIGN.md's wording (which follows Unity's
// left-handed AI2-THOR), so that "right" means right in the rendered image.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "datnav/base/protocol.h"

namespace datnav {

class PhysicsWorld;

enum class Action : int { MoveAhead = 0, RotateLeft, RotateRight, LookUp, LookDown, Done };
inline constexpr int kNumActions = 6;
inline constexpr std::array<Action, kNumActions> kAllActions = {
    Action::MoveAhead, Action::RotateLeft, Action::RotateRight,
    Action::LookUp,    Action::LookDown,   Action::Done};

std::string_view action_name(Action action);  // "MoveAhead", ...
std::optional<Action> parse_action(std::string_view name);

// Agent pose on the grid. Positions are integer grid indices so that long
// walks never drift: x = ix * grid_size, z = iz * grid_size.
struct AgentPose {
  int ix = 0;
  int iz = 0;
  int rotation = 0;   // degrees in [0, 360), a multiple of rotate_step
  int horizon = 0;    // degrees, in [horizon_min, horizon_max]
  float floor_y = 0;  // floor height under the agent, m (not part of the state key)

  float x(const ProtocolConfig& c) const { return ix * c.grid_size; }
  float z(const ProtocolConfig& c) const { return iz * c.grid_size; }
  bool operator==(const AgentPose& o) const {
    return ix == o.ix && iz == o.iz && rotation == o.rotation && horizon == o.horizon;
  }
};

// "x|z|rotation|horizon" with x, z printed with 2 decimals (offline data keys).
std::string state_key(const AgentPose& pose, const ProtocolConfig& config);

// Grid step (dx, dz) in cells of a heading: yaw 45 gives (1, 1); only multiples
// of 45 degrees are valid headings for MoveAhead.
Eigen::Vector2i heading_step(int rotation_deg);

struct StepResult {
  bool success = false;   // the action changed the pose (Done: always true)
  bool collided = false;  // MoveAhead blocked by geometry or missing floor
  bool done = false;      // the action was Done
};

// Camera position (world, m) of a pose.
Eigen::Vector3f camera_position(const AgentPose& pose, const ProtocolConfig& config);

// The MoveAhead test shared by the agent and the navigation grid, so they can
// never disagree: the destination pose, or nullopt when blocked.
std::optional<AgentPose> try_move_ahead(const PhysicsWorld& world, const ProtocolConfig& config,
                                        const AgentPose& pose);

// One action. A failed action leaves `pose` unchanged. Never throws.
StepResult step(const PhysicsWorld& world, const ProtocolConfig& config, AgentPose& pose,
                Action action);

}  // namespace datnav
