#include "datnav/dat/dat_agent.h"

#include <algorithm>
#include <cmath>

namespace datnav::dat {

InputBuilder::InputBuilder(const DatConfig& config, ImageEncoder* encoder)
    : config_(&config),
      encoder_(encoder),
      tomg_(config.tomg_length, config.tomg_confidence, config.tomg_keep,
            config.memory_feature_values()) {}

void InputBuilder::reset(int target) {
  target_ = std::clamp(target, 0, config_->num_categories() - 1);
  tomg_.clear();
  previous_action_ = -1;
}

bool InputBuilder::uses_features(const Observation& obs) const {
  return obs.features && obs.features_spec && obs.feature_count == config_->image_dim() &&
         *obs.features_spec == encoder_->spec();
}

StepInput InputBuilder::build(const Observation& obs) {
  if (uses_features(obs)) {
    return build(obs, std::vector<float>(obs.features, obs.features + obs.feature_count));
  }
  const std::uint8_t* rgb = obs.rgb && !obs.rgb->empty() ? obs.rgb->data() : nullptr;
  return build(obs, encoder_->encode(rgb, obs.width, obs.height));
}

StepInput InputBuilder::build(const Observation& obs, std::vector<float> image) {
  const DatConfig& c = *config_;
  StepInput in;
  const int categories = c.num_categories();
  in.target = std::clamp(obs.target >= 0 ? obs.target : target_, 0, categories - 1);
  in.previous_action = previous_action_;
  in.image = std::move(image);

  // Detector rows: appearance (the learned detector's embedding; zeros for the
  // oracle and noisy detectors, which give none), box normalised by the image
  // size, confidence, target indicator.
  const float w = obs.width > 0 ? static_cast<float>(obs.width) : 1.0f;
  const float h = obs.height > 0 ? static_cast<float>(obs.height) : 1.0f;
  const int row = c.object_dim();
  in.objects.assign(static_cast<std::size_t>(categories) * row, 0.0f);
  const int rows = std::min(categories, static_cast<int>(obs.detections.size()));
  for (int q = 0; q < categories; ++q) {
    float* out = in.objects.data() + static_cast<std::size_t>(q) * row + c.object_appearance;
    out[5] = q == in.target ? 1.0f : 0.0f;
    if (q >= rows) continue;  // no such row (not rendered): absent
    const auto& d = obs.detections[static_cast<std::size_t>(q)];
    if (d.present && obs.appearance_dim == c.object_appearance &&
        obs.appearance.size() >= static_cast<std::size_t>(q + 1) * obs.appearance_dim) {
      std::copy_n(obs.appearance.data() + static_cast<std::size_t>(q) * obs.appearance_dim,
                  obs.appearance_dim, out - c.object_appearance);
    }
    if (d.present) {
      out[0] = d.box[0] / w;
      out[1] = d.box[1] / h;
      out[2] = d.box[2] / w;
      out[3] = d.box[3] / h;
      out[4] = d.confidence;
    }
  }

  // The TOMG: the target row and the pose relative to the start.
  const TomgPose pose{obs.pose.x, obs.pose.z, static_cast<float>(obs.pose.rotation),
                      static_cast<float>(obs.pose.horizon)};
  const auto& t = obs.detections[static_cast<std::size_t>(in.target)];
  if (t.present) {
    TomgNode node;
    node.box = {t.box[0] / w, t.box[1] / h, t.box[2] / w, t.box[3] / h};
    node.confidence = t.confidence;
    node.x = pose.x;
    node.z = pose.z;
    node.rotation = pose.rotation;
    node.horizon = pose.horizon;
    if (c.memory_feature == MemoryFeature::Object) node.feature = in.objects;
    if (c.memory_feature == MemoryFeature::Image) node.feature = in.image;
    tomg_.observe(node);
  }
  in.tomg = tomg_.features(pose, c.egocentric, &in.tomg_valid);
  return in;
}

int greedy_action(const std::array<float, kNumActions>& logits) {
  return static_cast<int>(std::max_element(logits.begin(), logits.end()) - logits.begin());
}

float log_probability(const std::array<float, kNumActions>& logits, int action) {
  const double top = logits[static_cast<std::size_t>(greedy_action(logits))];
  double total = 0;
  for (const float l : logits) total += std::exp(static_cast<double>(l) - top);
  return static_cast<float>(static_cast<double>(logits[static_cast<std::size_t>(action)]) - top -
                            std::log(total));
}

int sample_action(const std::array<float, kNumActions>& logits, double u) {
  const float top = logits[static_cast<std::size_t>(greedy_action(logits))];
  double p[kNumActions], total = 0;
  for (int a = 0; a < kNumActions; ++a) total += p[a] = std::exp(logits[a] - top);
  u *= total;
  int action = 0;
  for (; action < kNumActions - 1; ++action) {
    if ((u -= p[action]) < 0) break;
  }
  return action;
}

DatAgent::DatAgent(DatModel model, std::unique_ptr<ImageEncoder> encoder, std::string name,
                   DatAgentOptions options)
    : model_(std::move(model)),
      encoder_(std::move(encoder)),
      name_(std::move(name)),
      options_(std::move(options)),
      inputs_(model_.config(), encoder_.get()) {
  model_.set_training(false);
  model_.reset(1);
}

void DatAgent::reset(const EpisodeSpec& episode) {
  episode_ = episode;
  inputs_.reset(episode.target);
  model_.reset(1);
}

StepInput DatAgent::make_input(const Observation& obs) { return inputs_.build(obs); }

std::string DatAgent::image_features_spec() const { return encoder_->spec(); }

int DatAgent::image_size() const { return model_.config().image_size; }

std::string DatAgent::target_set() const { return model_.config().target_set; }

std::string DatAgent::detector() const { return model_.config().detector; }

Action DatAgent::act(const Observation& obs) {
  input_ = inputs_.build(obs);
  output_ = model_.step({input_}).front();
  int action = greedy_action(output_.logits);
  if (!options_.greedy) {
    const auto bits =
        keyed_random(episode_.seed, episode_.episode_id, static_cast<std::uint64_t>(obs.step));
    action = sample_action(output_.logits, static_cast<double>(bits >> 11) * 0x1.0p-53);
  }
  inputs_.record_action(action);
  return static_cast<Action>(action);
}

Expected<std::unique_ptr<Agent>> make_dat_agent(const std::string& checkpoint,
                                                DatAgentOptions options) {
  auto model = DatModel::load(checkpoint);
  if (!model) return model.error();
  const DatConfig& c = model->config();
  const std::string spec = options.image_encoder.empty() ? c.image_encoder : options.image_encoder;
  auto encoder = make_image_encoder(spec, c.image_channels, c.image_grid);
  if (!encoder) return make_error(checkpoint, encoder.error().message);
  return std::unique_ptr<Agent>(std::make_unique<DatAgent>(
      std::move(model).value(), std::move(encoder).value(), "dat:" + checkpoint, options));
}

}  // namespace datnav::dat
