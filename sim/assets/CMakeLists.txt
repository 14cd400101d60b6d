# datnav_assets: the immutable Scene, the scene.json loader and mesh import
# through assimp (meshes inside zip archives included). assimp and minizip are
# private; Eigen appears in scene.h.

# How a mesh file is handed to assimp, shared by the importer and by
# datnav-mesh-check, the program the importer runs to read a file on disk in a
# process of its own first (a hang or crash in assimp ends that process).
add_library(datnav_mesh_read STATIC src/mesh_read.cpp)
target_include_directories(datnav_mesh_read PUBLIC ../base/include)
target_link_libraries(datnav_mesh_read PRIVATE datnav_warnings assimp::assimp)
add_executable(datnav-mesh-check src/mesh_check_main.cpp)
target_link_libraries(datnav-mesh-check PRIVATE datnav_warnings datnav_mesh_read assimp::assimp)
# Beside the datnav CLI, where the importer looks first.
set_target_properties(datnav-mesh-check PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
include(GNUInstallDirs)
install(TARGETS datnav-mesh-check RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/datnav)

add_library(datnav_assets
  src/scene.cpp
  src/scene_loader.cpp
  src/mesh_import.cpp
  src/zip_io.cpp
)
target_include_directories(datnav_assets PUBLIC include PRIVATE src)
target_link_libraries(datnav_assets
  PUBLIC datnav_base Eigen3::Eigen
  PRIVATE datnav_warnings datnav_mesh_read assimp::assimp PkgConfig::MINIZIP)
# Whatever links datnav_assets can import meshes.
add_dependencies(datnav_assets datnav-mesh-check)
target_compile_definitions(datnav_assets PRIVATE
  DATNAV_MESH_CHECK_BUILD_PATH="$<TARGET_FILE:datnav-mesh-check>"
  DATNAV_MESH_CHECK_INSTALL_PATH="${CMAKE_INSTALL_FULL_LIBEXECDIR}/datnav/datnav-mesh-check")
