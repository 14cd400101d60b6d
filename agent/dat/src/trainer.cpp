#include "datnav/dat/trainer.h"

#include <cassert>
#include <mutex>
#include <sstream>

#include "model_impl.h"

namespace datnav::dat {

struct Trainer::Impl {
  TrainerOptions options;
  torch::optim::Adam optimizer;
  std::tuple<torch::Tensor, torch::Tensor> start_state;
  std::int64_t updates = 0;

  Impl(DatNet& net, const TrainerOptions& o)
      : options(o), optimizer(net->parameters(), torch::optim::AdamOptions(o.learning_rate)) {}

  void apply(DatNet& net, const torch::Tensor& loss) {
    optimizer.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(net->parameters(), options.max_grad_norm);
    optimizer.step();
    ++updates;
  }
};

Trainer::Trainer(DatModel& model, const TrainerOptions& options)
    : model_(&model), impl_(std::make_unique<Impl>(model.impl().net, options)) {}
Trainer::Trainer(Trainer&&) noexcept = default;
Trainer::~Trainer() = default;

float Trainer::imitation_update(const std::vector<StepInput>& inputs,
                                const std::vector<int>& expert) {
  assert(inputs.size() == expert.size() && !inputs.empty());
  auto& m = model_->impl();
  auto batch = m.make_batch(inputs);
  batch.tomg.zero_();  // no history: search thinking alone decides
  std::fill(batch.tomg_valid.begin(), batch.tomg_valid.end(), 0);
  const auto out = m.net->forward(batch, m.net->zero_state(static_cast<int>(inputs.size())));
  const auto target = torch::tensor(std::vector<std::int64_t>(expert.begin(), expert.end()));
  const auto loss = torch::nn::functional::cross_entropy(out.logits, target);
  impl_->apply(m.net, loss);
  return loss.item<float>();
}

void Trainer::begin_rollout() {
  const auto& [h, c] = model_->impl().state;
  impl_->start_state = {h.detach().clone(), c.detach().clone()};
}

UpdateStats Trainer::actor_critic_update(const Rollout& r) {
  auto& m = model_->impl();
  const auto steps = r.inputs.size();
  assert(steps > 0 && r.actions.size() == steps && r.rewards.size() == steps &&
         r.done.size() == steps);
  const auto agents = static_cast<std::int64_t>(r.inputs.front().size());
  assert(std::get<0>(impl_->start_state).defined());
  auto state = impl_->start_state;
  std::vector<torch::Tensor> log_probs, entropies, values;
  for (std::size_t t = 0; t < steps; ++t) {
    const auto out = m.net->forward(m.make_batch(r.inputs[t]), state);
    const auto log_p = torch::log_softmax(out.logits, 1);
    const auto actions =
        torch::tensor(std::vector<std::int64_t>(r.actions[t].begin(), r.actions[t].end()));
    log_probs.push_back(log_p.gather(1, actions.unsqueeze(1)).squeeze(1));
    entropies.push_back(-(log_p.exp() * log_p).sum(1));
    values.push_back(out.value);
    std::vector<float> keep(static_cast<std::size_t>(agents));
    for (std::int64_t b = 0; b < agents; ++b) keep[b] = r.done[t][b] ? 0.0f : 1.0f;
    const auto k = torch::tensor(keep).view({1, agents, 1});
    state = {std::get<0>(out.state) * k, std::get<1>(out.state) * k};
  }
  // GAE from the end, cutting at episode ends.
  const auto& opt = impl_->options;
  auto next_value = torch::tensor(r.bootstrap_value);
  auto gae = torch::zeros({agents});
  auto ret = next_value.clone();
  torch::Tensor policy_loss = torch::zeros({}), value_loss = torch::zeros({}),
                entropy = torch::zeros({});
  for (std::size_t i = steps; i-- > 0;) {
    std::vector<float> cont(static_cast<std::size_t>(agents));
    for (std::int64_t b = 0; b < agents; ++b) cont[b] = r.done[i][b] ? 0.0f : 1.0f;
    const auto c = torch::tensor(cont), reward = torch::tensor(r.rewards[i]);
    const auto value = values[i].detach();
    ret = reward + opt.gamma * c * ret;
    const auto delta = reward + opt.gamma * c * next_value - value;
    gae = delta + opt.gamma * opt.gae_lambda * c * gae;
    value_loss = value_loss + 0.5 * (ret - values[i]).pow(2).sum();
    policy_loss = policy_loss - (log_probs[i] * gae).sum();
    entropy = entropy + entropies[i].sum();
    next_value = value;
  }
  const double n = static_cast<double>(steps) * static_cast<double>(agents);
  policy_loss = policy_loss / n;
  value_loss = value_loss / n;
  entropy = entropy / n;
  const auto loss = policy_loss - opt.entropy_weight * entropy + opt.value_weight * value_loss;
  impl_->apply(m.net, loss);
  UpdateStats stats;
  stats.loss = loss.item<float>();
  stats.policy_loss = policy_loss.item<float>();
  stats.value_loss = value_loss.item<float>();
  stats.entropy = entropy.item<float>();
  return stats;
}

std::int64_t Trainer::updates() const { return impl_->updates; }

void Trainer::set_learning_rate(float learning_rate) {
  for (auto& group : impl_->optimizer.param_groups()) {
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(learning_rate);
  }
}

Expected<bool> Trainer::save(const std::string& path) const {
  torch::serialize::OutputArchive archive, optimizer;
  write_model(model_->impl(), archive);
  impl_->optimizer.save(optimizer);
  archive.write("optimizer", optimizer);
  archive.write("updates", torch::tensor(impl_->updates));
  auto generator = at::detail::getDefaultCPUGenerator();
  {
    std::lock_guard<std::mutex> lock(generator.mutex());
    archive.write("cpu_rng", generator.get_state());
  }
  return save_archive(archive, path);
}

Expected<bool> Trainer::resume(const std::string& path) {
  torch::serialize::InputArchive archive, optimizer;
  auto opened = open_archive(path, archive);
  if (!opened) return opened.error();
  torch::Tensor config_text, updates, rng;
  if (!archive.try_read("datnav_dat_config", config_text) ||
      !archive.try_read("optimizer", optimizer) || !archive.try_read("updates", updates) ||
      !archive.try_read("cpu_rng", rng)) {
    return make_error(path, "not a DAT training checkpoint (no optimizer / updates / RNG record)");
  }
  const auto c = config_text.contiguous();
  const std::string stored(reinterpret_cast<const char*>(c.data_ptr<std::uint8_t>()),
                           static_cast<std::size_t>(c.numel()));
  const std::string mine = config_to_text(model_->config());
  if (stored != mine) {
    // Name the first differing line.
    std::istringstream a(stored), b(mine);
    std::string la, lb;
    while (std::getline(a, la) && std::getline(b, lb) && la == lb) {
    }
    return make_error(path, "training checkpoint is for another model (checkpoint '" + la +
                                "', model '" + lb + "')");
  }
  try {
    impl_->optimizer.load(optimizer);
    auto generator = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(generator.mutex());
    generator.set_state(rng);
  } catch (const std::exception& e) {
    return make_error(path, std::string("bad optimizer state: ") + e.what());
  }
  impl_->updates = updates.item<std::int64_t>();
  return true;
}

}  // namespace datnav::dat
