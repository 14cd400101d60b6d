#include "detector_net.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

#include "blas.h"
#include "cnn_encoder_net.h"
#include "conv_stack.h"
#include "datnav/base/categories.h"
#include "datnav/dat/learned_detector.h"
#include "torch_text.h"

namespace datnav::dat {
namespace {

constexpr std::int64_t kDetectorFormat = 1;

std::string header_text(const DetectorFile& f) {
  const DetectorShape& s = f.net->shape;
  std::ostringstream out;
  out << "target_set=" << f.target_set << "\ncategories=" << s.categories << "\nsize=" << s.size
      << "\nwidth=" << s.width << "\nembed=" << s.embed << "\nmin_confidence=" << f.min_confidence
      << "\n";
  return out.str();
}

// Parses header_text(); every key present once and in range.
Expected<DetectorFile> parse_header(const std::string& text, const std::string& path) {
  std::map<std::string, std::string> values;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) return make_error(path, "malformed header line \"" + line + "\"");
    values[line.substr(0, eq)] = line.substr(eq + 1);
  }
  DetectorShape shape;
  DetectorFile file;
  auto number = [&](const char* key, int low, int high, int& into) -> bool {
    const auto it = values.find(key);
    if (it == values.end()) return false;
    char* end = nullptr;
    const long v = std::strtol(it->second.c_str(), &end, 10);
    if (end != it->second.c_str() + it->second.size() || v < low || v > high) return false;
    into = static_cast<int>(v);
    return true;
  };
  if (!number("categories", 1, 64, shape.categories) || !number("size", 16, 1024, shape.size) ||
      !number("width", 1, 512, shape.width) || !number("embed", 1, 4096, shape.embed) ||
      shape.size % 8 != 0)
    return make_error(path, "bad detector header (categories, size, width or embed)");
  const auto set = values.find("target_set");
  if (set == values.end() || !find_target_set(set->second))
    return make_error(path, "bad detector header: unknown or missing target_set");
  if (find_target_set(set->second)->size() != shape.categories)
    return make_error(path, "bad detector header: categories do not match the target set");
  const auto conf = values.find("min_confidence");
  char* end = nullptr;
  if (conf == values.end()) return make_error(path, "bad detector header: no min_confidence");
  file.min_confidence = std::strtof(conf->second.c_str(), &end);
  if (end != conf->second.c_str() + conf->second.size() || !(file.min_confidence >= 0) ||
      file.min_confidence >= 1)
    return make_error(path, "bad detector header: min_confidence must be in [0, 1)");
  file.target_set = set->second;
  file.net = DetectorNet(shape);
  return file;
}

std::string resolve(const std::string& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) return (std::filesystem::path(file) / "detector.pt");
  return file;
}

}  // namespace

std::unique_ptr<ConvStack> detector_stack(DetectorNetImpl& net, ConvAlgorithm algorithm,
                                          std::string* why) {
  if (!contiguous_float_parameters(net)) {
    if (why != nullptr) *why = "the detector's weights are not contiguous floats";
    return nullptr;
  }
  const std::vector<ConvLayerSpec> layers = {
      conv_layer("conv1", -1, net.conv1, true),     conv_layer("conv2", 0, net.conv2, true),
      conv_layer("conv3", 1, net.conv3, true),      conv_layer("conv4", 2, net.conv4, true),
      conv_layer("conv5", 3, net.conv5, true),      conv_layer("embedding", 4, net.embedding, true),
      conv_layer("heatmap", 5, net.heatmap, false), conv_layer("boxes", 4, net.boxes, false)};
  return ConvStack::create(layers, 3, net.shape.size, {6, 7, 5}, algorithm, why);
}

namespace {

class LearnedPixelDetector final : public PixelDetector {
 public:
  LearnedPixelDetector(DetectorFile file, std::string spec, ConvBackend backend)
      : file_(std::move(file)), spec_(std::move(spec)) {
    file_.net->eval();
    if (backend != ConvBackend::kTorch) {
      std::string why;
      stack_ = detector_stack(
          *file_.net,
          backend == ConvBackend::kDirect ? ConvAlgorithm::kDirect : ConvAlgorithm::kWinograd,
          &why);
      if (!stack_) warn_torch_fallback("learned detector", why);
    }
  }
  void detect(const std::uint8_t* rgb, int width, int height, Detections& rows,
              std::vector<float>& appearance) override {
    const DetectorShape& s = file_.net->shape;
    if (rgb == nullptr || width <= 0 || height <= 0) {
      rows.assign(static_cast<std::size_t>(s.categories), Detection{});
      appearance.assign(static_cast<std::size_t>(s.categories) * s.embed, 0.0f);
      return;
    }
    torch::NoGradGuard no_grad;
    const torch::Tensor image = preprocess_rgb(rgb, width, height, s.size);
    if (stack_) {
      stack_->run(image.data_ptr<float>());
      const std::int64_t g = stack_->output_side(0);
      DetectorNetImpl::Output out;
      auto view = [&](int k) {
        return torch::from_blob(const_cast<float*>(stack_->output(k)),
                                {1, stack_->output_channels(k), g, g});
      };
      out.heat = view(0);
      out.box = view(1);
      out.embed = view(2);
      decode_rows(out, 0, width, height, file_.min_confidence, rows, appearance);
      return;
    }
    const auto blas_lock = lock_blas_if_unsafe();
    const auto out = file_.net->forward(image.unsqueeze(0));
    decode_rows(out, 0, width, height, file_.min_confidence, rows, appearance);
  }
  int appearance_dim() const override { return file_.net->shape.embed; }
  std::string spec() const override { return spec_; }

 private:
  DetectorFile file_;
  std::string spec_;
  std::unique_ptr<ConvStack> stack_;  // null: LibTorch's forward
};

}  // namespace

DetectorNetImpl::DetectorNetImpl(const DetectorShape& s) : shape(s) {
  namespace nn = torch::nn;
  const int w = s.width;
  conv1 = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(3, w, 3).stride(2).padding(1)));
  conv2 = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(w, 2 * w, 3).stride(2).padding(1)));
  conv3 =
      register_module("conv3", nn::Conv2d(nn::Conv2dOptions(2 * w, 4 * w, 3).stride(2).padding(1)));
  conv4 = register_module("conv4", nn::Conv2d(nn::Conv2dOptions(4 * w, 4 * w, 3).padding(1)));
  conv5 = register_module("conv5",
                          nn::Conv2d(nn::Conv2dOptions(4 * w, 4 * w, 3).padding(2).dilation(2)));
  embedding = register_module("embedding", nn::Conv2d(nn::Conv2dOptions(4 * w, s.embed, 1)));
  heatmap = register_module("heatmap", nn::Conv2d(nn::Conv2dOptions(s.embed, s.categories, 1)));
  boxes = register_module("boxes", nn::Conv2d(nn::Conv2dOptions(4 * w, 4, 3).padding(1)));
  torch::NoGradGuard no_grad;
  heatmap->bias.fill_(-2.19f);  // CenterNet's prior: sigmoid = 0.1
  boxes->bias.fill_(-3.0f);     // distances of exp(-3) = 5 % of the image side
}

DetectorNetImpl::Output DetectorNetImpl::forward(const torch::Tensor& x) {
  auto h = torch::relu(conv1->forward(x));
  h = torch::relu(conv2->forward(h));
  h = torch::relu(conv3->forward(h));
  h = torch::relu(conv4->forward(h));
  h = torch::relu(conv5->forward(h));
  Output out;
  out.embed = torch::relu(embedding->forward(h));
  out.heat = heatmap->forward(out.embed);
  out.box = boxes->forward(h);
  return out;
}

void decode_rows(const DetectorNetImpl::Output& out, int b, int width, int height,
                 float min_confidence, Detections& rows, std::vector<float>& appearance) {
  const auto heat = torch::sigmoid(out.heat[b]).flatten(1).contiguous();                // [C, G*G]
  const auto box = torch::exp(out.box[b].clamp(-12.0f, 2.0f)).flatten(1).contiguous();  // [4, G*G]
  const auto embed = out.embed[b].flatten(1).contiguous();                              // [E, G*G]
  const int categories = static_cast<int>(heat.size(0));
  const int cells = static_cast<int>(heat.size(1));
  const int grid = static_cast<int>(std::lround(std::sqrt(static_cast<double>(cells))));
  const int dims = static_cast<int>(embed.size(0));
  rows.assign(static_cast<std::size_t>(categories), Detection{});
  appearance.assign(static_cast<std::size_t>(categories) * dims, 0.0f);
  const float* h = heat.data_ptr<float>();
  const float* bx = box.data_ptr<float>();
  const float* e = embed.data_ptr<float>();
  for (int c = 0; c < categories; ++c) {
    const float* row = h + static_cast<std::size_t>(c) * cells;
    int best = 0;
    for (int k = 1; k < cells; ++k) {
      if (row[k] > row[best]) best = k;
    }
    if (row[best] < min_confidence) continue;
    Detection& d = rows[static_cast<std::size_t>(c)];
    d.present = true;
    d.confidence = row[best];
    d.object = -1;
    const float cx = (static_cast<float>(best % grid) + 0.5f) / static_cast<float>(grid);
    const float cy = (static_cast<float>(best / grid) + 0.5f) / static_cast<float>(grid);
    const float fw = static_cast<float>(width), fh = static_cast<float>(height);
    d.box = {std::clamp(cx - bx[best], 0.0f, 1.0f) * fw,
             std::clamp(cy - bx[cells + best], 0.0f, 1.0f) * fh,
             std::clamp(cx + bx[2 * cells + best], 0.0f, 1.0f) * fw,
             std::clamp(cy + bx[3 * cells + best], 0.0f, 1.0f) * fh};
    for (int k = 0; k < dims; ++k)
      appearance[static_cast<std::size_t>(c) * dims + k] =
          e[static_cast<std::size_t>(k) * cells + best];
  }
}

Expected<bool> save_detector(const DetectorFile& f, const std::string& path) {
  try {
    torch::serialize::OutputArchive archive;
    archive.write("datnav_detector_format", torch::tensor({kDetectorFormat}, torch::kLong));
    archive.write("datnav_detector_header", text_tensor(header_text(f)));
    archive.write("datnav_detector_info", text_tensor(f.info));
    for (const auto& p : f.net->named_parameters()) archive.write("weights/" + p.key(), p.value());
    const std::string tmp = path + ".tmp";
    archive.save_to(tmp);
    std::filesystem::rename(tmp, path);
  } catch (const std::exception& e) {
    return make_error(path, std::string("cannot be written: ") + e.what());
  }
  return true;
}

Expected<DetectorFile> load_detector(const std::string& path_in) {
  const std::string path = resolve(path_in);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return make_error(path, "no such detector file (datnav train-detector writes OUT/detector.pt)");
  torch::serialize::InputArchive archive;
  torch::Tensor format, header, info;
  try {
    archive.load_from(path);
    archive.read("datnav_detector_format", format);
    archive.read("datnav_detector_header", header);
    archive.read("datnav_detector_info", info);
  } catch (const std::exception&) {
    return make_error(path, "not a datnav detector file (corrupt, or another kind of checkpoint)");
  }
  if (format.numel() != 1 || format.item<std::int64_t>() != kDetectorFormat)
    return make_error(path, "unknown detector file format");
  auto file = parse_header(tensor_text(header), path);
  if (!file) return file.error();
  file->info = tensor_text(info);
  torch::NoGradGuard no_grad;
  for (auto& p : file->net->named_parameters()) {
    torch::Tensor value;
    try {
      archive.read("weights/" + p.key(), value);
    } catch (const std::exception&) {
      return make_error(path, "missing parameter " + p.key());
    }
    if (value.sizes() != p.value().sizes())
      return make_error(path, "parameter " + p.key() + " has the wrong shape");
    p.value().copy_(value);
  }
  return file;
}

Expected<LearnedDetectorInfo> read_learned_detector_info(const std::string& file) {
  auto loaded = load_detector(file);
  if (!loaded) return loaded.error();
  const DetectorShape& s = loaded->net->shape;
  return LearnedDetectorInfo{loaded->target_set,     s.size,      s.width, s.embed,
                             loaded->min_confidence, loaded->info};
}

Expected<std::unique_ptr<PixelDetector>> make_learned_detector(const std::string& file,
                                                               const TargetSet& targets) {
  const ConvBackendChoice choice = conv_backend_from_env();
  if (!choice.error.empty()) return make_error("", choice.error);
  return make_learned_detector_on(file, targets, choice.backend);
}

Expected<std::unique_ptr<PixelDetector>> make_learned_detector_on(const std::string& file,
                                                                  const TargetSet& targets,
                                                                  ConvBackend backend) {
  auto loaded = load_detector(file);
  if (!loaded) return loaded.error();
  if (loaded->target_set != std::string(targets.name))
    return make_error(resolve(file), "detects the " + loaded->target_set +
                                         " target set; the scene uses " +
                                         std::string(targets.name));
  return std::unique_ptr<PixelDetector>(std::make_unique<LearnedPixelDetector>(
      std::move(loaded).value(), "learned:" + file, backend));
}

}  // namespace datnav::dat
