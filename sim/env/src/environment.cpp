#include "datnav/env/environment.h"

#include <cmath>
#include <deque>

namespace datnav {

RelativePose relative_pose(const AgentPose& start, const AgentPose& pose,
                           const ProtocolConfig& config) {
  // Express the displacement in the start's frame: z along the start heading,
  // x along the heading rotated by +90 degrees of yaw (the agent's left).
  const float yaw = start.rotation * float(M_PI) / 180.0f;
  const float dx = (pose.ix - start.ix) * config.grid_size;
  const float dz = (pose.iz - start.iz) * config.grid_size;
  RelativePose r;
  r.z = dx * std::sin(yaw) + dz * std::cos(yaw);
  r.x = dx * std::cos(yaw) - dz * std::sin(yaw);
  r.rotation = ((pose.rotation - start.rotation) % 360 + 360) % 360;
  r.horizon = pose.horizon;
  return r;
}

void apply_detector_spec(const DetectorSpec& spec, EnvironmentConfig& config) {
  const std::uint64_t seed = config.detector.seed;
  config.detector = spec.kind == DetectorSpec::Kind::Noisy ? spec.noise : DetectorConfig{};
  config.detector.seed = seed;
  config.learned_detector = spec.kind == DetectorSpec::Kind::Learned ? spec.file : std::string();
}

DetectorSpec detector_spec_of(const EnvironmentConfig& config) {
  DetectorSpec spec;
  const DetectorConfig& d = config.detector;
  if (!config.learned_detector.empty()) {
    spec.kind = DetectorSpec::Kind::Learned;
    spec.file = config.learned_detector;
  } else if (d.miss_rate > 0 || d.box_jitter > 0 || d.confidence_noise > 0 ||
             d.false_positive_rate > 0) {
    spec.kind = DetectorSpec::Kind::Noisy;
    spec.noise = d;
  }
  return spec;
}

Expected<Environment> Environment::create(std::shared_ptr<const World> world,
                                          const EnvironmentConfig& config) {
  Environment env;
  env.config_ = config;
  if (config.render) {
    RenderConfig rc = config.render_config;
    auto renderer = Renderer::create(*world->scene, rc);
    if (!renderer) return renderer.error();
    env.renderer_.emplace(std::move(renderer).value());
    env.detector_.emplace(*world->scene, config.detector);
    if (!config.learned_detector.empty()) {
      auto learned = make_pixel_detector(config.learned_detector, world->scene->targets());
      if (!learned) return learned.error();
      env.pixel_detector_ = std::move(learned).value();
    }
  }
  env.world_ = std::move(world);
  return env;
}

Environment::Environment(Environment&&) noexcept = default;
Environment& Environment::operator=(Environment&&) noexcept = default;
Environment::~Environment() = default;

const std::vector<std::uint8_t>& Environment::goal_states(const std::string& category) {
  for (const auto& [name, goal] : goals_) {
    if (name == category) return goal;
  }
  goals_.emplace_back(category,
                      world_->visibility.states_seeing(world_->physics, world_->graph, category));
  return goals_.back().second;
}

void Environment::move(Action action) {
  const StepResult r = datnav::step(world_->physics, world_->protocol, pose_, action);
  truth_.collided = r.collided;
  truth_.success_action = r.success;
  truth_.done = r.done;
  observation_.last_action_success = r.success;
  ++observation_.step;
}

void Environment::sense() {
  Observation& o = observation_;
  o.pose = relative_pose(start_, pose_, world_->protocol);
  if (!renderer_) return;
  unsigned sensors = kSensorRgb | kSensorInstance;
  if (config_.depth) sensors |= kSensorDepth;
  const Frame& frame = renderer_->render(pose_, world_->protocol, sensors);
  o.width = frame.width;
  o.height = frame.height;
  o.rgb = &frame.rgb;
  o.depth = config_.depth ? &frame.depth : nullptr;
  o.instance = config_.instance_to_agent ? &frame.instance : nullptr;
  if (pixel_detector_) {
    pixel_detector_->detect(frame.rgb.data(), frame.width, frame.height, o.detections,
                            o.appearance);
    o.appearance_dim = pixel_detector_->appearance_dim();
  } else {
    o.detections = detector_->detect(frame, frame_key_ * 4096 + static_cast<std::uint64_t>(o.step));
  }
}

void Environment::judge() {
  truth_.target_visible = false;
  for (int object : target_objects_) {
    if (world_->visibility.is_visible(world_->physics, pose_, object)) {
      truth_.target_visible = true;
      break;
    }
  }
  const Observation& o = observation_;
  truth_.detector_sees = renderer_ && o.target >= 0 &&
                         o.target < static_cast<int>(o.detections.size()) &&
                         o.detections[o.target].confidence > config_.detector_seen_confidence;
}

const Observation& Environment::reset(const AgentPose& start, int target, std::uint64_t frame_key) {
  start_ = pose_ = start;
  frame_key_ = frame_key;
  observation_ = Observation{};
  const Scene& scene = *world_->scene;
  const TargetSet& targets = scene.targets();
  observation_.target = target;
  observation_.target_name =
      target >= 0 && target < targets.size() ? std::string(targets[target]) : std::string();
  observation_.detections.assign(static_cast<std::size_t>(targets.size()), Detection{});
  target_objects_.clear();
  for (int i = 0; i < static_cast<int>(scene.objects.size()); ++i) {
    if (scene.objects[i].category == observation_.target_name) target_objects_.push_back(i);
  }
  truth_ = StepTruth{};
  sense();
  judge();
  return observation_;
}

const Observation& Environment::step(Action action) {
  move(action);
  sense();
  judge();
  return observation_;
}

Expected<std::unique_ptr<EnvironmentInterface>> open_live_environment(
    const std::string& scene_path, const WorldOptions& world_options,
    const EnvironmentConfig& config) {
  auto world = open_world(scene_path, world_options);
  if (!world) return world.error();
  auto env = Environment::create(std::move(world).value(), config);
  if (!env) return env.error();
  return std::unique_ptr<EnvironmentInterface>(new Environment(std::move(env).value()));
}

Expected<std::unique_ptr<EnvironmentInterface>> open_live_environment(
    std::shared_ptr<const World> world, const EnvironmentConfig& config) {
  auto env = Environment::create(std::move(world), config);
  if (!env) return env.error();
  return std::unique_ptr<EnvironmentInterface>(new Environment(std::move(env).value()));
}

}  // namespace datnav
