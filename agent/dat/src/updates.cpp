#include "datnav/dat/updates.h"

#include <algorithm>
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
    step(net, loss);
    ++updates;
  }
  // One Adam step without counting an update (PPO takes several per update).
  void step(DatNet& net, const torch::Tensor& loss) {
    optimizer.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(net->parameters(), options.max_grad_norm);
    optimizer.step();
  }
};

namespace {

struct PpoLoss {
  torch::Tensor policy, value, clipped;
};

// The clipped surrogate and the value loss (means over the samples).
PpoLoss ppo_loss(const torch::Tensor& new_log_prob, const torch::Tensor& old_log_prob,
                 const torch::Tensor& advantage, const torch::Tensor& value,
                 const torch::Tensor& returns, double clip) {
  const auto ratio = (new_log_prob - old_log_prob).exp();
  const auto unclipped = ratio * advantage;
  const auto clipped = ratio.clamp(1.0 - clip, 1.0 + clip) * advantage;
  PpoLoss out;
  out.policy = -torch::min(unclipped, clipped).mean();
  out.value = 0.5 * (returns - value).pow(2).mean();
  out.clipped = ((ratio - 1.0).abs() > clip).to(torch::kFloat).mean();
  return out;
}

torch::Tensor table_tensor(const std::vector<std::vector<float>>& rows) {
  const auto t = static_cast<std::int64_t>(rows.size());
  const auto b = static_cast<std::int64_t>(rows.front().size());
  auto out = torch::empty({t, b});
  float* p = out.data_ptr<float>();
  for (const auto& row : rows) {
    assert(static_cast<std::int64_t>(row.size()) == b);
    p = std::copy(row.begin(), row.end(), p);
  }
  return out;
}

// Rows `index` of a batch (index: int64 [K]).
StepBatch select_rows(const StepBatch& batch, const torch::Tensor& index,
                      const std::vector<std::int64_t>& rows) {
  StepBatch out;
  out.image = batch.image.index_select(0, index);
  out.objects = batch.objects.index_select(0, index);
  out.target = batch.target.index_select(0, index);
  out.previous_action = batch.previous_action.index_select(0, index);
  out.tomg = batch.tomg.index_select(0, index);
  out.tomg_valid.reserve(rows.size());
  for (const auto r : rows) out.tomg_valid.push_back(batch.tomg_valid[static_cast<std::size_t>(r)]);
  return out;
}

}  // namespace

Advantages generalised_advantages(const std::vector<std::vector<float>>& rewards,
                                  const std::vector<std::vector<float>>& values,
                                  const std::vector<std::vector<bool>>& done,
                                  const std::vector<float>& bootstrap, float gamma, float lambda) {
  const std::size_t steps = rewards.size();
  assert(values.size() == steps && done.size() == steps);
  Advantages out;
  out.advantage.assign(steps, {});
  out.returns.assign(steps, {});
  if (steps == 0) return out;
  const std::size_t agents = rewards.front().size();
  std::vector<double> gae(agents, 0.0), next_value(bootstrap.begin(), bootstrap.end());
  assert(next_value.size() == agents);
  for (std::size_t i = steps; i-- > 0;) {
    out.advantage[i].resize(agents);
    out.returns[i].resize(agents);
    for (std::size_t b = 0; b < agents; ++b) {
      const double cont = done[i][b] ? 0.0 : 1.0;
      const double delta = rewards[i][b] + gamma * cont * next_value[b] - values[i][b];
      gae[b] = delta + gamma * lambda * cont * gae[b];
      out.advantage[i][b] = static_cast<float>(gae[b]);
      out.returns[i][b] = static_cast<float>(gae[b] + values[i][b]);
      next_value[b] = values[i][b];
    }
  }
  return out;
}

PpoTerms ppo_terms(const std::vector<float>& new_log_prob, const std::vector<float>& old_log_prob,
                   const std::vector<float>& advantage, const std::vector<float>& value,
                   const std::vector<float>& returns, float clip) {
  auto t = [](const std::vector<float>& v) { return torch::tensor(v); };
  const auto loss =
      ppo_loss(t(new_log_prob), t(old_log_prob), t(advantage), t(value), t(returns), clip);
  PpoTerms out;
  out.policy_loss = loss.policy.item<double>();
  out.value_loss = loss.value.item<double>();
  out.clip_fraction = loss.clipped.item<double>();
  return out;
}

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
  // Every step of the rollout in one sequence call (modules.h forward_sequence).
  auto keep = torch::empty({static_cast<std::int64_t>(steps), agents});
  auto actions = torch::empty({static_cast<std::int64_t>(steps), agents}, torch::kInt64);
  {
    float* k = keep.data_ptr<float>();
    std::int64_t* a = actions.data_ptr<std::int64_t>();
    for (std::size_t t = 0; t < steps; ++t) {
      for (std::int64_t b = 0; b < agents; ++b) {
        *k++ = r.done[t][b] ? 0.0f : 1.0f;
        *a++ = r.actions[t][b];
      }
    }
  }
  const auto out = m.net->forward_sequence(m.make_batch(r.inputs), static_cast<std::int64_t>(steps),
                                           impl_->start_state, keep);
  const auto log_p = torch::log_softmax(out.logits, 1);
  const auto chosen = log_p.gather(1, actions.view({-1, 1})).view({-1, agents});
  const auto step_entropy = (-(log_p.exp() * log_p).sum(1)).view({-1, agents});
  const auto step_value = out.value.view({-1, agents});
  std::vector<torch::Tensor> log_probs, entropies, values;
  for (std::size_t t = 0; t < steps; ++t) {
    log_probs.push_back(chosen[static_cast<std::int64_t>(t)]);
    entropies.push_back(step_entropy[static_cast<std::int64_t>(t)]);
    values.push_back(step_value[static_cast<std::int64_t>(t)]);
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

UpdateStats Trainer::ppo_update(const Rollout& r) {
  auto& m = model_->impl();
  const auto steps = static_cast<std::int64_t>(r.inputs.size());
  assert(steps > 0 && static_cast<std::int64_t>(r.log_probs.size()) == steps &&
         static_cast<std::int64_t>(r.values.size()) == steps);
  const auto agents = static_cast<std::int64_t>(r.inputs.front().size());
  assert(std::get<0>(impl_->start_state).defined());
  const auto& opt = impl_->options;
  const auto& ppo = opt.ppo;
  const auto gae = generalised_advantages(r.rewards, r.values, r.done, r.bootstrap_value, opt.gamma,
                                          opt.gae_lambda);
  auto advantage = table_tensor(gae.advantage);
  if (ppo.normalise_advantages && advantage.numel() > 1) {
    advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8);
  }
  const auto returns = table_tensor(gae.returns), old_log_prob = table_tensor(r.log_probs);
  auto actions = torch::empty({steps, agents}, torch::kInt64);
  auto keep = torch::empty({steps, agents});
  {
    auto* a = actions.data_ptr<std::int64_t>();
    auto* k = keep.data_ptr<float>();
    for (std::size_t t = 0; t < r.actions.size(); ++t) {
      for (std::size_t b = 0; b < static_cast<std::size_t>(agents); ++b) {
        *a++ = r.actions[t][b];
        *k++ = r.done[t][b] ? 0.0f : 1.0f;
      }
    }
  }
  const StepBatch all = m.make_batch(r.inputs);  // T * B rows, step-major

  const int groups = static_cast<int>(std::clamp<std::int64_t>(ppo.minibatches, 1, agents));
  UpdateStats stats;
  for (int epoch = 0; epoch < std::max(1, ppo.epochs); ++epoch) {
    const auto order = torch::randperm(agents, torch::kInt64);
    double policy_sum = 0, value_sum = 0, entropy_sum = 0, loss_sum = 0, clipped_sum = 0,
           kl_sum = 0;
    for (int g = 0; g < groups; ++g) {
      const auto begin = agents * g / groups, end = agents * (g + 1) / groups;
      const auto index = order.slice(0, begin, end);
      const auto group = end - begin;
      const auto contiguous_index = index.contiguous();
      const auto* first = contiguous_index.data_ptr<std::int64_t>();
      // Rows t * B + b of the group's agents, step-major.
      std::vector<std::int64_t> rows;
      rows.reserve(static_cast<std::size_t>(steps * group));
      for (std::int64_t t = 0; t < steps; ++t) {
        for (std::int64_t k = 0; k < group; ++k) rows.push_back(t * agents + first[k]);
      }
      const auto row_index = torch::tensor(rows, torch::kInt64);
      std::tuple<torch::Tensor, torch::Tensor> state = {
          std::get<0>(impl_->start_state).index_select(1, index),
          std::get<1>(impl_->start_state).index_select(1, index)};
      const auto out = m.net->forward_sequence(select_rows(all, row_index, rows), steps, state,
                                               keep.index_select(1, index));
      const auto log_p = torch::log_softmax(out.logits, 1);
      const auto new_log_prob =
          log_p.gather(1, actions.index_select(1, index).reshape({-1, 1})).view({steps, group});
      const auto value = out.value.view({steps, group});
      const auto entropy = (-(log_p.exp() * log_p).sum(1)).mean();
      const auto old = old_log_prob.index_select(1, index);
      const auto terms = ppo_loss(new_log_prob, old, advantage.index_select(1, index), value,
                                  returns.index_select(1, index), ppo.clip);
      const auto loss =
          terms.policy - opt.entropy_weight * entropy + opt.value_weight * terms.value;
      impl_->step(m.net, loss);
      const double share = static_cast<double>(end - begin) / static_cast<double>(agents);
      policy_sum += share * terms.policy.item<double>();
      value_sum += share * terms.value.item<double>();
      entropy_sum += share * entropy.item<double>();
      loss_sum += share * loss.item<double>();
      clipped_sum += share * terms.clipped.item<double>();
      kl_sum += share * (old - new_log_prob).mean().item<double>();
    }
    stats.loss = static_cast<float>(loss_sum);
    stats.policy_loss = static_cast<float>(policy_sum);
    stats.value_loss = static_cast<float>(value_sum);
    stats.entropy = static_cast<float>(entropy_sum);
    stats.clip_fraction = static_cast<float>(clipped_sum);
    stats.approx_kl = static_cast<float>(kl_sum);
  }
  ++impl_->updates;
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
