// Where datnav finds its helper files: the import check program
// (datnav-mesh-check) and the codec module (libdatnav_codec.so).
#pragma once

#include <string>

namespace datnav::detail {

struct HelperFile {
  const char* name;          // file name, e.g. "datnav-mesh-check"
  const char* env_var;       // its override, e.g. "DATNAV_MESH_CHECK"
  const char* build_path;    // where the build tree puts it
  const char* install_path;  // where cmake --install puts it
  int access_mode;           // what access(2) must allow: X_OK for a program, R_OK for a module
};

// $env_var if set (as given, whether or not it exists), else the first that
// exists with `access_mode` of: beside the executable or shared object this
// code is linked into (the datnav CLI, a test, the Python module), beside the
// running executable, the build tree's, the installed one. Empty when none.
std::string find_helper_file(const HelperFile& helper);

}  // namespace datnav::detail
