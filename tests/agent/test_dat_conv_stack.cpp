// The oneDNN convolution graph (conv_stack.h) against LibTorch's conv2d on a
// branching graph of every kind of layer the detector and the encoder have
// (5x5 / 2, 3x3 / 1, dilated 3x3, 1x1, two heads on one layer), its choice of
// Winograd, its bits under other thread counts and in parallel, its refusals,
// and DATNAV_CONV.
#include "conv_stack.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <cstring>
#include <thread>

namespace datnav::dat {
namespace {

struct Graph {
  std::vector<torch::nn::Conv2d> convs;
  std::vector<ConvLayerSpec> layers;
};

// a: 3 -> 8, 5x5 / 2, pad 2, ReLU (the image)
// b: 8 -> 16, 3x3 / 1, pad 1, ReLU (a)      Winograd where oneDNN has it
// c: 16 -> 16, 3x3 dilation 2, pad 2, ReLU (b)
// d: 16 -> 5, 1x1, no ReLU (c)              output 0
// e: 8 -> 4, 3x3 / 2, pad 1, no ReLU (a)    output 1
// (b is output 2.)
Graph make_graph() {
  torch::manual_seed(11);
  Graph g;
  struct L {
    const char* name;
    int input, in, out, k, s, p, d;
    bool relu;
  };
  const L spec[] = {{"a", -1, 3, 8, 5, 2, 2, 1, true},
                    {"b", 0, 8, 16, 3, 1, 1, 1, true},
                    {"c", 1, 16, 16, 3, 1, 2, 2, true},
                    {"d", 2, 16, 5, 1, 1, 0, 1, false},
                    {"e", 0, 8, 4, 3, 2, 1, 1, false}};
  for (const L& l : spec) {
    g.convs.push_back(torch::nn::Conv2d(
        torch::nn::Conv2dOptions(l.in, l.out, l.k).stride(l.s).padding(l.p).dilation(l.d)));
    torch::NoGradGuard no_grad;
    g.convs.back()->bias.uniform_(-0.3, 0.3);
    ConvLayerSpec c;
    c.name = l.name;
    c.input = l.input;
    c.in_channels = l.in;
    c.out_channels = l.out;
    c.kernel = l.k;
    c.stride = l.s;
    c.padding = l.p;
    c.dilation = l.d;
    c.relu = l.relu;
    c.weight = g.convs.back()->weight.data_ptr<float>();
    c.bias = g.convs.back()->bias.data_ptr<float>();
    g.layers.push_back(c);
  }
  return g;
}

// LibTorch's outputs d, e, b of the graph on image [3, S, S].
std::vector<torch::Tensor> reference(Graph& g, const torch::Tensor& image) {
  torch::NoGradGuard no_grad;
  const auto x = image.unsqueeze(0);
  const auto a = torch::relu(g.convs[0]->forward(x));
  const auto b = torch::relu(g.convs[1]->forward(a));
  const auto c = torch::relu(g.convs[2]->forward(b));
  return {g.convs[3]->forward(c)[0], g.convs[4]->forward(a)[0], b[0]};
}

torch::Tensor output_tensor(const ConvStack& stack, int k) {
  const int c = stack.output_channels(k), s = stack.output_side(k);
  return torch::from_blob(const_cast<float*>(stack.output(k)), {c, s, s}).clone();
}

// Largest |a - b| over the largest |b|.
double relative_error(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>() / std::max(1e-30, b.abs().max().item<double>());
}

bool cpu_has_avx512() {
#if defined(__x86_64__)
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq");
#else
  return false;
#endif
}

class ConvStackTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!conv_stack_available()) GTEST_SKIP() << "built without oneDNN (libdnnl-dev)";
  }
};

// Tolerances: direct convolutions sum the same products in another order
// (1e-5 of the output's range); Winograd's transforms round more (1e-4).
TEST_F(ConvStackTest, GivesLibTorchsOutputsOnABranchingGraph) {
  Graph g = make_graph();
  // 37: odd sides (padding and stride at the borders, c dilated as it is);
  // 40: c's input side (20) is even, so Winograd runs c as its 4 phases.
  for (const int side : {37, 40}) {
    for (const auto algorithm : {ConvAlgorithm::kDirect, ConvAlgorithm::kWinograd}) {
      std::string why;
      auto stack = ConvStack::create(g.layers, 3, side, {3, 4, 1}, algorithm, &why);
      ASSERT_TRUE(stack) << why;
      const int half = (side + 1) / 2;  // a's output side
      EXPECT_EQ(stack->output_channels(0), 5);
      EXPECT_EQ(stack->output_side(0), half);
      EXPECT_EQ(stack->output_channels(1), 4);
      EXPECT_EQ(stack->output_side(1), (half + 1) / 2);
      EXPECT_EQ(stack->output_channels(2), 16);
      EXPECT_EQ(stack->output_side(2), half);
      const double tolerance = algorithm == ConvAlgorithm::kDirect ? 1e-5 : 1e-4;
      for (int trial = 0; trial < 3; ++trial) {
        const auto image = torch::randn({3, side, side}).contiguous();
        stack->run(image.data_ptr<float>());
        const auto want = reference(g, image);
        for (int k = 0; k < 3; ++k) {
          const auto got = output_tensor(*stack, k);
          ASSERT_EQ(got.sizes(), want[k].sizes()) << k;
          EXPECT_LT(relative_error(got, want[k]), tolerance)
              << "side " << side << " output " << k << ": " << stack->implementations();
          EXPECT_GT(want[k].abs().max().item<double>(), 0.1) << "a real signal";
        }
        // The ReLU layer's output is exactly non-negative, with exact zeros.
        const auto relu = output_tensor(*stack, 2);
        EXPECT_GE(relu.min().item<float>(), 0.0f);
        EXPECT_GT((relu == 0).sum().item<int>(), 0);
      }
    }
  }
}

// Without the ReLU the comparison above would fail: the check can fail.
TEST_F(ConvStackTest, AMissingReluIsSeen) {
  Graph g = make_graph();
  g.layers[1].relu = false;
  auto stack = ConvStack::create(g.layers, 3, 37, {3, 4, 1}, ConvAlgorithm::kDirect, nullptr);
  ASSERT_TRUE(stack);
  const auto image = torch::randn({3, 37, 37}).contiguous();
  stack->run(image.data_ptr<float>());
  EXPECT_GT(relative_error(output_tensor(*stack, 2), reference(g, image)[2]), 0.1);
}

// Winograd for 3x3 stride-1 layers: b directly, c (dilated by 2) as its four
// phases when its input side is even; never for a (5x5 / 2) or e (3x3 / 2).
TEST_F(ConvStackTest, WinogradOnlyFor3x3StrideOneWhereTheCpuHasIt) {
  Graph g = make_graph();
  auto part = [](const std::string& all, const std::string& from, const std::string& to) {
    const auto a = all.find(from), b = to.empty() ? std::string::npos : all.find(to);
    EXPECT_NE(a, std::string::npos) << all;
    return all.substr(a, b == std::string::npos ? std::string::npos : b - a);
  };
  for (const int side : {37, 40}) {
    auto wino = ConvStack::create(g.layers, 3, side, {3}, ConvAlgorithm::kWinograd, nullptr);
    auto direct = ConvStack::create(g.layers, 3, side, {3}, ConvAlgorithm::kDirect, nullptr);
    ASSERT_TRUE(wino && direct);
    const std::string w = wino->implementations(), d = direct->implementations();
    EXPECT_EQ(d.find("wino"), std::string::npos) << d;
    EXPECT_EQ(d.find("phases"), std::string::npos) << d;
    const bool avx512 = cpu_has_avx512();
    // e.g. "a jit:avx512_core, b jit_wino_4x3:avx512_core, c 4 phases jit_wino_4x3:..."
    EXPECT_EQ(part(w, "a ", ", b ").find("wino"), std::string::npos) << w;
    EXPECT_EQ(part(w, "b ", ", c ").find("wino") != std::string::npos, avx512) << w;
    const std::string c = part(w, "c ", ", d ");
    EXPECT_EQ(c.find("4 phases jit_wino") != std::string::npos, avx512 && side == 40) << w;
    if (side == 37) {
      EXPECT_EQ(c.find("wino"), std::string::npos) << w;
    }
    EXPECT_EQ(part(w, "e ", "").find("wino"), std::string::npos) << w;
  }
}

TEST_F(ConvStackTest, BitsDoNotDependOnThreadsOrOnOtherStacks) {
  Graph g = make_graph();
  const auto image = torch::randn({3, 64, 64}).contiguous();
  auto one = ConvStack::create(g.layers, 3, 64, {3, 4}, ConvAlgorithm::kWinograd, nullptr);
  ASSERT_TRUE(one);
  const int before = torch::get_num_threads();
  torch::set_num_threads(1);
  one->run(image.data_ptr<float>());
  const auto first = output_tensor(*one, 0), first_e = output_tensor(*one, 1);
  torch::set_num_threads(2);
  one->run(image.data_ptr<float>());
  EXPECT_TRUE(torch::equal(output_tensor(*one, 0), first));
  EXPECT_TRUE(torch::equal(output_tensor(*one, 1), first_e));
  torch::set_num_threads(before);
  // Two stacks in two threads at once, 20 runs each: the same bits every time.
  auto two = ConvStack::create(g.layers, 3, 64, {3, 4}, ConvAlgorithm::kWinograd, nullptr);
  ASSERT_TRUE(two);
  int same[2] = {0, 0};
  auto work = [&](ConvStack* s, int* count) {
    for (int i = 0; i < 20; ++i) {
      s->run(image.data_ptr<float>());
      *count += std::memcmp(s->output(0), first.data_ptr<float>(), first.numel() * 4) == 0;
    }
  };
  std::thread t1(work, one.get(), &same[0]), t2(work, two.get(), &same[1]);
  t1.join();
  t2.join();
  EXPECT_EQ(same[0], 20);
  EXPECT_EQ(same[1], 20);
}

TEST_F(ConvStackTest, BadGraphsAreRefusedWithAReason) {
  Graph g = make_graph();
  auto refused = [&](std::vector<ConvLayerSpec> layers, int side, const std::string& part) {
    std::string why;
    auto stack = ConvStack::create(layers, 3, side, {0}, ConvAlgorithm::kWinograd, &why);
    EXPECT_FALSE(stack);
    EXPECT_NE(why.find(part), std::string::npos) << why;
  };
  auto later = g.layers;
  later[1].input = 1;  // reads itself
  refused(later, 37, "b reads a layer that does not come before it");
  auto channels = g.layers;
  channels[3].in_channels = 8;  // c has 16
  refused(channels, 37, "d: channels");
  auto weights = g.layers;
  weights[0].weight = nullptr;
  refused(weights, 37, "a: channels");
  auto unpadded = g.layers;
  unpadded[0].padding = 0;
  refused(unpadded, 3, "a has no output pixels");  // a 5x5 kernel on 3 pixels
  refused({}, 37, "empty");
  std::string why;
  EXPECT_FALSE(ConvStack::create(g.layers, 3, 37, {7}, ConvAlgorithm::kDirect, &why));
  EXPECT_NE(why.find("no such output"), std::string::npos) << why;
}

TEST(ConvBackend, ReadFromDatnavConv) {
  const char* saved = std::getenv("DATNAV_CONV");
  const std::string keep = saved != nullptr ? saved : "";
  unsetenv("DATNAV_CONV");
  EXPECT_EQ(conv_backend_from_env().backend, ConvBackend::kWinograd);
  setenv("DATNAV_CONV", "torch", 1);
  EXPECT_EQ(conv_backend_from_env().backend, ConvBackend::kTorch);
  setenv("DATNAV_CONV", "direct", 1);
  EXPECT_EQ(conv_backend_from_env().backend, ConvBackend::kDirect);
  setenv("DATNAV_CONV", "winograd", 1);
  EXPECT_EQ(conv_backend_from_env().backend, ConvBackend::kWinograd);
  EXPECT_TRUE(conv_backend_from_env().error.empty());
  setenv("DATNAV_CONV", "fast", 1);
  EXPECT_NE(conv_backend_from_env().error.find(
                "DATNAV_CONV=fast is not a convolution path: expected torch, direct"),
            std::string::npos);
  if (saved != nullptr) {
    setenv("DATNAV_CONV", keep.c_str(), 1);
  } else {
    unsetenv("DATNAV_CONV");
  }
}

}  // namespace
}  // namespace datnav::dat
