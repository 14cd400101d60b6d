#include "datnav/scenes/shell_textures.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "datnav/base/random.h"

namespace datnav::scenes {
namespace {

constexpr int kSide = kShellTextureSide;

// Counter-based draws (the generator's own scheme): the n-th draw of a key.
struct Draws {
  std::uint64_t key;
  std::uint64_t counter = 0;
  float uniform() {
    return static_cast<float>(splitmix64(key ^ splitmix64(++counter)) >> 40) * (1.0f / 16777216.0f);
  }
  float range(float a, float b) { return a + (b - a) * uniform(); }
};

// Smooth noise in [-1, 1] that tiles: a `cells` x `cells` grid of draws,
// interpolated bilinearly (smoothstep weights) with wrap-around.
cv::Mat1f tiling_noise(Draws& draws, int cells) {
  std::vector<float> grid(static_cast<std::size_t>(cells) * cells);
  for (auto& g : grid) g = draws.range(-1.0f, 1.0f);
  cv::Mat1f out(kSide, kSide);
  const float step = static_cast<float>(cells) / kSide;
  for (int y = 0; y < kSide; ++y) {
    for (int x = 0; x < kSide; ++x) {
      const float gx = x * step, gy = y * step;
      const int x0 = static_cast<int>(gx), y0 = static_cast<int>(gy);
      float tx = gx - x0, ty = gy - y0;
      tx = tx * tx * (3 - 2 * tx);
      ty = ty * ty * (3 - 2 * ty);
      const auto at = [&](int i, int j) { return grid[(j % cells) * cells + (i % cells)]; };
      const float top = at(x0, y0) + (at(x0 + 1, y0) - at(x0, y0)) * tx;
      const float bottom = at(x0, y0 + 1) + (at(x0 + 1, y0 + 1) - at(x0, y0 + 1)) * tx;
      out(y, x) = top + (bottom - top) * ty;
    }
  }
  return out;
}

// Per-texel shade factors (1 = the base colour) -> RGBA bytes.
Texture to_texture(const cv::Mat1f& shade, const Eigen::Vector3f& rgb, Draws& draws, float grain,
                   std::string_view name) {
  Texture t;
  t.source = "datnav shell texture: " + std::string(name);
  t.width = kSide;
  t.height = kSide;
  t.rgba.resize(static_cast<std::size_t>(kSide) * kSide * 4);
  for (int y = 0; y < kSide; ++y) {
    for (int x = 0; x < kSide; ++x) {
      const float s = shade(y, x) * (1.0f + grain * draws.range(-1.0f, 1.0f));
      std::uint8_t* px = &t.rgba[(static_cast<std::size_t>(y) * kSide + x) * 4];
      for (int c = 0; c < 3; ++c) {
        px[c] = static_cast<std::uint8_t>(std::clamp(std::lround(255.0f * rgb[c] * s), 0L, 255L));
      }
      px[3] = 255;
    }
  }
  return t;
}

// Planks along u, 8 to a texture (1.12 m): each board in runs of 0.5 to 1
// texture widths with its own tone, streaks of grain along it, dark joints.
ShellTexture planks(const Eigen::Vector3f& rgb, Draws& d) {
  constexpr int kBoards = 8, kBoard = kSide / kBoards;
  cv::Mat1f shade(kSide, kSide, 1.0f);
  for (int b = 0; b < kBoards; ++b) {
    const int y0 = b * kBoard;
    // Joints: a first one anywhere, then every 128 to 256 texels (wrapping).
    std::vector<int> joints;
    const int first = static_cast<int>(d.range(0, kSide));
    joints.push_back(first);
    if (d.uniform() < 0.6f) joints.push_back((first + kSide / 2) % kSide);
    std::sort(joints.begin(), joints.end());
    std::vector<float> tone(joints.size());
    for (auto& t : tone) t = d.range(0.82f, 1.10f);
    // Grain: each texel row of the board has its own shade.
    std::vector<float> row(kBoard);
    float drift = 0;
    for (auto& r : row) {
      drift = 0.7f * drift + d.range(-0.06f, 0.06f);
      r = 1.0f + drift;
    }
    for (int x = 0; x < kSide; ++x) {
      // The run this x lies in: the last joint at or before it (wrapping).
      std::size_t run = joints.size() - 1;
      for (std::size_t j = 0; j < joints.size(); ++j) {
        if (joints[j] <= x) run = j;
      }
      for (int y = 0; y < kBoard; ++y) shade(y0 + y, x) = tone[run] * row[y];
    }
    for (int j : joints) cv::line(shade, {j, y0}, {j, y0 + kBoard - 1}, 0.55f, 1);
    cv::line(shade, {0, y0}, {kSide - 1, y0}, 0.5f, 1);
  }
  return {to_texture(shade, rgb, d, 0.03f, "planks"), 1.12f};
}

// `n` x `n` square tiles with grout 1/32 of a tile wide.
ShellTexture tiles(const Eigen::Vector3f& rgb, Draws& d, int n, float metres) {
  const int tile = kSide / n;
  const int grout = std::max(2, tile / 24);
  cv::Mat1f shade(kSide, kSide, 1.0f);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const float tone = d.range(0.94f, 1.04f);
      cv::rectangle(shade, cv::Rect(i * tile, j * tile, tile, tile), tone, cv::FILLED);
    }
  }
  // Grout lines at the tile edges (half on each side of a border, so the
  // pattern tiles).
  const float grout_shade = rgb.mean() > 0.6f ? 0.78f : 1.25f;
  for (int k = 0; k <= n; ++k) {
    const int p = k * tile;
    cv::rectangle(shade, cv::Rect(p - grout / 2, 0, grout, kSide), grout_shade, cv::FILLED);
    cv::rectangle(shade, cv::Rect(0, p - grout / 2, kSide, grout), grout_shade, cv::FILLED);
  }
  return {to_texture(shade, rgb, d, 0.015f, "tiles"), metres};
}

// Paint over plaster: blotches of +-4 % on two scales.
ShellTexture paint(const Eigen::Vector3f& rgb, Draws& d) {
  const cv::Mat1f coarse = tiling_noise(d, 4), fine = tiling_noise(d, 16);
  cv::Mat1f shade = 1.0f + 0.03f * coarse + 0.015f * fine;
  return {to_texture(shade, rgb, d, 0.01f, "paint"), 2.0f};
}

// Vertical stripes, 16 texels (5 cm) each, alternating with a darker tone,
// and a thin line between them.
ShellTexture wallpaper(const Eigen::Vector3f& rgb, Draws& d) {
  const float dark = d.range(0.80f, 0.90f);
  const cv::Mat1f fine = tiling_noise(d, 16);
  cv::Mat1f shade = 1.0f + 0.01f * fine;
  for (int x = 0; x < kSide; x += 32) {
    cv::rectangle(shade, cv::Rect(x + 16, 0, 16, kSide), dark, cv::FILLED);
    cv::line(shade, {x + 16, 0}, {x + 16, kSide - 1}, 0.7f, 1);
  }
  return {to_texture(shade, rgb, d, 0.01f, "wallpaper"), 0.8f};
}

}  // namespace

std::string_view shell_style_name(ShellStyle style) {
  switch (style) {
    case ShellStyle::Planks:
      return "planks";
    case ShellStyle::Tiles:
      return "tiles";
    case ShellStyle::Paint:
      return "paint";
    case ShellStyle::Wallpaper:
      return "wallpaper";
  }
  return "?";
}

ShellTexture make_shell_texture(ShellStyle style, const Eigen::Vector3f& rgb, std::uint64_t key) {
  Draws d{splitmix64(key ^ 0x5e11u)};
  switch (style) {
    case ShellStyle::Planks:
      return planks(rgb, d);
    case ShellStyle::Tiles:
      return tiles(rgb, d, 4, 1.2f);  // 0.3 m tiles
    case ShellStyle::Paint:
      return paint(rgb, d);
    case ShellStyle::Wallpaper:
      return wallpaper(rgb, d);
  }
  assert(false);
  return paint(rgb, d);
}

void planar_uvs(MeshPart& part, const Eigen::Vector3f& offset, float metres) {
  part.uvs.resize(part.positions.size());
  for (std::size_t v = 0; v < part.positions.size(); ++v) {
    const Eigen::Vector3f p = (part.positions[v] + offset) / metres;
    const Eigen::Vector3f n = part.normals[v].cwiseAbs();
    if (n.y() >= n.x() && n.y() >= n.z()) {
      part.uvs[v] = {p.x(), p.z()};
    } else if (n.x() >= n.z()) {
      part.uvs[v] = {p.z(), p.y()};
    } else {
      part.uvs[v] = {p.x(), p.y()};
    }
  }
}

}  // namespace datnav::scenes
