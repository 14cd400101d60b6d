// The batch runner: N worker threads, each with its own environment (physics,
// renderer, goal sets). Work is handed out one scene at a time: a worker
// builds a scene, runs all of that scene's episodes and then claims the next
// scene, so each scene is built once per run whatever the number of workers
// (a run uses at most as many workers as it has scenes). One JSON line per
// finished episode, flushed as it finishes (in completion order; the records
// themselves do not depend on the number of workers), resumable and shardable.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "datnav/agent/agent.h"
#include "datnav/base/expected.h"
#include "datnav/env/environment.h"
#include "datnav/eval/episodes.h"

namespace datnav {

// Where a run stands, for RunConfig::progress.
struct RunProgress {
  int finished = 0;       // episodes written by this run so far
  std::size_t total = 0;  // episodes this run runs (those already in the file excluded)
  int successes = 0;      // of the finished ones
  double seconds = 0;     // since the run started
  bool last = false;      // the final call: every worker has returned
};

// The CLI's progress bar on stderr: "[====   ] 40/100 episodes  2.1 ep/s  ETA
// 0m29s  SR 45.0%", redrawn in place, a newline after the last call. Nothing
// when total is 0.
void draw_run_progress(const RunProgress& progress);

// The CLI's warnings: "datnav: MESSAGE" and a newline on stderr.
void print_run_warning(const std::string& message);

struct RunConfig {
  std::string scenes_dir;
  // A state cache (`datnav cache`, offline.h): when set, episodes run on the
  // cached environment (cached_environment.h) and scenes_dir is not read.
  std::string cache_dir;
  std::string episodes_file;
  std::string agent = "random";
  std::string out;  // results.jsonl
  int workers = 1;
  int shard_index = 0;  // this shard: episodes with index % shard_count == shard_index
  int shard_count = 1;
  bool resume = false;     // skip episodes already in `out`
  int max_steps = 0;       // 0: the protocol's (100; 200 in living rooms)
  std::uint64_t seed = 0;  // agents' and detector noise's RNG key
  bool render = true;      // RGB + instance (detector) every step; off for blind agents
  EnvironmentConfig environment;
  // An agent that records its training image size (Agent::image_size(), e.g. a
  // DAT checkpoint) is run at that size when this is set, and refused at any
  // other size when it is not.
  bool follow_agent_image_size = false;
  // A learned agent that records its detector (DAT checkpoints) runs with it,
  // instead of environment's, when set (eval without --detector); when not
  // set, a different one is refused.
  bool follow_agent_detector = false;
  ProtocolConfig protocol;
  // Called on the calling thread about every 200 ms while the workers run and
  // once more (RunProgress::last) when they have all returned; empty: no
  // progress (the library prints nothing). draw_run_progress() is the CLI's bar.
  std::function<void(const RunProgress&)> progress;
  // Told, in one sentence naming the file, what the run mended by itself (the
  // torn last line of a resumed file, cut off); empty: nothing is said.
  // print_run_warning() is the CLI's.
  std::function<void(const std::string&)> warning;
  // Learned agents sample their actions (--sample) instead of taking the
  // argmax (the default, the authors' test protocol).
  bool sample = false;
};

// One finished episode, as written to the JSON lines file.
struct EpisodeRecord {
  std::string episode_id, scene_id, room_type, object_category, agent;
  std::uint64_t seed = 0;
  bool success = false;
  int length = 0;   // L: actions taken, Done included
  int optimal = 0;  // L*
  int seen_step_gt =
      -1;  // actions taken when the target was first visible (ground truth), -1 never
  int seen_step_detector = -1;  // the same by the detector (confidence > 0.4)
  // Actions taken when the detector first stopped seeing the target after its
  // first sight: -1 when it never lost it (or never saw it), -2 in records
  // written before datnav stored it (unknown).
  int lost_step_detector = -1;
  int collisions = 0;
  bool called_done = false;
  std::vector<std::string> actions;
  std::vector<std::string> poses;  // state keys: the start, then after each action
  // What identifies the run that made this record (run_id()); empty in files
  // written before datnav stored it.
  std::string run;
};

std::string record_to_json_line(const EpisodeRecord& record);
// Fails naming `where` and the field on a malformed line or a number out of range.
Expected<EpisodeRecord> record_from_json_line(const std::string& line, const std::string& where);

// The identity of a run, stored in each of its records: a digest of the agent
// spec, the seed, the episode file's contents, the step limit, rendering and
// image size, and the protocol. Shards and worker counts of one run share it;
// `eval --resume` refuses to append to records of another run and `metrics`
// refuses to score records of different runs together (unless told to merge).
std::string run_id(const RunConfig& config, const std::string& episodes_text);

struct RunSummary {
  int total = 0;      // episodes of this shard
  int skipped = 0;    // already in the output (--resume)
  int finished = 0;   // run now
  int successes = 0;  // among finished
  bool interrupted = false;
  double seconds = 0;
  long steps = 0;
  int scenes_built = 0;  // environments built: one per scene, more when there are fewer scenes
                         // than workers (a scene's episodes are then split between workers)
  // CPU time of each worker thread, s (scene building, stepping, rendering and
  // the agent; the progress loop excluded): how the work was spread.
  std::vector<double> worker_cpu_seconds;
};

// One episode's settings beside the episode itself.
struct EpisodeSettings {
  std::uint64_t seed = 0;   // the record's seed; keys the detector noise (episode_frame_key)
  int limit = 100;          // most actions (Done included)
  ProtocolConfig protocol;  // how the record's poses are written (state keys)
  std::string run;          // the record's run (run_id()); empty for none
};

// Where run_episode stands after the reset (step 0) and after each action.
struct EpisodeStep {
  int step = 0;                    // actions taken so far
  const Action* action = nullptr;  // the one just taken; null after the reset
  const Observation* observation = nullptr;
  const EpisodeRecord* record = nullptr;  // so far: actions, poses, first sights, collisions
};

// What a driver other than the batch runner adds to run_episode (`datnav
// video`: a frame per observation, the replay's actions and its pose checks).
struct EpisodeHooks {
  // The action of step `step` (0-based) instead of the agent's; required when
  // run_episode gets no agent.
  std::function<Action(int step)> action;
  // Called after the reset and after each action; an error ends the episode
  // and is run_episode's result.
  std::function<Expected<bool>(const EpisodeStep&)> observe;
};

// One episode from its reset to Done or settings.limit actions, as its record:
// the agent (may be null with hooks.action) is reset with `spec`, then asked
// for an action per observation. Shared by the batch runner, the videos and
// the Python module's evaluate().
Expected<EpisodeRecord> run_episode(EnvironmentInterface& env, Agent* agent, const Episode& episode,
                                    const EpisodeSpec& spec, const EpisodeSettings& settings,
                                    const EpisodeHooks& hooks = {});

// Runs the episodes. `stop` (may be null) is polled between episodes (Ctrl-C).
Expected<RunSummary> run_evaluation(const RunConfig& config,
                                    const std::atomic<bool>* stop = nullptr);

// The detector-noise key of an episode in a run with `seed` (what the runner
// passes to EnvironmentInterface::reset()), so that other drivers of the same
// episode (the Python module) see the same observations.
std::uint64_t episode_frame_key(std::uint64_t seed, const std::string& episode_id);

// Parses "i/N" (0 <= i < N).
Expected<std::pair<int, int>> parse_shard(const std::string& text);

}  // namespace datnav
