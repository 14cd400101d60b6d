// Episode videos (`datnav video`): per observation the first-person RGB with
// the detector's boxes and confidences, the top-down map with the path so
// far, and a caption line (step, action, target, phase, whether the target is
// visible). Written as MP4 through OpenCV's video writer (fourcc mp4v) and/or
// a folder of PNG frames; an episode of L actions gives L + 1 frames (the
// start, then one after each action).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "datnav/agent/agent.h"
#include "datnav/base/expected.h"
#include "datnav/eval/episodes.h"
#include "datnav/eval/runner.h"
#include "datnav/nav/world.h"
#include "datnav/pictures/trajectory_figure.h"

namespace datnav {

struct VideoConfig {
  std::string out;         // MP4 file (*.mp4), or "" for none
  std::string frames_dir;  // a PNG per frame (frame_0000.png, ...), or "" for none
  double fps = 4;          // frames per second of the MP4
  int size = 300;          // side of the first-person view in the video, pixels
  // Side the environment renders (the detector's boxes are in these pixels):
  // 0 = `size`. Replays should use the size of the eval run (its --size).
  int render_size = 0;
  SeenDefinition seen = SeenDefinition::Detector;  // which first sight starts "navigate"
  std::string device = "auto";                     // EGL device (renderer.h)
  // The detector whose rows are drawn (DetectorSpec text, detector.h); a replay
  // should name the eval run's.
  std::string detector = "oracle";
};

struct VideoSummary {
  int frames = 0;
  int width = 0, height = 0;  // of each frame, pixels
  double seconds = 0;         // wall time of rendering and encoding
  EpisodeRecord record;       // what was played (live: the agent's episode)
  // The detector's first sight in this playing (-1: never); a replay rendered
  // at another size than the eval run can differ from the record's.
  int replayed_seen_detector = -1;
};

// Replays `record` in a live environment of `world`: the detector's rows are
// those the eval run saw (same seed and frame key); a replayed pose that
// differs from the record's fails naming `where`. Nothing is left at
// config.out when it fails.
Expected<VideoSummary> write_replay_video(std::unique_ptr<World> world, const EpisodeRecord& record,
                                          const VideoConfig& config, const std::string& where);

// Runs `agent` on `episode` live (`max_steps` 0: the protocol's 100, 200 in
// living rooms; `seed` keys the agent and the detector as in `datnav eval`),
// writing the video as it goes.
Expected<VideoSummary> write_live_video(std::unique_ptr<World> world, const Episode& episode,
                                        Agent& agent, std::uint64_t seed, int max_steps,
                                        const VideoConfig& config);

}  // namespace datnav
