#include "datnav/nav/motion.h"

#include <array>
#include <cmath>
#include <cstdio>

#include "datnav/nav/physics.h"

namespace datnav {
namespace {

constexpr std::array<std::string_view, kNumActions> kActionNames = {
    "MoveAhead", "RotateLeft", "RotateRight", "LookUp", "LookDown", "Done"};

int wrap_degrees(int degrees) { return ((degrees % 360) + 360) % 360; }

}  // namespace

std::string_view action_name(Action action) { return kActionNames[static_cast<int>(action)]; }

std::optional<Action> parse_action(std::string_view name) {
  for (int i = 0; i < kNumActions; ++i) {
    if (kActionNames[i] == name) return static_cast<Action>(i);
  }
  return std::nullopt;
}

std::string state_key(const AgentPose& pose, const ProtocolConfig& config) {
  char buffer[96];
  // +0.0 turns a printed "-0.00" into "0.00".
  std::snprintf(buffer, sizeof buffer, "%.2f|%.2f|%d|%d", pose.x(config) + 0.0f,
                pose.z(config) + 0.0f, pose.rotation, pose.horizon);
  return buffer;
}

Eigen::Vector2i heading_step(int rotation_deg) {
  static constexpr std::array<std::array<int, 2>, 8> kSteps = {
      {{0, 1}, {1, 1}, {1, 0}, {1, -1}, {0, -1}, {-1, -1}, {-1, 0}, {-1, 1}}};
  const int r = wrap_degrees(rotation_deg);
  if (r % 45 != 0) return {0, 0};
  const auto& s = kSteps[r / 45];
  return {s[0], s[1]};
}

Eigen::Vector3f camera_position(const AgentPose& pose, const ProtocolConfig& config) {
  return {pose.x(config), pose.floor_y + config.body.camera_height, pose.z(config)};
}

std::optional<AgentPose> try_move_ahead(const PhysicsWorld& world, const ProtocolConfig& config,
                                        const AgentPose& pose) {
  const Eigen::Vector2i d = heading_step(pose.rotation);
  if (d.isZero()) return std::nullopt;
  AgentPose next = pose;
  next.ix += d.x();
  next.iz += d.y();
  const float x = next.x(config);
  const float z = next.z(config);
  // Floor under the destination: the first surface below the step height,
  // flat enough to stand on, at most step_height below the current floor.
  const float step = config.body.step_height;
  const auto hit = world.ray_cast({x, pose.floor_y + step + 0.01f, z}, {x, pose.floor_y - step, z});
  const float min_up = std::cos(config.max_floor_slope_deg * float(M_PI) / 180.0f);
  if (!hit || hit->normal.y() < min_up)
    return std::nullopt;  // no floor, or the underside of something
  next.floor_y = hit->point.y();
  const Eigen::Vector3f from(pose.x(config), pose.floor_y, pose.z(config));
  const Eigen::Vector3f to(x, next.floor_y, z);
  if (!world.capsule_sweep_free(from, to)) return std::nullopt;
  return next;
}

StepResult step(const PhysicsWorld& world, const ProtocolConfig& config, AgentPose& pose,
                Action action) {
  StepResult result;
  switch (action) {
    case Action::MoveAhead: {
      if (const auto next = try_move_ahead(world, config, pose)) {
        pose = *next;
        result.success = true;
      } else {
        result.collided = true;
      }
      break;
    }
    case Action::RotateLeft:  // +yaw is a left turn in the right-handed world (motion.h)
      pose.rotation = wrap_degrees(pose.rotation + config.rotate_step_deg);
      result.success = true;
      break;
    case Action::RotateRight:
      pose.rotation = wrap_degrees(pose.rotation - config.rotate_step_deg);
      result.success = true;
      break;
    case Action::LookUp:
      if (pose.horizon - config.look_step_deg >= config.horizon_min_deg) {
        pose.horizon -= config.look_step_deg;
        result.success = true;
      }
      break;
    case Action::LookDown:
      if (pose.horizon + config.look_step_deg <= config.horizon_max_deg) {
        pose.horizon += config.look_step_deg;
        result.success = true;
      }
      break;
    case Action::Done:
      result.success = true;
      result.done = true;
      break;
  }
  return result;
}

}  // namespace datnav
