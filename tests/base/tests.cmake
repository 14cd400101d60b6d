# datnav_base's tests; included from tests/CMakeLists.txt, which defines
# datnav_add_test(). Paths are relative to tests/.
datnav_add_test(test_categories base/test_categories.cpp)
datnav_add_test(test_hash base/test_hash.cpp)
datnav_add_test(test_protocol base/test_protocol.cpp)
datnav_add_test(test_worker_pool base/test_worker_pool.cpp)
# Checked writes and range-checked JSON (issue 10).
datnav_add_test(test_file_io base/test_file_io.cpp)
datnav_add_test(test_json_checked base/test_json_checked.cpp)
# The codec module and its loader (issue 13); included from tests/CMakeLists.txt.
datnav_add_test(test_helper_files base/test_helper_files.cpp)
datnav_add_test(test_image_codec base/test_image_codec.cpp ${CMAKE_DL_LIBS})
datnav_add_test(test_codec_module base/test_codec_module.cpp ${CMAKE_DL_LIBS})
target_include_directories(test_codec_module PRIVATE ${PROJECT_SOURCE_DIR}/sim/base/src/io)
target_compile_definitions(test_codec_module PRIVATE DATNAV_CODEC_MODULE="$<TARGET_FILE:datnav_codec>")
add_dependencies(test_codec_module datnav_codec)

# The CLI starts without OpenCV's imgcodecs and videoio (the 230 libraries
# they pull in), and a missing module is one clear message and exit 1 for a
# command that renders textures; scene-info decodes none and never needs it.
if(TARGET datnav-core)
  add_test(NAME codec_not_linked_at_start_up
           COMMAND bash -c "out=$(ldd $<TARGET_FILE:datnav-core>) || exit 1; \
             echo \"$out\" | wc -l; ! echo \"$out\" | grep -E 'libopencv_(imgcodecs|videoio)|libgdal|libavcodec'")
  add_test(NAME codec_missing_module_cli
           COMMAND bash -c "\
             out=$(DATNAV_CODEC=/no/such/libdatnav_codec.so $<TARGET_FILE:datnav> \
                   render ${DATNAV_SHARED_DIR}/assets/chair.glb --pose 0,0,0,0 2>&1); \
             rc=$?; echo \"$out\"; [ $rc -eq 1 ] && [ $(echo \"$out\" | wc -l) -eq 1 ] && \
             echo \"$out\" | grep -q 'chair.glb: its textures cannot be decoded: .*set DATNAV_CODEC to its path' && \
             DATNAV_CODEC=/no/such/libdatnav_codec.so $<TARGET_FILE:datnav> \
                   scene-info ${DATNAV_SHARED_DIR}/assets/chair.glb >/dev/null")
endif()
# The C allocator's settings (datnav/base/heap.h); each test in its own process.
datnav_add_test(test_heap base/test_heap.cpp)
