# datnav_render's tests (issue 3); included from tests/CMakeLists.txt, which
# defines datnav_add_test(). Paths are relative to this file, whoever includes it.
set(DATNAV_RENDER_TEST_DIR ${CMAKE_CURRENT_LIST_DIR})
datnav_add_test(test_egl_context ${DATNAV_RENDER_TEST_DIR}/test_egl_context.cpp)
datnav_add_test(test_renderer ${DATNAV_RENDER_TEST_DIR}/test_renderer.cpp)
datnav_add_test(test_closed_surface ${DATNAV_RENDER_TEST_DIR}/test_closed_surface.cpp)
target_include_directories(test_closed_surface PRIVATE ${PROJECT_SOURCE_DIR}/sim/render/src)
datnav_add_test(test_detector ${DATNAV_RENDER_TEST_DIR}/test_detector.cpp)
datnav_add_test(test_pixel_visibility ${DATNAV_RENDER_TEST_DIR}/test_pixel_visibility.cpp)

# Without an EGL vendor library `datnav render` must exit non-zero with the
# diagnostic (not crash): point glvnd at an empty vendor directory.
if(TARGET datnav)
  set(DATNAV_EMPTY_EGL_VENDORS ${CMAKE_CURRENT_BINARY_DIR}/empty_egl_vendor.d)
  file(MAKE_DIRECTORY ${DATNAV_EMPTY_EGL_VENDORS})
  set(DATNAV_NO_EGL_SCENE ${CMAKE_CURRENT_BINARY_DIR}/render_without_egl_scene)
  add_test(NAME render_without_egl
           COMMAND bash -c "\
             $<TARGET_FILE:datnav> make-scene --out ${DATNAV_NO_EGL_SCENE} >/dev/null || exit 1; \
             out=$(__EGL_VENDOR_LIBRARY_DIRS=${DATNAV_EMPTY_EGL_VENDORS} $<TARGET_FILE:datnav> \
                   render ${DATNAV_NO_EGL_SCENE} --pose 3,4.5,270,0 --rgb ${DATNAV_NO_EGL_SCENE}/x.png 2>&1); \
             rc=$?; echo \"$out\"; \
             [ $rc -eq 1 ] && echo \"$out\" | grep -q 'no EGL vendor file' && \
             [ ! -e ${DATNAV_NO_EGL_SCENE}/x.png ]")
  set_tests_properties(render_without_egl PROPERTIES TIMEOUT 120)
endif()
