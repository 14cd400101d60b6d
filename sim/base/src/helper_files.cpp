#include "datnav/base/helper_files.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

namespace datnav::detail {

namespace fs = std::filesystem;

std::string find_helper_file(const HelperFile& helper) {
  if (const char* set = std::getenv(helper.env_var); set && *set) return set;
  std::vector<fs::path> candidates;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&find_helper_file), &info) && info.dli_fname &&
      fs::path(info.dli_fname).is_absolute()) {
    candidates.push_back(fs::path(info.dli_fname).parent_path() / helper.name);
  }
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(self.parent_path() / helper.name);
  candidates.emplace_back(helper.build_path);
  candidates.emplace_back(helper.install_path);
  for (const fs::path& candidate : candidates) {
    if (access(candidate.c_str(), helper.access_mode) == 0) return candidate.string();
  }
  return {};
}

}  // namespace datnav::detail
