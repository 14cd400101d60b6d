// train-encoder: datnav's own image encoder (docs/image-encoder.md).
#include <iostream>

#include "commands.h"
#include "datnav/base/categories.h"
#include "datnav/dat/encoder_training.h"
#include "datnav/dat/learned_detector.h"
#include "datnav/eval/episodes.h"

namespace datnav::cli {

Runner add_train_encoder(CLI::App& app) {
  auto* command = app.add_subcommand(
      "train-encoder",
      "Train datnav's image encoder (spec cnn:FILE) on renders of reachable states of the "
      "training-split scenes, with a pretext task: which of the 22 target categories are in "
      "view, and the coarse depth of each grid cell (docs/image-encoder.md). Validation figures "
      "are computed on the val-split scenes and printed against trivial baselines. "
      "Set LP_NUM_THREADS=1 for Mesa's software renderer on shared machines");
  auto scenes = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto c = std::make_shared<dat::EncoderTrainingConfig>();
  command->add_option("--scenes", *scenes, "Folder of scene folders (datnav gen-scenes)")
      ->required();
  command->add_option("--out", *out, "Encoder file to write (use as --image-encoder cnn:FILE)")
      ->required();
  command->add_option("--channels", c->channels, "Feature channels (cpu preset 32, paper 512)")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  command->add_option("--grid", c->grid, "Feature grid side (both presets 7)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command->add_option("--samples", c->samples, "Training renders in all (over the train scenes)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  command
      ->add_option("--val-samples", c->val_samples,
                   "Validation renders in all (over the val scenes)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  command->add_option("--epochs", c->epochs, "Passes over the training renders")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  command->add_option("--size", c->size, "Network input side, pixels (renders are resampled)")
      ->check(CLI::Range(8, 1024))
      ->capture_default_str();
  command->add_option("--render-size", c->render_size, "Render side, pixels (eval default 300)")
      ->check(CLI::Range(8, 4096))
      ->capture_default_str();
  command->add_option("--width", c->width, "Channels of the first convolution")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  command->add_option("--batch", c->batch, "Batch size")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  command->add_option("--lr", c->learning_rate, "Adam learning rate")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_option("--threads", c->threads, "Torch threads (1 gives bit-identical runs)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  command->add_option("--seed", c->seed, "Seed: rendered states, initialisation, batch order")
      ->capture_default_str();
  return [scenes, out, c]() {
    auto found = discover_scenes(*scenes);
    if (!found) return fail(found.error().message);
    std::vector<std::string> train, val;
    for (const auto& scene : *found) {
      if (scene.split == "train") train.push_back(scene.path);
      if (scene.split == "val") val.push_back(scene.path);
    }
    if (train.empty()) return fail(*scenes + ": no training-split scene (floorplans 1-20)");
    if (val.empty()) {
      return fail(*scenes + ": no val-split scene (floorplans 21, 23, ..., 29) to validate on");
    }
    std::cout << "train-encoder: " << train.size() << " training and " << val.size()
              << " validation scenes\n";
    auto report = dat::train_image_encoder(train, val, *c, *out, [](const std::string& line) {
      std::cout << "  " << line << std::endl;
    });
    if (!report) return fail(report.error().message);
    std::cout << report->summary() << "wrote " << *out << " (use --image-encoder cnn:" << *out
              << ")\n";
    return 0;
  };
}

}  // namespace datnav::cli

namespace datnav::cli {

Runner add_train_detector(CLI::App& app) {
  auto* command = app.add_subcommand(
      "train-detector",
      "Train datnav's learned object detector (--detector learned:OUT/detector.pt) on renders of "
      "reachable states of the training-split scenes, labelled with the box of every visible "
      "instance of the target set from the instance sensor; the validation loss is measured on "
      "the val-split scenes after every epoch (OUT/log.csv; datnav plot curves OUT). Resumable "
      "(--resume). Then datnav eval-detector gives AP, recall by size, false positives and "
      "calibration (docs/detector.md). Set LP_NUM_THREADS=1 on shared machines");
  auto scenes = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto c = std::make_shared<dat::DetectorTrainingConfig>();
  command->add_option("--scenes", *scenes, "Folder of scene folders (datnav gen-scenes)")
      ->required();
  command->add_option("--out", *out, "Run folder: detector.pt, log.csv, resume.pt")->required();
  command->add_option("--target-set", c->target_set, "ai2thor (rooms) or robothor (apartments)")
      ->capture_default_str();
  command->add_option("--samples", c->samples, "Training renders in all (over the train scenes)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  command->add_option("--val-samples", c->val_samples, "Validation renders (over val scenes)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  command->add_option("--epochs", c->epochs, "Passes over the training renders")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  command->add_option("--size", c->size, "Network input side, pixels (a multiple of 8)")
      ->check(CLI::Range(16, 1024))
      ->capture_default_str();
  command->add_option("--render-size", c->render_size, "Render side, pixels (eval default 300)")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  command->add_option("--width", c->width, "Channels of the first convolution (then 2x, 4x)")
      ->check(CLI::Range(1, 512))
      ->capture_default_str();
  command
      ->add_option("--embed", c->embed,
                   "Appearance embedding size: the DAT model's object_appearance (cpu preset 16, "
                   "paper 256)")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  command->add_option("--batch", c->batch, "Batch size")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  command->add_option("--lr", c->learning_rate, "Adam learning rate")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_option("--min-confidence", c->min_confidence, "Rows below it are absent")
      ->check(CLI::Range(0.0, 0.999))
      ->capture_default_str();
  command->add_option("--threads", c->threads, "Torch threads (1 gives bit-identical runs)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  command->add_option("--seed", c->seed, "Seed: rendered states, initialisation, batch order")
      ->capture_default_str();
  command->add_flag("--resume", c->resume, "Continue OUT/resume.pt after its last epoch");
  command
      ->add_option("--stop-after", c->stop_after,
                   "Stop after this many epochs of this run, keeping OUT/resume.pt for --resume "
                   "(0: to the end)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  return [scenes, out, c]() {
    auto found = discover_scenes(*scenes);
    if (!found) return fail(found.error().message);
    std::vector<std::string> train, val;
    for (const auto& scene : *found) {
      if (target_set_of_room_type(scene.room_type).name != c->target_set) continue;
      if (scene.split == "train") train.push_back(scene.path);
      if (scene.split == "val") val.push_back(scene.path);
    }
    if (train.empty())
      return fail(*scenes + ": no training-split scene of the " + c->target_set + " target set");
    if (val.empty())
      return fail(*scenes + ": no val-split scene of the " + c->target_set + " target set");
    std::cout << "train-detector: " << train.size() << " training and " << val.size()
              << " validation scenes\n";
    auto report = dat::train_detector(train, val, *c, *out, [](const std::string& line) {
      std::cerr << "  " << line << std::endl;
    });
    if (!report) return fail(report.error().message);
    std::cout << "renders: " << report->train_samples << " train, " << report->val_samples
              << " validation (" << report->render_seconds << " s); training "
              << report->train_seconds << " s\n";
    if (!report->epochs.empty())
      std::cout << "final training loss " << report->epochs.back().train_loss
                << ", validation loss " << report->epochs.back().val_loss << "\n";
    if (!report->finished) {
      std::cout << "stopped early; continue with the same command and --resume\n";
      return 0;
    }
    std::cout << "wrote " << report->file << " (use --detector learned:" << report->file << ")\n";
    return 0;
  };
}

}  // namespace datnav::cli
