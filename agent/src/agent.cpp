#include "datnav/agent/agent.h"
#include "datnav/base/hash.h"
#include "datnav/base/random.h"

#include <map>
#include <mutex>
#include <string>
#include <utility>

namespace datnav {
namespace {

constexpr auto splitmix = splitmix64;  // datnav/base/random.h

// Uniform over the first `choices` actions, keyed by (seed, episode, step).
// "random": all 6. "walk": the 5 other than Done, so that every episode runs
// to the step limit (a fixed-length policy for timing runs, bench_runner).
class UniformAgent : public Agent {
 public:
  UniformAgent(int choices, std::string name) : choices_(choices), name_(std::move(name)) {}
  void reset(const EpisodeSpec& episode) override {
    seed_ = episode.seed;
    key_ = episode.episode_id;
    step_ = 0;
  }
  Action act(const Observation&) override {
    // Unbiased enough: 2^64 mod 6 is negligible.
    return static_cast<Action>(keyed_random(seed_, key_, step_++) % choices_);
  }
  std::string name() const override { return name_; }

 private:
  static_assert(static_cast<int>(Action::Done) == kNumActions - 1, "Done is the last action");
  std::uint64_t choices_;
  std::string name_;
  std::uint64_t seed_ = 0;
  std::string key_;
  std::uint64_t step_ = 0;
};

class OracleAgent : public Agent {
 public:
  void reset(const EpisodeSpec&) override {}
  Action act(const Observation&) override { return view_ ? view_->best_action() : Action::Done; }
  std::string name() const override { return "oracle"; }
  bool privileged() const override { return true; }
  void attach(const PrivilegedView* view) override { view_ = view; }

 private:
  const PrivilegedView* view_ = nullptr;
};

}  // namespace

std::uint64_t keyed_random(std::uint64_t seed, const std::string& key, std::uint64_t counter) {
  const std::uint64_t h = fnv1a64(key, kKeyHashBasis);
  return splitmix(splitmix(seed ^ h) + counter);
}

std::vector<int> keyed_permutation(std::uint64_t seed, const std::string& key, int n) {
  std::vector<int> order(static_cast<std::size_t>(std::max(n, 0)));
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  for (int i = n - 1; i > 0; --i) {
    const auto j = static_cast<int>(keyed_random(seed, key, static_cast<std::uint64_t>(i)) %
                                    static_cast<std::uint64_t>(i + 1));
    std::swap(order[static_cast<std::size_t>(i)], order[static_cast<std::size_t>(j)]);
  }
  return order;
}

namespace {
std::mutex& factory_mutex() {
  static std::mutex m;
  return m;
}
std::map<std::string, AgentFactoryWithOptions>& factories() {
  static std::map<std::string, AgentFactoryWithOptions> f;
  return f;
}
}  // namespace

void register_agent_factory(const std::string& prefix, AgentFactory factory) {
  register_agent_factory(
      prefix, AgentFactoryWithOptions([factory](const std::string& argument, const AgentOptions&) {
        return factory(argument);
      }));
}

void register_agent_factory(const std::string& prefix, AgentFactoryWithOptions factory) {
  std::lock_guard<std::mutex> lock(factory_mutex());
  factories()[prefix] = std::move(factory);
}

Expected<std::unique_ptr<Agent>> make_agent(const std::string& spec) {
  return make_agent(spec, AgentOptions{});
}

Expected<std::unique_ptr<Agent>> make_agent(const std::string& spec, const AgentOptions& options) {
  if (spec == "random") return std::unique_ptr<Agent>(new UniformAgent(kNumActions, "random"));
  if (spec == "walk") return std::unique_ptr<Agent>(new UniformAgent(kNumActions - 1, "walk"));
  if (spec == "oracle") return std::unique_ptr<Agent>(new OracleAgent());
  if (const auto colon = spec.find(':'); colon != std::string::npos) {
    AgentFactoryWithOptions factory;
    {
      std::lock_guard<std::mutex> lock(factory_mutex());
      const auto it = factories().find(spec.substr(0, colon));
      if (it != factories().end()) factory = it->second;
    }
    if (factory) return factory(spec.substr(colon + 1), options);
    if (spec.rfind("dat:", 0) == 0 || spec.rfind("torchscript:", 0) == 0) {
      return make_error(
          "agent \"" + spec + "\"",
          "this datnav was built without that agent (DAT needs DATNAV_WITH_TORCH=ON; TorchScript "
          "agents are not implemented yet)");
    }
  }
  return make_error(
      "agent \"" + spec + "\"",
      "unknown agent; expected random, oracle, walk, dat:CHECKPOINT or torchscript:FILE");
}

}  // namespace datnav
