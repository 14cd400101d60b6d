// Image encoder specs (image_encoder.h): cell-colour, cnn:FILE, builtin:NAME and
// torchscript:FILE, checked against values computed independently (by Python
// for the TorchScript contract) and for every refusal.
#include "datnav/dat/image_encoder.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "cnn_encoder.h"
#include "cnn_encoder_net.h"
#include "datnav/dat/config.h"
#include "datnav/dat/encoder_training.h"
#include "datnav/dat/model.h"
#include "test_files.h"

namespace datnav::dat {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> formula_image(int width, int height) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int c = 0; c < 3; ++c) {
        rgb[(static_cast<std::size_t>(y) * width + x) * 3 + c] =
            static_cast<std::uint8_t>((7 * x + 13 * y + 50 * c) % 256);
      }
    }
  }
  return rgb;
}

std::vector<std::uint8_t> random_image(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * height * 3);
  for (auto& v : rgb) v = static_cast<std::uint8_t>(rng() & 255u);
  return rgb;
}

// Runs the fixture script with the system Python (which has torch).
void make_fixtures(const std::string& mode, const fs::path& dir) {
  const std::string command = "/usr/bin/python3 " DATNAV_SOURCE_DIR
                              "/tests/agent/make_torchscript_fixtures.py " +
                              mode + " " + dir.string();
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
}

std::string error_of(const std::string& spec, int channels, int grid) {
  auto encoder = make_image_encoder(spec, channels, grid);
  return encoder ? std::string("<accepted>") : encoder.error().message;
}

EncoderTrainingConfig small_cnn() {
  EncoderTrainingConfig c;
  c.channels = 8;
  c.grid = 3;
  c.size = 32;
  c.width = 4;
  c.seed = 5;
  return c;
}

TEST(ImageEncoder, CellColourHasTheModelShape) {
  auto encoder = make_image_encoder("cell-colour", 12, 4);
  ASSERT_TRUE(encoder) << encoder.error().message;
  const auto rgb = random_image(20, 10, 1);
  EXPECT_EQ((*encoder)->encode(rgb.data(), 20, 10).size(), 12u * 4 * 4);
  EXPECT_EQ((*encoder)->spec(), "cell-colour");
}

TEST(ImageEncoder, UnknownSpecsAreRefused) {
  EXPECT_NE(error_of("resnet", 32, 7).find("unknown image encoder 'resnet'"), std::string::npos);
  EXPECT_NE(error_of("cnn:", 32, 7).find("no file or name"), std::string::npos);
  EXPECT_NE(error_of("cell-colour", 0, 7).find("not positive"), std::string::npos);
}

TEST(ImageEncoder, SpecFormsAreRecognisedWithoutOpeningFiles) {
  for (const char* spec : {"cell-colour", "cnn:a.pt", "builtin:encoder-cpu", "torchscript:/x.pt"}) {
    EXPECT_TRUE(is_image_encoder_spec(spec)) << spec;
  }
  for (const char* spec : {"", "cell", "cnn:", "builtin:", "torchscript:", "resnet:x.pt"}) {
    EXPECT_FALSE(is_image_encoder_spec(spec)) << spec;
  }
}

TEST(ImageEncoder, TorchScriptMatchesPythonOnTheSameImage) {
  const auto dir = testing::temp_folder();
  make_fixtures("encoder", dir);
  auto encoder = make_image_encoder("torchscript:" + (dir / "encoder.pt").string(), 4, 2);
  ASSERT_TRUE(encoder) << encoder.error().message;
  const auto rgb = formula_image(40, 30);
  const auto features = (*encoder)->encode(rgb.data(), 40, 30);
  std::ifstream in(dir / "expected.txt");
  std::vector<float> expected;
  for (float v; in >> v;) expected.push_back(v);
  ASSERT_EQ(expected.size(), 16u);
  ASSERT_EQ(features.size(), 16u);
  for (std::size_t i = 0; i < 16; ++i) EXPECT_NEAR(features[i], expected[i], 1e-5) << i;
  // No image: zeros, as for every encoder.
  for (float v : (*encoder)->encode(nullptr, 0, 0)) EXPECT_EQ(v, 0.0f);
}

TEST(ImageEncoder, TorchScriptOfAnotherShapeIsRefusedNamingBothShapes) {
  const auto dir = testing::temp_folder();
  make_fixtures("encoder", dir);
  const auto file = (dir / "wrong_shape.pt").string();
  const auto message = error_of("torchscript:" + file, 4, 2);
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find("[1, 5, 2, 2]"), std::string::npos) << message;
  EXPECT_NE(message.find("[1, 4, 2, 2]"), std::string::npos) << message;
}

TEST(ImageEncoder, FilesThatAreNotTorchScriptAreRefusedByName) {
  const auto dir = testing::temp_folder();
  const auto file = (dir / "notes.pt").string();
  testing::write_file(file, "this is not a TorchScript archive\n");
  auto message = error_of("torchscript:" + file, 4, 2);
  EXPECT_NE(message.find(file + ": not a TorchScript module"), std::string::npos) << message;
  message = error_of("torchscript:" + (dir / "missing.pt").string(), 4, 2);
  EXPECT_NE(message.find("missing.pt: TorchScript image encoder file not found"), std::string::npos)
      << message;
}

TEST(ImageEncoder, CnnHasItsShapeAndIsDeterministic) {
  const auto dir = testing::temp_folder();
  const auto file = (dir / "enc.pt").string();
  ASSERT_TRUE(write_untrained_encoder(file, small_cnn()));
  auto a = make_image_encoder("cnn:" + file, 8, 3);
  auto b = make_image_encoder("cnn:" + file, 8, 3);
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_EQ((*a)->spec(), "cnn:" + file);
  const auto rgb = random_image(50, 40, 2);
  const auto fa = (*a)->encode(rgb.data(), 50, 40);
  ASSERT_EQ(fa.size(), 8u * 3 * 3);
  EXPECT_EQ(fa, (*a)->encode(rgb.data(), 50, 40));  // same call, same values
  EXPECT_EQ(fa, (*b)->encode(rgb.data(), 50, 40));  // two loads, same values
  for (float v : fa) EXPECT_GE(v, 0.0f);            // ReLU features
  const auto other = random_image(50, 40, 3);
  EXPECT_NE(fa, (*a)->encode(other.data(), 50, 40));
  for (float v : (*a)->encode(nullptr, 0, 0)) EXPECT_EQ(v, 0.0f);
}

TEST(ImageEncoder, CnnAreaResamplingMakesAUniformImageSizeIndependent) {
  const auto dir = testing::temp_folder();
  const auto file = (dir / "enc.pt").string();
  ASSERT_TRUE(write_untrained_encoder(file, small_cnn()));
  auto encoder = make_image_encoder("cnn:" + file, 8, 3);
  ASSERT_TRUE(encoder) << encoder.error().message;
  const std::vector<std::uint8_t> small(17 * 23 * 3, 100), large(300 * 300 * 3, 100);
  const auto fs = (*encoder)->encode(small.data(), 17, 23);
  const auto fl = (*encoder)->encode(large.data(), 300, 300);
  for (std::size_t i = 0; i < fs.size(); ++i) EXPECT_NEAR(fs[i], fl[i], 1e-5) << i;
}

TEST(ImageEncoder, CnnSeedsGiveDifferentWeights) {
  const auto dir = testing::temp_folder();
  auto c = small_cnn();
  ASSERT_TRUE(write_untrained_encoder((dir / "a.pt").string(), c));
  c.seed = 6;
  ASSERT_TRUE(write_untrained_encoder((dir / "b.pt").string(), c));
  auto a = make_image_encoder("cnn:" + (dir / "a.pt").string(), 8, 3);
  auto b = make_image_encoder("cnn:" + (dir / "b.pt").string(), 8, 3);
  ASSERT_TRUE(a && b);
  const auto rgb = random_image(32, 32, 4);
  EXPECT_NE((*a)->encode(rgb.data(), 32, 32), (*b)->encode(rgb.data(), 32, 32));
}

TEST(ImageEncoder, CnnOfAnotherShapeIsRefusedNamingBothShapes) {
  const auto dir = testing::temp_folder();
  const auto file = (dir / "enc.pt").string();
  ASSERT_TRUE(write_untrained_encoder(file, small_cnn()));
  const auto message = error_of("cnn:" + file, 16, 3);
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find("8 x 3 x 3"), std::string::npos) << message;
  EXPECT_NE(message.find("16 x 3 x 3"), std::string::npos) << message;
}

TEST(ImageEncoder, BadCnnFilesAreRefusedByName) {
  const auto dir = testing::temp_folder();
  const auto good = (dir / "enc.pt").string();
  ASSERT_TRUE(write_untrained_encoder(good, small_cnn()));
  // Truncated.
  const auto truncated = (dir / "truncated.pt").string();
  {
    std::ifstream in(good, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    testing::write_file(truncated, bytes.substr(0, bytes.size() / 2));
  }
  auto message = error_of("cnn:" + truncated, 8, 3);
  EXPECT_NE(message.find(truncated + ": not a readable datnav CNN image encoder"),
            std::string::npos)
      << message;
  // A DAT checkpoint is a torch archive but not an encoder.
  const auto checkpoint = (dir / "dat.pt").string();
  auto config = preset_config("cpu");
  ASSERT_TRUE(config);
  auto model = DatModel::create(*config, 0);
  ASSERT_TRUE(model) << model.error().message;
  ASSERT_TRUE(model->save(checkpoint));
  message = error_of("cnn:" + checkpoint, 8, 3);
  EXPECT_NE(message.find(checkpoint + ": not a datnav CNN image encoder"), std::string::npos)
      << message;
  // Missing; and a TorchScript module given as cnn.
  message = error_of("cnn:" + (dir / "none.pt").string(), 8, 3);
  EXPECT_NE(message.find("none.pt: image encoder file not found"), std::string::npos) << message;
}

TEST(ImageEncoder, BuiltinNamesAreFoundThroughDatnavModels) {
  const auto dir = testing::temp_folder();
  ASSERT_TRUE(write_untrained_encoder((dir / "tiny.pt").string(), small_cnn()));
  ASSERT_EQ(setenv("DATNAV_MODELS", ("/nonexistent:" + dir.string()).c_str(), 1), 0);
  auto file = find_model_file("tiny");
  ASSERT_TRUE(file) << file.error().message;
  EXPECT_EQ(fs::path(*file), dir / "tiny.pt");
  auto encoder = make_image_encoder("builtin:tiny", 8, 3);
  ASSERT_TRUE(encoder) << encoder.error().message;
  EXPECT_EQ((*encoder)->spec(), "builtin:tiny");
  const auto message = error_of("builtin:absent", 8, 3);
  EXPECT_NE(message.find("absent.pt' not found"), std::string::npos) << message;
  EXPECT_NE(message.find(dir.string()), std::string::npos) << message;
  EXPECT_FALSE(find_model_file("../etc/passwd"));
  unsetenv("DATNAV_MODELS");
}

TEST(ImageEncoder, TheShippedCpuEncoderIsTheCpuPresetDefault) {
  auto config = preset_config("cpu");
  ASSERT_TRUE(config);
  EXPECT_EQ(config->image_encoder, "builtin:encoder-cpu");
  auto encoder =
      make_image_encoder(config->image_encoder, config->image_channels, config->image_grid);
  ASSERT_TRUE(encoder) << encoder.error().message;
  const auto rgb = random_image(300, 300, 7);
  const auto features = (*encoder)->encode(rgb.data(), 300, 300);
  EXPECT_EQ(features.size(), 32u * 7 * 7);
  // The file is found from the source tree's models/ (compiled in).
  auto file = find_model_file("encoder-cpu");
  ASSERT_TRUE(file) << file.error().message;
  EXPECT_TRUE(fs::exists(*file));
}

TEST(ImageEncoder, BatchedEncodingEqualsOneByOne) {
  const auto a = random_image(64, 64, 1), b = random_image(64, 64, 2);
  for (const char* spec : {"cell-colour", "builtin:encoder-cpu"}) {
    auto encoder = make_image_encoder(spec, 32, 7);
    ASSERT_TRUE(encoder) << encoder.error().message;
    const auto batch = (*encoder)->encode_batch({a.data(), nullptr, b.data()}, 64, 64);
    ASSERT_EQ(batch.size(), 3u);
    const auto one_a = (*encoder)->encode(a.data(), 64, 64);
    const auto one_b = (*encoder)->encode(b.data(), 64, 64);
    ASSERT_EQ(batch[0].size(), one_a.size());
    double differ = 0;
    for (std::size_t i = 0; i < one_a.size(); ++i) {
      EXPECT_NEAR(batch[0][i], one_a[i], 1e-5) << spec << " " << i;
      EXPECT_NEAR(batch[2][i], one_b[i], 1e-5) << spec << " " << i;
      EXPECT_EQ(batch[1][i], 0.0f) << "no image gives zeros";
      differ += std::abs(one_a[i] - one_b[i]);
    }
    EXPECT_GT(differ, 1e-3) << spec << ": two images, two feature maps";
  }
}

// The area resampling: every output to the bit as a per-output loop (the
// windows' rows summed left to right and scaled, then those summed top to
// bottom and scaled), within 1e-6 of torch's adaptive_avg_pool2d (which sums
// in another order), and preprocess_rgb to the bit normalise_input of it; on
// sizes that shrink, keep and grow the image, not square.
TEST(ImageEncoder, AreaResamplingIsTheSeparableWindowMean) {
  const std::pair<int, int> shapes[] = {{300, 300}, {301, 199}, {96, 96}, {17, 23}};
  for (const auto& [width, height] : shapes) {
    const auto rgb = random_image(width, height, static_cast<unsigned>(width * height));
    for (const int size : {160, 96, 7}) {
      const auto got = resample_rgb(rgb.data(), width, height, size);
      const float* g = got.data_ptr<float>();
      auto lo = [size](int n, int i) { return int(long(i) * n / size); };
      auto hi = [size](int n, int i) { return int((long(i + 1) * n + size - 1) / size); };
      int differ = 0;
      for (int c = 0; c < 3; ++c) {
        for (int i = 0; i < size; ++i) {
          for (int j = 0; j < size; ++j) {
            const int x0 = lo(width, j), x1 = hi(width, j), y0 = lo(height, i), y1 = hi(height, i);
            float total = 0;
            for (int y = y0; y < y1; ++y) {
              float row = 0;
              for (int x = x0; x < x1; ++x) row += rgb[(std::size_t(y) * width + x) * 3 + c];
              total += row * (1.0f / (255.0f * float(x1 - x0)));
            }
            differ += g[(c * size + i) * size + j] != total * (1.0f / float(y1 - y0));
          }
        }
      }
      EXPECT_EQ(differ, 0) << width << "x" << height << " -> " << size;
      const auto bytes = torch::from_blob(const_cast<std::uint8_t*>(rgb.data()), {height, width, 3},
                                          torch::kUInt8);
      const auto pooled = torch::adaptive_avg_pool2d(
          bytes.permute({2, 0, 1}).to(torch::kFloat32).div(255.0f).unsqueeze(0), {size, size})[0];
      EXPECT_LT((pooled - got).abs().max().item<float>(), 1e-6f) << width << " -> " << size;
      EXPECT_TRUE(
          torch::equal(preprocess_rgb(rgb.data(), width, height, size), normalise_input(got)))
          << width << " -> " << size;
    }
  }
}

// The shipped encoder through the oneDNN graph (conv_stack.h, the default)
// gives LibTorch's features to 1e-4 of their range, on images of the
// render size and of the encoder's own input size.
TEST(ImageEncoder, TheOneDnnGraphGivesLibTorchsFeatures) {
  if (!conv_stack_available()) GTEST_SKIP() << "built without oneDNN (libdnnl-dev)";
  auto file = find_model_file("encoder-cpu");
  ASSERT_TRUE(file) << file.error().message;
  auto reference = make_cnn_encoder_on(*file, "builtin:encoder-cpu", 32, 7, ConvBackend::kTorch);
  auto fast = make_cnn_encoder_on(*file, "builtin:encoder-cpu", 32, 7, ConvBackend::kWinograd);
  ASSERT_TRUE(reference && fast);
  int compared = 0;
  for (const int side : {300, 96}) {
    for (const auto& rgb : {random_image(side, side, 3), formula_image(side, side)}) {
      const auto want = (*reference)->encode(rgb.data(), side, side);
      const auto got = (*fast)->encode(rgb.data(), side, side);
      ASSERT_EQ(want.size(), got.size());
      float range = 0, worst = 0;
      for (std::size_t i = 0; i < want.size(); ++i) {
        range = std::max(range, std::abs(want[i]));
        worst = std::max(worst, std::abs(want[i] - got[i]));
      }
      EXPECT_GT(range, 0.01f);
      EXPECT_LT(worst, 1e-4f * range) << side;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 4);
}

}  // namespace
}  // namespace datnav::dat
