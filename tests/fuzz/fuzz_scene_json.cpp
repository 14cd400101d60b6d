// libFuzzer harness: scene.json text through parse_scene_json(). Mesh names
// resolve against a scratch folder holding one small OBJ (box.obj); inputs
// naming a mesh outside that folder are skipped so the fuzzer never reads the
// machine's own files.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "datnav/assets/scene_loader.h"
#include "fuzz_input.h"

namespace {

constexpr char kBoxObj[] =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "f 1 2 3 4\nf 5 8 7 6\nf 1 5 6 2\nf 2 6 7 3\nf 3 7 8 4\nf 4 8 5 1\n";

// A mesh name that stays inside the scratch folder: one plain path component.
bool local_name(const std::string& name) {
  if (name.empty() || name == "." || name == "..") return false;
  return name.find_first_of("/\\!") == std::string::npos;
}

bool meshes_are_local(const nlohmann::json& j) {
  if (j.is_object()) {
    for (const auto& [key, value] : j.items()) {
      if (key == "mesh" && value.is_string() && !local_name(value.get<std::string>())) return false;
      if (!meshes_are_local(value)) return false;
    }
  } else if (j.is_array()) {
    for (const auto& value : j)
      if (!meshes_are_local(value)) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string base_dir = [] {
    datnav::fuzz::write_input("box.obj", reinterpret_cast<const std::uint8_t*>(kBoxObj),
                              sizeof kBoxObj - 1);
    return datnav::fuzz::scratch_dir().string();
  }();
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto probe = nlohmann::json::parse(text, nullptr, false);
  if (!probe.is_discarded() && !meshes_are_local(probe)) return 0;
  auto scene = datnav::parse_scene_json(text, "scene.json", base_dir);
  if (!scene) {
    if (scene.error().message.find("scene.json") == std::string::npos)
      datnav::fuzz::invariant_failed("a scene.json error does not name the file");
    return 0;
  }
  const int objects = static_cast<int>(scene->objects.size());
  for (int i = 0; i < objects; ++i) {
    const int parent = scene->objects[i].parent;
    if (parent < -1 || parent >= objects || parent == i)
      datnav::fuzz::invariant_failed("an object's parent is out of range");
  }
  return 0;
}
