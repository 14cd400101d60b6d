# render, topdown and egl-info (issue 3). DATNAV_HAVE_RENDER_COMMANDS is set by
# tools/CMakeLists.txt when cmd_render.cpp exists.
target_sources(datnav PRIVATE cmd_render.cpp)
target_link_libraries(datnav PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
