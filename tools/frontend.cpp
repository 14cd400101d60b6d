// datnav: the command users run. It links nothing heavy and hands the
// command line unchanged to one of two back ends beside it:
//   datnav-torch  every command, linked with LibTorch (DAT agents, training,
//                 image encoders), which takes about a second to load;
//   datnav-core   every command that needs no LibTorch, loaded much faster.
// A command goes to datnav-torch when it can need LibTorch: train,
// reproduce (and submit reproduce), dat-init, train-encoder, any argument naming a dat: or
// torchscript: agent or a learned detector (learned, learned:FILE), --features (cache and its Slurm
// submission), and the top-level --help (the full list of commands). `datnav version` is answered
// here. Without a LibTorch build only datnav-core exists.
//
// $DATNAV_EXECUTABLE is set to this program for the back end, so that what it
// starts later (Slurm scripts, Python tools) runs the front end again.

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>

namespace {

namespace fs = std::filesystem;

bool starts_with(std::string_view text, std::string_view prefix) {
  return text.substr(0, prefix.size()) == prefix;
}

bool needs_torch(int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return true;  // the top-level help lists every command
  const std::string_view command = argv[1];
  for (const char* torch_command :
       {"train", "reproduce", "dat-init", "train-encoder", "train-detector"})
    if (command == torch_command) return true;
  if (command == "submit" && argc > 2 && std::string_view(argv[2]) == "reproduce") return true;
  for (int i = 2; i < argc; ++i) {
    std::string_view arg = argv[i];
    if (arg == "--features" || starts_with(arg, "--features=")) return true;
    if (const auto eq = arg.find('='); starts_with(arg, "--") && eq != std::string_view::npos)
      arg = arg.substr(eq + 1);
    if (starts_with(arg, "dat:") || starts_with(arg, "torchscript:") ||
        starts_with(arg, "learned:") || arg == "learned")
      return true;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) {
    std::fprintf(stderr, "datnav: cannot find this program's path (/proc/self/exe): %s\n",
                 ec.message().c_str());
    return 1;
  }
  const fs::path core = self.parent_path() / "datnav-core";
  const fs::path torch = self.parent_path() / "datnav-torch";
#ifdef DATNAV_TORCH_VERSION
  const bool have_torch = access(torch.c_str(), X_OK) == 0;
#else
  const bool have_torch = false;  // built without LibTorch (a stale datnav-torch is ignored)
#define DATNAV_TORCH_VERSION ""
#endif
  if (argc == 2 && std::string_view(argv[1]) == "version") {
    std::printf("datnav %s\n", DATNAV_VERSION);
    if (have_torch)
      std::printf(
          "LibTorch %s, loaded only by the commands that need it (`datnav version --torch` "
          "loads it and names its devices)\n",
          DATNAV_TORCH_VERSION);
    else
      std::printf("built without LibTorch (DATNAV_WITH_TORCH=OFF)\n");
    return 0;
  }
  const bool torch_version =
      argc == 3 && std::string_view(argv[1]) == "version" && std::string_view(argv[2]) == "--torch";
  const fs::path& backend = have_torch && (torch_version || needs_torch(argc, argv)) ? torch : core;
  if (torch_version) argv[2] = nullptr;  // the back end's own `version`
  setenv("DATNAV_EXECUTABLE", self.c_str(), 1);
  execv(backend.c_str(), argv);
  std::fprintf(stderr, "datnav: cannot run %s: %s\n", backend.c_str(), std::strerror(errno));
  return 1;
}
