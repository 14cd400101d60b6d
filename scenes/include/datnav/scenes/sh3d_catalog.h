// Sweet Home 3D furniture catalogues (Debian package sweethome3d-furniture):
// each .sh3f archive is a zip holding OBJ + MTL + textures and a
// PluginFurnitureCatalog.properties listing every model with its name,
// category, size in centimetres, creator and licence.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "datnav/assets/mesh_import.h"
#include "datnav/base/expected.h"

namespace datnav::scenes {

inline constexpr const char* kSh3dFurnitureDir = "/usr/share/sweethome3d/furniture";

struct CatalogEntry {
  std::string archive;  // path of the .sh3f file
  int number = 0;       // the "#N" of the properties file
  std::string id;
  std::string name;      // e.g. "Toaster"
  std::string category;  // Sweet Home 3D's category, e.g. "Kitchen"
  std::string model;     // path inside the archive, e.g. "scopia/toaster/toaster.obj"
  float width_cm = 0;    // along x
  float depth_cm = 0;    // along z
  float height_cm = 0;   // along y
  Eigen::Matrix3f model_rotation = Eigen::Matrix3f::Identity();
  std::string creator;
  std::string license;  // the catalogue's licence line

  // "ARCHIVE!/inner/path.obj", for import_mesh().
  std::string mesh_path() const;
  // Import options that reproduce Sweet Home 3D's placement: modelRotation,
  // resized to width x height x depth (cm -> m), pivot at the base centre.
  ImportOptions import_options() const;
  Eigen::Vector3f size_m() const { return Eigen::Vector3f(width_cm, height_cm, depth_cm) / 100.0f; }
};

// Reads the catalogue of one archive; fails naming the archive when it is not
// a zip, has no catalogue, or an entry lacks its model or size.
Expected<std::vector<CatalogEntry>> read_sh3d_catalog(const std::string& archive);

// The .sh3f archives of a folder (default: the Debian package's), sorted.
std::vector<std::string> sh3d_archives(const std::string& folder = kSh3dFurnitureDir);

// Parses Java .properties text (comments, continuations, \uXXXX escapes) into
// key -> value pairs in file order.
std::vector<std::pair<std::string, std::string>> parse_properties(const std::string& text);

}  // namespace datnav::scenes
