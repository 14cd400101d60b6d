#include "datnav/dat/encoder_training.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <sstream>

#include "cnn_encoder_net.h"
#include "datnav/agent/agent.h"
#include "datnav/base/categories.h"
#include "datnav/dat/torch_info.h"
#include "datnav/nav/world.h"
#include "datnav/render/pixel_visibility.h"
#include "datnav/render/renderer.h"

namespace datnav::dat {
namespace {

constexpr int kCategories = kNumTargetCategories;

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

CnnShape shape_of(const EncoderTrainingConfig& c) { return {c.channels, c.grid, c.size, c.width}; }

// Rendered samples: images quantised to bytes after resampling (what the
// encoder sees, up to 1/510), labels and coarse depth.
struct Dataset {
  torch::Tensor images;  // [N, 3, size, size] uint8
  torch::Tensor labels;  // [N, 22] float 0/1
  torch::Tensor depth;   // [N, grid, grid] float, m
  int size() const { return images.defined() ? static_cast<int>(images.size(0)) : 0; }
};

// The pretext targets of one frame (encoder_training.h).
void frame_targets(const Frame& frame, const Scene& scene, const EncoderTrainingConfig& c,
                   float* labels, float* depth) {
  const auto pixels = count_object_pixels(frame, static_cast<int>(scene.objects.size()), 0.0f);
  std::vector<long> per_category(kCategories, 0);
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const auto index = target_category_index(scene.objects[o].category);
    if (index) per_category[static_cast<std::size_t>(*index)] += pixels[o].pixels;
  }
  const double need = c.min_category_fraction * frame.width * frame.height;
  for (int q = 0; q < kCategories; ++q) labels[q] = per_category[q] >= need ? 1.0f : 0.0f;
  const int g = c.grid;
  std::vector<double> sum(static_cast<std::size_t>(g) * g, 0.0);
  std::vector<long> count(sum.size(), 0);
  for (int v = 0; v < frame.height; ++v) {
    for (int u = 0; u < frame.width; ++u) {
      const float d = frame.depth_at(u, v);
      const auto cell = static_cast<std::size_t>((v * g / frame.height) * g + u * g / frame.width);
      sum[cell] += d > 0 ? std::min(d, c.max_depth_m) : c.max_depth_m;
      ++count[cell];
    }
  }
  for (std::size_t i = 0; i < sum.size(); ++i) {
    depth[i] = static_cast<float>(count[i] ? sum[i] / count[i] : c.max_depth_m);
  }
}

// `total` renders spread evenly over `scenes` (the first ones get one more),
// each scene's states drawn without repetition by a keyed shuffle.
Expected<Dataset> render_dataset(const std::vector<std::string>& scenes, int total,
                                 const EncoderTrainingConfig& c, const std::string& what,
                                 const TrainingProgress& progress) {
  Dataset data;
  const int n = static_cast<int>(scenes.size());
  data.images = torch::empty({total, 3, c.size, c.size}, torch::kUInt8);
  data.labels = torch::zeros({total, kCategories});
  data.depth = torch::zeros({total, c.grid, c.grid});
  int filled = 0;
  for (int s = 0; s < n && filled < total; ++s) {
    const int want = total / n + (s < total % n ? 1 : 0);
    if (want == 0) continue;
    auto world = open_world(scenes[static_cast<std::size_t>(s)]);
    if (!world) return world.error();
    RenderConfig rc;
    rc.set_image_size(c.render_size);
    auto renderer = Renderer::create(*(*world)->scene, rc);
    if (!renderer) return make_error(scenes[static_cast<std::size_t>(s)], renderer.error().message);
    const int states = (*world)->graph.state_count();
    if (states == 0) return make_error(scenes[static_cast<std::size_t>(s)], "no reachable state");
    const std::string key = std::filesystem::path(scenes[static_cast<std::size_t>(s)]).filename();
    const std::vector<int> order = keyed_permutation(c.seed, key, states);
    const auto& scene = *(*world)->scene;
    for (int k = 0; k < want; ++k) {
      const int state = order[static_cast<std::size_t>(k % states)];
      const Frame& frame = renderer->render((*world)->graph.pose(state), (*world)->protocol);
      const auto image = resample_rgb(frame.rgb.data(), frame.width, frame.height, c.size);
      data.images[filled] = image.mul(255.0f).round().clamp(0, 255).to(torch::kUInt8);
      frame_targets(frame, scene, c, data.labels[filled].data_ptr<float>(),
                    data.depth[filled].data_ptr<float>());
      ++filled;
    }
    if (progress) {
      progress(what + " scene " + std::to_string(s + 1) + "/" + std::to_string(n) + " (" + key +
               "): " + std::to_string(filled) + "/" + std::to_string(total) + " renders");
    }
  }
  return data;
}

struct PretextNetImpl : torch::nn::Module {
  PretextNetImpl(const CnnShape& shape, float mean_depth)
      : backbone(register_module("backbone", CnnBackbone(shape))),
        categories(register_module(
            "categories",
            torch::nn::Linear(shape.channels * shape.grid * shape.grid, kCategories))),
        depth(register_module("depth",
                              torch::nn::Conv2d(torch::nn::Conv2dOptions(shape.channels, 1, 1)))) {
    torch::NoGradGuard no_grad;
    depth->bias.fill_(mean_depth);
  }
  // x normalised [B, 3, S, S] -> (category logits [B, 22], depth [B, G, G]).
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x) {
    const auto f = backbone->forward(x);
    return {categories->forward(f.flatten(1)), depth->forward(f).squeeze(1)};
  }
  CnnBackbone backbone;
  torch::nn::Linear categories;
  torch::nn::Conv2d depth;
};
TORCH_MODULE(PretextNet);

torch::Tensor batch_images(const Dataset& d, const torch::Tensor& index) {
  return normalise_input(d.images.index_select(0, index).to(torch::kFloat32).div(255.0f));
}

struct Evaluation {
  double loss = 0, bce = 0, depth_mae = 0;
  torch::Tensor scores;  // [N, 22] probabilities
};

Evaluation evaluate(PretextNet& net, const Dataset& d, const EncoderTrainingConfig& c) {
  torch::NoGradGuard no_grad;
  net->eval();
  Evaluation e;
  std::vector<torch::Tensor> scores;
  const int n = d.size();
  for (int start = 0; start < n; start += 128) {
    const auto index = torch::arange(start, std::min(n, start + 128), torch::kLong);
    const auto [logits, depth] = net->forward(batch_images(d, index));
    const auto labels = d.labels.index_select(0, index);
    e.bce += torch::binary_cross_entropy_with_logits(logits, labels, {}, {}, at::Reduction::Sum)
                 .item<double>() /
             kCategories;
    e.depth_mae +=
        (depth - d.depth.index_select(0, index)).abs().sum().item<double>() / (c.grid * c.grid);
    scores.push_back(torch::sigmoid(logits));
  }
  e.bce /= n;
  e.depth_mae /= n;
  e.loss = e.bce + c.depth_weight * e.depth_mae;
  e.scores = torch::cat(scores);
  return e;
}

// Non-interpolated average precision (mean precision at each positive, ties
// broken by index); -1 without positives.
double average_precision(const float* scores, const float* labels, int n, int stride) {
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return scores[static_cast<std::size_t>(a) * stride] >
           scores[static_cast<std::size_t>(b) * stride];
  });
  double hits = 0, sum = 0;
  for (int rank = 0; rank < n; ++rank) {
    if (labels[static_cast<std::size_t>(order[static_cast<std::size_t>(rank)]) * stride] > 0.5f) {
      hits += 1;
      sum += hits / (rank + 1);
    }
  }
  return hits > 0 ? sum / hits : -1;
}

std::string fixed(double v, int digits = 3) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << v;
  return out.str();
}

}  // namespace

std::string EncoderTrainingReport::summary() const {
  std::ostringstream out;
  out << "renders: " << train_samples << " train, " << val_samples << " validation ("
      << fixed(render_seconds, 1) << " s); training " << fixed(train_seconds, 1) << " s\n";
  out << "pretext loss on the training renders: " << fixed(initial_loss) << " before, "
      << fixed(final_loss) << " after; validation " << fixed(val_loss) << "\n";
  out << "validation categories in view: mAP " << fixed(val_map) << " (chance "
      << fixed(val_chance_map) << "), accuracy " << fixed(val_accuracy, 4) << " (majority "
      << fixed(val_majority_accuracy, 4) << ")\n";
  out << "validation coarse depth: MAE " << fixed(val_depth_mae_m) << " m (training mean per cell "
      << fixed(val_depth_mean_mae_m) << " m)\n";
  out << "per category (validation positives, AP, chance AP):\n";
  for (const auto& f : categories) {
    out << "  " << f.category << " " << f.val_positives;
    if (f.val_positives > 0) out << " " << fixed(f.ap) << " " << fixed(f.chance_ap);
    out << "\n";
  }
  return out.str();
}

Expected<bool> write_untrained_encoder(const std::string& out,
                                       const EncoderTrainingConfig& config) {
  torch::manual_seed(config.seed);
  CnnBackbone net(shape_of(config));
  return save_cnn(net, "untrained (seed " + std::to_string(config.seed) + ")", out);
}

Expected<EncoderTrainingReport> train_image_encoder(const std::vector<std::string>& train_scenes,
                                                    const std::vector<std::string>& val_scenes,
                                                    const EncoderTrainingConfig& c,
                                                    const std::string& out,
                                                    const TrainingProgress& progress) {
  if (train_scenes.empty()) return make_error("", "train-encoder: no training scene");
  if (val_scenes.empty()) return make_error("", "train-encoder: no validation scene");
  if (c.samples < 1 || c.val_samples < 1 || c.epochs < 0 || c.batch < 1 || c.size < 8 ||
      c.render_size < 8 || c.channels < 1 || c.grid < 1 || c.width < 1 || c.threads < 1) {
    return make_error("", "train-encoder: sizes must be positive (size and render size >= 8)");
  }
  const ScopedTorchThreads threads(c.threads);

  EncoderTrainingReport report;
  const auto render_start = Clock::now();
  auto train = render_dataset(train_scenes, c.samples, c, "training", progress);
  if (!train) return train.error();
  auto val = render_dataset(val_scenes, c.val_samples, c, "validation", progress);
  if (!val) return val.error();
  report.render_seconds = seconds_since(render_start);
  report.train_samples = train->size();
  report.val_samples = val->size();

  torch::manual_seed(c.seed);
  const auto mean_depth = train->depth.mean(0);  // [G, G]
  PretextNet net(shape_of(c), mean_depth.mean().item<float>());
  torch::optim::Adam optimiser(net->parameters(), torch::optim::AdamOptions(c.learning_rate));
  report.initial_loss = evaluate(net, *train, c).loss;
  if (progress) progress("initial pretext loss " + fixed(report.initial_loss));

  const auto train_start = Clock::now();
  const int n = train->size();
  for (int epoch = 0; epoch < c.epochs; ++epoch) {
    net->train();
    const auto perm = torch::randperm(n, torch::kLong);
    double sum = 0;
    int batches = 0;
    for (int start = 0; start < n; start += c.batch) {
      const auto index = perm.slice(0, start, std::min(n, start + c.batch));
      auto x = batch_images(*train, index);
      auto depth = train->depth.index_select(0, index);
      if (c.flip) {
        const auto flip = torch::rand({index.size(0)}) < 0.5;
        x = torch::where(flip.view({-1, 1, 1, 1}), x.flip({3}), x);
        depth = torch::where(flip.view({-1, 1, 1}), depth.flip({2}), depth);
      }
      const auto [logits, predicted] = net->forward(x);
      const auto loss =
          torch::binary_cross_entropy_with_logits(logits, train->labels.index_select(0, index)) +
          c.depth_weight * (predicted - depth).abs().mean();
      optimiser.zero_grad();
      loss.backward();
      optimiser.step();
      sum += loss.item<double>();
      ++batches;
    }
    if (progress) {
      const auto v = evaluate(net, *val, c);
      progress("epoch " + std::to_string(epoch + 1) + "/" + std::to_string(c.epochs) +
               ": training loss " + fixed(sum / std::max(1, batches)) + ", validation loss " +
               fixed(v.loss) + ", validation depth MAE " + fixed(v.depth_mae) + " m (" +
               fixed(seconds_since(train_start), 0) + " s)");
    }
  }
  report.train_seconds = seconds_since(train_start);
  report.final_loss = evaluate(net, *train, c).loss;

  // Validation figures against trivial baselines.
  const auto v = evaluate(net, *val, c);
  report.val_loss = v.loss;
  report.val_depth_mae_m = v.depth_mae;
  report.val_depth_mean_mae_m = (val->depth - mean_depth.unsqueeze(0)).abs().mean().item<double>();
  const auto prevalence = train->labels.mean(0);
  const auto majority = (prevalence > 0.5).to(torch::kFloat32).unsqueeze(0);
  const auto predicted = (v.scores > 0.5).to(torch::kFloat32);
  report.val_accuracy = (predicted == val->labels).to(torch::kFloat32).mean().item<double>();
  report.val_majority_accuracy =
      (majority.expand_as(val->labels) == val->labels).to(torch::kFloat32).mean().item<double>();
  const auto scores = v.scores.contiguous();
  const auto labels = val->labels.contiguous();
  double ap_sum = 0, chance_sum = 0;
  int with_positives = 0;
  for (int q = 0; q < kCategories; ++q) {
    CategoryFigures f;
    f.category = std::string(target_categories()[static_cast<std::size_t>(q)]);
    f.val_positives = static_cast<int>(labels.select(1, q).sum().item<double>());
    if (f.val_positives > 0) {
      f.ap = average_precision(scores.data_ptr<float>() + q, labels.data_ptr<float>() + q,
                               val->size(), kCategories);
      f.chance_ap = static_cast<double>(f.val_positives) / val->size();
      ap_sum += f.ap;
      chance_sum += f.chance_ap;
      ++with_positives;
    }
    report.categories.push_back(f);
  }
  if (with_positives > 0) {
    report.val_map = ap_sum / with_positives;
    report.val_chance_map = chance_sum / with_positives;
  }

  std::ostringstream info;
  info << "datnav train-encoder: seed " << c.seed << ", " << c.epochs << " epochs, batch "
       << c.batch << ", lr " << c.learning_rate << ", renders " << c.render_size << " px, "
       << train_scenes.size() << " training and " << val_scenes.size() << " validation scenes\n"
       << report.summary();
  auto saved = save_cnn(net->backbone, info.str(), out);
  if (!saved) return saved.error();
  return report;
}

}  // namespace datnav::dat
