#include "conv_stack.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <set>

#ifdef DATNAV_HAVE_DNNL
#include <oneapi/dnnl/dnnl.hpp>

#include <algorithm>
#include <memory>
#include <unordered_map>
#endif

namespace datnav::dat {

ConvBackendChoice conv_backend_from_env() {
  ConvBackendChoice choice;
  const char* value = std::getenv("DATNAV_CONV");
  if (value == nullptr || *value == '\0' || std::strcmp(value, "winograd") == 0) return choice;
  if (std::strcmp(value, "direct") == 0) {
    choice.backend = ConvBackend::kDirect;
  } else if (std::strcmp(value, "torch") == 0) {
    choice.backend = ConvBackend::kTorch;
  } else {
    choice.error = std::string("DATNAV_CONV=") + value +
                   " is not a convolution path: expected torch, direct or winograd (the default)";
  }
  return choice;
}

void warn_torch_fallback(const std::string& what, const std::string& why) {
  static std::mutex mutex;
  static std::set<std::string> said;
  const std::lock_guard<std::mutex> lock(mutex);
  if (!said.insert(what).second) return;
  std::fprintf(stderr,
               "datnav: the %s runs on LibTorch's convolutions (slower, same outputs to "
               "float rounding): %s\n",
               what.c_str(), why.c_str());
}

#ifdef DATNAV_HAVE_DNNL

bool conv_stack_available() { return true; }

struct ConvStack::Impl {
  dnnl::engine engine{dnnl::engine::kind::cpu, 0};
  dnnl::stream stream{engine};
  dnnl::memory image;                 // plain [1, C, S, S] over the caller's buffer
  std::vector<dnnl::memory> results;  // each layer's output, in its own layout
  std::vector<int> sides;             // each layer's output side
  std::vector<dnnl::memory> outputs;  // plain [1, C, s, s] of the requested layers
  std::vector<int> output_layers;
  std::vector<int> channels;           // each layer's output channels
  std::vector<dnnl::primitive> steps;  // reorders and convolutions, in order
  std::vector<std::unordered_map<int, dnnl::memory>> arguments;
  std::string implementations;

  std::vector<std::pair<std::size_t, dnnl::memory::desc>> scratch;  // step, its scratchpad
  std::vector<char> scratch_buffer;  // one for every step: they run one after the other

  void add(dnnl::primitive p, std::unordered_map<int, dnnl::memory> args) {
    steps.push_back(std::move(p));
    arguments.push_back(std::move(args));
  }
  void add_convolution(const dnnl::convolution_forward::primitive_desc& pd, const dnnl::memory& src,
                       const dnnl::memory& weights, const dnnl::memory& bias,
                       const dnnl::memory& dst) {
    const dnnl::memory::desc need = pd.scratchpad_desc();
    if (need.get_size() > 0) scratch.emplace_back(steps.size(), need);
    add(dnnl::convolution_forward(pd), {{DNNL_ARG_SRC, src},
                                        {DNNL_ARG_WEIGHTS, weights},
                                        {DNNL_ARG_BIAS, bias},
                                        {DNNL_ARG_DST, dst}});
  }
  // A layer's output (in whatever layout it has), its size, and how oneDNN ran it.
  void record_layer(const dnnl::memory& result, int side, int out_channels,
                    const std::string& how) {
    results.push_back(result);
    sides.push_back(side);
    channels.push_back(out_channels);
    if (!implementations.empty()) implementations += ", ";
    implementations += how;
  }
  // After the last step: the scratch buffer, shared by the steps that need one.
  void bind_scratch() {
    std::size_t largest = 0;
    for (const auto& s : scratch) largest = std::max(largest, s.second.get_size());
    scratch_buffer.assign(largest + 64, 0);
    void* aligned = scratch_buffer.data();
    std::size_t space = scratch_buffer.size();
    std::align(64, largest, aligned, space);
    for (const auto& [step, desc] : scratch)
      arguments[step][DNNL_ARG_SCRATCHPAD] = dnnl::memory(desc, engine, aligned);
  }
  // `from` in layout `want`: itself, or a copy made by a reorder step.
  dnnl::memory in_layout(const dnnl::memory& from, const dnnl::memory::desc& want) {
    if (from.get_desc() == want) return from;
    dnnl::memory to(want, engine);
    add(dnnl::reorder(from, to), {{DNNL_ARG_FROM, from}, {DNNL_ARG_TO, to}});
    return to;
  }
};

ConvStack::ConvStack(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ConvStack::~ConvStack() = default;

std::unique_ptr<ConvStack> ConvStack::create(const std::vector<ConvLayerSpec>& layers, int channels,
                                             int size, const std::vector<int>& outputs,
                                             ConvAlgorithm algorithm, std::string* why) {
  using dnnl::memory;
  using tag = memory::format_tag;
  using dt = memory::data_type;
  auto fail = [why](const std::string& message) {
    if (why != nullptr) *why = message;
    return std::unique_ptr<ConvStack>();
  };
  if (channels <= 0 || size <= 0 || layers.empty()) return fail("empty convolution graph");
  std::string current = "the image";
  try {
    auto impl = std::make_unique<Impl>();
    impl->image = memory({{1, channels, size, size}, dt::f32, tag::nchw}, impl->engine, nullptr);
    for (std::size_t li = 0; li < layers.size(); ++li) {
      const ConvLayerSpec& l = layers[li];
      current = l.name.empty() ? "layer " + std::to_string(li) : l.name;
      if (l.input < -1 || l.input >= static_cast<int>(li))
        return fail(current + " reads a layer that does not come before it");
      const int in_side = l.input < 0 ? size : impl->sides[l.input];
      const int in_channels = l.input < 0 ? channels : impl->channels[l.input];
      if (l.in_channels != in_channels || l.out_channels <= 0 || l.kernel <= 0 || l.stride <= 0 ||
          l.dilation <= 0 || l.padding < 0 || l.weight == nullptr || l.bias == nullptr)
        return fail(current + ": channels, kernel, stride, dilation, padding or weights invalid");
      const int side = (in_side + 2 * l.padding - l.dilation * (l.kernel - 1) - 1) / l.stride + 1;
      if (side <= 0) return fail(current + " has no output pixels");
      const memory::dims src_dims{1, l.in_channels, in_side, in_side};
      const memory::dims weight_dims{l.out_channels, l.in_channels, l.kernel, l.kernel};
      const memory::dims dst_dims{1, l.out_channels, side, side};
      dnnl::post_ops post;
      if (l.relu) post.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.0f, 0.0f);
      dnnl::primitive_attr attr;
      attr.set_post_ops(post);
      // The stack's own scratch memory: oneDNN's default is one buffer shared
      // by every primitive of the process, which two stacks running in two
      // threads would write at once.
      attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
      auto describe = [&](dnnl::algorithm a) {
        return dnnl::convolution_forward::desc(
            dnnl::prop_kind::forward_inference, a, memory::desc(src_dims, dt::f32, tag::any),
            memory::desc(weight_dims, dt::f32, tag::any),
            memory::desc({l.out_channels}, dt::f32, tag::x),
            memory::desc(dst_dims, dt::f32, tag::any), {l.stride, l.stride},
            {l.dilation - 1, l.dilation - 1}, {l.padding, l.padding}, {l.padding, l.padding});
      };
      const memory source = l.input < 0 ? impl->image : impl->results[l.input];
      memory given_weights({weight_dims, dt::f32, tag::oihw}, impl->engine,
                           const_cast<float*>(l.weight));
      memory bias({{l.out_channels}, dt::f32, tag::x}, impl->engine);
      std::memcpy(bias.get_data_handle(), l.bias, sizeof(float) * l.out_channels);
      // Weights: reordered once into `pd`'s layout, in memory the stack owns.
      auto weights_for = [&](const dnnl::convolution_forward::primitive_desc& pd) {
        memory weights(pd.weights_desc(), impl->engine);
        dnnl::reorder(given_weights, weights).execute(impl->stream, given_weights, weights);
        impl->stream.wait();
        return weights;
      };
      // A 3x3 "same" convolution dilated by d on a side divisible by d is d x d
      // undilated ones, one on each phase (the pixels (d i + a, d j + b)), which
      // Winograd can run: the phases become a batch of d^2 images.
      const int d = l.dilation;
      if (algorithm == ConvAlgorithm::kWinograd && l.kernel == 3 && l.stride == 1 && d > 1 &&
          l.padding == d && in_side % d == 0) {
        const int h = in_side / d;
        dnnl::convolution_forward::primitive_desc pd;
        bool made = false;
        try {
          pd = dnnl::convolution_forward::primitive_desc(
              dnnl::convolution_forward::desc(
                  dnnl::prop_kind::forward_inference, dnnl::algorithm::convolution_winograd,
                  memory::desc({d * d, l.in_channels, h, h}, dt::f32, tag::any),
                  memory::desc(weight_dims, dt::f32, tag::any),
                  memory::desc({l.out_channels}, dt::f32, tag::x),
                  memory::desc({d * d, l.out_channels, h, h}, dt::f32, tag::any), {1, 1}, {0, 0},
                  {1, 1}, {1, 1}),
              attr, impl->engine);
          made = true;
        } catch (const dnnl::error&) {
          // No Winograd on this CPU: the dilated direct convolution below.
        }
        if (made) {
          // [1, C, H, H] plain seen as [a][b][C][i][j] (strides of the pixel d i + a, d j + b).
          auto phases_view = [&](int c, const memory& plain) {
            const memory::dims strides{in_side, 1, static_cast<memory::dim>(in_side) * in_side,
                                       static_cast<memory::dim>(d) * in_side, d};
            return memory(memory::desc({d, d, c, h, h}, dt::f32, strides), impl->engine,
                          plain.get_data_handle());
          };
          const memory plain_in =
              impl->in_layout(source, memory::desc(src_dims, dt::f32, tag::nchw));
          memory batch_in({{d * d, l.in_channels, h, h}, dt::f32, tag::nchw}, impl->engine);
          const memory batch_in_view(memory::desc({d, d, l.in_channels, h, h}, dt::f32, tag::abcde),
                                     impl->engine, batch_in.get_data_handle());
          const memory in_view = phases_view(l.in_channels, plain_in);
          impl->add(dnnl::reorder(in_view, batch_in_view),
                    {{DNNL_ARG_FROM, in_view}, {DNNL_ARG_TO, batch_in_view}});
          const memory src = impl->in_layout(batch_in, pd.src_desc());
          memory dst(pd.dst_desc(), impl->engine);
          impl->add_convolution(pd, src, weights_for(pd), bias, dst);
          const memory batch_out =
              impl->in_layout(dst, memory::desc({d * d, l.out_channels, h, h}, dt::f32, tag::nchw));
          const memory batch_out_view(
              memory::desc({d, d, l.out_channels, h, h}, dt::f32, tag::abcde), impl->engine,
              batch_out.get_data_handle());
          memory plain_out(memory::desc(dst_dims, dt::f32, tag::nchw), impl->engine);
          const memory out_view = phases_view(l.out_channels, plain_out);
          impl->add(dnnl::reorder(batch_out_view, out_view),
                    {{DNNL_ARG_FROM, batch_out_view}, {DNNL_ARG_TO, out_view}});
          impl->record_layer(
              plain_out, side, l.out_channels,
              current + " " + std::to_string(d * d) + " phases " + pd.impl_info_str());
          continue;
        }
      }
      dnnl::convolution_forward::primitive_desc pd;
      bool made = false;
      if (algorithm == ConvAlgorithm::kWinograd && l.kernel == 3 && l.stride == 1 &&
          l.dilation == 1) {
        try {
          pd = dnnl::convolution_forward::primitive_desc(
              describe(dnnl::algorithm::convolution_winograd), attr, impl->engine);
          made = true;
        } catch (const dnnl::error&) {
          // No Winograd on this CPU (oneDNN has it for AVX-512 only): direct.
        }
      }
      if (!made)
        pd = dnnl::convolution_forward::primitive_desc(
            describe(dnnl::algorithm::convolution_direct), attr, impl->engine);
      const memory src = impl->in_layout(source, pd.src_desc());
      memory dst(pd.dst_desc(), impl->engine);
      impl->add_convolution(pd, src, weights_for(pd), bias, dst);
      impl->record_layer(dst, side, l.out_channels, current + " " + pd.impl_info_str());
    }
    current = "the outputs";
    for (int k : outputs) {
      if (k < 0 || k >= static_cast<int>(layers.size())) return fail("no such output layer");
      memory plain({{1, impl->channels[k], impl->sides[k], impl->sides[k]}, dt::f32, tag::nchw},
                   impl->engine);
      impl->add(dnnl::reorder(impl->results[k], plain),
                {{DNNL_ARG_FROM, impl->results[k]}, {DNNL_ARG_TO, plain}});
      impl->outputs.push_back(plain);
      impl->output_layers.push_back(k);
    }
    impl->bind_scratch();
    return std::unique_ptr<ConvStack>(new ConvStack(std::move(impl)));
  } catch (const dnnl::error& e) {
    return fail("oneDNN refused " + current + ": " + e.what());
  }
}

void ConvStack::run(const float* image) {
  impl_->image.set_data_handle(const_cast<float*>(image));
  for (std::size_t i = 0; i < impl_->steps.size(); ++i)
    impl_->steps[i].execute(impl_->stream, impl_->arguments[i]);
  impl_->stream.wait();
}

const float* ConvStack::output(int k) const {
  return static_cast<const float*>(
      impl_->outputs.at(static_cast<std::size_t>(k)).get_data_handle());
}
int ConvStack::output_channels(int k) const {
  return impl_->channels.at(static_cast<std::size_t>(impl_->output_layers.at(k)));
}
int ConvStack::output_side(int k) const {
  return impl_->sides.at(static_cast<std::size_t>(impl_->output_layers.at(k)));
}
std::string ConvStack::implementations() const { return impl_->implementations; }

#else  // built without oneDNN

bool conv_stack_available() { return false; }

struct ConvStack::Impl {};
ConvStack::ConvStack(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ConvStack::~ConvStack() = default;
std::unique_ptr<ConvStack> ConvStack::create(const std::vector<ConvLayerSpec>&, int, int,
                                             const std::vector<int>&, ConvAlgorithm,
                                             std::string* why) {
  if (why != nullptr) *why = "datnav was built without oneDNN (libdnnl-dev)";
  return nullptr;
}
void ConvStack::run(const float*) {}
const float* ConvStack::output(int) const { return nullptr; }
int ConvStack::output_channels(int) const { return 0; }
int ConvStack::output_side(int) const { return 0; }
std::string ConvStack::implementations() const { return ""; }

#endif

}  // namespace datnav::dat
