# datnav_agent: the Agent interface and simple agents (no LibTorch). Filled by
# the episode-runner issue; for now an interface library carrying its edges.
add_library(datnav_agent INTERFACE)
target_include_directories(datnav_agent INTERFACE include)
target_link_libraries(datnav_agent INTERFACE datnav_sim)

# datnav_dat: the DAT model family (the only library that includes LibTorch).
if(DATNAV_WITH_TORCH)
  find_package(Torch REQUIRED)
  add_library(datnav_dat dat/src/torch_info.cpp)
  target_include_directories(datnav_dat PUBLIC dat/include)
  target_link_libraries(datnav_dat PUBLIC datnav_agent PRIVATE datnav_warnings ${TORCH_LIBRARIES})
  # Torch's own flags stay private: nothing outside datnav_dat sees torch headers.
  target_compile_options(datnav_dat PRIVATE ${TORCH_CXX_FLAGS})
endif()
