// The Agent interface and the built-in agents (no LibTorch here).
//
// An agent sees only an Observation (environment.h): images, the detector's
// rows (one per category of the scene's target set), its pose relative to the episode start,
// whether its last action succeeded and the target category. The one exception is explicit: an
// agent that declares itself privileged (the oracle upper bound) is handed a PrivilegedView with
// the ground-truth planner; the runner records which agents used it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/env/environment.h"
#include "datnav/nav/motion.h"

namespace datnav {

struct EpisodeSpec {
  std::string episode_id;
  std::string scene_id;
  std::string room_type;
  int target = -1;  // row of the target in the scene's target set
  std::string target_name;
  std::uint64_t seed = 0;  // the run's seed; agents key their RNG on (seed, episode_id)
  std::string target_set;  // name of the scene's target set (categories.h)
};

// Ground truth for privileged agents only.
class PrivilegedView {
 public:
  virtual ~PrivilegedView() = default;
  // The first action of a shortest path from the current state to a state
  // where the target is visible (Done when already there).
  virtual Action best_action() const = 0;
};

class Agent {
 public:
  virtual ~Agent() = default;
  virtual void reset(const EpisodeSpec& episode) = 0;
  virtual Action act(const Observation& observation) = 0;
  virtual std::string name() const = 0;
  // Privileged agents get the view before reset(); others never see it.
  virtual bool privileged() const { return false; }
  virtual void attach(const PrivilegedView* /*view*/) {}
  // Sensors this agent needs (the runner renders only when some agent does).
  virtual bool needs_images() const { return false; }
  // The image-encoder spec (image_encoder.h) whose precomputed features this
  // agent can take instead of RGB (Observation::features, from a state cache
  // built with that spec); "" when it needs the images themselves.
  virtual std::string image_features_spec() const { return ""; }
  // Side of the square images (pixels) this agent was trained on; 0 when it
  // does not say (the runner then renders at the run's size).
  virtual int image_size() const { return 0; }
  // Name of the target set (categories.h) this agent was trained on, whose
  // rows and indices it expects; "" when it works with any set.
  virtual std::string target_set() const { return ""; }
  // The detector spec (DetectorSpec::text(), detector.h) this agent was trained
  // with, whose rows and appearance it expects; "" when it works with any.
  virtual std::string detector() const { return ""; }
};

// How a learned agent acts (the CLI's --sample).
struct AgentOptions {
  // false (the default, the authors' test protocol): the argmax of the policy;
  // true: sample it with the keyed RNG of (seed, episode id, step).
  bool sample = false;
};

// "random" (uniform over the 6 actions, the paper's Random row), "oracle",
// "walk" (uniform over the 5 actions other than Done: every episode runs to
// the step limit, a fixed-length policy for timing runs), or
// "PREFIX:ARGUMENT" for a registered factory (the CLI registers "dat:" when it
// is built with LibTorch, so this library never links it). Unknown specs fail
// with a message listing what is accepted.
Expected<std::unique_ptr<Agent>> make_agent(const std::string& spec);
Expected<std::unique_ptr<Agent>> make_agent(const std::string& spec, const AgentOptions& options);

// A factory for specs "PREFIX:ARGUMENT"; it receives ARGUMENT.
using AgentFactory = Expected<std::unique_ptr<Agent>> (*)(const std::string& argument);
// Registers (or replaces) the factory of `prefix` (without the colon). Thread-safe.
void register_agent_factory(const std::string& prefix, AgentFactory factory);
// The same for a factory that also takes the run's AgentOptions.
using AgentFactoryWithOptions =
    std::function<Expected<std::unique_ptr<Agent>>(const std::string&, const AgentOptions&)>;
void register_agent_factory(const std::string& prefix, AgentFactoryWithOptions factory);

// Counter-based RNG (SplitMix64) keyed by (seed, text, counter): the same
// numbers whatever thread or order an episode runs in.
std::uint64_t keyed_random(std::uint64_t seed, const std::string& key, std::uint64_t counter);
// 0 .. n-1 shuffled by Fisher-Yates with keyed_random(seed, key, i) (i from n-1
// down to 1): the same order on every machine and thread.
std::vector<int> keyed_permutation(std::uint64_t seed, const std::string& key, int n);

}  // namespace datnav
