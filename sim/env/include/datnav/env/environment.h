// The live environment of one scene: physics motion, rendering, the detector,
// and the ground truth an evaluator needs (kept out of the agent's observation).
//
// step(const model, mutable state) style: the World is the immutable model
// (scene, collision world, navigation graph, visibility), shared by every
// environment opened on it; the pose, step count, renderer and detector are
// this object's own state. A step runs in named stages: motion (the agent's
// pose through the collision world), sensing (render, then detect), truth
// (what the evaluator is told: target visible, detector sees it).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/nav/world.h"
#include "datnav/render/detector.h"
#include "datnav/render/renderer.h"

namespace datnav {

// Pose relative to the episode start (what DAT's memory stores): x, z in m in
// the start's frame (z ahead, x to the left, as yaw grows to the left), and
// rotation / horizon in degrees (rotation relative to the start heading).
struct RelativePose {
  float x = 0;
  float z = 0;
  int rotation = 0;
  int horizon = 0;
};

// What an agent may use, and nothing else (no object positions).
struct Observation {
  int step = 0;                                         // actions taken so far
  int width = 0, height = 0;                            // of the images (0 when not rendered)
  const std::vector<std::uint8_t>* rgb = nullptr;       // width * height * 3, or null
  const std::vector<float>* depth = nullptr;            // metres, or null (when asked for)
  const std::vector<std::int32_t>* instance = nullptr;  // only when asked for
  // Precomputed image features of this view (a state cache's features.h5 row:
  // feature_count floats, the encoder named by the cache's features_spec), or
  // null. Only the cached environment with EnvironmentConfig::cached_features.
  const float* features = nullptr;
  int feature_count = 0;
  const std::string* features_spec = nullptr;  // the encoder spec of `features`
  // The detector's rows, one per category of the scene's target set (22 for
  // ai2thor, 13 for robothor); all absent when not rendered.
  Detections detections;
  // Appearance embedding of each detector row (detections.size() x
  // appearance_dim, row-major): the learned detector's features at its box;
  // empty (appearance_dim 0) for the oracle and noisy detectors, which have none.
  std::vector<float> appearance;
  int appearance_dim = 0;
  RelativePose pose;
  bool last_action_success = true;
  int target = -1;  // row of the target category in the scene's target set
  std::string target_name;
};

struct EnvironmentConfig {
  bool render = true;              // RGB + instance (for the detector) every step
  bool depth = false;              // also give the agent depth
  bool instance_to_agent = false;  // also give the agent the instance mask
  RenderConfig render_config;
  DetectorConfig detector;
  // A learned detector's checkpoint (DetectorSpec "learned:FILE"): when set, the
  // rows and appearance come from it (make_pixel_detector) and `detector`'s
  // noise is not used. Empty: the rule-based detector of `detector`.
  std::string learned_detector;
  float detector_seen_confidence = 0.4f;  // "first saw" by the detector (DAT code's rule)
  // State caches only: when the cache's features_spec equals this (an image
  // encoder spec, image_encoder.h), serve each state's features.h5 row as
  // Observation::features and skip reading the images (rgb stays null); a
  // cache with other or no features serves images as usual. Empty: off. The
  // live environment ignores it.
  std::string cached_features_spec;
};

// Sets `config`'s detector to `spec` (keeping its seed): the noise of a
// noisy spec, none for the oracle, the file of a learned one.
void apply_detector_spec(const DetectorSpec& spec, EnvironmentConfig& config);
// The spec `config` describes (DetectorSpec::text() of it).
DetectorSpec detector_spec_of(const EnvironmentConfig& config);

// Ground truth for the evaluator after each step.
struct StepTruth {
  bool target_visible = false;  // an instance of the target is visible (ray test)
  bool detector_sees = false;   // the detector's target confidence > detector_seen_confidence
  bool collided = false;
  bool success_action = false;  // the action changed the pose (Done: true)
  bool done = false;
};

// What an episode runner or trainer drives, whatever is behind it: the live
// simulator (Environment, below) or a state cache looked up
// (cached_environment.h, open_cached_environment()). Both give identical
// observations and truth for the same episode. Not thread-safe: one per thread.
class EnvironmentInterface {
 public:
  virtual ~EnvironmentInterface() = default;
  // Starts an episode at `start` (a reachable grid state) towards `target` (a
  // row of target_set(), 0 .. target_set().size() - 1); `frame_key` seeds the detector's
  // noise. Returns the first observation, valid until the next call.
  virtual const Observation& reset(const AgentPose& start, int target, std::uint64_t frame_key) = 0;
  // One action; never throws. The observation is valid until the next call.
  virtual const Observation& step(Action action) = 0;
  virtual const StepTruth& truth() const = 0;
  virtual const AgentPose& pose() const = 0;
  // State index of the current pose (0 .. state_count() - 1).
  virtual int state() const = 0;
  // Goal mask of a category (1 where an instance is visible), computed once.
  virtual const std::vector<std::uint8_t>& goal_states(const std::string& category) = 0;

  // The grid-state graph (NavGraph's state numbering).
  virtual int state_count() const = 0;
  virtual AgentPose state_pose(int state) const = 0;
  // State index of a pose, or -1 when it is not a reachable state.
  virtual int state_index(const AgentPose& pose) const = 0;
  // Successor of `state` under `action` (a failed action returns `state`).
  virtual int next_state(int state, Action action) const = 0;
  virtual const ProtocolConfig& protocol() const = 0;
  virtual const std::string& scene_name() const = 0;
  virtual const std::string& room_type() const = 0;  // "" when unknown
  // The scene's target set (categories.h): what `target` and the detector rows index.
  virtual const TargetSet& target_set() const = 0;
};

class Environment : public EnvironmentInterface {
 public:
  // Takes a world (shared: N environments on one scene hold one World; its
  // collision queries are safe from several threads) and, when rendering,
  // creates this environment's renderer and detector.
  static Expected<Environment> create(std::shared_ptr<const World> world,
                                      const EnvironmentConfig& config);
  Environment(Environment&&) noexcept;
  Environment& operator=(Environment&&) noexcept;
  ~Environment() override;

  const World& world() const { return *world_; }
  // Starts an episode at `start` towards `target` (a target category index);
  // `frame_key` seeds the detector's noise. Returns the first observation.
  const Observation& reset(const AgentPose& start, int target, std::uint64_t frame_key) override;
  const Observation& step(Action action) override;
  const StepTruth& truth() const override { return truth_; }
  const AgentPose& pose() const override { return pose_; }
  int state() const override { return world_->graph.state_of(pose_); }
  // Goal mask of a category (states where it is visible), computed once and cached.
  const std::vector<std::uint8_t>& goal_states(const std::string& category) override;

  int state_count() const override { return world_->graph.state_count(); }
  AgentPose state_pose(int state) const override { return world_->graph.pose(state); }
  int state_index(const AgentPose& pose) const override { return world_->graph.state_of(pose); }
  int next_state(int state, Action action) const override {
    return world_->graph.next(state, action);
  }
  const ProtocolConfig& protocol() const override { return world_->protocol; }
  const std::string& scene_name() const override { return world_->scene->name; }
  const std::string& room_type() const override {
    static const std::string kNone;
    return world_->scene->room_type ? *world_->scene->room_type : kNone;
  }
  const TargetSet& target_set() const override { return world_->scene->targets(); }

 private:
  Environment() = default;
  // The stages of reset() and step(), in this order.
  void move(Action action);  // motion: pose through the collision world
  void sense();              // sensing: render the pose, then detect
  void judge();              // truth: target visible; the detector sees it

  std::shared_ptr<const World> world_;
  EnvironmentConfig config_;
  std::optional<Renderer> renderer_;
  std::optional<Detector> detector_;
  std::unique_ptr<PixelDetector> pixel_detector_;
  AgentPose start_, pose_;
  std::uint64_t frame_key_ = 0;
  Observation observation_;
  StepTruth truth_;
  std::vector<int> target_objects_;
  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> goals_;
};

RelativePose relative_pose(const AgentPose& start, const AgentPose& pose,
                           const ProtocolConfig& config);

// The live environment of a scene folder (or scene.json / bare mesh) behind the
// interface; every error names the scene file. See open_cached_environment()
// (cached_environment.h) for the cached one.
Expected<std::unique_ptr<EnvironmentInterface>> open_live_environment(
    const std::string& scene_path, const WorldOptions& world_options,
    const EnvironmentConfig& config);
// A live environment on a world already open (shared with every other
// environment made from it: the memory of N environments on one scene is one
// World and N renderers).
Expected<std::unique_ptr<EnvironmentInterface>> open_live_environment(
    std::shared_ptr<const World> world, const EnvironmentConfig& config);

}  // namespace datnav
