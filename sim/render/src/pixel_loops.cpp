#include "pixel_loops.h"

#include <bit>

namespace datnav::render {

// The read-back loops run once a frame over every pixel: vectorised (GCC's -O2
// does not, and -O2 builds are the default) and with an AVX2 clone picked at
// load time where the CPU has it. Both give the same bytes as scalar code
// (the same IEEE operations on each pixel).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define DATNAV_PIXEL_LOOP \
  __attribute__((optimize("tree-vectorize"), target_clones("avx2", "default")))
#elif defined(__x86_64__) && defined(__clang__)
#define DATNAV_PIXEL_LOOP __attribute__((target_clones("avx2", "default")))
#else
#define DATNAV_PIXEL_LOOP
#endif

// RGBA rows to RGB rows (glReadPixels' own RGBA -> RGB conversion on llvmpipe
// is a generic per-pixel path, several times slower than reading RGBA).
DATNAV_PIXEL_LOOP void rgba_to_rgb(const std::uint8_t* rgba, std::uint8_t* rgb,
                                   std::size_t pixels) {
  for (std::size_t i = 0; i < pixels; ++i) {
    rgb[3 * i + 0] = rgba[4 * i + 0];
    rgb[3 * i + 1] = rgba[4 * i + 1];
    rgb[3 * i + 2] = rgba[4 * i + 2];
  }
}

// Window depth in [0, 1] to metres along the view axis, 0 where nothing was
// drawn (d = 1). The division is never by zero (its divisor lies in [2n, 2f]);
// the mask instead of a branch lets it be vectorised.
DATNAV_PIXEL_LOOP void perspective_depth_to_metres(float* depth, std::size_t pixels, float n,
                                                   float f) {
  for (std::size_t i = 0; i < pixels; ++i) {
    const float d = depth[i];
    const float metres = 2.0f * n * f / (f + n - (2.0f * d - 1.0f) * (f - n));
    const std::uint32_t keep = 0u - std::uint32_t(d < 1.0f);
    depth[i] = std::bit_cast<float>(std::bit_cast<std::uint32_t>(metres) & keep);
  }
}

DATNAV_PIXEL_LOOP void orthographic_depth_to_metres(float* depth, std::size_t pixels, float n,
                                                    float f) {
  const float scale = f - n;
  for (std::size_t i = 0; i < pixels; ++i) {
    const float d = depth[i];
    const float metres = n + d * scale;
    const std::uint32_t keep = 0u - std::uint32_t(d < 1.0f);
    depth[i] = std::bit_cast<float>(std::bit_cast<std::uint32_t>(metres) & keep);
  }
}

// The alpha channel of RGBA rows to instance ids (code - 2).
DATNAV_PIXEL_LOOP void alpha_to_instance(const std::uint8_t* rgba, std::int32_t* instance,
                                         std::size_t pixels) {
  for (std::size_t i = 0; i < pixels; ++i) instance[i] = std::int32_t(rgba[4 * i + 3]) - 2;
}

}  // namespace datnav::render
