#pragma once
// How datnav hands a mesh file to assimp, shared by the importer
// (mesh_import.cpp) and by the import check program (mesh_check_main.cpp),
// which reads a file on disk in a process of its own first so that an assimp
// hang or crash on a malformed file cannot take the caller down.

#include <optional>
#include <string>

#include "datnav/base/expected.h"

namespace Assimp {
class Importer;
}

namespace datnav::detail {

// Sets the importer's properties (points and lines are dropped).
void configure(Assimp::Importer& importer);

// Reads `file` (a path, or a name inside the importer's IO system; named
// `path` in messages) with `importer`, refuses what assimp's post-processing
// would trip over (empty faces, out-of-range indices, non-finite vertices) and
// post-processes it. Nullopt on success; the scene is then importer.GetScene().
std::optional<Error> read_checked(Assimp::Importer& importer, const std::string& file,
                                  const std::string& path);

// Marks the start of the check program's own one-line message on its stderr,
// after anything assimp printed there (ASCII record separator + "datnav:").
inline constexpr const char* kCheckMessageMark = "\036datnav:";

}  // namespace datnav::detail
