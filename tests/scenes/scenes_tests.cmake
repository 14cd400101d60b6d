# Scene library tests (included from tests/CMakeLists.txt).
datnav_add_test(test_asset_pack scenes/test_asset_pack.cpp)
