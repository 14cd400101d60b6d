// Internal, torch-free: the factories of the trained CNN encoder that
// make_image_encoder (image_encoder.cpp) dispatches to.
#pragma once

#include <memory>
#include <string>

#include "conv_stack.h"
#include "datnav/dat/image_encoder.h"

namespace datnav::dat {

// "cnn:FILE": loads FILE (cnn_encoder_net.h format); refuses a file whose
// output shape is not channels x grid x grid, naming both shapes. `spec` is
// what the encoder reports as its spec().
Expected<std::unique_ptr<ImageEncoder>> make_cnn_encoder(const std::string& file,
                                                         const std::string& spec, int channels,
                                                         int grid);
// The same on a given convolution path (conv_stack.h), not DATNAV_CONV's.
Expected<std::unique_ptr<ImageEncoder>> make_cnn_encoder_on(const std::string& file,
                                                            const std::string& spec, int channels,
                                                            int grid, ConvBackend backend);

}  // namespace datnav::dat
