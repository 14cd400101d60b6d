// Headless OpenGL contexts through EGL, with no window and no display server.
//
// Device selection (docs/rendering.md): "auto" takes the first GPU that EGL
// enumerates (EGL_EXT_device_enumeration + EGL_EXT_platform_device) and falls
// back to Mesa's CPU rasteriser (llvmpipe), through a software EGL device or
// the EGL_MESA_platform_surfaceless platform; "cpu" asks for Mesa directly;
// "N" picks EGL device N; "cuda:N" picks the device whose CUDA ordinal is N
// (counted among CUDA_VISIBLE_DEVICES when that is set), as NVIDIA's driver
// reports it through EGL_NV_device_cuda.
//
// libEGL is opened at run time (dlopen), so a machine without it still runs the
// rest of datnav and gets a diagnostic instead of a loader error. No EGL or GL
// header appears here.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "datnav/base/expected.h"

namespace datnav {

// Where a context should come from, parsed from "auto", "cpu", "N" or "cuda:N".
struct EglDeviceSpec {
  enum class Kind { Auto, Cpu, Index, Cuda };
  Kind kind = Kind::Auto;
  int number = -1;  // EGL device index (Index) or CUDA ordinal (Cuda)
};
Expected<EglDeviceSpec> parse_egl_device_spec(const std::string& text);

struct EglContextConfig {
  std::string device = "auto";  // see parse_egl_device_spec
  int gl_major = 3;             // core profile, at least 3.3
  int gl_minor = 3;
};

// One EGL device as enumerated by EGL_EXT_device_enumeration.
struct EglDeviceInfo {
  int index = -1;
  std::string kind;                // "cuda", "drm", "software" or "unknown"
  std::string drm_file;            // e.g. /dev/dri/card0 (EGL_EXT_device_drm), or ""
  std::optional<int> cuda_device;  // CUDA ordinal (EGL_NV_device_cuda), physical numbering
  std::string extensions;          // device extension string
};

// What a created context runs on.
struct EglContextInfo {
  std::string platform;   // "device 0 (cuda)", "device 1 (software)", "surfaceless", ...
  int device_index = -1;  // EGL device index, -1 for the surfaceless / default platform
  std::string egl_vendor;
  std::string egl_version;
  std::string gl_vendor;
  std::string gl_renderer;  // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string gl_version;
  int gl_major = 0;
  int gl_minor = 0;
  bool software = false;  // Mesa llvmpipe / softpipe
};

// Devices EGL enumerates; fails with a diagnostic when libEGL or the
// enumeration extensions are missing.
Expected<std::vector<EglDeviceInfo>> list_egl_devices();

// Multi-line hints about the EGL set-up of this process: libEGL, the glvnd
// vendor files found, NVIDIA devices without an NVIDIA vendor file,
// CUDA_VISIBLE_DEVICES hiding every GPU, ... Empty lines are never produced.
std::string egl_diagnostics();

// Sizes Mesa's software rasteriser for `parallel_renderers` renderers that
// draw at the same time (eval workers, cache jobs, VectorEnv workers), on a
// machine with `cores` cores (0: the cores this process may run on). llvmpipe
// gives each EGL display one rasteriser, and software contexts spread over up
// to four displays (EglContext::create), so D = min(renderers, 4) rasterisers
// work in parallel; each gets t = cores / D - ceil(renderers / D) threads of
// its own, or none when t < 2 (one rasteriser thread only adds a hand-over per
// frame; with none, the drawing thread rasterises its own frames). On 2 cores
// that is 0 for 1 and for 2 workers, the fastest setting measured there
// (docs/rendering.md). Sets LP_NUM_THREADS to that when it is unset; call it
// before the renderers are created (llvmpipe reads it when it initialises a
// display). Returns LP_NUM_THREADS as it is now.
std::string size_software_rasteriser(int parallel_renderers, int cores = 0);
// The thread count size_software_rasteriser() chooses (cores >= 1).
int software_rasteriser_threads(int parallel_renderers, int cores);

// A GL context with no surface, current on one thread at a time. Move-only;
// destroying it destroys every GL object created in it.
class EglContext {
 public:
  // Fails with a message that says what is missing and how to fix it.
  static Expected<EglContext> create(const EglContextConfig& config = {});

  EglContext(EglContext&&) noexcept;
  EglContext& operator=(EglContext&&) noexcept;
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;
  ~EglContext();

  // Makes the context current on the calling thread (a no-op when it already
  // is). False when it is current on another thread.
  bool make_current() const;
  // Releases it from the calling thread so that another thread may use it.
  void release_current() const;
  bool is_current() const;

  const EglContextInfo& info() const;
  // Address of a GL or EGL entry point, nullptr when absent.
  void* proc_address(const char* name) const;

 private:
  struct Impl;
  explicit EglContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace datnav
