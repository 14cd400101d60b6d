# datnav_render: the EGL context, the renderer and its sensors, pixel
# visibility and the detector model (issue 3). libEGL is opened at run time
# (dlopen) and GL entry points come from eglGetProcAddress, so only the EGL/GL
# headers are needed at build time; no GL type appears in a public header.
find_path(DATNAV_EGL_INCLUDE_DIR EGL/egl.h REQUIRED)
find_path(DATNAV_GLCOREARB_INCLUDE_DIR GL/glcorearb.h REQUIRED)
add_library(datnav_render
  src/egl_context.cpp
  src/renderer.cpp
  src/pixel_loops.cpp
  src/camera_math.cpp
  src/closed_surface.cpp
  src/pixel_visibility.cpp
  src/detector.cpp
)
target_include_directories(datnav_render PUBLIC include
  PRIVATE src ${DATNAV_EGL_INCLUDE_DIR} ${DATNAV_GLCOREARB_INCLUDE_DIR})
target_link_libraries(datnav_render
  PUBLIC datnav_nav
  PRIVATE datnav_warnings ${CMAKE_DL_LIBS} Threads::Threads)
