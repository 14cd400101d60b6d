# datnav_agent: the Agent interface and simple agents (no LibTorch).
add_library(datnav_agent src/agent.cpp)
target_include_directories(datnav_agent PUBLIC include)
target_link_libraries(datnav_agent PUBLIC datnav_env PRIVATE datnav_warnings)

# datnav_dat_config: DatConfig, its presets and the checkpoint header text
# (config_to_text / config_from_text). Plain data, no LibTorch: built in every
# configuration, so its tests and fuzz harness run without LibTorch too.
add_library(datnav_dat_config dat/src/config.cpp)
target_include_directories(datnav_dat_config PUBLIC dat/include)
target_link_libraries(datnav_dat_config PUBLIC datnav_base PRIVATE datnav_warnings datnav_render)

# datnav_dat: the DAT model family (the only library that includes LibTorch).
if(DATNAV_WITH_TORCH)
  find_package(Torch REQUIRED)
  # For `datnav version`, whose front end does not load LibTorch (tools/).
  set(DATNAV_TORCH_VERSION "${Torch_VERSION}" CACHE INTERNAL "LibTorch's version")
  add_library(datnav_dat dat/src/torch_info.cpp dat/src/blas.cpp dat/src/batched_matmul.cpp dat/src/row_gather.cpp dat/src/tomg.cpp
                         dat/src/modules.cpp dat/src/model.cpp dat/src/image_features.cpp dat/src/image_encoder.cpp
                         dat/src/dat_agent.cpp dat/src/updates.cpp dat/src/training.cpp)
  target_include_directories(datnav_dat PUBLIC dat/include)
  target_link_libraries(datnav_dat PUBLIC datnav_agent datnav_dat_config PRIVATE datnav_warnings
                                                                    ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
  # Torch's own flags stay private: nothing outside datnav_dat sees torch headers.
  target_compile_options(datnav_dat PRIVATE ${TORCH_CXX_FLAGS})
  # Image encoders, their training and TorchScript agents (docs/image-encoder.md,
  # docs/torchscript.md); builtin:NAME encoders are looked up in models/.
  target_sources(datnav_dat PRIVATE dat/src/cnn_encoder.cpp dat/src/encoder_training.cpp
                                    dat/src/torchscript_agent.cpp dat/src/detector_net.cpp
                                    dat/src/detector_training.cpp)
  # The frames' area resampling (resample_rgb): element-wise loops over a row,
  # vectorised at -O2 only with GCC's dynamic cost model (the same bits: the
  # sums keep their order, nothing is reassociated).
  set_source_files_properties(dat/src/cnn_encoder.cpp PROPERTIES
                              COMPILE_OPTIONS "-fvect-cost-model=dynamic")
  # The learned detector's and the image encoder's frames through oneDNN
  # (dat/src/conv_stack.h; libdnnl-dev, the oneDNN LibTorch itself runs on);
  # without it, LibTorch's forward.
  target_sources(datnav_dat PRIVATE dat/src/conv_stack.cpp)
  find_path(DATNAV_DNNL_INCLUDE oneapi/dnnl/dnnl.hpp)
  find_library(DATNAV_DNNL_LIBRARY dnnl)
  if(DATNAV_DNNL_INCLUDE AND DATNAV_DNNL_LIBRARY)
    target_compile_definitions(datnav_dat PRIVATE DATNAV_HAVE_DNNL)
    target_include_directories(datnav_dat PRIVATE ${DATNAV_DNNL_INCLUDE})
    target_link_libraries(datnav_dat PRIVATE ${DATNAV_DNNL_LIBRARY})
  else()
    message(STATUS "datnav: oneDNN (libdnnl-dev) missing: the detector and encoder use LibTorch's convolutions")
  endif()
  # The image attention's softmax (dat/src/softmax.h): rows in LibTorch's AVX2
  # order of operations, with SLEEF's exponential as LibTorch's (libsleef-dev);
  # without SLEEF or off x86-64, LibTorch's softmax.
  target_sources(datnav_dat PRIVATE dat/src/softmax.cpp)
  find_path(DATNAV_SLEEF_INCLUDE sleef.h)
  find_library(DATNAV_SLEEF_LIBRARY sleef)
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND DATNAV_SLEEF_INCLUDE AND DATNAV_SLEEF_LIBRARY)
    target_sources(datnav_dat PRIVATE dat/src/softmax_avx2.cpp)
    set_source_files_properties(dat/src/softmax_avx2.cpp PROPERTIES
                                COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=off")
    target_compile_definitions(datnav_dat PRIVATE DATNAV_SOFTMAX_AVX2)
    target_include_directories(datnav_dat PRIVATE ${DATNAV_SLEEF_INCLUDE})
    target_link_libraries(datnav_dat PRIVATE ${DATNAV_SLEEF_LIBRARY})
  else()
    message(STATUS "datnav: SLEEF (libsleef-dev) or x86-64 missing: the attention uses LibTorch's softmax")
  endif()
endif()
