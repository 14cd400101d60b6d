// The LibTorch modules against values worked out by hand (this test, like the
// library, includes torch; the others use the torch-free façade).
#include "modules.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "datnav/dat/model.h"
#include "model_impl.h"
#include "test_files.h"

namespace datnav::dat {
namespace {

// Rows of the default (ai2thor) target set, which these models use.
constexpr int kCategories22 = 22;

DatConfig small_config() {
  auto c = preset_config("cpu");
  EXPECT_TRUE(c.ok());
  return *c;
}

// A one-channel, one-implicit-node, dilation-1 TAMSA with taps (1, 10, 100).
Tamsa hand_tamsa(bool circle) {
  DatConfig c = small_config();
  c.nav_hidden = 1;
  c.implicit_nodes = 1;
  c.multi_scale = false;
  c.target_aware = false;
  c.circle_padding = circle;
  Tamsa tamsa(c);
  torch::NoGradGuard no_grad;
  tamsa->conv_weights[0].copy_(torch::tensor({1.0f, 10.0f, 100.0f}).view({1, 1, 3}));
  tamsa->conv_biases[0].zero_();
  tamsa->scale_weights.fill_(1.0);
  return tamsa;
}

TEST(DatModules, GatherIndexPointsAtTheZeroRowOutsideTheValidNodes) {
  const auto index = conv_gather_index({3, 0}, 5, 1, true);
  ASSERT_EQ(index.sizes(), (std::vector<std::int64_t>{2, 5, 3}));
  EXPECT_EQ(index[0][0][0].item<std::int64_t>(), 2);   // wraps to node 2
  EXPECT_EQ(index[0][3][1].item<std::int64_t>(), 5);   // invalid centre -> zero row
  EXPECT_EQ(index[1][0][1].item<std::int64_t>(), 11);  // agent 1's zero row: 1 * 6 + 5
}

TEST(DatModules, CirclePaddingKernelByHand) {
  // Y = (1, 2, 3, 0, 0), three valid nodes.
  const auto y = torch::tensor({1.0f, 2.0f, 3.0f, 0.0f, 0.0f}).view({1, 5, 1});
  auto circle = hand_tamsa(true);
  auto h = circle->kernel(y, {3}).flatten();
  // H(0) = Y(2) + 10 Y(0) + 100 Y(1) = 213; H(1) = 1 + 20 + 300; H(2) = 2 + 30 + 100.
  EXPECT_TRUE(torch::equal(h, torch::tensor({213.0f, 321.0f, 132.0f, 0.0f, 0.0f}))) << h;
  auto zero = hand_tamsa(false);
  h = zero->kernel(y, {3}).flatten();
  EXPECT_TRUE(torch::equal(h, torch::tensor({210.0f, 321.0f, 32.0f, 0.0f, 0.0f}))) << h;
  // Y~ = H^T Y = 213 + 642 + 396.
  const auto one_hot = torch::zeros({1, kCategories22});
  const auto aggregated = circle->kernel(y, {3}).transpose(1, 2).matmul(y);
  EXPECT_FLOAT_EQ(aggregated.item<float>(), 1251.0f);
  // NT = ReLU(w * 1251 + b) + 1251 (mean over one implicit node).
  const double w = circle->out->weight.item<double>(), b = circle->out->bias.item<double>();
  EXPECT_NEAR(circle->forward(y, {3}, one_hot).item<double>(), std::max(0.0, w * 1251 + b) + 1251,
              1e-3);
}

TEST(DatModules, CirclePaddedTamsaIgnoresTheNumberOfEmptySlots) {
  DatConfig c = small_config();
  torch::manual_seed(3);
  Tamsa tamsa(c);
  const auto y = torch::randn({1, 27, c.nav_hidden});
  const auto one_hot = torch::one_hot(torch::tensor({4}), kCategories22).to(torch::kFloat);
  auto long_out = tamsa->forward(y, {3}, one_hot);
  auto short_out = tamsa->forward(y.narrow(1, 0, 5).contiguous(), {3}, one_hot);
  EXPECT_TRUE(torch::allclose(long_out, short_out, 1e-5, 1e-6));
  ASSERT_EQ(long_out.sizes(), (std::vector<std::int64_t>{1, c.nav_hidden}));
  // The whole multi-scale kernel is L x P with zero rows past the valid nodes.
  const auto h = tamsa->kernel(y, {3});
  ASSERT_EQ(h.sizes(), (std::vector<std::int64_t>{1, 27, 3}));
  EXPECT_EQ(h.narrow(1, 3, 24).abs().sum().item<float>(), 0.0f);
  EXPECT_GT(h.narrow(1, 0, 3).abs().sum().item<float>(), 0.0f);
}

TEST(DatModules, NavigationIsExactlyZeroWhileTheTomgIsEmpty) {
  for (auto aggregator :
       {Aggregator::AveragePool, Aggregator::Transformer, Aggregator::Tcn, Aggregator::Dynamic}) {
    DatConfig c = small_config();
    c.aggregator = aggregator;
    Navigation nav(c);
    nav->train();  // dropout on: still exactly zero
    StepBatch batch;
    batch.tomg = torch::randn({2, c.tomg_length, kEgoValues});  // junk in the empty slots
    batch.tomg_valid = {0, 4};
    const auto one_hot = torch::one_hot(torch::tensor({1, 2}), kCategories22).to(torch::kFloat);
    const auto nt = nav->forward(batch, one_hot);
    ASSERT_EQ(nt.sizes(), (std::vector<std::int64_t>{2, c.nav_hidden}));
    EXPECT_EQ(nt[0].abs().sum().item<float>(), 0.0f) << static_cast<int>(aggregator);
    EXPECT_GT(nt[1].abs().sum().item<float>(), 0.0f) << static_cast<int>(aggregator);
    EXPECT_FALSE(nt.isnan().any().item<bool>());
  }
}

TEST(DatModules, SearchAssociationIsADistributionOverTheRows) {
  DatConfig c = small_config();
  Search search(c);
  search->eval();
  StepBatch batch;
  batch.image = torch::randn({2, c.image_channels, c.image_grid, c.image_grid});
  batch.objects = torch::rand({2, kCategories22, c.object_dim()});
  batch.previous_action = torch::zeros({2, kNumActions});
  const auto one_hot = torch::one_hot(torch::tensor({0, 7}), kCategories22).to(torch::kFloat);
  const auto g = search->association(batch, one_hot);
  ASSERT_EQ(g.sizes(), (std::vector<std::int64_t>{2, kCategories22}));
  EXPECT_TRUE(torch::allclose(g.sum(1), torch::ones({2}), 1e-5, 1e-5));
  // At initialisation the intrinsic attention is uniform (1/22 for every row).
  const auto intrinsic = one_hot.matmul(torch::softmax(search->intrinsic, 0).t());
  EXPECT_TRUE(torch::allclose(intrinsic, torch::full({2, kCategories22}, 1.0 / 22), 1e-6));
  const auto st = search->forward(batch, one_hot);
  EXPECT_EQ(st.size(1), search->output_dim());
}

// The paper's image attention (eqs. 2-4) has no positions: shuffling the
// image's cells leaves search thinking's output as it is. The spatial branch
// keeps the layout: the same shuffle changes it. With the image keys zeroed the
// attention is uniform, and the spatial branch gives the 1 x 1 convolution's
// map itself.
TEST(DatModules, OnlyTheSpatialImageBranchSeesWhereInTheImageThingsAre) {
  StepBatch batch;
  DatConfig c = small_config();
  batch.image = torch::randn({2, c.image_channels, c.image_grid, c.image_grid});
  batch.objects = torch::rand({2, kCategories22, c.object_dim()});
  batch.previous_action = torch::zeros({2, kNumActions});
  const auto one_hot = torch::one_hot(torch::tensor({3, 12}), kCategories22).to(torch::kFloat);
  const auto cells = c.image_grid * c.image_grid;
  const auto order = torch::randperm(cells, torch::TensorOptions().dtype(torch::kLong));
  StepBatch shuffled = batch;
  shuffled.image = batch.image.flatten(2).index_select(2, order).view_as(batch.image);
  ASSERT_FALSE(torch::equal(shuffled.image, batch.image));
  torch::NoGradGuard no_grad;
  for (const ImageBranch branch : {ImageBranch::Attention, ImageBranch::Spatial}) {
    c.image_branch = branch;
    torch::manual_seed(5);
    Search search(c);
    search->eval();
    const auto a = search->forward(batch, one_hot), b = search->forward(shuffled, one_hot);
    ASSERT_EQ(a.size(1), search->output_dim());
    if (branch == ImageBranch::Attention) {
      EXPECT_TRUE(torch::allclose(a, b, 1e-4, 1e-5)) << (a - b).abs().max().item<float>();
    } else {
      EXPECT_GT((a - b).abs().max().item<float>(), 1e-3f);
      EXPECT_EQ(a.size(1), kCategories22 * c.object_embed + c.baseline_image_channels * cells +
                               c.action_embed);
      search->image_k->weight.zero_();
      const auto uniform = search->forward(batch, one_hot);
      const auto map = torch::relu(search->spatial_image(batch.image)).flatten(1);
      const auto image_part = uniform.narrow(1, kCategories22 * c.object_embed, map.size(1));
      EXPECT_TRUE(torch::allclose(image_part, map, 1e-5, 1e-6));
    }
  }
}

// A checkpoint whose weights do not fit its config can only be written by hand
// (with torch), so DatModel::load's refusal is tested here rather than in test_dat_model.
TEST(DatModules, CheckpointWhoseWeightsDoNotFitItsConfigIsRefused) {
  const auto path = (testing::temp_folder() / "mismatch.pt").string();
  auto write = [&](const DatConfig& stated, const DatConfig& actual) {
    DatNet net(actual);
    torch::serialize::OutputArchive archive, weights;
    archive.write("datnav_dat_format", torch::tensor(std::int64_t{1}));
    const auto text = config_to_text(stated);
    auto bytes = torch::empty({static_cast<std::int64_t>(text.size())}, torch::kUInt8);
    std::memcpy(bytes.data_ptr<std::uint8_t>(), text.data(), text.size());
    archive.write("datnav_dat_config", bytes);
    for (const auto& p : net->named_parameters()) weights.write(p.key(), p.value());
    archive.write("weights", weights);
    archive.save_to(path);
  };
  const DatConfig cpu = small_config();
  write(cpu, cpu);
  EXPECT_TRUE(DatModel::load(path).ok());
  DatConfig wider = cpu;
  wider.lstm_hidden = 64;
  write(cpu, wider);
  auto refused = DatModel::load(path);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("lstm"), std::string::npos) << refused.error().message;
  EXPECT_NE(refused.error().message.find("shape"), std::string::npos);
  auto baseline = variant_config("cpu", "ablation-1");
  write(cpu, *baseline);  // the search-thinking parameters are missing
  refused = DatModel::load(path);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("missing"), std::string::npos) << refused.error().message;
  DatConfig no_gate = cpu;
  no_gate.target_aware = false;
  write(no_gate, cpu);  // two more tensors (the target gate) than the config needs
  refused = DatModel::load(path);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("tensors"), std::string::npos) << refused.error().message;
  std::filesystem::remove(path);
}

// ---------------------------------------------------------------- golden logits
//
// tests/agent/data/dat_golden.txt holds, for every variant of the cpu preset
// (and the paper preset's DAT), the logits and values of a fixed network on
// fixed inputs, one step and a 3-step sequence (the training path), and the
// gradients of a fixed loss, as computed by the model code before the faster
// kernels (batched_matmul.h) replaced LibTorch's bmm. Any later change to
// the modules must keep them to the stated tolerance. DATNAV_WRITE_GOLDEN=FILE
// writes the file instead of comparing (how it was made).

// Deterministic inputs (an LCG, not <random>, so that the file does not
// depend on the standard library).
struct Lcg {
  std::uint64_t s;
  float next() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<float>((s >> 40) & 0xffffff) / 16777216.0f;
  }
};

std::vector<StepInput> golden_inputs(const DatConfig& c, int batch, std::uint64_t seed) {
  Lcg rng{seed};
  std::vector<StepInput> out(static_cast<std::size_t>(batch));
  for (int i = 0; i < batch; ++i) {
    auto& in = out[static_cast<std::size_t>(i)];
    in.image.resize(static_cast<std::size_t>(c.image_dim()));
    for (auto& v : in.image) v = rng.next();
    in.objects.resize(static_cast<std::size_t>(c.num_categories() * c.object_dim()));
    for (auto& v : in.objects) v = rng.next();
    in.target = (i * 5 + static_cast<int>(seed)) % c.num_categories();
    in.previous_action = (i + static_cast<int>(seed)) % (kNumActions + 1) - 1;
    in.tomg.resize(static_cast<std::size_t>(c.tomg_length * kEgoValues));
    for (auto& v : in.tomg) v = 2.0f * rng.next() - 1.0f;
    in.tomg_valid = (i * 7 + static_cast<int>(seed) * 3) % (c.tomg_length + 1);
  }
  return out;
}

// name -> values of one variant.
using Golden = std::map<std::string, std::vector<double>>;

std::vector<double> values_of(const torch::Tensor& t) {
  const auto c = t.detach().to(torch::kDouble).contiguous().view({-1});
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}

Golden golden_of(const std::string& preset, const std::string& variant) {
  auto config = variant_config(preset, variant);
  EXPECT_TRUE(config.ok()) << variant;
  torch::manual_seed(20261224);
  DatModel::Impl impl(*config);  // eval mode: no dropout
  auto& net = impl.net;
  // Training draws from memory and scales the weights so that the products are
  // far from zero (an untrained actor is almost uniform).
  {
    torch::NoGradGuard no_grad;
    net->actor->weight.mul_(100.0);
  }
  Golden g;
  const int batch = 5, steps = 3, agents = 4;
  const auto one = impl.make_batch(golden_inputs(*config, batch, 1));
  const auto out = net->forward(one, net->zero_state(batch));
  g["step.logits"] = values_of(out.logits);
  g["step.value"] = values_of(out.value);
  std::vector<std::vector<StepInput>> sequence;
  for (int t = 0; t < steps; ++t) sequence.push_back(golden_inputs(*config, agents, 10 + t));
  const auto keep =
      torch::tensor({1.0f, 1.0f, 0.0f, 1.0f, 1.0f, 0.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f})
          .view({steps, agents});
  net->zero_grad();
  const auto seq =
      net->forward_sequence(impl.make_batch(sequence), steps, net->zero_state(agents), keep);
  g["sequence.logits"] = values_of(seq.logits);
  g["sequence.value"] = values_of(seq.value);
  const auto weights = torch::arange(seq.logits.numel()).view(seq.logits.sizes()).to(torch::kFloat);
  const auto loss = (seq.logits * torch::sin(weights)).sum() + seq.value.pow(2).sum();
  loss.backward();
  for (const auto& p : net->named_parameters()) {
    if (!p.value().grad().defined()) continue;
    const auto grad = p.value().grad();
    g["grad." + p.key()] = {grad.sum().item<double>(), grad.abs().sum().item<double>()};
  }
  return g;
}

std::vector<std::pair<std::string, std::string>> golden_variants() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& v : variant_names()) out.emplace_back("cpu", v);
  out.emplace_back("paper", "dat");
  return out;
}

TEST(DatModules, LogitsAndGradientsEqualTheGoldenOnesForEveryVariant) {
  const char* write = std::getenv("DATNAV_WRITE_GOLDEN");
  const auto file = std::filesystem::path(DATNAV_SOURCE_DIR) / "tests/agent/data/dat_golden.txt";
  if (write) {
    std::ofstream out(write);
    out.precision(17);
    for (const auto& [preset, variant] : golden_variants()) {
      for (const auto& [name, values] : golden_of(preset, variant)) {
        out << preset << "/" << variant << " " << name << " " << values.size();
        for (double v : values) out << " " << v;
        out << "\n";
      }
    }
    ASSERT_TRUE(out.good()) << write;
    GTEST_SKIP() << "wrote " << write;
  }
  std::ifstream in(file);
  ASSERT_TRUE(in) << file;
  std::map<std::string, Golden> expected;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string key, name;
    std::size_t n = 0;
    s >> key >> name >> n;
    std::vector<double> values(n);
    for (auto& v : values) s >> v;
    ASSERT_TRUE(static_cast<bool>(s)) << line.substr(0, 80);
    expected[key][name] = values;
  }
  ASSERT_EQ(expected.size(), golden_variants().size());
  // Relative 1e-4 (float32 products summed in another order, another CPU's
  // BLAS kernels, another LibTorch thread count), absolute 1e-5 near zero.
  for (const auto& [preset, variant] : golden_variants()) {
    const auto key = preset + "/" + variant;
    const Golden got = golden_of(preset, variant);
    const Golden& want = expected[key];
    ASSERT_EQ(got.size(), want.size()) << key;
    double worst = 0;
    for (const auto& [name, values] : want) {
      ASSERT_EQ(got.count(name), 1u) << key << " " << name;
      const auto& mine = got.at(name);
      ASSERT_EQ(mine.size(), values.size()) << key << " " << name;
      for (std::size_t i = 0; i < values.size(); ++i) {
        const double err = std::abs(mine[i] - values[i]);
        // A gradient's signed sum (element 0) cancels over thousands of
        // entries: its rounding scales with the sum of magnitudes (element 1).
        const bool signed_sum = name.rfind("grad.", 0) == 0 && i == 0;
        const double allowed =
            1e-5 + 1e-4 * std::abs(values[i]) + (signed_sum ? 1e-5 * std::abs(values[1]) : 0.0);
        worst = std::max(worst, err / allowed);
        EXPECT_LE(err, allowed) << key << " " << name << "[" << i << "]: " << mine[i] << " against "
                                << values[i];
      }
    }
    std::cout << key << ": worst error " << worst << " of the tolerance\n";
  }
}

}  // namespace
}  // namespace datnav::dat
