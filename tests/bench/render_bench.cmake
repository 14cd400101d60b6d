# Renderer benchmark (issue 3); included from tests/CMakeLists.txt. Not run by
# ctest: `build/tests/bench_render` prints frames per second and triangles.
add_executable(bench_render ${CMAKE_CURRENT_LIST_DIR}/bench_render.cpp)
target_link_libraries(bench_render PRIVATE datnav_warnings datnav_sim datnav_scenes
                                           benchmark::benchmark)
# DATNAV_SHARED_DIR (../shared) is set by tests/CMakeLists.txt.
target_compile_definitions(bench_render PRIVATE DATNAV_SHARED_DIR="${DATNAV_SHARED_DIR}")
