# EGL renderer, sensors, pixel visibility and the detector model (issue 3).
# libEGL is opened at run time (dlopen) and GL entry points come from
# eglGetProcAddress, so only the EGL/GL headers are needed at build time.
find_path(DATNAV_EGL_INCLUDE_DIR EGL/egl.h REQUIRED)
find_path(DATNAV_GLCOREARB_INCLUDE_DIR GL/glcorearb.h REQUIRED)
target_sources(datnav_sim PRIVATE
  src/render/egl_context.cpp
  src/render/renderer.cpp
  src/render/closed_surface.cpp
  src/render/pixel_visibility.cpp
  src/render/detector.cpp
)
target_include_directories(datnav_sim PRIVATE src/render ${DATNAV_EGL_INCLUDE_DIR}
                                              ${DATNAV_GLCOREARB_INCLUDE_DIR})
target_link_libraries(datnav_sim PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
