// Procedural textures for the room shell: wood planks, tiles, paint and
// wallpaper, drawn with OpenCV's imgproc from a counter-based RNG, so that
// the same key gives the same texels on any machine and with any --jobs.
#pragma once

#include <cstdint>
#include <string_view>

#include "datnav/assets/scene.h"

namespace datnav::scenes {

enum class ShellStyle {
  Planks,     // floor: wooden planks 0.14 m wide, staggered joints, grain
  Tiles,      // floor or wall: square tiles with grout lines
  Paint,      // wall: paint over plaster, a faint blotchy relief
  Wallpaper,  // wall: vertical stripes in two tones of the colour
};

// "planks", "tiles", "paint", "wallpaper".
std::string_view shell_style_name(ShellStyle style);

// Pixels a side of every shell texture.
inline constexpr int kShellTextureSide = 256;

struct ShellTexture {
  Texture texture;      // kShellTextureSide x kShellTextureSide, opaque
  float metres = 1.0f;  // side of the square one copy of the texture covers, m
};

// The texture of a style in base colour `rgb` (each in [0, 1]); `key` varies
// tones, joints and grain. A pure function of its arguments.
ShellTexture make_shell_texture(ShellStyle style, const Eigen::Vector3f& rgb, std::uint64_t key);

// Planar texture coordinates for a box-shaped part placed at `offset` (world
// = model position + offset): each vertex is projected along its normal's
// largest axis, in units of `metres`, so that neighbouring walls and the
// floor's tiles line up in world space.
void planar_uvs(MeshPart& part, const Eigen::Vector3f& offset, float metres);

}  // namespace datnav::scenes
