#include "datnav/render/egl_context.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <set>
#include <thread>

namespace datnav {
namespace {

#define DATNAV_CONTEXT(var, config)                                                          \
  auto var##_made = EglContext::create(config);                                              \
  if (!var##_made) {                                                                         \
    if (std::getenv("DATNAV_SKIP_RENDER_TESTS")) GTEST_SKIP() << var##_made.error().message; \
    FAIL() << var##_made.error().message;                                                    \
  }                                                                                          \
  EglContext& var = *var##_made

TEST(EglDeviceSpec, Parses) {
  EXPECT_EQ(parse_egl_device_spec("auto")->kind, EglDeviceSpec::Kind::Auto);
  EXPECT_EQ(parse_egl_device_spec("cpu")->kind, EglDeviceSpec::Kind::Cpu);
  auto index = parse_egl_device_spec("2");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->kind, EglDeviceSpec::Kind::Index);
  EXPECT_EQ(index->number, 2);
  auto cuda = parse_egl_device_spec("cuda:1");
  ASSERT_TRUE(cuda);
  EXPECT_EQ(cuda->kind, EglDeviceSpec::Kind::Cuda);
  EXPECT_EQ(cuda->number, 1);
  for (const char* bad : {"gpu", "-1", "cuda:", "cuda:x", "1.5", "99999"}) {
    auto r = parse_egl_device_spec(bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.error().message.find("expected auto, cpu"), std::string::npos);
  }
}

TEST(EglContext, CreatesACoreContextOnTheCpu) {
  EglContextConfig config;
  config.device = "cpu";
  DATNAV_CONTEXT(context, config);
  const EglContextInfo& info = context.info();
  EXPECT_FALSE(info.gl_renderer.empty());
  EXPECT_FALSE(info.platform.empty());
  EXPECT_GE(info.gl_major * 10 + info.gl_minor, 33) << info.gl_version;
  EXPECT_TRUE(info.software) << info.gl_renderer;
  EXPECT_FALSE(context.is_current());  // creation leaves it free for any thread
  EXPECT_TRUE(context.make_current());
  EXPECT_TRUE(context.is_current());
  EXPECT_NE(context.proc_address("glDrawElements"), nullptr);
  context.release_current();
  EXPECT_FALSE(context.is_current());
}

TEST(EglContext, AutoFallsBackToMesaWithoutAGpu) {
  DATNAV_CONTEXT(context, EglContextConfig{});
  EXPECT_GE(context.info().gl_major, 3);
}

TEST(EglContext, MovesOwnership) {
  EglContextConfig config;
  config.device = "cpu";
  DATNAV_CONTEXT(a, config);
  const std::string renderer = a.info().gl_renderer;
  EglContext b = std::move(a);
  EXPECT_EQ(b.info().gl_renderer, renderer);
  EXPECT_TRUE(b.make_current());
  EglContext c = std::move(b);
  EXPECT_TRUE(c.is_current());  // the same EGL context moved
}

TEST(EglContext, OnePerThread) {
  EglContextConfig config;
  config.device = "cpu";
  DATNAV_CONTEXT(a, config);
  DATNAV_CONTEXT(b, config);
  bool ok_a = false, ok_b = false;
  std::thread ta([&] {
    ok_a = a.make_current();
    a.release_current();
  });
  std::thread tb([&] {
    ok_b = b.make_current();
    b.release_current();
  });
  ta.join();
  tb.join();
  EXPECT_TRUE(ok_a);
  EXPECT_TRUE(ok_b);
  // Destroying one context leaves the other usable.
  { EglContext gone = std::move(a); }
  EXPECT_TRUE(b.make_current());
}

// llvmpipe rasterises the frames of one EGL display one at a time, so
// software contexts spread over the displays Mesa offers (the software
// device and the surfaceless platform, each with no and with an empty
// attribute list), least used first.
TEST(EglContext, SoftwareContextsTakeTheLeastUsedOfFourDisplays) {
  EglContextConfig config;
  config.device = "cpu";
  DATNAV_CONTEXT(a, config);
  if (a.info().gl_renderer.find("llvmpipe") == std::string::npos)
    GTEST_SKIP() << "not Mesa's llvmpipe: " << a.info().gl_renderer;
  DATNAV_CONTEXT(b, config);
  DATNAV_CONTEXT(c, config);
  DATNAV_CONTEXT(d, config);
  const std::set<std::string> four = {a.info().platform, b.info().platform, c.info().platform,
                                      d.info().platform};
  EXPECT_EQ(four.size(), 4u) << a.info().platform << " | " << b.info().platform << " | "
                             << c.info().platform << " | " << d.info().platform;
  const std::string freed = b.info().platform;
  { EglContext gone = std::move(b); }
  DATNAV_CONTEXT(e, config);
  EXPECT_EQ(e.info().platform, freed);  // the only display without a user
  DATNAV_CONTEXT(f, config);            // a fifth shares one
  EXPECT_EQ(four.count(f.info().platform), 1u) << f.info().platform;
  std::thread other([&] {
    EXPECT_TRUE(f.make_current());
    f.release_current();
  });
  other.join();
  EXPECT_TRUE(e.make_current());
  e.release_current();
}

// Rasteriser threads per display: t = cores / D - ceil(renderers / D) with
// D = min(renderers, 4), and none when t < 2.
TEST(SoftwareRasteriser, ThreadsLeaveOneCorePerRendererAndSpreadTheRest) {
  EXPECT_EQ(software_rasteriser_threads(1, 2), 0);  // one thread would only hand over
  EXPECT_EQ(software_rasteriser_threads(2, 2), 0);  // 1 core each: rasterise in the worker
  EXPECT_EQ(software_rasteriser_threads(1, 16), 15);
  EXPECT_EQ(software_rasteriser_threads(2, 16), 7);  // 8 cores each, one draws
  EXPECT_EQ(software_rasteriser_threads(2, 4), 0);   // 4 / 2 - 1 = 1 < 2
  EXPECT_EQ(software_rasteriser_threads(4, 16), 3);
  EXPECT_EQ(software_rasteriser_threads(8, 16), 2);  // 2 renderers per display, 4 cores
  EXPECT_EQ(software_rasteriser_threads(6, 8), 0);   // 8 / 4 - 2
  EXPECT_EQ(software_rasteriser_threads(4, 2), 0);   // more renderers than cores
}

TEST(SoftwareRasteriser, SetsLpNumThreadsOnlyWhenUnset) {
  const char* saved = std::getenv("LP_NUM_THREADS");
  const std::string before = saved ? saved : "";
  unsetenv("LP_NUM_THREADS");
  EXPECT_EQ(size_software_rasteriser(2, 8), "3");
  ASSERT_NE(std::getenv("LP_NUM_THREADS"), nullptr);
  EXPECT_STREQ(std::getenv("LP_NUM_THREADS"), "3");
  setenv("LP_NUM_THREADS", "5", 1);
  EXPECT_EQ(size_software_rasteriser(2, 8), "5");  // the user's value stays
  EXPECT_STREQ(std::getenv("LP_NUM_THREADS"), "5");
  if (saved) {
    setenv("LP_NUM_THREADS", before.c_str(), 1);
  } else {
    unsetenv("LP_NUM_THREADS");
  }
}

TEST(EglContext, ANonexistentDeviceIsAClearError) {
  EglContextConfig config;
  config.device = "57";
  auto context = EglContext::create(config);
  ASSERT_FALSE(context);
  EXPECT_NE(context.error().message.find("EGL device 57 does not exist"), std::string::npos)
      << context.error().message;
}

TEST(EglContext, ACudaDeviceWithoutNvidiaIsAClearError) {
  auto devices = list_egl_devices();
  ASSERT_TRUE(devices) << devices.error().message;
  for (const auto& d : *devices)
    if (d.cuda_device) GTEST_SKIP() << "an NVIDIA device is present";
  EglContextConfig config;
  config.device = "cuda:0";
  auto context = EglContext::create(config);
  ASSERT_FALSE(context);
  EXPECT_NE(context.error().message.find("CUDA device"), std::string::npos)
      << context.error().message;
}

// cuda:N counts among CUDA_VISIBLE_DEVICES, as CUDA itself does.
TEST(EglContext, CudaOrdinalsFollowCudaVisibleDevices) {
  auto devices = list_egl_devices();
  ASSERT_TRUE(devices) << devices.error().message;
  for (const auto& d : *devices)
    if (d.cuda_device) GTEST_SKIP() << "an NVIDIA device is present";
  const char* saved = std::getenv("CUDA_VISIBLE_DEVICES");
  const std::string before = saved ? saved : "";
  setenv("CUDA_VISIBLE_DEVICES", "3,5", 1);
  EglContextConfig config;
  config.device = "cuda:1";
  auto second = EglContext::create(config);
  config.device = "cuda:2";
  auto third = EglContext::create(config);
  if (saved) {
    setenv("CUDA_VISIBLE_DEVICES", before.c_str(), 1);
  } else {
    unsetenv("CUDA_VISIBLE_DEVICES");
  }
  ASSERT_FALSE(second);
  EXPECT_NE(second.error().message.find("reports CUDA device 5"), std::string::npos)
      << second.error().message;
  ASSERT_FALSE(third);
  EXPECT_NE(third.error().message.find("CUDA device 2 is not among CUDA_VISIBLE_DEVICES=\"3,5\""),
            std::string::npos)
      << third.error().message;
}

TEST(EglContext, ListsDevicesAndDiagnoses) {
  auto devices = list_egl_devices();
  ASSERT_TRUE(devices) << devices.error().message;
  for (int i = 0; i < int(devices->size()); ++i) {
    EXPECT_EQ((*devices)[i].index, i);
    EXPECT_FALSE((*devices)[i].kind.empty());
  }
  const std::string hints = egl_diagnostics();
  EXPECT_NE(hints.find("EGL vendor files"), std::string::npos) << hints;
}

}  // namespace
}  // namespace datnav
