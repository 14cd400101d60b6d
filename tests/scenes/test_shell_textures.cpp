#include "datnav/scenes/shell_textures.h"

#include <gtest/gtest.h>

namespace datnav::scenes {
namespace {

constexpr ShellStyle kStyles[] = {ShellStyle::Planks, ShellStyle::Tiles, ShellStyle::Paint,
                                  ShellStyle::Wallpaper};

Eigen::Vector3f mean_rgb(const Texture& t) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < t.rgba.size(); i += 4) {
    for (int c = 0; c < 3; ++c) sum[c] += t.rgba[i + c];
  }
  return (sum / (255.0 * (t.rgba.size() / 4))).cast<float>();
}

TEST(ShellTextures, EveryStyleIsAnOpaqueSquareInItsColour) {
  const Eigen::Vector3f colour(0.7f, 0.55f, 0.38f);
  for (ShellStyle style : kStyles) {
    SCOPED_TRACE(std::string(shell_style_name(style)));
    const ShellTexture t = make_shell_texture(style, colour, 7);
    EXPECT_EQ(t.texture.width, kShellTextureSide);
    EXPECT_EQ(t.texture.height, kShellTextureSide);
    ASSERT_EQ(t.texture.rgba.size(), std::size_t(kShellTextureSide) * kShellTextureSide * 4);
    EXPECT_GT(t.metres, 0.5f);
    EXPECT_LE(t.metres, 2.0f);
    for (std::size_t i = 3; i < t.texture.rgba.size(); i += 4) ASSERT_EQ(t.texture.rgba[i], 255);
    // The mean stays near the colour asked for (joints and grout shift it a little) ...
    EXPECT_LT((mean_rgb(t.texture) - colour).cwiseAbs().maxCoeff(), 0.1f);
    // ... and the texture is not flat.
    int differing = 0;
    for (std::size_t i = 0; i < t.texture.rgba.size(); i += 4)
      differing += std::abs(int(t.texture.rgba[i]) - int(t.texture.rgba[0])) > 4;
    EXPECT_GT(differing, kShellTextureSide * kShellTextureSide / 20);
  }
}

TEST(ShellTextures, SameKeySameBytesOtherKeyOtherTexels) {
  const Eigen::Vector3f colour(0.85f, 0.87f, 0.9f);
  for (ShellStyle style : kStyles) {
    SCOPED_TRACE(std::string(shell_style_name(style)));
    const ShellTexture a = make_shell_texture(style, colour, 11);
    const ShellTexture b = make_shell_texture(style, colour, 11);
    const ShellTexture c = make_shell_texture(style, colour, 12);
    EXPECT_EQ(a.texture.rgba, b.texture.rgba);
    EXPECT_NE(a.texture.rgba, c.texture.rgba);
  }
}

TEST(ShellTextures, PlanarUvsFollowWorldMetres) {
  // The floor's top face (normal +y) maps (x, z), a wall facing +z maps (x, y)
  // and one facing +x maps (z, y), each in units of the texture's size and
  // offset by the piece's placement.
  MeshPart part;
  part.positions = {{1, 0, 2}, {1, 0.5f, 2}, {0.5f, 1, 3}};
  part.normals = {{0, 1, 0}, {0, 0, 1}, {-1, 0, 0}};
  planar_uvs(part, {0.5f, 0, -1}, 0.5f);
  ASSERT_EQ(part.uvs.size(), 3u);
  EXPECT_TRUE(part.uvs[0].isApprox(Eigen::Vector2f(3, 2)));
  EXPECT_TRUE(part.uvs[1].isApprox(Eigen::Vector2f(3, 1)));
  EXPECT_TRUE(part.uvs[2].isApprox(Eigen::Vector2f(4, 2)));
}

TEST(ShellTextures, StylesHaveNames) {
  EXPECT_EQ(shell_style_name(ShellStyle::Planks), "planks");
  EXPECT_EQ(shell_style_name(ShellStyle::Tiles), "tiles");
  EXPECT_EQ(shell_style_name(ShellStyle::Paint), "paint");
  EXPECT_EQ(shell_style_name(ShellStyle::Wallpaper), "wallpaper");
}

}  // namespace
}  // namespace datnav::scenes
