// EGL context creation: libEGL through dlopen, devices through
// EGL_EXT_device_enumeration, Mesa's surfaceless platform as the fallback.
#include "datnav/render/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <dlfcn.h>
#include <link.h>
#include <sched.h>

#include <GL/glcorearb.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

namespace datnav {
namespace {

// The EGL entry points we use, resolved from libEGL.so.1 once per process.
struct EglApi {
  void* library = nullptr;
  std::string load_error;
  PFNEGLGETPROCADDRESSPROC GetProcAddress = nullptr;
  PFNEGLGETERRORPROC GetError = nullptr;
  PFNEGLQUERYSTRINGPROC QueryString = nullptr;
  PFNEGLGETDISPLAYPROC GetDisplay = nullptr;
  PFNEGLINITIALIZEPROC Initialize = nullptr;
  PFNEGLTERMINATEPROC Terminate = nullptr;
  PFNEGLBINDAPIPROC BindAPI = nullptr;
  PFNEGLCHOOSECONFIGPROC ChooseConfig = nullptr;
  PFNEGLCREATECONTEXTPROC CreateContext = nullptr;
  PFNEGLDESTROYCONTEXTPROC DestroyContext = nullptr;
  PFNEGLCREATEPBUFFERSURFACEPROC CreatePbufferSurface = nullptr;
  PFNEGLDESTROYSURFACEPROC DestroySurface = nullptr;
  PFNEGLMAKECURRENTPROC MakeCurrent = nullptr;
  PFNEGLGETCURRENTCONTEXTPROC GetCurrentContext = nullptr;
  PFNEGLRELEASETHREADPROC ReleaseThread = nullptr;
  // Extensions (nullptr when absent).
  PFNEGLQUERYDEVICESEXTPROC QueryDevices = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC QueryDeviceString = nullptr;
  PFNEGLQUERYDEVICEATTRIBEXTPROC QueryDeviceAttrib = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC GetPlatformDisplay = nullptr;
};

template <class F>
void resolve(EglApi& api, F& fn, const char* name) {
  fn = reinterpret_cast<F>(dlsym(api.library, name));
  if (!fn && api.GetProcAddress) fn = reinterpret_cast<F>(api.GetProcAddress(name));
}

const EglApi& egl() {
  static const EglApi api = [] {
    EglApi a;
    a.library = dlopen("libEGL.so.1", RTLD_NOW | RTLD_LOCAL);
    if (!a.library) {
      a.load_error =
          "libEGL.so.1 could not be loaded (" + std::string(dlerror()) +
          "); install libegl1 (glvnd) plus libegl-mesa0 and libgl1-mesa-dri for CPU rendering, "
          "or the NVIDIA driver's EGL library for a GPU";
      return a;
    }
    resolve(a, a.GetProcAddress, "eglGetProcAddress");
    resolve(a, a.GetError, "eglGetError");
    resolve(a, a.QueryString, "eglQueryString");
    resolve(a, a.GetDisplay, "eglGetDisplay");
    resolve(a, a.Initialize, "eglInitialize");
    resolve(a, a.Terminate, "eglTerminate");
    resolve(a, a.BindAPI, "eglBindAPI");
    resolve(a, a.ChooseConfig, "eglChooseConfig");
    resolve(a, a.CreateContext, "eglCreateContext");
    resolve(a, a.DestroyContext, "eglDestroyContext");
    resolve(a, a.CreatePbufferSurface, "eglCreatePbufferSurface");
    resolve(a, a.DestroySurface, "eglDestroySurface");
    resolve(a, a.MakeCurrent, "eglMakeCurrent");
    resolve(a, a.GetCurrentContext, "eglGetCurrentContext");
    resolve(a, a.ReleaseThread, "eglReleaseThread");
    if (!a.GetProcAddress || !a.Initialize || !a.CreateContext || !a.MakeCurrent) {
      a.load_error = "libEGL.so.1 lacks core EGL entry points; reinstall libegl1";
      return a;
    }
    a.QueryDevices =
        reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(a.GetProcAddress("eglQueryDevicesEXT"));
    a.QueryDeviceString = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
        a.GetProcAddress("eglQueryDeviceStringEXT"));
    a.QueryDeviceAttrib = reinterpret_cast<PFNEGLQUERYDEVICEATTRIBEXTPROC>(
        a.GetProcAddress("eglQueryDeviceAttribEXT"));
    a.GetPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        a.GetProcAddress("eglGetPlatformDisplayEXT"));
    return a;
  }();
  return api;
}

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

std::string egl_error_name(EGLint code) {
  switch (code) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE:
      return "EGL_BAD_SURFACE";
    default: {
      std::ostringstream s;
      s << "EGL error 0x" << std::hex << code;
      return s.str();
    }
  }
}

std::string last_error() { return egl().GetError ? egl_error_name(egl().GetError()) : "?"; }

// eglTerminate would destroy every context of a display, and displays are
// shared per device within a process, so initialisation is reference counted.
std::mutex display_mutex;
std::map<EGLDisplay, int> display_users;

bool acquire_display(EGLDisplay display) {
  std::lock_guard<std::mutex> lock(display_mutex);
  int& users = display_users[display];
  if (users == 0) {
    EGLint major = 0, minor = 0;
    if (!egl().Initialize(display, &major, &minor)) {
      display_users.erase(display);
      return false;
    }
  }
  ++users;
  return true;
}

void release_display(EGLDisplay display) {
  std::lock_guard<std::mutex> lock(display_mutex);
  auto it = display_users.find(display);
  if (it == display_users.end()) return;
  if (--it->second == 0) {
    egl().Terminate(display);
    display_users.erase(it);
  }
}

std::vector<EGLDeviceEXT> query_devices() {
  std::vector<EGLDeviceEXT> devices;
  if (!egl().QueryDevices) return devices;
  EGLint count = 0;
  if (!egl().QueryDevices(0, nullptr, &count) || count <= 0) return devices;
  devices.resize(count);
  if (!egl().QueryDevices(count, devices.data(), &count)) return {};
  devices.resize(count);
  return devices;
}

EglDeviceInfo describe(EGLDeviceEXT device, int index) {
  EglDeviceInfo info;
  info.index = index;
  const char* ext =
      egl().QueryDeviceString ? egl().QueryDeviceString(device, EGL_EXTENSIONS) : nullptr;
  info.extensions = ext ? ext : "";
  if (has_extension(ext, "EGL_EXT_device_drm") && egl().QueryDeviceString) {
    const char* file = egl().QueryDeviceString(device, EGL_DRM_DEVICE_FILE_EXT);
    if (file) info.drm_file = file;
  }
  if (has_extension(ext, "EGL_NV_device_cuda") && egl().QueryDeviceAttrib) {
    EGLAttrib cuda = -1;
    if (egl().QueryDeviceAttrib(device, EGL_CUDA_DEVICE_NV, &cuda)) info.cuda_device = int(cuda);
  }
  if (info.cuda_device) {
    info.kind = "cuda";
  } else if (has_extension(ext, "EGL_MESA_device_software")) {
    info.kind = "software";
  } else if (!info.drm_file.empty()) {
    info.kind = "drm";
  } else {
    info.kind = "unknown";
  }
  return info;
}

// CUDA ordinal as the application counts it -> physical ordinal.
std::optional<int> physical_cuda_device(int visible) {
  const char* env = std::getenv("CUDA_VISIBLE_DEVICES");
  if (!env) return visible;
  std::vector<int> ids;
  std::stringstream list(env);
  std::string item;
  while (std::getline(list, item, ',')) {
    char* end = nullptr;
    const long id = std::strtol(item.c_str(), &end, 10);
    if (end == item.c_str() || *end != '\0') return std::nullopt;  // UUIDs: cannot map
    if (id < 0) break;  // CUDA stops at the first invalid ordinal
    ids.push_back(int(id));
  }
  if (visible < 0 || visible >= int(ids.size())) return std::nullopt;
  return ids[visible];
}

// A display to try, in order of preference.
struct Candidate {
  EGLDisplay display = EGL_NO_DISPLAY;
  std::string platform;
  int device_index = -1;
  bool software = false;  // Mesa's CPU rasteriser (llvmpipe)
};

// Users of a display now (0 when not initialised).
int display_user_count(EGLDisplay display) {
  std::lock_guard<std::mutex> lock(display_mutex);
  const auto it = display_users.find(display);
  return it == display_users.end() ? 0 : it->second;
}

// Mesa's llvmpipe has one rasteriser per EGL display (its screen), shared by
// every context of that display under one lock, so renderers of one display
// rasterise one frame at a time whatever LP_NUM_THREADS is. EGL returns a new
// display for another attribute list, and Mesa counts no list and an empty
// one as two; so each software path (the software device, the surfaceless
// platform) is offered twice, and a new context takes the software display
// with the fewest users: up to four renderers of a process (e.g. 4 eval
// workers) each get their own rasteriser. GPUs are unaffected.
const EGLint kEmptyAttributes[] = {EGL_NONE};

std::vector<Candidate> candidates(const EglDeviceSpec& spec, std::string& why_none) {
  const EglApi& api = egl();
  std::vector<Candidate> out;
  std::vector<EglDeviceInfo> infos;
  const std::vector<EGLDeviceEXT> devices =
      api.GetPlatformDisplay ? query_devices() : std::vector<EGLDeviceEXT>{};
  infos.reserve(devices.size());
  for (int i = 0; i < int(devices.size()); ++i) infos.push_back(describe(devices[i], i));
  auto device_display = [&](int i, const EGLint* attributes = nullptr) {
    Candidate c;
    c.display = api.GetPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], attributes);
    c.platform = "device " + std::to_string(i) + " (" + infos[i].kind + ")";
    if (attributes) c.platform += ", second display";
    c.device_index = i;
    c.software = infos[i].kind == "software";
    return c;
  };
  auto software_device = [&](int i) {
    out.push_back(device_display(i));
    out.push_back(device_display(i, kEmptyAttributes));
  };
  auto surfaceless = [&]() {
    const char* client = api.QueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (api.GetPlatformDisplay && has_extension(client, "EGL_MESA_platform_surfaceless")) {
      for (const EGLint* attributes : {static_cast<const EGLint*>(nullptr), kEmptyAttributes}) {
        Candidate c;
        c.display =
            api.GetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, attributes);
        c.platform = attributes ? "surfaceless, second display" : "surfaceless";
        c.software = true;
        out.push_back(c);
      }
    }
  };
  // Software displays least used first (GPU displays keep their place).
  auto spread_software = [&]() {
    std::vector<std::size_t> at;  // positions of the software displays
    std::vector<std::pair<int, Candidate>> software;
    for (std::size_t k = 0; k < out.size(); ++k) {
      if (!out[k].software) continue;
      at.push_back(k);
      software.emplace_back(display_user_count(out[k].display), out[k]);
    }
    std::stable_sort(software.begin(), software.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t j = 0; j < at.size(); ++j) out[at[j]] = software[j].second;
  };
  switch (spec.kind) {
    case EglDeviceSpec::Kind::Index:
      if (spec.number < 0 || spec.number >= int(devices.size())) {
        why_none = "EGL device " + std::to_string(spec.number) + " does not exist (" +
                   std::to_string(devices.size()) + " enumerated; run 'datnav egl-info')";
        return {};
      }
      if (infos[spec.number].kind == "software") {
        software_device(spec.number);
        spread_software();
      } else {
        out.push_back(device_display(spec.number));
      }
      return out;
    case EglDeviceSpec::Kind::Cuda: {
      const auto physical = physical_cuda_device(spec.number);
      if (!physical) {
        why_none = "CUDA device " + std::to_string(spec.number) +
                   " is not among CUDA_VISIBLE_DEVICES=\"" +
                   std::string(std::getenv("CUDA_VISIBLE_DEVICES")) + "\"";
        return {};
      }
      for (int i = 0; i < int(devices.size()); ++i) {
        if (infos[i].cuda_device == *physical) out.push_back(device_display(i));
      }
      if (out.empty())
        why_none = "no EGL device reports CUDA device " + std::to_string(*physical) +
                   " (EGL_NV_device_cuda); is NVIDIA's EGL vendor library installed?";
      return out;
    }
    case EglDeviceSpec::Kind::Cpu:
      for (int i = 0; i < int(devices.size()); ++i) {
        if (infos[i].kind == "software") software_device(i);
      }
      surfaceless();
      spread_software();
      break;
    case EglDeviceSpec::Kind::Auto:
      // GPUs first (CUDA, then other DRM devices), then Mesa's software paths.
      for (const char* kind : {"cuda", "drm", "unknown"}) {
        for (int i = 0; i < int(devices.size()); ++i) {
          if (infos[i].kind == kind) out.push_back(device_display(i));
        }
      }
      for (int i = 0; i < int(devices.size()); ++i) {
        if (infos[i].kind == "software") software_device(i);
      }
      surfaceless();
      spread_software();
      break;
  }
  if (out.empty()) {
    Candidate c;
    c.display = api.GetDisplay(EGL_DEFAULT_DISPLAY);
    c.platform = "default display";
    out.push_back(c);
  }
  return out;
}

}  // namespace

Expected<EglDeviceSpec> parse_egl_device_spec(const std::string& text) {
  EglDeviceSpec spec;
  auto number = [&](const std::string& digits) -> std::optional<int> {
    if (digits.empty() || digits.size() > 4) return std::nullopt;
    for (char c : digits)
      if (c < '0' || c > '9') return std::nullopt;
    return std::stoi(digits);
  };
  if (text == "auto" || text.empty()) return spec;
  if (text == "cpu") {
    spec.kind = EglDeviceSpec::Kind::Cpu;
    return spec;
  }
  if (text.rfind("cuda:", 0) == 0) {
    if (auto n = number(text.substr(5))) {
      spec.kind = EglDeviceSpec::Kind::Cuda;
      spec.number = *n;
      return spec;
    }
  } else if (auto n = number(text)) {
    spec.kind = EglDeviceSpec::Kind::Index;
    spec.number = *n;
    return spec;
  }
  return make_error("--device \"" + text + "\"",
                    "expected auto, cpu, an EGL device index N or cuda:N");
}

Expected<std::vector<EglDeviceInfo>> list_egl_devices() {
  const EglApi& api = egl();
  if (!api.load_error.empty()) return make_error("EGL", api.load_error);
  const char* client = api.QueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!api.QueryDevices || !has_extension(client, "EGL_EXT_device_enumeration")) {
    return make_error("EGL",
                      "EGL_EXT_device_enumeration is not available (no EGL vendor library "
                      "loaded?)\n" +
                          egl_diagnostics());
  }
  std::vector<EglDeviceInfo> out;
  const auto devices = query_devices();
  out.reserve(devices.size());
  for (int i = 0; i < int(devices.size()); ++i) out.push_back(describe(devices[i], i));
  return out;
}

std::string egl_diagnostics() {
  namespace fs = std::filesystem;
  std::ostringstream out;
  const EglApi& api = egl();
  if (!api.load_error.empty()) out << "- " << api.load_error << "\n";
  // glvnd vendor files: __EGL_VENDOR_LIBRARY_FILENAMES wins over the directories.
  std::vector<std::string> dirs;
  std::vector<std::string> vendor_files;
  if (const char* files = std::getenv("__EGL_VENDOR_LIBRARY_FILENAMES")) {
    std::stringstream list(files);
    std::string f;
    while (std::getline(list, f, ':'))
      if (!f.empty() && fs::exists(f)) vendor_files.push_back(f);
    out << "- __EGL_VENDOR_LIBRARY_FILENAMES=" << files << "\n";
  } else {
    if (const char* env = std::getenv("__EGL_VENDOR_LIBRARY_DIRS")) {
      std::stringstream list(env);
      std::string d;
      while (std::getline(list, d, ':')) dirs.push_back(d);
      out << "- __EGL_VENDOR_LIBRARY_DIRS=" << env << "\n";
    } else {
      dirs = {"/etc/glvnd/egl_vendor.d", "/usr/share/glvnd/egl_vendor.d",
              "/usr/local/share/glvnd/egl_vendor.d"};
    }
    for (const auto& d : dirs) {
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(d, ec)) {
        if (e.path().extension() == ".json") vendor_files.push_back(e.path().string());
      }
    }
  }
  bool nvidia_vendor = false;
  for (const auto& f : vendor_files) {
    if (f.find("nvidia") != std::string::npos) nvidia_vendor = true;
  }
  if (vendor_files.empty()) {
    out << "- no EGL vendor file (glvnd *.json) found; install libegl-mesa0 for CPU rendering "
           "(50_mesa.json) or the NVIDIA driver's EGL files (10_nvidia.json), or unset "
           "__EGL_VENDOR_LIBRARY_DIRS / __EGL_VENDOR_LIBRARY_FILENAMES\n";
  } else {
    out << "- EGL vendor files:";
    for (const auto& f : vendor_files) out << " " << f;
    out << "\n";
  }
  const bool nvidia_gpu = fs::exists("/dev/nvidia0") || fs::exists("/proc/driver/nvidia/version");
  if (nvidia_gpu && !nvidia_vendor) {
    out << "- an NVIDIA GPU is present but no NVIDIA EGL vendor file (10_nvidia.json) was found: "
           "install the driver's EGL library (libnvidia-egl / libegl-nvidia0); in Docker set "
           "NVIDIA_DRIVER_CAPABILITIES=graphics,compute,utility\n";
  }
  if (const char* cvd = std::getenv("CUDA_VISIBLE_DEVICES")) {
    const std::string v = cvd;
    if (v.empty() || v == "-1" || v == "none" || v == "NoDevFiles") {
      out << "- CUDA_VISIBLE_DEVICES=\"" << v
          << "\" hides every GPU from CUDA; cuda:N device selection cannot work\n";
    } else {
      out << "- CUDA_VISIBLE_DEVICES=" << v << " (cuda:N counts among these)\n";
    }
  }
  if (!nvidia_gpu && !fs::exists("/dev/dri")) {
    out << "- no GPU device node (/dev/nvidia*, /dev/dri); only Mesa's CPU rasteriser (llvmpipe) "
           "can work: needs libegl-mesa0 and libgl1-mesa-dri\n";
  }
  std::string s = out.str();
  if (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

namespace {

// The EGL objects of one context (destroyed in reverse order of creation).
struct ContextHandles {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  EGLSurface surface = EGL_NO_SURFACE;  // 1x1 pbuffer when surfaceless contexts are absent
  EglContextInfo info;

  ~ContextHandles() {
    if (context != EGL_NO_CONTEXT) {
      if (egl().GetCurrentContext() == context)
        egl().MakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      egl().DestroyContext(display, context);
    }
    if (surface != EGL_NO_SURFACE) egl().DestroySurface(display, surface);
    if (display != EGL_NO_DISPLAY) release_display(display);
  }
};

// Keeps the GL drivers that EGL loaded (Mesa's *_dri.so) loaded until the
// process exits. Mesa unloads its driver when the last display is
// terminated and loads it again for the next context (every scene of a
// run); unloaded, the driver's globals vanish and LeakSanitizer reported the
// blocks they held as leaks of an unnamed module, in every sanitizer test
// that renders.
void keep_gl_drivers_loaded() {
  static std::once_flag once;
  std::call_once(once, [] {
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void*) {
          const char* name = info->dlpi_name;
          if (name && std::strstr(name, "_dri.so")) {
            // RTLD_NOLOAD: only an already-loaded library; the handle is kept.
            (void)dlopen(name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
          }
          return 0;
        },
        nullptr);
  });
}

// Tries one display; on failure returns the reason.
std::string try_create(const Candidate& c, const EglContextConfig& config,
                       std::unique_ptr<ContextHandles>& impl) {
  const EglApi& api = egl();
  if (c.display == EGL_NO_DISPLAY) return c.platform + ": no display (" + last_error() + ")";
  if (!acquire_display(c.display))
    return c.platform + ": eglInitialize failed (" + last_error() + ")";
  keep_gl_drivers_loaded();
  auto ctx = std::make_unique<ContextHandles>();
  ctx->display = c.display;
  if (!api.BindAPI(EGL_OPENGL_API)) return c.platform + ": desktop OpenGL API not supported";
  const char* ext = api.QueryString(c.display, EGL_EXTENSIONS);
  const bool surfaceless_ok = has_extension(ext, "EGL_KHR_surfaceless_context");
  const EGLint with_pbuffer[] = {EGL_SURFACE_TYPE,
                                 EGL_PBUFFER_BIT,
                                 EGL_RENDERABLE_TYPE,
                                 EGL_OPENGL_BIT,
                                 EGL_RED_SIZE,
                                 8,
                                 EGL_GREEN_SIZE,
                                 8,
                                 EGL_BLUE_SIZE,
                                 8,
                                 EGL_NONE};
  const EGLint any_surface[] = {EGL_SURFACE_TYPE, 0, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig egl_config = nullptr;
  EGLint count = 0;
  bool pbuffer = true;
  if (!api.ChooseConfig(c.display, with_pbuffer, &egl_config, 1, &count) || count < 1) {
    pbuffer = false;
    if (!api.ChooseConfig(c.display, any_surface, &egl_config, 1, &count) || count < 1)
      return c.platform + ": no EGL config with desktop OpenGL";
  }
  const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                            config.gl_major,
                            EGL_CONTEXT_MINOR_VERSION,
                            config.gl_minor,
                            EGL_CONTEXT_OPENGL_PROFILE_MASK,
                            EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                            EGL_NONE};
  ctx->context = api.CreateContext(c.display, egl_config, EGL_NO_CONTEXT, attribs);
  if (ctx->context == EGL_NO_CONTEXT) {
    return c.platform + ": no OpenGL " + std::to_string(config.gl_major) + "." +
           std::to_string(config.gl_minor) + " core context (" + last_error() + ")";
  }
  if (!surfaceless_ok) {
    if (!pbuffer) return c.platform + ": neither surfaceless contexts nor pbuffers";
    const EGLint size[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
    ctx->surface = api.CreatePbufferSurface(c.display, egl_config, size);
    if (ctx->surface == EGL_NO_SURFACE)
      return c.platform + ": pbuffer failed (" + last_error() + ")";
  }
  if (!api.MakeCurrent(c.display, ctx->surface, ctx->surface, ctx->context))
    return c.platform + ": eglMakeCurrent failed (" + last_error() + ")";
  auto get_string = reinterpret_cast<PFNGLGETSTRINGPROC>(api.GetProcAddress("glGetString"));
  auto get_integer = reinterpret_cast<PFNGLGETINTEGERVPROC>(api.GetProcAddress("glGetIntegerv"));
  if (!get_string || !get_integer) return c.platform + ": glGetString not found";
  auto str = [&](GLenum name) {
    const GLubyte* s = get_string(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
  };
  EglContextInfo& info = ctx->info;
  info.platform = c.platform;
  info.device_index = c.device_index;
  const char* vendor = api.QueryString(c.display, EGL_VENDOR);
  const char* version = api.QueryString(c.display, EGL_VERSION);
  info.egl_vendor = vendor ? vendor : "";
  info.egl_version = version ? version : "";
  info.gl_vendor = str(GL_VENDOR);
  info.gl_renderer = str(GL_RENDERER);
  info.gl_version = str(GL_VERSION);
  get_integer(GL_MAJOR_VERSION, &info.gl_major);
  get_integer(GL_MINOR_VERSION, &info.gl_minor);
  info.software = info.gl_renderer.find("llvmpipe") != std::string::npos ||
                  info.gl_renderer.find("softpipe") != std::string::npos;
  // Leave the context free so the thread that renders can take it.
  api.MakeCurrent(c.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  impl = std::move(ctx);
  return "";
}

}  // namespace

struct EglContext::Impl {
  std::unique_ptr<ContextHandles> handles;
};

int software_rasteriser_threads(int parallel_renderers, int cores) {
  const int displays = std::clamp(parallel_renderers, 1, 4);
  const int per_display = (std::max(parallel_renderers, 1) + displays - 1) / displays;
  const int threads = cores / displays - per_display;
  return threads >= 2 ? threads : 0;
}

std::string size_software_rasteriser(int parallel_renderers, int cores) {
  if (const char* set = std::getenv("LP_NUM_THREADS")) return set;
  if (cores <= 0) {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    cores = sched_getaffinity(0, sizeof allowed, &allowed) == 0
                ? CPU_COUNT(&allowed)
                : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  }
  const std::string value = std::to_string(software_rasteriser_threads(parallel_renderers, cores));
  setenv("LP_NUM_THREADS", value.c_str(), 0);
  return value;
}

Expected<EglContext> EglContext::create(const EglContextConfig& config) {
  const EglApi& api = egl();
  if (!api.load_error.empty()) return make_error("EGL", api.load_error);
  auto spec = parse_egl_device_spec(config.device);
  if (!spec) return spec.error();
  // One context created at a time, so that concurrent workers choosing the
  // least-used software display see each other's choice.
  static std::mutex creation_mutex;
  std::lock_guard<std::mutex> creating(creation_mutex);
  std::string why_none;
  const std::vector<Candidate> list = candidates(*spec, why_none);
  if (list.empty()) return make_error("EGL", why_none + "\n" + egl_diagnostics());
  std::string reasons;
  for (const Candidate& c : list) {
    std::unique_ptr<ContextHandles> handles;
    const std::string why = try_create(c, config, handles);
    if (handles) return EglContext(std::make_unique<Impl>(Impl{std::move(handles)}));
    reasons += (reasons.empty() ? "" : "; ") + why;
  }
  return make_error("EGL", "no OpenGL context could be created (device \"" + config.device +
                               "\": " + reasons + ")\n" + egl_diagnostics());
}

EglContext::EglContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
EglContext::EglContext(EglContext&&) noexcept = default;
EglContext& EglContext::operator=(EglContext&&) noexcept = default;
EglContext::~EglContext() = default;

bool EglContext::make_current() const {
  if (egl().GetCurrentContext() == impl_->handles->context) return true;
  return egl().MakeCurrent(impl_->handles->display, impl_->handles->surface,
                           impl_->handles->surface, impl_->handles->context);
}

void EglContext::release_current() const {
  if (egl().GetCurrentContext() == impl_->handles->context)
    egl().MakeCurrent(impl_->handles->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

bool EglContext::is_current() const { return egl().GetCurrentContext() == impl_->handles->context; }

const EglContextInfo& EglContext::info() const { return impl_->handles->info; }

void* EglContext::proc_address(const char* name) const {
  return reinterpret_cast<void*>(egl().GetProcAddress(name));
}

}  // namespace datnav
