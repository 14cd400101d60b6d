// The BLAS behind LibTorch (agent/dat/src/blas.cpp): what it reports, and that
// agents stepping in several threads at once get the logits one thread gets.
// ctest also runs this file under Debian's sequential OpenBLAS and its pthreads
// build (LD_LIBRARY_PATH, DATNAV_EXPECT_BLAS; tests/agent/dat_tests.cmake).

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "datnav/dat/model.h"
#include "datnav/dat/torch_info.h"

namespace datnav::dat {
namespace {

constexpr int kCategories22 = 22;

std::string expected_blas() {
  const char* e = std::getenv("DATNAV_EXPECT_BLAS");
  return e ? e : "";
}

TEST(Blas, InfoNamesTheLibraryAndWhetherCallsAreSerialised) {
  const std::string info = blas_info();
  ASSERT_FALSE(info.empty());
  const std::string expected = expected_blas();
  if (expected == "sequential") {
    EXPECT_NE(info.find("OpenBLAS"), std::string::npos) << info;
    EXPECT_NE(info.find("(sequential, no locking"), std::string::npos) << info;
    EXPECT_TRUE(blas_calls_serialised()) << info;
    // The notice printed on first use names the library and the remedy.
    EXPECT_NE(blas_warning().find(info.substr(0, info.find(" (sequential"))), std::string::npos)
        << blas_warning();
    EXPECT_NE(blas_warning().find("libopenblas0-pthread"), std::string::npos) << blas_warning();
  } else if (expected == "pthreads") {
    EXPECT_NE(info.find("OpenBLAS"), std::string::npos) << info;
    EXPECT_FALSE(blas_calls_serialised()) << info;
    EXPECT_EQ(blas_warning(), "");
    // One BLAS thread per caller unless the user sets OPENBLAS_NUM_THREADS.
    const std::string threads = std::getenv("OPENBLAS_NUM_THREADS") ? "" : ", 1 thread)";
    EXPECT_NE(info.find("(pthreads" + threads), std::string::npos) << info;
  } else {
    ASSERT_TRUE(expected.empty()) << "DATNAV_EXPECT_BLAS=" << expected << " is not a variant";
    // Serialised exactly when it is a sequential OpenBLAS.
    EXPECT_EQ(blas_calls_serialised(), info.find("(sequential") != std::string::npos) << info;
  }
}

// A run of one agent's steps with random inputs: images, detector rows, a TOMG
// that fills up, previous actions.
std::vector<StepInput> episode_inputs(const DatConfig& c, int steps, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<StepInput> out(static_cast<std::size_t>(steps));
  for (int s = 0; s < steps; ++s) {
    StepInput& in = out[static_cast<std::size_t>(s)];
    in.image.resize(static_cast<std::size_t>(c.image_dim()));
    for (auto& v : in.image) v = u(rng);
    in.objects.resize(static_cast<std::size_t>(kCategories22) * c.object_dim());
    for (auto& v : in.objects) v = u(rng);
    in.target = s % kCategories22;
    in.previous_action = s == 0 ? -1 : s % 6;
    in.tomg_valid = std::min(s / 3, c.tomg_length);
    in.tomg.assign(static_cast<std::size_t>(c.tomg_length) * kEgoValues, 0.0f);
    for (int k = 0; k < in.tomg_valid * kEgoValues; ++k) in.tomg[k] = 2 * u(rng) - 1;
  }
  return out;
}

std::vector<float> run_episode(DatModel& model, const std::vector<StepInput>& inputs) {
  model.reset(1);
  std::vector<float> logits;
  for (const StepInput& in : inputs) {
    const auto out = model.step({in}).front();
    logits.insert(logits.end(), out.logits.begin(), out.logits.end());
    logits.push_back(out.value);
  }
  return logits;
}

// Four agents of one checkpoint stepping at once, as four eval workers do,
// must give bit for bit what one agent alone gives. Debian's sequential
// OpenBLAS got 2-4 % of small products wrong this way before datnav took its
// lock (blas.cpp), which changed 3-7 of 100 records between runs.
TEST(Blas, ConcurrentAgentStepsGiveTheLogitsOfOneThread) {
  for (const std::string variant : {"dat", "ablation-1"}) {  // DAT and the baseline
    auto config = variant_config("cpu", variant);
    ASSERT_TRUE(config.ok()) << variant;
    constexpr int kThreads = 4, kEpisodes = 12, kSteps = 30;
    std::vector<DatModel> models;
    for (int t = 0; t < kThreads; ++t) {  // same seed: the same weights
      auto m = DatModel::create(*config, 7);
      ASSERT_TRUE(m.ok()) << m.error().message;
      m->set_training(false);
      models.push_back(std::move(m).value());
    }
    std::vector<std::vector<StepInput>> inputs;
    std::vector<std::vector<float>> expected;
    for (int e = 0; e < kEpisodes; ++e) {
      inputs.push_back(episode_inputs(*config, kSteps, static_cast<std::uint32_t>(100 + e)));
      expected.push_back(run_episode(models[0], inputs.back()));
    }
    std::vector<int> wrong(kThreads, 0);
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, t] {
        for (int round = 0; round < 3; ++round) {
          for (int e = 0; e < kEpisodes; ++e) {
            const int episode = (e + t) % kEpisodes;  // different episodes side by side
            const auto got = run_episode(models[static_cast<std::size_t>(t)],
                                         inputs[static_cast<std::size_t>(episode)]);
            const auto& want = expected[static_cast<std::size_t>(episode)];
            if (got.size() != want.size() ||
                std::memcmp(got.data(), want.data(), got.size() * sizeof(float)) != 0)
              ++wrong[static_cast<std::size_t>(t)];
          }
        }
      });
    }
    for (auto& th : threads) th.join();
    for (int t = 0; t < kThreads; ++t)
      EXPECT_EQ(wrong[static_cast<std::size_t>(t)], 0)
          << variant << ": thread " << t << " of " << 3 * kEpisodes << " episodes; BLAS "
          << blas_info();
  }
}

}  // namespace
}  // namespace datnav::dat
