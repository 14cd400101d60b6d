#include "cnn_encoder.h"

#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <tuple>
#include <utility>
#include <vector>

#include "blas.h"
#include "cnn_encoder_net.h"
#include "conv_stack.h"
#include "model_impl.h"
#include "torch_text.h"

namespace datnav::dat {
namespace {

constexpr std::int64_t kCnnFormat = 1;

std::string shape_text(const torch::Tensor& t) {
  std::ostringstream out;
  out << t.sizes();
  return out.str();
}

std::string shape_record(const CnnShape& s) {
  return "channels=" + std::to_string(s.channels) + "\ngrid=" + std::to_string(s.grid) +
         "\nsize=" + std::to_string(s.size) + "\nwidth=" + std::to_string(s.width) + "\n";
}

// Parses shape_record(); every key must be present, positive and in range.
bool parse_shape(const std::string& text, CnnShape& shape) {
  std::map<std::string, int> values;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) return false;
    try {
      std::size_t used = 0;
      const int v = std::stoi(line.substr(eq + 1), &used);
      if (used != line.size() - eq - 1) return false;
      values[line.substr(0, eq)] = v;
    } catch (...) {
      return false;
    }
  }
  for (const char* key : {"channels", "grid", "size", "width"}) {
    const auto it = values.find(key);
    if (it == values.end() || it->second <= 0 || it->second > 4096) return false;
  }
  if (values.size() != 4) return false;
  shape = {values["channels"], values["grid"], values["size"], values["width"]};
  return shape.size >= 8;
}

// The backbone's convolutions as a oneDNN graph (conv_stack.h); the pooling
// stays LibTorch's. Null where oneDNN is not there or refuses (*why).
std::unique_ptr<ConvStack> encoder_stack(CnnBackboneImpl& net, ConvAlgorithm algorithm,
                                         std::string* why) {
  if (!contiguous_float_parameters(net)) {
    if (why != nullptr) *why = "the encoder's weights are not contiguous floats";
    return nullptr;
  }
  const std::vector<ConvLayerSpec> layers = {
      conv_layer("conv1", -1, net.conv1, true), conv_layer("conv2", 0, net.conv2, true),
      conv_layer("conv3", 1, net.conv3, true), conv_layer("conv4", 2, net.conv4, true),
      conv_layer("out", 3, net.out, true)};
  return ConvStack::create(layers, 3, net.shape.size, {4}, algorithm, why);
}

class CnnImageEncoder final : public ImageEncoder {
 public:
  CnnImageEncoder(CnnBackbone net, std::string spec, ConvBackend backend)
      : net_(std::move(net)), spec_(std::move(spec)) {
    net_->eval();
    if (backend != ConvBackend::kTorch) {
      std::string why;
      stack_ = encoder_stack(
          *net_,
          backend == ConvBackend::kDirect ? ConvAlgorithm::kDirect : ConvAlgorithm::kWinograd,
          &why);
      if (!stack_) warn_torch_fallback("image encoder", why);
    }
  }
  std::vector<float> encode(const std::uint8_t* rgb, int width, int height) override {
    const CnnShape& s = net_->shape;
    std::vector<float> out(static_cast<std::size_t>(s.channels) * s.grid * s.grid, 0.0f);
    if (rgb == nullptr || width <= 0 || height <= 0) return out;
    torch::NoGradGuard no_grad;
    if (stack_) {
      encode_with_stack(rgb, width, height, out.data());
      return out;
    }
    const auto blas_lock = lock_blas_if_unsafe();
    const auto features =
        net_->forward(preprocess_rgb(rgb, width, height, s.size).unsqueeze(0)).contiguous();
    std::memcpy(out.data(), features.data_ptr<float>(), out.size() * sizeof(float));
    return out;
  }
  std::vector<std::vector<float>> encode_batch(const std::vector<const std::uint8_t*>& rgb,
                                               int width, int height) override {
    const CnnShape& s = net_->shape;
    const auto size = static_cast<std::size_t>(s.channels) * s.grid * s.grid;
    std::vector<std::vector<float>> out(rgb.size(), std::vector<float>(size, 0.0f));
    if (stack_) {
      // One frame at a time: oneDNN gains nothing from batches of such small
      // images, and each frame's features are those of encode().
      torch::NoGradGuard no_grad;
      for (std::size_t i = 0; i < rgb.size(); ++i) {
        if (rgb[i] != nullptr && width > 0 && height > 0)
          encode_with_stack(rgb[i], width, height, out[i].data());
      }
      return out;
    }
    std::vector<torch::Tensor> images;
    std::vector<std::size_t> index;
    for (std::size_t i = 0; i < rgb.size(); ++i) {
      if (rgb[i] == nullptr || width <= 0 || height <= 0) continue;
      images.push_back(preprocess_rgb(rgb[i], width, height, s.size));
      index.push_back(i);
    }
    if (images.empty()) return out;
    const auto blas_lock = lock_blas_if_unsafe();
    torch::NoGradGuard no_grad;
    const auto features = net_->forward(torch::stack(images)).contiguous();
    for (std::size_t k = 0; k < index.size(); ++k) {
      std::memcpy(out[index[k]].data(), features[static_cast<std::int64_t>(k)].data_ptr<float>(),
                  size * sizeof(float));
    }
    return out;
  }
  int channels() const override { return net_->shape.channels; }
  int grid() const override { return net_->shape.grid; }
  std::string spec() const override { return spec_; }

 private:
  // The backbone's forward through the oneDNN graph, pooled as forward() pools.
  void encode_with_stack(const std::uint8_t* rgb, int width, int height, float* into) {
    const CnnShape& s = net_->shape;
    const torch::Tensor image = preprocess_rgb(rgb, width, height, s.size);
    stack_->run(image.data_ptr<float>());
    const std::int64_t side = stack_->output_side(0);
    const auto map = torch::from_blob(const_cast<float*>(stack_->output(0)),
                                      {1, stack_->output_channels(0), side, side});
    const auto pooled = torch::adaptive_avg_pool2d(map, {s.grid, s.grid}).contiguous();
    std::memcpy(into, pooled.data_ptr<float>(),
                sizeof(float) * static_cast<std::size_t>(s.channels) * s.grid * s.grid);
  }

  CnnBackbone net_;
  std::string spec_;
  std::unique_ptr<ConvStack> stack_;  // null: LibTorch's forward
};

}  // namespace

CnnBackboneImpl::CnnBackboneImpl(const CnnShape& s) : shape(s) {
  namespace nn = torch::nn;
  const int w = s.width;
  conv1 = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(3, w, 5).stride(2).padding(2)));
  conv2 = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(w, 2 * w, 3).stride(2).padding(1)));
  conv3 =
      register_module("conv3", nn::Conv2d(nn::Conv2dOptions(2 * w, 4 * w, 3).stride(2).padding(1)));
  conv4 =
      register_module("conv4", nn::Conv2d(nn::Conv2dOptions(4 * w, 4 * w, 3).stride(1).padding(1)));
  out = register_module("out", nn::Conv2d(nn::Conv2dOptions(4 * w, s.channels, 1)));
}

torch::Tensor CnnBackboneImpl::forward(const torch::Tensor& x) {
  auto h = torch::relu(conv1->forward(x));
  h = torch::relu(conv2->forward(h));
  h = torch::relu(conv3->forward(h));
  h = torch::relu(conv4->forward(h));
  h = torch::relu(out->forward(h));
  return torch::adaptive_avg_pool2d(h, {shape.grid, shape.grid});
}

ConvLayerSpec conv_layer(const char* name, int input, const torch::nn::Conv2d& conv, bool relu) {
  const auto& o = conv->options;
  ConvLayerSpec l;
  l.name = name;
  l.input = input;
  l.in_channels = static_cast<int>(o.in_channels());
  l.out_channels = static_cast<int>(o.out_channels());
  l.kernel = static_cast<int>((*o.kernel_size())[0]);
  l.stride = static_cast<int>((*o.stride())[0]);
  l.padding = static_cast<int>((*c10::get<torch::ExpandingArray<2>>(o.padding()))[0]);
  l.dilation = static_cast<int>((*o.dilation())[0]);
  l.relu = relu;
  l.weight = conv->weight.data_ptr<float>();
  l.bias = conv->bias.data_ptr<float>();
  return l;
}

bool contiguous_float_parameters(const torch::nn::Module& net) {
  for (const auto& p : net.parameters()) {
    if (!p.is_contiguous() || p.scalar_type() != torch::kFloat) return false;
  }
  return true;
}

torch::Tensor resample_rgb(const std::uint8_t* rgb, int width, int height, int size) {
  if (rgb == nullptr || width <= 0 || height <= 0) return torch::zeros({3, size, size});
  // Adaptive average pooling (output cell i covers [floor(i n / s), ceil((i + 1) n / s))),
  // done separably by hand: torch's adaptive_avg_pool2d takes ~14 ms for 300 -> 96.
  auto window = [size](int n, int i) {
    const auto lo = static_cast<int>((static_cast<long>(i) * n) / size);
    const auto hi = static_cast<int>((static_cast<long>(i + 1) * n + size - 1) / size);
    return std::pair<int, int>{lo, hi};
  };
  // Pass 1, along the rows: columns[c][y][j] = the window's sum (an exact
  // integer, as a float sum of bytes is) times 1 / (255 width of the window).
  // Pass 2, down the columns: each output the float sum of its window's rows,
  // first to last, times 1 / height of the window. Planes keep both passes'
  // inner loops over contiguous j.
  std::vector<int> x0(size), x1(size);
  std::vector<float> x_scale(size);
  for (int j = 0; j < size; ++j) {
    std::tie(x0[j], x1[j]) = window(width, j);
    x_scale[j] = 1.0f / (255.0f * static_cast<float>(x1[j] - x0[j]));
  }
  const std::size_t column_plane = static_cast<std::size_t>(height) * size;
  std::vector<float> columns(column_plane * 3);  // [c][y][j]
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* row = rgb + static_cast<std::size_t>(y) * width * 3;
    float* r = columns.data() + static_cast<std::size_t>(y) * size;
    float* g = r + column_plane;
    float* b = g + column_plane;
    for (int j = 0; j < size; ++j) {
      int sum_r = 0, sum_g = 0, sum_b = 0;
      for (int x = x0[j]; x < x1[j]; ++x) {
        sum_r += row[3 * x];
        sum_g += row[3 * x + 1];
        sum_b += row[3 * x + 2];
      }
      r[j] = static_cast<float>(sum_r) * x_scale[j];
      g[j] = static_cast<float>(sum_g) * x_scale[j];
      b[j] = static_cast<float>(sum_b) * x_scale[j];
    }
  }
  auto image = torch::empty({3, size, size});
  float* out = image.data_ptr<float>();
  const std::size_t plane = static_cast<std::size_t>(size) * size;
  for (int i = 0; i < size; ++i) {
    const auto [y0, y1] = window(height, i);
    const float scale = 1.0f / static_cast<float>(y1 - y0);
    for (int c = 0; c < 3; ++c) {
      float* __restrict o = out + c * plane + static_cast<std::size_t>(i) * size;
      const float* in = columns.data() + c * column_plane;
      const float* __restrict first = in + static_cast<std::size_t>(y0) * size;
      for (int j = 0; j < size; ++j) o[j] = first[j];
      for (int y = y0 + 1; y < y1; ++y) {
        const float* __restrict next = in + static_cast<std::size_t>(y) * size;
        for (int j = 0; j < size; ++j) o[j] += next[j];
      }
      for (int j = 0; j < size; ++j) o[j] *= scale;
    }
  }
  return image;
}

torch::Tensor normalise_input(const torch::Tensor& resampled) {
  return resampled.sub(0.5f).div(0.25f);
}

torch::Tensor preprocess_rgb(const std::uint8_t* rgb, int width, int height, int size) {
  if (rgb == nullptr || width <= 0 || height <= 0) return torch::zeros({3, size, size});
  return normalise_input(resample_rgb(rgb, width, height, size)).contiguous();
}

Expected<bool> save_cnn(const CnnBackbone& net, const std::string& info, const std::string& path) {
  torch::serialize::OutputArchive archive;
  archive.write("datnav_cnn_encoder_format", torch::tensor(kCnnFormat));
  archive.write("datnav_cnn_encoder_shape", text_tensor(shape_record(net->shape)));
  archive.write("datnav_cnn_encoder_info", text_tensor(info));
  torch::serialize::OutputArchive weights;
  for (const auto& p : net->named_parameters()) weights.write(p.key(), p.value());
  archive.write("weights", weights);
  return save_archive(archive, path, "image encoder");
}

Expected<LoadedCnn> load_cnn(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    return make_error(path, "image encoder file not found");
  }
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const std::exception&) {
    return make_error(path, "not a readable datnav CNN image encoder (corrupt or truncated)");
  }
  torch::Tensor version, shape_t, info_t;
  if (!archive.try_read("datnav_cnn_encoder_format", version) ||
      !archive.try_read("datnav_cnn_encoder_shape", shape_t)) {
    return make_error(path,
                      "not a datnav CNN image encoder (no datnav_cnn_encoder_format / "
                      "shape record; a TorchScript encoder is spec torchscript:FILE)");
  }
  if (version.numel() != 1 || version.item<std::int64_t>() != kCnnFormat) {
    return make_error(path, "CNN image encoder format " + shape_text(version) +
                                " is not the format " + std::to_string(kCnnFormat) +
                                " this datnav reads");
  }
  CnnShape shape;
  if (!parse_shape(tensor_text(shape_t), shape)) {
    return make_error(path,
                      "bad shape record in the CNN image encoder: '" + tensor_text(shape_t) + "'");
  }
  LoadedCnn loaded;
  if (archive.try_read("datnav_cnn_encoder_info", info_t)) loaded.info = tensor_text(info_t);
  loaded.net = CnnBackbone(shape);
  torch::serialize::InputArchive weights;
  if (!archive.try_read("weights", weights)) {
    return make_error(path, "CNN image encoder has no weights record");
  }
  torch::NoGradGuard no_grad;
  std::size_t expected = 0;
  for (auto& p : loaded.net->named_parameters()) {
    torch::Tensor stored;
    if (!weights.try_read(p.key(), stored)) {
      return make_error(path, "CNN image encoder parameter '" + p.key() + "' is missing");
    }
    if (stored.sizes() != p.value().sizes()) {
      return make_error(path, "CNN image encoder parameter '" + p.key() + "' has shape " +
                                  shape_text(stored) + " but its shape record needs " +
                                  shape_text(p.value()));
    }
    p.value().copy_(stored);
    ++expected;
  }
  if (weights.keys().size() != expected) {
    return make_error(path, "CNN image encoder holds " + std::to_string(weights.keys().size()) +
                                " tensors but its shape record needs " + std::to_string(expected));
  }
  loaded.net->eval();
  return loaded;
}

Expected<std::unique_ptr<ImageEncoder>> make_cnn_encoder(const std::string& file,
                                                         const std::string& spec, int channels,
                                                         int grid) {
  const ConvBackendChoice choice = conv_backend_from_env();
  if (!choice.error.empty()) return make_error("", choice.error);
  return make_cnn_encoder_on(file, spec, channels, grid, choice.backend);
}

Expected<std::unique_ptr<ImageEncoder>> make_cnn_encoder_on(const std::string& file,
                                                            const std::string& spec, int channels,
                                                            int grid, ConvBackend backend) {
  auto loaded = load_cnn(file);
  if (!loaded) return loaded.error();
  const CnnShape& s = loaded->net->shape;
  if (s.channels != channels || s.grid != grid) {
    return make_error(file, "image encoder '" + spec + "' gives " + std::to_string(s.channels) +
                                " x " + std::to_string(s.grid) + " x " + std::to_string(s.grid) +
                                " features but the model expects " + std::to_string(channels) +
                                " x " + std::to_string(grid) + " x " + std::to_string(grid));
  }
  return std::unique_ptr<ImageEncoder>(
      std::make_unique<CnnImageEncoder>(std::move(loaded->net), spec, backend));
}

}  // namespace datnav::dat
