// A fixed, training-free image encoder used until a trained one is given:
// RGB -> image_channels x grid x grid features. Plain C++, no LibTorch.
//
// Each of the grid x grid cells gives 7 statistics (mean and standard deviation
// of R, G, B in [0, 1], and a constant 1); a fixed Gaussian projection (seeded,
// the same in every run) maps them to `channels` values followed by ReLU.
// It carries colour layout only: a stand-in for the paper's frozen ResNet18
// (see docs/dat.md), recorded in checkpoints as image_encoder=cell-colour.
#pragma once

#include <cstdint>
#include <vector>

namespace datnav::dat {

// `rgb` is width * height * 3 bytes, row-major; null gives all zeros.
std::vector<float> cell_colour_features(const std::uint8_t* rgb, int width, int height,
                                        int channels, int grid);

}  // namespace datnav::dat
