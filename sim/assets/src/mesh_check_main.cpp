// datnav-mesh-check FILE...: reads mesh files with assimp as datnav's importer
// does. Run by the importer as a process of its own (precheck_meshes in
// mesh_import.cpp): if assimp hangs or aborts on a malformed file, this
// program is what hangs or dies, and the importer charges it to that file.
//
// It reports on stderr, one line each, after detail::kCheckMessageMark:
//   begin K            before reading the K-th file (0-based)
//   ok K               it read cleanly
//   fail K MESSAGE     datnav's one-line message for it
// and exits 0 once every file is reported.

#include <assimp/Importer.hpp>
#include <cstdio>
#include <string>

#include "mesh_read.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: %s FILE...\n(reads mesh files with assimp as datnav does; run by "
                 "datnav itself)\n",
                 argv[0]);
    return 2;
  }
  const char* mark = datnav::detail::kCheckMessageMark;
  for (int k = 0; k + 1 < argc; ++k) {
    std::fprintf(stderr, "%sbegin %d\n", mark, k);
    std::fflush(stderr);
    Assimp::Importer importer;
    datnav::detail::configure(importer);
    if (auto failed = datnav::detail::read_checked(importer, argv[k + 1], argv[k + 1])) {
      std::string message = failed->message;
      for (char& c : message)
        if (c == '\n' || c == '\r') c = ' ';
      std::fprintf(stderr, "%sfail %d %s\n", mark, k, message.c_str());
    } else {
      std::fprintf(stderr, "%sok %d\n", mark, k);
    }
    std::fflush(stderr);
  }
  return 0;
}
