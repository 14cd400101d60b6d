// OpenBLAS is found at run time, among the libraries already loaded (LibTorch
// links libblas.so.3, which Debian's alternatives point at OpenBLAS or at the
// reference BLAS), so nothing here links or includes it.
//
// Debian's libopenblas0-serial is built with USE_THREAD=0 and without
// USE_LOCKING: its buffer allocator is unguarded, and two threads multiplying
// at once get wrong products now and then (3-4 % of 1 x 512 x 512 sgemm calls
// from four threads on Debian 12's 0.3.21; none with libopenblas0-pthread). The
// pthread and OpenMP builds lock it. With several eval workers each running an
// agent, that made learned agents' records differ from run to run.

#include "blas.h"

#include <dlfcn.h>

#include <cstdlib>
#include <iostream>
#include <string>

#include "datnav/dat/torch_info.h"

namespace datnav::dat {
namespace {

struct Blas {
  std::string name = "not OpenBLAS (reference BLAS or another library)";
  std::string config;  // OpenBLAS's own build string
  bool serialised = false;
};

std::string blas_warning_text(const std::string& config) {
  return "datnav: the BLAS, " + config +
         " (sequential, no locking), is not safe for concurrent calls: the agent steps and encoder "
         "forwards of parallel "
         "workers run one at a time (install libopenblas0-pthread, or select it with "
         "update-alternatives --config libblas.so.3-x86_64-linux-gnu, to run them in parallel)";
}

const Blas& blas() {
  static const Blas found = [] {
    Blas b;
    void* library = dlopen("libopenblas.so.0", RTLD_NOW | RTLD_NOLOAD);
    auto symbol = [&](const char* name) {
      void* s = library ? dlsym(library, name) : nullptr;
      return s ? s : dlsym(RTLD_DEFAULT, name);
    };
    const auto get_parallel = reinterpret_cast<int (*)()>(symbol("openblas_get_parallel"));
    if (!get_parallel) return b;
    const auto get_config = reinterpret_cast<char* (*)()>(symbol("openblas_get_config"));
    const auto set_threads = reinterpret_cast<void (*)(int)>(symbol("openblas_set_num_threads"));
    const auto get_threads = reinterpret_cast<int (*)()>(symbol("openblas_get_num_threads"));
    const int parallel = get_parallel();  // 0 sequential, 1 pthreads, 2 OpenMP
    // One BLAS thread per caller unless the user says otherwise: datnav runs
    // its workers in parallel, and that is what the sequential build gave.
    if (parallel != 0 && set_threads && !std::getenv("OPENBLAS_NUM_THREADS") &&
        !std::getenv("GOTO_NUM_THREADS"))
      set_threads(1);
    b.serialised = parallel == 0;
    b.config = get_config ? get_config() : "OpenBLAS";
    b.name = b.config;
    b.name += parallel == 0   ? " (sequential, no locking: LibTorch forwards run one at a time)"
              : parallel == 1 ? " (pthreads"
                              : " (OpenMP";
    if (parallel != 0) {
      const int threads = get_threads ? get_threads() : 0;
      b.name += ", " + std::to_string(threads) + (threads == 1 ? " thread)" : " threads)");
    }
    if (b.serialised) std::cerr << blas_warning_text(b.config) << "\n";
    return b;
  }();
  return found;
}

std::mutex& blas_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

std::string blas_info() { return blas().name; }

bool blas_calls_serialised() { return blas().serialised; }

std::string blas_warning() { return blas().serialised ? blas_warning_text(blas().config) : ""; }

std::unique_lock<std::mutex> lock_blas_if_unsafe() {
  if (!blas().serialised) return {};
  return std::unique_lock<std::mutex>(blas_mutex());
}

}  // namespace datnav::dat
