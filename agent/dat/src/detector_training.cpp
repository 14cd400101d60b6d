// Training of the learned detector (learned_detector.h, docs/detector.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>

#include "cnn_encoder_net.h"
#include "datnav/agent/agent.h"
#include "datnav/base/categories.h"
#include "datnav/dat/learned_detector.h"
#include "datnav/dat/torch_info.h"
#include "datnav/nav/world.h"
#include "datnav/render/pixel_visibility.h"
#include "datnav/render/renderer.h"
#include "detector_net.h"
#include "torch_text.h"

namespace datnav::dat {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Rendered samples and their targets on the network's cell grid.
struct Dataset {
  torch::Tensor images;  // [N, 3, S, S] uint8 (resampled, quantised)
  torch::Tensor heat;    // [N, C, G, G] Gaussian targets, 1 at instance centres
  torch::Tensor box;     // [N, 4, G, G] distances to the edges (fractions of the side)
  torch::Tensor weight;  // [N, G, G] box-loss weight (0 away from instances)
  int size() const { return images.defined() ? static_cast<int>(images.size(0)) : 0; }
};

struct Instance {
  int category = 0;
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // fractions of the image side
};

// The visible instances of the target set in `frame` (instance sensor).
std::vector<Instance> frame_instances(const Frame& frame, const Scene& scene) {
  std::vector<Instance> out;
  for (const TruthBox& t : frame_truth(frame, scene)) {
    out.push_back({t.category, t.box[0] / frame.width, t.box[1] / frame.height,
                   t.box[2] / frame.width, t.box[3] / frame.height});
  }
  return out;
}

// Writes the targets of `instances` into sample `n` of `data` (G cells a side).
void fill_targets(const std::vector<Instance>& instances, int grid, Dataset& data, int n) {
  torch::Tensor heat_n = data.heat[n], box_n = data.box[n], weight_n = data.weight[n];
  auto heat = heat_n.accessor<float, 3>();
  auto box = box_n.accessor<float, 3>();
  auto weight = weight_n.accessor<float, 2>();
  std::vector<float> owner(static_cast<std::size_t>(grid) * grid, 0.0f);
  for (const auto& in : instances) {
    const float g = static_cast<float>(grid);
    const int ci = std::clamp(static_cast<int>((in.x0 + in.x1) * 0.5f * g), 0, grid - 1);
    const int cj = std::clamp(static_cast<int>((in.y0 + in.y1) * 0.5f * g), 0, grid - 1);
    const float sx = std::max(0.5f, (in.x1 - in.x0) * g / 6.0f);
    const float sy = std::max(0.5f, (in.y1 - in.y0) * g / 6.0f);
    for (int j = 0; j < grid; ++j) {
      for (int i = 0; i < grid; ++i) {
        const float dx = static_cast<float>(i - ci), dy = static_cast<float>(j - cj);
        const float v = std::exp(-(dx * dx) / (2 * sx * sx) - (dy * dy) / (2 * sy * sy));
        if (v < 1e-4f) continue;
        heat[in.category][j][i] = std::max(heat[in.category][j][i], v);
        const float cx = (static_cast<float>(i) + 0.5f) / g,
                    cy = (static_cast<float>(j) + 0.5f) / g;
        const bool inside = cx >= in.x0 && cx <= in.x1 && cy >= in.y0 && cy <= in.y1;
        if ((inside || (i == ci && j == cj)) && v > owner[static_cast<std::size_t>(j) * grid + i]) {
          owner[static_cast<std::size_t>(j) * grid + i] = v;
          weight[j][i] = v;
          box[0][j][i] = std::max(0.0f, cx - in.x0);
          box[1][j][i] = std::max(0.0f, cy - in.y0);
          box[2][j][i] = std::max(0.0f, in.x1 - cx);
          box[3][j][i] = std::max(0.0f, in.y1 - cy);
        }
      }
    }
  }
}

Expected<Dataset> render_dataset(const std::vector<std::string>& scenes, int total,
                                 const DetectorTrainingConfig& c, const TargetSet& targets,
                                 const std::string& what, const DetectorProgress& progress) {
  Dataset data;
  const int grid = c.size / 8, categories = targets.size();
  data.images = torch::empty({total, 3, c.size, c.size}, torch::kUInt8);
  data.heat = torch::zeros({total, categories, grid, grid});
  data.box = torch::zeros({total, 4, grid, grid});
  data.weight = torch::zeros({total, grid, grid});
  const int n = static_cast<int>(scenes.size());
  int filled = 0;
  for (int s = 0; s < n && filled < total; ++s) {
    const std::string& path = scenes[static_cast<std::size_t>(s)];
    const int want = total / n + (s < total % n ? 1 : 0);
    if (want == 0) continue;
    auto world = open_world(path);
    if (!world) return world.error();
    if ((*world)->scene->targets().name != targets.name)
      return make_error(path, "uses the " + std::string((*world)->scene->targets().name) +
                                  " target set; the detector is trained for " +
                                  std::string(targets.name) + " (--target-set)");
    RenderConfig rc;
    rc.set_image_size(c.render_size);
    auto renderer = Renderer::create(*(*world)->scene, rc);
    if (!renderer) return make_error(path, renderer.error().message);
    const int states = (*world)->graph.state_count();
    if (states == 0) return make_error(path, "no reachable state");
    const std::vector<int> order =
        keyed_permutation(c.seed, "detector/" + fs::path(path).filename().string(), states);
    for (int k = 0; k < want; ++k) {
      const int state = order[static_cast<std::size_t>(k % states)];
      const Frame& frame = renderer->render((*world)->graph.pose(state), (*world)->protocol,
                                            kSensorRgb | kSensorInstance);
      const auto image = resample_rgb(frame.rgb.data(), frame.width, frame.height, c.size);
      data.images[filled] = image.mul(255.0f).round().clamp(0, 255).to(torch::kUInt8);
      fill_targets(frame_instances(frame, *(*world)->scene), grid, data, filled);
      ++filled;
    }
    if (progress)
      progress(what + " renders: scene " + std::to_string(s + 1) + "/" + std::to_string(n) + " (" +
               fs::path(path).filename().string() + "), " + std::to_string(filled) + "/" +
               std::to_string(total));
  }
  return data;
}

// Smallest box distance trained (a fraction of the image side: half a pixel of a
// 300 px frame); smaller targets are clamped to it.
constexpr float kMinDistance = 1.0f / 600.0f;

// CenterNet's penalty-reduced focal loss (per positive) plus the weighted L1 box loss.
torch::Tensor detection_loss(const DetectorNetImpl::Output& out, const torch::Tensor& heat,
                             const torch::Tensor& box, const torch::Tensor& weight,
                             float box_weight) {
  const auto p = torch::sigmoid(out.heat).clamp(1e-4, 1 - 1e-4);
  const auto positive = heat.ge(0.999f).to(torch::kFloat32);
  const auto pos_loss = -(torch::log(p) * (1 - p).pow(2) * positive).sum();
  const auto neg_loss = -(torch::log(1 - p) * p.pow(2) * (1 - heat).pow(4) * (1 - positive)).sum();
  const auto positives = positive.sum().clamp_min(1.0);
  const auto focal = (pos_loss + neg_loss) / positives;
  // L1 in log space: out.box holds log distances, so the loss is scale-free
  // and its gradient never vanishes (a softplus output collapsed to 0 in the
  // first epoch and then hardly moved).
  const auto w = weight.unsqueeze(1);
  const auto l1 = ((out.box - torch::log(box.clamp_min(kMinDistance))).abs() * w).sum() /
                  (w.sum().clamp_min(1e-6) * 4);
  return focal + box_weight * l1;
}

struct Batch {
  torch::Tensor x, heat, box, weight;
};

Batch make_batch(const Dataset& d, const torch::Tensor& index, bool flip) {
  Batch b;
  b.x = normalise_input(d.images.index_select(0, index).to(torch::kFloat32).div(255.0f));
  b.heat = d.heat.index_select(0, index);
  b.box = d.box.index_select(0, index);
  b.weight = d.weight.index_select(0, index);
  if (flip) {
    const auto f = torch::rand({index.size(0)}) < 0.5;
    const auto f4 = f.view({-1, 1, 1, 1});
    b.x = torch::where(f4, b.x.flip({3}), b.x);
    b.heat = torch::where(f4, b.heat.flip({3}), b.heat);
    // Mirrored: the left and right distances swap.
    const auto mirrored =
        b.box.flip({3}).index_select(1, torch::tensor({2, 1, 0, 3}, torch::kLong));
    b.box = torch::where(f4, mirrored, b.box);
    b.weight = torch::where(f.view({-1, 1, 1}), b.weight.flip({2}), b.weight);
  }
  return b;
}

double mean_loss(DetectorNet& net, const Dataset& d, float box_weight) {
  torch::NoGradGuard no_grad;
  net->eval();
  double sum = 0;
  const int n = d.size();
  for (int start = 0; start < n; start += 64) {
    const auto index = torch::arange(start, std::min(n, start + 64), torch::kLong);
    const Batch b = make_batch(d, index, false);
    sum += detection_loss(net->forward(b.x), b.heat, b.box, b.weight, box_weight).item<double>() *
           static_cast<double>(index.size(0));
  }
  return n ? sum / n : 0.0;
}

std::string config_text(const DetectorTrainingConfig& c, int categories) {
  std::ostringstream out;
  out << "target_set=" << c.target_set << " categories=" << categories << " size=" << c.size
      << " width=" << c.width << " embed=" << c.embed << " render_size=" << c.render_size
      << " samples=" << c.samples << " val_samples=" << c.val_samples << " batch=" << c.batch
      << " lr=" << c.learning_rate << " box_weight=" << c.box_weight
      << " min_confidence=" << c.min_confidence << " flip=" << c.flip << " seed=" << c.seed
      << " epochs=" << c.epochs;
  return out.str();
}

// OUT/resume.pt: the configuration, the epochs done and their log, the weights
// and Adam's state.
Expected<bool> save_resume(const std::string& path, const std::string& config, DetectorNet& net,
                           torch::optim::Adam& optimiser, const std::vector<DetectorEpoch>& log) {
  try {
    torch::serialize::OutputArchive archive;
    archive.write("config", text_tensor(config));
    std::vector<double> values;
    for (const auto& e : log)
      values.insert(values.end(), {double(e.epoch), e.train_loss, e.val_loss});
    archive.write("log", torch::tensor(values, torch::kDouble));
    torch::serialize::OutputArchive weights, adam;
    for (const auto& p : net->named_parameters()) weights.write(p.key(), p.value());
    optimiser.save(adam);
    archive.write("weights", weights);
    archive.write("adam", adam);
    archive.save_to(path + ".tmp");
    fs::rename(path + ".tmp", path);
  } catch (const std::exception& e) {
    return make_error(path, std::string("cannot be written: ") + e.what());
  }
  return true;
}

Expected<std::vector<DetectorEpoch>> load_resume(const std::string& path, const std::string& config,
                                                 DetectorNet& net, torch::optim::Adam& optimiser) {
  std::vector<DetectorEpoch> log;
  try {
    torch::serialize::InputArchive archive, weights, adam;
    archive.load_from(path);
    torch::Tensor text, values;
    archive.read("config", text);
    if (tensor_text(text) != config)
      return make_error(path, "was written by a run of another configuration (" +
                                  tensor_text(text) + "); remove it or rerun with those settings");
    archive.read("log", values);
    archive.read("weights", weights);
    archive.read("adam", adam);
    torch::NoGradGuard no_grad;
    for (auto& p : net->named_parameters()) {
      torch::Tensor v;
      weights.read(p.key(), v);
      p.value().copy_(v);
    }
    optimiser.load(adam);
    const auto v = values.contiguous();
    for (std::int64_t i = 0; i + 2 < v.numel(); i += 3)
      log.push_back({static_cast<int>(v[i].item<double>()), v[i + 1].item<double>(),
                     v[i + 2].item<double>(), 0.0});
  } catch (const std::exception& e) {
    return make_error(path, std::string("cannot be resumed from (corrupt): ") + e.what());
  }
  return log;
}

Expected<bool> write_log(const std::string& path, const std::vector<DetectorEpoch>& log) {
  std::ofstream out(path + ".tmp");
  out << "epoch,train_loss,val_loss\n";
  for (const auto& e : log) out << e.epoch << "," << e.train_loss << "," << e.val_loss << "\n";
  out.close();
  if (!out) return make_error(path, "cannot be written");
  std::error_code ec;
  fs::rename(path + ".tmp", path, ec);
  if (ec) return make_error(path, "cannot be written: " + ec.message());
  return true;
}

std::string fixed(double v, int digits = 4) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << v;
  return out.str();
}

Expected<bool> check_config(const DetectorTrainingConfig& c) {
  if (!find_target_set(c.target_set))
    return make_error("--target-set", "unknown target set '" + c.target_set + "' (expected " +
                                          target_set_names() + ")");
  if (c.size < 16 || c.size % 8 != 0) return make_error("--size", "must be a multiple of 8, >= 16");
  if (c.width < 1 || c.embed < 1 || c.samples < 1 || c.val_samples < 1 || c.epochs < 0 ||
      c.batch < 1 || c.render_size < 16 || c.threads < 1)
    return make_error("train-detector", "sizes must be positive");
  if (!(c.min_confidence >= 0 && c.min_confidence < 1))
    return make_error("--min-confidence", "must be in [0, 1)");
  return true;
}

}  // namespace

Expected<bool> write_untrained_detector(const std::string& file, const DetectorTrainingConfig& c) {
  auto ok = check_config(c);
  if (!ok) return ok.error();
  torch::manual_seed(c.seed);
  DetectorFile f;
  f.net =
      DetectorNet(DetectorShape{find_target_set(c.target_set)->size(), c.size, c.width, c.embed});
  f.target_set = c.target_set;
  f.min_confidence = c.min_confidence;
  f.info = "untrained (seed " + std::to_string(c.seed) + ")";
  return save_detector(f, file);
}

Expected<DetectorTrainingReport> train_detector(const std::vector<std::string>& train_scenes,
                                                const std::vector<std::string>& val_scenes,
                                                const DetectorTrainingConfig& c,
                                                const std::string& out_dir,
                                                const DetectorProgress& progress) {
  auto ok = check_config(c);
  if (!ok) return ok.error();
  if (train_scenes.empty()) return make_error("train-detector", "no training scene");
  if (val_scenes.empty()) return make_error("train-detector", "no validation scene");
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return make_error(out_dir, "cannot be created: " + ec.message());
  const std::string resume_path = (fs::path(out_dir) / "resume.pt").string();
  const std::string final_path = (fs::path(out_dir) / "detector.pt").string();
  const std::string log_path = (fs::path(out_dir) / "log.csv").string();
  if (!c.resume && fs::exists(resume_path, ec))
    return make_error(resume_path,
                      "exists: a run was cut short here; rerun with --resume, or "
                      "remove it to start again");
  if (!c.resume && fs::exists(final_path, ec))
    return make_error(final_path, "exists; choose another --out or remove it");

  const TargetSet& targets = *find_target_set(c.target_set);
  const ScopedTorchThreads threads(c.threads);

  DetectorTrainingReport report;
  report.file = final_path;
  const auto render_start = Clock::now();
  auto train = render_dataset(train_scenes, c.samples, c, targets, "training", progress);
  if (!train) return train.error();
  auto val = render_dataset(val_scenes, c.val_samples, c, targets, "validation", progress);
  if (!val) return val.error();
  report.render_seconds = seconds_since(render_start);
  report.train_samples = train->size();
  report.val_samples = val->size();

  torch::manual_seed(c.seed);
  DetectorNet net(DetectorShape{targets.size(), c.size, c.width, c.embed});
  torch::optim::Adam optimiser(net->parameters(), torch::optim::AdamOptions(c.learning_rate));
  const std::string config = config_text(c, targets.size());
  std::vector<DetectorEpoch> log;
  if (c.resume && fs::exists(resume_path, ec)) {
    auto loaded = load_resume(resume_path, config, net, optimiser);
    if (!loaded) return loaded.error();
    log = std::move(loaded).value();
    if (progress) progress("resumed after epoch " + std::to_string(log.size()));
  } else if (c.resume && fs::exists(final_path, ec)) {
    return make_error(final_path, "is already finished; nothing to resume");
  }
  report.initial_loss = mean_loss(net, *train, c.box_weight);
  if (progress) progress("training loss before this run: " + fixed(report.initial_loss));

  const auto train_start = Clock::now();
  const int n = train->size();
  const int batches = (n + c.batch - 1) / c.batch;
  const int first_epoch = static_cast<int>(log.size());
  for (int epoch = first_epoch; epoch < c.epochs; ++epoch) {
    if (c.stop_after > 0 && epoch - first_epoch >= c.stop_after) {
      report.train_seconds = seconds_since(train_start);
      report.file.clear();
      if (progress)
        progress("stopped after epoch " + std::to_string(epoch) +
                 " (--stop-after); rerun with "
                 "--resume to continue");
      return report;
    }
    // Seeded per epoch, so a resumed run draws the same order and flips.
    torch::manual_seed(c.seed * 7919 + static_cast<std::uint64_t>(epoch) + 1);
    // Cosine decay of the learning rate, a function of the epoch alone (so a
    // resumed run continues it).
    const double lr = c.learning_rate * 0.5 *
                      (1.0 + std::cos(M_PI * static_cast<double>(epoch) / std::max(1, c.epochs)));
    for (auto& group : optimiser.param_groups())
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    net->train();
    const auto perm = torch::randperm(n, torch::kLong);
    double sum = 0;
    for (int b = 0; b < batches; ++b) {
      const auto index = perm.slice(0, b * c.batch, std::min(n, (b + 1) * c.batch));
      const Batch batch = make_batch(*train, index, c.flip);
      const auto loss =
          detection_loss(net->forward(batch.x), batch.heat, batch.box, batch.weight, c.box_weight);
      optimiser.zero_grad();
      loss.backward();
      optimiser.step();
      sum += loss.item<double>();
      if (progress && ((b + 1) % 20 == 0 || b + 1 == batches))
        progress("epoch " + std::to_string(epoch + 1) + "/" + std::to_string(c.epochs) + " [" +
                 std::to_string(b + 1) + "/" + std::to_string(batches) + "] loss " +
                 fixed(sum / (b + 1)));
    }
    DetectorEpoch e{epoch + 1, sum / std::max(1, batches), mean_loss(net, *val, c.box_weight),
                    seconds_since(train_start)};
    log.push_back(e);
    report.epochs.push_back(e);
    if (progress)
      progress("epoch " + std::to_string(e.epoch) + "/" + std::to_string(c.epochs) +
               ": training loss " + fixed(e.train_loss) + ", validation loss " + fixed(e.val_loss) +
               " (" + fixed(e.seconds, 0) + " s)");
    auto saved = save_resume(resume_path, config, net, optimiser, log);
    if (!saved) return saved.error();
    auto logged = write_log(log_path, log);
    if (!logged) return logged.error();
  }
  report.train_seconds = seconds_since(train_start);
  if (report.epochs.empty() && !log.empty()) report.epochs = log;

  DetectorFile file;
  file.net = net;
  file.target_set = c.target_set;
  file.min_confidence = c.min_confidence;
  file.info = "datnav train-detector: " + config + ", " + std::to_string(train_scenes.size()) +
              " training and " + std::to_string(val_scenes.size()) +
              " validation scenes; final validation loss " +
              (log.empty() ? std::string("-") : fixed(log.back().val_loss));
  auto saved = save_detector(file, final_path);
  if (!saved) return saved.error();
  auto logged = write_log(log_path, log);
  if (!logged) return logged.error();
  fs::remove(resume_path, ec);
  report.finished = true;
  return report;
}

}  // namespace datnav::dat
