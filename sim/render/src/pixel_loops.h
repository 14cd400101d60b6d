// The renderer's read-back loops over every pixel of a frame (internal to
// datnav_render): RGBA to RGB, window depth to metres, alpha codes to
// instance ids. Vectorised, with an AVX2 clone picked at load time where the
// CPU has it (pixel_loops.cpp).
#pragma once

#include <cstddef>
#include <cstdint>

namespace datnav::render {

// Alpha codes of the instance ids (INSTANCE_IN_ALPHA): id + 2, so 0..255 holds
// architecture (-2), background (-1) and objects 0..253.
constexpr int kMaxAlphaObjects = 254;
constexpr float kBackgroundAlpha = (1.0f + 0.25f) / 255.0f;  // as the shader writes codes

// RGBA rows to RGB rows (glReadPixels' own RGBA -> RGB conversion on llvmpipe
// is a generic per-pixel path, several times slower than reading RGBA).
void rgba_to_rgb(const std::uint8_t* rgba, std::uint8_t* rgb, std::size_t pixels);

// Window depth in [0, 1] to metres along the view axis, 0 where nothing was
// drawn (d = 1), for a perspective and an orthographic projection (near n, far f, m).
void perspective_depth_to_metres(float* depth, std::size_t pixels, float n, float f);
void orthographic_depth_to_metres(float* depth, std::size_t pixels, float n, float f);

// The alpha channel of RGBA rows to instance ids (code - 2).
void alpha_to_instance(const std::uint8_t* rgba, std::int32_t* instance, std::size_t pixels);

}  // namespace datnav::render
