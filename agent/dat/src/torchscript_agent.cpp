#include "datnav/dat/torchscript_agent.h"

#include <torch/script.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "blas.h"
#include "datnav/base/categories.h"

namespace datnav::dat {
namespace {

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

constexpr int kDetectionValues = 6;

}  // namespace

struct TorchScriptAgent::Impl {
  std::string file;
  torch::jit::Module module;
  bool has_reset = false;
  int previous_action = -1;
  int episode_target = 0;  // used when an observation carries no target
  std::vector<float> logits;
  std::string error;
  bool failed_this_episode = false;

  std::vector<c10::IValue> inputs(const Observation& obs) const {
    torch::Tensor rgb;
    if (obs.rgb != nullptr && !obs.rgb->empty() && obs.width > 0 && obs.height > 0) {
      const auto bytes =
          torch::from_blob(const_cast<std::uint8_t*>(obs.rgb->data()), {obs.height, obs.width, 3},
                           torch::kUInt8);  // read only: converted at once below
      rgb = bytes.permute({2, 0, 1}).to(torch::kFloat32).div(255.0f).unsqueeze(0).contiguous();
    } else {
      rgb = torch::zeros({1, 3, 1, 1});
    }
    const float w = obs.width > 0 ? static_cast<float>(obs.width) : 1.0f;
    const float h = obs.height > 0 ? static_cast<float>(obs.height) : 1.0f;
    const auto rows = static_cast<std::int64_t>(obs.detections.size());
    auto detections = torch::zeros({rows, kDetectionValues});
    auto d = detections.accessor<float, 2>();
    for (int q = 0; q < rows; ++q) {
      const auto& det = obs.detections[static_cast<std::size_t>(q)];
      if (!det.present) continue;
      d[q][0] = det.box[0] / w;
      d[q][1] = det.box[1] / h;
      d[q][2] = det.box[2] / w;
      d[q][3] = det.box[3] / h;
      d[q][4] = det.confidence;
      d[q][5] = 1.0f;
    }
    const int t = obs.target >= 0 ? obs.target : episode_target;
    const auto target = torch::tensor({static_cast<std::int64_t>(t)}, torch::kLong);
    const auto pose = torch::tensor({obs.pose.x, obs.pose.z, static_cast<float>(obs.pose.rotation),
                                     static_cast<float>(obs.pose.horizon)});
    const auto previous = torch::tensor({static_cast<std::int64_t>(previous_action)}, torch::kLong);
    return {rgb, detections, target, pose, previous};
  }

  // Runs forward; "" or the problem.
  std::string run(const Observation& obs) {
    try {
      const auto blas_lock = lock_blas_if_unsafe();
      torch::NoGradGuard no_grad;
      const auto out = module.forward(inputs(obs));
      if (!out.isTensor()) return "forward does not return a tensor";
      const auto t = out.toTensor();
      if (t.numel() != kNumActions || !(t.dim() == 1 || (t.dim() == 2 && t.size(0) == 1))) {
        std::ostringstream s;
        s << "forward returns shape " << t.sizes() << " instead of [6] or [1, 6] logits";
        return s.str();
      }
      const auto f = t.to(torch::kFloat32).contiguous().view({-1});
      logits.assign(f.data_ptr<float>(), f.data_ptr<float>() + kNumActions);
      return "";
    } catch (const std::exception& e) {
      return "forward fails: " + first_line(e.what());
    }
  }

  std::string call_reset() {
    if (!has_reset) return "";
    try {
      module.get_method("reset")({});
      return "";
    } catch (const std::exception& e) {
      return "reset() fails: " + first_line(e.what());
    }
  }
};

TorchScriptAgent::TorchScriptAgent(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
TorchScriptAgent::~TorchScriptAgent() = default;

Expected<std::unique_ptr<TorchScriptAgent>> TorchScriptAgent::load(const std::string& file) {
  auto impl = std::make_unique<Impl>();
  impl->file = file;
  if (!std::filesystem::is_regular_file(file)) {
    return make_error(file, "TorchScript agent file not found");
  }
  try {
    impl->module = torch::jit::load(file, torch::kCPU);
  } catch (const std::exception& e) {
    return make_error(file,
                      "not a TorchScript module (torch.jit.save output): " + first_line(e.what()));
  }
  impl->module.eval();
  if (!impl->module.find_method("forward")) {
    return make_error(file, "TorchScript agent has no forward method (see docs/torchscript.md)");
  }
  impl->has_reset = impl->module.find_method("reset").has_value();
  // The contract check: one step on a black 300 x 300 image, then reset().
  const std::vector<std::uint8_t> black(300 * 300 * 3, 0);
  Observation probe;
  probe.width = probe.height = 300;
  probe.rgb = &black;
  probe.target = 0;
  probe.detections.resize(static_cast<std::size_t>(ai2thor_target_set().size()));
  if (auto problem = impl->call_reset(); !problem.empty()) return make_error(file, problem);
  if (auto problem = impl->run(probe); !problem.empty()) {
    return make_error(file, "TorchScript agent " + problem + " (on a black 300 x 300 image; " +
                                "the contract is in docs/torchscript.md)");
  }
  if (auto problem = impl->call_reset(); !problem.empty()) return make_error(file, problem);
  impl->logits.clear();
  return std::unique_ptr<TorchScriptAgent>(new TorchScriptAgent(std::move(impl)));
}

void TorchScriptAgent::reset(const EpisodeSpec& episode) {
  impl_->previous_action = -1;
  impl_->episode_target = std::max(episode.target, 0);
  impl_->failed_this_episode = false;
  impl_->logits.clear();
  if (auto problem = impl_->call_reset(); !problem.empty()) {
    impl_->error = problem;
    impl_->failed_this_episode = true;
    std::cerr << "datnav: torchscript agent " << impl_->file << ": " << problem << "\n";
  }
}

Action TorchScriptAgent::act(const Observation& observation) {
  if (impl_->failed_this_episode) return Action::Done;
  if (auto problem = impl_->run(observation); !problem.empty()) {
    if (impl_->error.empty()) {  // once per agent: a broken module fails every episode
      std::cerr << "datnav: torchscript agent " << impl_->file << ": " << problem << " at step "
                << observation.step << "; the episode ends with Done\n";
    }
    impl_->error = problem;
    impl_->failed_this_episode = true;
    return Action::Done;
  }
  const auto& l = impl_->logits;
  const int action = static_cast<int>(std::max_element(l.begin(), l.end()) - l.begin());
  impl_->previous_action = action;
  return static_cast<Action>(action);
}

std::string TorchScriptAgent::name() const { return "torchscript:" + impl_->file; }
const std::vector<float>& TorchScriptAgent::last_logits() const { return impl_->logits; }
const std::string& TorchScriptAgent::last_error() const { return impl_->error; }

Expected<std::unique_ptr<Agent>> make_torchscript_agent(const std::string& file) {
  auto agent = TorchScriptAgent::load(file);
  if (!agent) return agent.error();
  return std::unique_ptr<Agent>(std::move(agent).value());
}

}  // namespace datnav::dat
