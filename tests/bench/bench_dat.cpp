// Forward time per step of the DAT model (batch of 1 and of 8 agents) for the
// `paper` and `cpu` presets: build/tests/bench_dat. Not run by ctest.
#include <benchmark/benchmark.h>

#include <random>

#include "datnav/base/heap.h"
#include "datnav/dat/model.h"
#include "datnav/dat/updates.h"

namespace {

// As the datnav CLI: freed memory stays in the heap (datnav/base/heap.h).
const bool kHeapKept = [] {
  datnav::keep_freed_memory();
  return true;
}();

using datnav::dat::DatModel;
using datnav::dat::StepInput;

std::vector<StepInput> inputs(const datnav::dat::DatConfig& c, int batch) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<StepInput> out(batch);
  for (int i = 0; i < batch; ++i) {
    auto& in = out[i];
    in.image.resize(c.image_dim());
    for (auto& v : in.image) v = u(rng);
    in.objects.resize(datnav::dat::DatConfig{}.num_categories() * c.object_dim());
    for (auto& v : in.objects) v = u(rng);
    in.target = i % 22;
    in.previous_action = i % 6;
    in.tomg.assign(c.tomg_length * datnav::dat::kEgoValues, 0.5f);
    in.tomg_valid = (i * 7) % (c.tomg_length + 1);
  }
  return out;
}

void BM_DatStep(benchmark::State& state, const char* preset, const char* variant) {
  const int batch = static_cast<int>(state.range(0));
  auto config = datnav::dat::variant_config(preset, variant);
  auto model = DatModel::create(*config, 1);
  const auto in = inputs(*config, batch);
  model->reset(batch);
  for (auto _ : state) benchmark::DoNotOptimize(model->step(in));
  state.counters["agent_steps/s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * batch, benchmark::Counter::kIsRate);
  state.counters["params"] = static_cast<double>(model->dims().parameters);
}

BENCHMARK_CAPTURE(BM_DatStep, paper_dat, "paper", "dat")
    ->Arg(1)
    ->Arg(8)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DatStep, cpu_dat, "cpu", "dat")
    ->Arg(1)
    ->Arg(8)
    ->Arg(64)
    ->Unit(benchmark::kMillisecond);
// Where the DAT step's time goes, by what each ablation row adds.
BENCHMARK_CAPTURE(BM_DatStep, cpu_ablation_3, "cpu", "ablation-3")
    ->Arg(64)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DatStep, cpu_ablation_4, "cpu", "ablation-4")
    ->Arg(64)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DatStep, cpu_ablation_6, "cpu", "ablation-6")
    ->Arg(64)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DatStep, paper_baseline, "paper", "ablation-1")
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DatStep, cpu_baseline, "cpu", "ablation-1")
    ->Arg(1)
    ->Arg(64)
    ->Unit(benchmark::kMillisecond);

// One imitation update (forward + backward + Adam) on a batch of samples.
void BM_DatImitationUpdate(benchmark::State& state, const char* preset) {
  const int batch = static_cast<int>(state.range(0));
  auto config = datnav::dat::variant_config(preset, "dat");
  auto model = DatModel::create(*config, 1);
  model->set_training(true);
  datnav::dat::Trainer trainer(*model, {});
  const auto in = inputs(*config, batch);
  std::vector<int> expert(batch, 0);
  for (auto _ : state) benchmark::DoNotOptimize(trainer.imitation_update(in, expert));
  state.counters["samples/s"] = benchmark::Counter(static_cast<double>(state.iterations()) * batch,
                                                   benchmark::Counter::kIsRate);
}

// One actor-critic update over a rollout of T steps of B agents (the model
// steps are timed separately above): agent steps learned per second.
void BM_DatActorCriticUpdate(benchmark::State& state, const char* preset) {
  const int steps = static_cast<int>(state.range(0)), batch = static_cast<int>(state.range(1));
  auto config = datnav::dat::variant_config(preset, "dat");
  auto model = DatModel::create(*config, 1);
  model->set_training(true);
  datnav::dat::Trainer trainer(*model, {});
  datnav::dat::Rollout rollout;
  for (int t = 0; t < steps; ++t) {
    rollout.inputs.push_back(inputs(*config, batch));
    rollout.actions.emplace_back(batch, t % 6);
    rollout.rewards.emplace_back(batch, -0.01f);
    rollout.done.emplace_back(batch, t == steps - 1);
  }
  rollout.bootstrap_value.assign(batch, 0.0f);
  model->reset(batch);
  trainer.begin_rollout();
  for (auto _ : state) benchmark::DoNotOptimize(trainer.actor_critic_update(rollout));
  state.counters["agent_steps/s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * steps * batch, benchmark::Counter::kIsRate);
}

// One PPO update (epochs x minibatches over the rollout) of T steps of B
// agents: agent steps learned per second.
void BM_DatPpoUpdate(benchmark::State& state, const char* preset, const char* variant) {
  const int steps = static_cast<int>(state.range(0)), batch = static_cast<int>(state.range(1));
  auto config = datnav::dat::variant_config(preset, variant);
  auto model = DatModel::create(*config, 1);
  model->set_training(false);
  datnav::dat::TrainerOptions options;
  options.ppo.epochs = static_cast<int>(state.range(2));
  options.ppo.minibatches = static_cast<int>(state.range(3));
  datnav::dat::Trainer trainer(*model, options);
  datnav::dat::Rollout rollout;
  for (int t = 0; t < steps; ++t) {
    rollout.inputs.push_back(inputs(*config, batch));
    rollout.actions.emplace_back(batch, t % 6);
    rollout.rewards.emplace_back(batch, -0.01f);
    rollout.done.emplace_back(batch, t == steps - 1);
    rollout.log_probs.emplace_back(batch, -1.79f);
    rollout.values.emplace_back(batch, 0.0f);
  }
  rollout.bootstrap_value.assign(batch, 0.0f);
  model->reset(batch);
  trainer.begin_rollout();
  for (auto _ : state) benchmark::DoNotOptimize(trainer.ppo_update(rollout));
  state.counters["agent_steps/s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * steps * batch, benchmark::Counter::kIsRate);
}

// {32, 64, 2, 2} is what `datnav train` runs (64 envs, rollout 32, 2 epochs x 2 minibatches).
BENCHMARK_CAPTURE(BM_DatPpoUpdate, cpu_dat, "cpu", "dat")
    ->Args({32, 64, 2, 2})
    ->Args({32, 64, 4, 2})
    ->Args({32, 64, 2, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DatPpoUpdate, cpu_baseline, "cpu", "ablation-1")
    ->Args({32, 64, 2, 2})
    ->Args({32, 64, 4, 2})
    ->Args({32, 64, 2, 1})
    ->Unit(benchmark::kMillisecond);
// Every other row of the tables, as `datnav train` runs them.
#define DATNAV_PPO_ROW(name, variant)                      \
  BENCHMARK_CAPTURE(BM_DatPpoUpdate, name, "cpu", variant) \
      ->Args({32, 64, 2, 2})                               \
      ->Unit(benchmark::kMillisecond)
DATNAV_PPO_ROW(cpu_ablation_2, "ablation-2");
DATNAV_PPO_ROW(cpu_ablation_3, "ablation-3");
DATNAV_PPO_ROW(cpu_ablation_4, "ablation-4");
DATNAV_PPO_ROW(cpu_ablation_5, "ablation-5");
DATNAV_PPO_ROW(cpu_ablation_6, "ablation-6");
DATNAV_PPO_ROW(cpu_ablation_7, "ablation-7");
DATNAV_PPO_ROW(cpu_ablation_8, "ablation-8");
DATNAV_PPO_ROW(cpu_tamsa_avgpool, "tamsa-avgpool");
DATNAV_PPO_ROW(cpu_tamsa_transformer, "tamsa-transformer");
DATNAV_PPO_ROW(cpu_tamsa_tcn, "tamsa-tcn");
DATNAV_PPO_ROW(cpu_memory_object_27, "memory-object-27");
DATNAV_PPO_ROW(cpu_memory_image_27, "memory-image-27");
BENCHMARK_CAPTURE(BM_DatPpoUpdate, paper_dat, "paper", "dat")
    ->Args({32, 64, 2, 1})
    ->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(BM_DatImitationUpdate, paper, "paper")->Arg(8)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DatImitationUpdate, cpu, "cpu")->Arg(8)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DatActorCriticUpdate, paper, "paper")
    ->Args({10, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DatActorCriticUpdate, cpu, "cpu")
    ->Args({10, 1})
    ->Args({30, 8})
    ->Args({32, 64})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
