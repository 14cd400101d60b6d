#include "datnav/env/cached_environment.h"

#include <optional>

#include "datnav/base/categories.h"

namespace datnav {
namespace {

class CachedEnvironment final : public EnvironmentInterface {
 public:
  // `cache` is shared, never written; features and learned rows are served
  // when the flags say so (make_cached_environment() has loaded them).
  CachedEnvironment(std::shared_ptr<const StateCache> cache, const EnvironmentConfig& config,
                    std::optional<StateImageReader> images, bool use_features, bool use_learned)
      : shared_(std::move(cache)),
        cache_(*shared_),
        config_(config),
        images_(std::move(images)),
        use_features_(use_features),
        use_learned_(use_learned) {}

  const Observation& reset(const AgentPose& start, int target, std::uint64_t frame_key) override {
    state_ = cache_.state_index(start);
    assert(state_ >= 0 && "reset() needs a reachable state (validate episodes first)");
    if (state_ < 0) state_ = 0;
    start_ = cache_.poses[state_];
    pose_ = start_;
    frame_key_ = frame_key;
    observation_ = Observation{};
    const TargetSet& targets = cache_.targets();
    observation_.target = target;
    observation_.target_name =
        target >= 0 && target < targets.size() ? std::string(targets[target]) : std::string();
    observation_.detections.assign(static_cast<std::size_t>(targets.size()), Detection{});
    truth_ = StepTruth{};
    observe();
    return observation_;
  }

  const Observation& step(Action action) override {
    const int next = cache_.next(state_, action);
    const bool success = action == Action::Done || next != state_;
    truth_.collided = action == Action::MoveAhead && next == state_;
    truth_.success_action = success;
    truth_.done = action == Action::Done;
    observation_.last_action_success = success;
    state_ = next;
    pose_ = cache_.poses[next];
    ++observation_.step;
    observe();
    return observation_;
  }

  const StepTruth& truth() const override { return truth_; }
  const AgentPose& pose() const override { return pose_; }
  int state() const override { return state_; }

  const std::vector<std::uint8_t>& goal_states(const std::string& category) override {
    for (const auto& [name, goal] : goals_) {
      if (name == category) return goal;
    }
    std::vector<std::uint8_t> goal(cache_.state_count(), 0);
    for (int s = 0; s < cache_.state_count(); ++s) {
      for (int k = cache_.ray_offsets[s]; k < cache_.ray_offsets[s + 1]; ++k) {
        if (cache_.objects[cache_.ray_objects[k]].category == category) {
          goal[s] = 1;
          break;
        }
      }
    }
    goals_.emplace_back(category, std::move(goal));
    return goals_.back().second;
  }

  int state_count() const override { return cache_.state_count(); }
  AgentPose state_pose(int state) const override { return cache_.poses[state]; }
  int state_index(const AgentPose& pose) const override { return cache_.state_index(pose); }
  int next_state(int state, Action action) const override { return cache_.next(state, action); }
  const ProtocolConfig& protocol() const override { return cache_.protocol; }
  const std::string& scene_name() const override { return cache_.scene_name; }
  const std::string& room_type() const override { return cache_.info.room_type; }
  const TargetSet& target_set() const override { return cache_.targets(); }

 private:
  // The live Environment::observe() by lookup.
  void observe() {
    Observation& o = observation_;
    o.pose = relative_pose(start_, pose_, cache_.protocol);
    truth_.target_visible = o.target >= 0 && ((cache_.ray_targets[state_] >> o.target) & 1u);
    truth_.detector_sees = false;
    if (!config_.render) return;
    const int size = cache_.render_size;
    o.width = o.height = size;
    if (use_features_) {
      o.feature_count = cache_.feature_size;
      o.features_spec = &cache_.features_spec;
      o.features = cache_.feature_rows->data() + std::size_t(state_) * cache_.feature_size;
    } else if (images_) {
      if (images_->read(state_, rgb_)) {
        o.width = o.height = images_->size();
        o.rgb = &rgb_;
      } else {
        o.rgb = nullptr;  // unreadable chunk: no image rather than a throw in the step loop
      }
    }
    const int rows = cache_.target_count();
    if (use_learned_) {  // the learned detector's rows, as the live one computed them
      const StateCache::LearnedRows& l = *cache_.learned;
      const int dims = cache_.learned_appearance;
      o.detections.assign(static_cast<std::size_t>(rows), Detection{});
      for (int c = 0; c < rows; ++c) {
        const std::size_t k = std::size_t(state_) * rows + c;
        if (!l.present[k]) continue;
        Detection& d = o.detections[static_cast<std::size_t>(c)];
        d.present = true;
        d.confidence = l.confidence[k];
        for (int j = 0; j < 4; ++j) d.box[j] = l.box[k * 4 + j];
      }
      const auto begin = l.appearance.begin() + std::ptrdiff_t(std::size_t(state_) * rows * dims);
      o.appearance.assign(begin, begin + std::ptrdiff_t(rows) * dims);
      o.appearance_dim = dims;
    } else {
      o.detections = cached_rule_rows(size);
    }
    truth_.detector_sees = o.target >= 0 && o.target < rows &&
                           o.detections[o.target].confidence > config_.detector_seen_confidence;
  }

  // The oracle's noise-free rows of the current state with the run's noise applied.
  Detections cached_rule_rows(int size) const {
    const int rows = cache_.target_count();
    Detections clean(static_cast<std::size_t>(rows));
    const std::size_t row = std::size_t(state_) * rows;
    const int min_pixels = std::max(config_.detector.min_pixels, 1);
    for (int c = 0; c < rows; ++c) {
      const int pixels = cache_.det_pixels[row + c];
      if (cache_.det_object[row + c] < 0 || pixels < min_pixels) continue;
      Detection& d = clean[c];
      d.present = true;
      d.object = cache_.det_object[row + c];
      d.pixels = pixels;
      for (int k = 0; k < 4; ++k) d.box[k] = float(cache_.det_box[(row + c) * 4 + k]);
      d.confidence = clean_detection_confidence(pixels, size, size, config_.detector);
    }
    return apply_detection_noise(clean, size, size,
                                 frame_key_ * 4096 + static_cast<std::uint64_t>(observation_.step),
                                 config_.detector);
  }

  std::shared_ptr<const StateCache> shared_;
  const StateCache& cache_;
  EnvironmentConfig config_;
  std::optional<StateImageReader> images_;
  bool use_features_ = false, use_learned_ = false;
  std::vector<std::uint8_t> rgb_;
  AgentPose start_, pose_;
  int state_ = 0;
  std::uint64_t frame_key_ = 0;
  Observation observation_;
  StepTruth truth_;
  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> goals_;
};

}  // namespace

Expected<std::unique_ptr<EnvironmentInterface>> make_cached_environment(
    std::shared_ptr<const StateCache> cache, const EnvironmentConfig& config) {
  if (!cache) return make_error("make_cached_environment", "no state cache (null)");
  const std::string where = cache->dir + "/cache.json";
  // What this run serves; a table it needs and the shared cache has not read
  // yet is read into a private copy (the shared one stays as it is).
  std::shared_ptr<StateCache> own;
  auto writable = [&]() -> StateCache& {
    if (!own) {
      own = std::make_shared<StateCache>(*cache);
      cache = own;
    }
    return *own;
  };
  const bool features = config.render && !config.cached_features_spec.empty() &&
                        cache->feature_size > 0 &&
                        cache->features_spec == config.cached_features_spec;
  if (features && !cache->feature_rows) {
    auto loaded = load_feature_rows(writable());
    if (!loaded) return loaded.error();
  }
  if (config.depth)
    return make_error(where, "a state cache holds no depth images; run without depth");
  if (config.instance_to_agent)
    return make_error(where, "a state cache holds no instance masks; run without them");
  std::optional<StateImageReader> images;
  const bool learned = config.render && !config.learned_detector.empty();
  if (learned) {
    if (cache->learned_detector.empty())
      return make_error(where, "holds no rows of learned:" + config.learned_detector +
                                   "; rebuild it with datnav cache --detector learned:" +
                                   config.learned_detector + ", or run live (--scenes)");
    auto same = check_same_detector(where, cache->learned_detector, detector_spec_of(config));
    if (!same)
      return make_error(where, "holds the rows of " + cache->learned_detector +
                                   ", the run asks for learned:" + config.learned_detector);
    if (!cache->learned) {
      auto loaded = load_learned_rows(writable());
      if (!loaded) return loaded.error();
    }
  }
  if (config.render) {
    if (cache->render_size == 0)
      return make_error(where,
                        "built without rendering (--size 0): no detections; run with "
                        "rendering off (--no-render) or rebuild the cache");
    const RenderConfig& rc = config.render_config;
    if (rc.width != cache->render_size || rc.height != cache->render_size)
      return make_error(where, "detections were cached at " + std::to_string(cache->render_size) +
                                   " x " + std::to_string(cache->render_size) +
                                   " pixels, the run asks for " + std::to_string(rc.width) + " x " +
                                   std::to_string(rc.height) + " (--size)");
    if (cache->image_size > 0 && !features) {
      auto reader = StateImageReader::open(*cache);
      if (!reader) return reader.error();
      images.emplace(std::move(reader).value());
    }
  }
  return std::unique_ptr<EnvironmentInterface>(
      new CachedEnvironment(std::move(cache), config, std::move(images), features, learned));
}

Expected<std::unique_ptr<EnvironmentInterface>> make_cached_environment(
    const StateCache& cache, const EnvironmentConfig& config) {
  return make_cached_environment(std::make_shared<const StateCache>(cache), config);
}

Expected<bool> load_cache_tables(StateCache& cache, const EnvironmentConfig& config) {
  if (!config.render) return true;
  if (!config.cached_features_spec.empty() && cache.feature_size > 0 &&
      cache.features_spec == config.cached_features_spec && !cache.feature_rows) {
    auto loaded = load_feature_rows(cache);
    if (!loaded) return loaded.error();
  }
  if (!config.learned_detector.empty() && !cache.learned_detector.empty() && !cache.learned) {
    auto loaded = load_learned_rows(cache);
    if (!loaded) return loaded.error();
  }
  return true;
}

Expected<std::unique_ptr<EnvironmentInterface>> open_cached_environment(
    const std::string& cache_scene_dir, const EnvironmentConfig& config) {
  auto cache = read_state_cache(cache_scene_dir);
  if (!cache) return cache.error();
  return make_cached_environment(*cache, config);
}

}  // namespace datnav
