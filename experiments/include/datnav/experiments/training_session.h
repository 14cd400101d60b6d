// The training session `datnav train` runs: a DAT variant on the train split
// of a scene library (live, or on the library's state cache), validated on its
// val split, written to a run folder. The CLI fills this struct from its
// flags and calls run_training_session(); everything between lives here.
// LibTorch builds only (datnav_experiments_training links datnav_dat).
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "datnav/base/expected.h"
#include "datnav/dat/training.h"

namespace datnav {

struct TrainingSession {
  std::string scenes;  // scene library (gen-scenes output)
  std::string out;     // run folder (created)
  std::string cache;   // state cache of `scenes` ("": live environments)
  bool resume = false;
  // Imitation updates even for a variant without Pretrain (the equal-start protocol).
  bool warm_start = false;
  int val_per_type = 5;      // validation episodes per room type (0: none)
  std::string val_episodes;  // val-split episode file instead of drawing val_per_type
  int val_workers = 1;
  int size = 128;               // rendered image width and height, pixels
  std::string device = "auto";  // EGL device
  bool cull_back_faces = false;
  std::string detector = "oracle";  // detector spec (parse_detector_spec)
  // Which of the options above and in `config` were given (not defaults):
  // the rest take the algorithm's (PPO), the cache's or the variant's defaults.
  struct Given {
    bool imitation_updates = false;
    bool learning_rate = false;
    bool gae_lambda = false;
    bool max_grad_norm = false;
    bool envs = false;
    bool val_per_type = false;
  } given;
  dat::TrainConfig config;
};

struct TrainingCallbacks {
  const std::atomic<bool>* stop = nullptr;                  // set: save a checkpoint and return
  std::function<void(const dat::TrainProgress&)> progress;  // per log row, or empty
  // A line for the user (no validation; what is being trained), or empty.
  std::function<void(const std::string&)> notice;
  // Called once all is checked and set up, just before the first update
  // (the CLI installs its Ctrl-C handler here), or empty.
  std::function<void()> starting;
};

// Completes the session's config (variant rules, defaults, the environment,
// the target set of the train split), draws the validation episodes once into
// the run folder (unless given), and trains. Errors name the flag or file.
Expected<dat::TrainResult> run_training_session(TrainingSession session,
                                                const TrainingCallbacks& callbacks);

}  // namespace datnav
