# The datnav CLI: thin commands that parse flags into config structs.
#
# `datnav` is a small front end (frontend.cpp) that runs one of two back ends
# with the same command line: datnav-core (every command that needs no
# LibTorch; it starts in a fraction of the time) and, in LibTorch builds,
# datnav-torch (every command). Both are built from the sources below; only
# main.cpp, cmd_misc.cpp and cmd_cache.cpp differ between them
# (DATNAV_HAVE_TORCH), the rest is compiled once.
set(DATNAV_CLI_SHARED common.cpp cmd_scene.cpp cmd_eval.cpp cmd_submit.cpp
                      cmd_show.cpp  # show, video (datnav_pictures' figures and videos)
                      cmd_render.cpp  # render, topdown, egl-info
                      cmd_scenes.cpp)  # gen-scenes, scene-stats
set(DATNAV_CLI_PER_BACKEND main.cpp cmd_misc.cpp cmd_cache.cpp)
set(DATNAV_CLI_LIBS datnav_warnings datnav_env datnav_scenes datnav_eval datnav_pictures datnav_experiments CLI11::CLI11
                    nlohmann_json::nlohmann_json opencv_core opencv_imgproc)
set(DATNAV_CLI_DEFINITIONS DATNAV_VERSION="${PROJECT_VERSION}" DATNAV_HAVE_RENDER_COMMANDS=1
                           DATNAV_HAVE_SCENE_COMMANDS=1
                           # plot and report run tools/plot.py and tools/report.py from this tree.
                           DATNAV_TOOLS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

add_library(datnav_cli_shared OBJECT ${DATNAV_CLI_SHARED})
target_link_libraries(datnav_cli_shared PRIVATE ${DATNAV_CLI_LIBS})
target_compile_definitions(datnav_cli_shared PRIVATE ${DATNAV_CLI_DEFINITIONS})

add_executable(datnav-core ${DATNAV_CLI_PER_BACKEND} $<TARGET_OBJECTS:datnav_cli_shared>)
target_link_libraries(datnav-core PRIVATE ${DATNAV_CLI_LIBS})
target_compile_definitions(datnav-core PRIVATE ${DATNAV_CLI_DEFINITIONS})

add_executable(datnav frontend.cpp)
target_link_libraries(datnav PRIVATE datnav_warnings)
target_compile_definitions(datnav PRIVATE DATNAV_VERSION="${PROJECT_VERSION}")
add_dependencies(datnav datnav-core)

if(DATNAV_WITH_TORCH)
  add_executable(datnav-torch ${DATNAV_CLI_PER_BACKEND} cmd_encoder.cpp cmd_train.cpp
                              cmd_reproduce.cpp $<TARGET_OBJECTS:datnav_cli_shared>)
  target_link_libraries(datnav-torch PRIVATE ${DATNAV_CLI_LIBS} datnav_dat datnav_experiments_training)
  target_compile_definitions(datnav-torch PRIVATE ${DATNAV_CLI_DEFINITIONS} DATNAV_HAVE_TORCH=1)
  target_compile_definitions(datnav PRIVATE DATNAV_TORCH_VERSION="${DATNAV_TORCH_VERSION}")
  add_dependencies(datnav datnav-torch)
endif()
