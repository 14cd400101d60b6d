// An agent exported from PyTorch as TorchScript ("torchscript:FILE"), with the
// input/output contract of docs/torchscript.md. Torch-free façade (pimpl).
//
// Each step calls the module's forward(rgb, detections, target, pose,
// previous_action) with
//   rgb             float [1, 3, H, W], RGB in [0, 1], rows top to bottom, at the
//                   render size (300 x 300 by default); [1, 3, 1, 1] zeros when
//                   nothing is rendered
//   detections      float [K, 6], one row per category of the scene's target
//                   set (categories.h: K = 22 for ai2thor, 13 for robothor): box x0 / W, y0 / H, x1
//                   / W, y1 / H (normalised, exclusive max), confidence in [0, 1], present (1 or
//                   0); absent rows are all zero
//   target          int64 [1], the target's row 0..K-1
//   pose            float [4], relative to the episode start (environment.h
//                   RelativePose): x (m, to the left), z (m, ahead), rotation
//                   (deg), horizon (deg, positive looks down)
//   previous_action int64 [1], the action of the last step (0 MoveAhead,
//                   1 RotateLeft, 2 RotateRight, 3 LookUp, 4 LookDown), -1 at
//                   the first step
// and expects a float tensor of 6 logits (shape [6] or [1, 6]) in that action
// order plus 5 = Done; the agent takes the argmax (the first on ties). The
// module keeps any recurrent state itself; its method reset(), when it has
// one, is called before every episode. A forward that throws or returns
// another shape ends the episode with Done and prints one message.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "datnav/agent/agent.h"

namespace datnav::dat {

class TorchScriptAgent final : public Agent {
 public:
  // Loads FILE and checks the contract with one forward on a black 300 x 300
  // image; fails with one message naming FILE (missing, not TorchScript, no
  // forward, forward fails, wrong output shape).
  static Expected<std::unique_ptr<TorchScriptAgent>> load(const std::string& file);
  ~TorchScriptAgent() override;

  void reset(const EpisodeSpec& episode) override;
  Action act(const Observation& observation) override;
  std::string name() const override;
  bool needs_images() const override { return true; }

  // The module's last output (6 values) and the last failure ("" when none).
  const std::vector<float>& last_logits() const;
  const std::string& last_error() const;

 private:
  struct Impl;
  explicit TorchScriptAgent(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The agent factory's "torchscript:FILE".
Expected<std::unique_ptr<Agent>> make_torchscript_agent(const std::string& file);

}  // namespace datnav::dat
