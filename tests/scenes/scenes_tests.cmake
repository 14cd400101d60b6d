# Scene library tests (included from tests/CMakeLists.txt).
datnav_add_test(test_asset_pack scenes/test_asset_pack.cpp)
datnav_add_test(test_builtin_geometry scenes/test_builtin_geometry.cpp)
target_include_directories(test_builtin_geometry PRIVATE ${PROJECT_SOURCE_DIR}/scenes/src)
datnav_add_test(test_shell_textures scenes/test_shell_textures.cpp)
datnav_add_test(test_room_generator scenes/test_room_generator.cpp)
target_link_libraries(test_room_generator PRIVATE nlohmann_json::nlohmann_json)
datnav_add_test(test_apartment_generator scenes/test_apartment_generator.cpp)
target_link_libraries(test_apartment_generator PRIVATE nlohmann_json::nlohmann_json)
add_test(NAME scenes_cli_end_to_end
         COMMAND ${CMAKE_COMMAND} -E env DATNAV=$<TARGET_FILE:datnav>
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/scenes/test_scenes_cli.sh)
datnav_add_test(test_library scenes/test_library.cpp)
