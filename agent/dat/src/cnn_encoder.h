// Internal, torch-free: the factories of the trained CNN encoder that
// make_image_encoder (image_encoder.cpp) dispatches to.
#pragma once

#include <memory>
#include <string>

#include "datnav/dat/image_encoder.h"

namespace datnav::dat {

// "cnn:FILE": loads FILE (cnn_encoder_net.h format); refuses a file whose
// output shape is not channels x grid x grid, naming both shapes. `spec` is
// what the encoder reports as its spec().
Expected<std::unique_ptr<ImageEncoder>> make_cnn_encoder(const std::string& file,
                                                         const std::string& spec, int channels,
                                                         int grid);

}  // namespace datnav::dat
