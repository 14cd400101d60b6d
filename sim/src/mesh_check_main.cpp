// datnav-mesh-check FILE: reads one mesh file with assimp as datnav's
// importer does and exits 0 when it reads cleanly, or 1 after printing
// detail::kCheckMessageMark and datnav's one-line message to stderr. Run by
// import_mesh() as a process of its own (see probe_in_child in
// mesh_import.cpp): if assimp hangs or aborts on a malformed file, this
// program is what hangs or dies.

#include <assimp/Importer.hpp>
#include <cstdio>
#include <string>

#include "mesh_read.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(
        stderr,
        "usage: %s FILE\n(reads a mesh file with assimp as datnav does; used by datnav itself)\n",
        argv[0]);
    return 2;
  }
  Assimp::Importer importer;
  datnav::detail::configure(importer);
  if (auto failed = datnav::detail::read_checked(importer, argv[1], argv[1])) {
    std::fprintf(stderr, "%s%s\n", datnav::detail::kCheckMessageMark, failed->message.c_str());
    return 1;
  }
  return 0;
}
