# The datnav CLI: thin commands that parse flags into config structs.
add_executable(datnav main.cpp common.cpp cmd_scene.cpp cmd_misc.cpp cmd_eval.cpp
                      cmd_cache.cpp cmd_submit.cpp)
target_link_libraries(datnav PRIVATE datnav_warnings datnav_sim datnav_scenes datnav_eval CLI11::CLI11
                                     nlohmann_json::nlohmann_json)
target_compile_definitions(datnav PRIVATE DATNAV_VERSION="${PROJECT_VERSION}")
target_sources(datnav PRIVATE cmd_show.cpp)  # show, video (datnav_eval's figures and videos)
# plot and report run tools/plot.py and tools/report.py from this source tree.
target_compile_definitions(datnav PRIVATE DATNAV_TOOLS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
if(DATNAV_WITH_TORCH)
  target_link_libraries(datnav PRIVATE datnav_dat)
  target_sources(datnav PRIVATE cmd_encoder.cpp)
  target_sources(datnav PRIVATE cmd_train.cpp cmd_reproduce.cpp)
  target_compile_definitions(datnav PRIVATE DATNAV_HAVE_TORCH=1)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_render.cpp)
  target_compile_definitions(datnav PRIVATE DATNAV_HAVE_RENDER_COMMANDS=1)
endif()
include(render.cmake OPTIONAL)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_scenes.cpp)
  target_compile_definitions(datnav PRIVATE DATNAV_HAVE_SCENE_COMMANDS=1)
endif()
include(scenes.cmake OPTIONAL)
