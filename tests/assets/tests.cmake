# datnav_assets' tests; included from tests/CMakeLists.txt.
datnav_add_test(test_scene assets/test_scene.cpp)
datnav_add_test(test_zip_io assets/test_zip_io.cpp)
target_include_directories(test_zip_io PRIVATE ${PROJECT_SOURCE_DIR}/sim/assets/src)
target_link_libraries(test_zip_io PRIVATE assimp::assimp PkgConfig::MINIZIP)
datnav_add_test(test_mesh_import assets/test_mesh_import.cpp)
datnav_add_test(test_scene_loader assets/test_scene_loader.cpp)
