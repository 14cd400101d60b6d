// The codec module through its loader: real textures, PNG and JPEG round
// trips, an MP4, and the one message a missing module gives.
#include "datnav/base/image_codec.h"

#include <gtest/gtest.h>

#include <dlfcn.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "datnav/assets/mesh_import.h"
#include "test_files.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

// A width x height BGR test pattern, rows `stride` bytes apart (padding 0xAB).
std::vector<unsigned char> pattern(int width, int height, int channels, std::size_t stride) {
  std::vector<unsigned char> pixels(stride * height, 0xAB);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c)
        pixels[y * stride + x * channels + c] = static_cast<unsigned char>(x * 7 + y * 13 + c * 50);
  return pixels;
}

// Tightly packed 8-bit BGR.
ImageView image_view_of(const unsigned char* data, int width, int height) {
  return {data, width, height, 3, 1, std::size_t(width) * 3};
}

TEST(ImageCodec, DecodesASweetHome3DJpegTextureInsideItsZip) {
  const std::string obj =
      "/usr/share/sweethome3d/furniture/KatorLegaz.sh3f!/katorlegaz/newspaper/newspaper.obj";
  if (!fs::exists("/usr/share/sweethome3d/furniture/KatorLegaz.sh3f"))
    GTEST_SKIP() << "sweethome3d-furniture is not installed";
  auto model = import_mesh(obj, {});
  ASSERT_TRUE(model.ok()) << model.error().message;
  ASSERT_EQ(model->textures.size(), 1u);
  const Texture& t = model->textures[0];
  EXPECT_EQ(t.source,
            "/usr/share/sweethome3d/furniture/KatorLegaz.sh3f!/katorlegaz/newspaper/Newspaper.jpg");
  // The file's JPEG header: 256 x 231, 3 components (opaque RGBA after decoding).
  EXPECT_EQ(t.width, 256);
  EXPECT_EQ(t.height, 231);
  ASSERT_EQ(t.rgba.size(), std::size_t(256) * 231 * 4);
  double mean = 0;
  bool opaque = true;
  for (std::size_t i = 0; i < t.rgba.size(); i += 4) {
    opaque &= t.rgba[i + 3] == 255;
    mean += t.rgba[i] + t.rgba[i + 1] + t.rgba[i + 2];
  }
  EXPECT_TRUE(opaque);
  mean /= 3.0 * 256 * 231;
  EXPECT_GT(mean, 40);  // a newspaper page: mostly light, not a blank decode
  EXPECT_LT(mean, 250);
}

TEST(ImageCodec, PngRoundTripKeepsEveryPixel) {
  for (const int channels : {1, 3, 4}) {
    const int width = 37, height = 21;
    const std::size_t stride = width * channels + 5;  // padded rows
    const auto pixels = pattern(width, height, channels, stride);
    ImageView view{pixels.data(), width, height, channels, 1, stride};
    std::vector<unsigned char> png;
    auto encoded = encode_image(view, ".png", png);
    ASSERT_TRUE(encoded.ok()) << encoded.error().message;
    ASSERT_TRUE(*encoded);
    ASSERT_GT(png.size(), 8u);
    EXPECT_EQ(std::memcmp(png.data(), "\x89PNG\r\n\x1a\n", 8), 0);
    RgbaImage back;
    auto decoded = decode_image_rgba(png.data(), png.size(), back);
    ASSERT_TRUE(decoded.ok()) << decoded.error().message;
    ASSERT_TRUE(*decoded);
    ASSERT_EQ(back.width, width);
    ASSERT_EQ(back.height, height);
    ASSERT_EQ(back.rgba.size(), std::size_t(width) * height * 4);
    int wrong = 0;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const unsigned char* in = &pixels[y * stride + x * channels];
        const unsigned char* out = &back.rgba[(std::size_t(y) * width + x) * 4];
        // BGR(A) in, RGBA out; grey is copied to R, G and B.
        const unsigned char r = channels == 1 ? in[0] : in[2], b = in[0];
        const unsigned char g = channels == 1 ? in[0] : in[1];
        const unsigned char a = channels == 4 ? in[3] : 255;
        wrong += out[0] != r || out[1] != g || out[2] != b || out[3] != a;
      }
    }
    EXPECT_EQ(wrong, 0) << channels << " channels";
  }
}

TEST(ImageCodec, SixteenBitPngKeepsItsSamplesAndDecodesToEightBits) {
  const int width = 5, height = 3;
  std::vector<std::uint16_t> depth(width * height);
  for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = static_cast<std::uint16_t>(i * 4000);
  ImageView view{depth.data(), width, height, 1, 2, width * sizeof(std::uint16_t)};
  std::vector<unsigned char> png;
  auto encoded = encode_image(view, ".png", png);
  ASSERT_TRUE(encoded.ok() && *encoded);
  // IHDR: bit depth 16, colour type 0 (grey).
  ASSERT_GT(png.size(), 26u);
  EXPECT_EQ(png[24], 16);
  EXPECT_EQ(png[25], 0);
  RgbaImage back;
  ASSERT_TRUE(*decode_image_rgba(png.data(), png.size(), back));
  ASSERT_EQ(back.width, width);
  for (std::size_t i = 0; i < depth.size(); ++i)  // rounded (half to even): within 0.5
    EXPECT_LE(std::abs(back.rgba[i * 4] - depth[i] / 256.0), 0.5) << i;
}

TEST(ImageCodec, JpegRoundTripIsClose) {
  const int width = 64, height = 48;
  std::vector<unsigned char> pixels(width * height * 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < 3; ++c)
        pixels[(y * width + x) * 3 + c] = static_cast<unsigned char>(40 + x * 2 + c * 30);
  std::vector<unsigned char> jpeg;
  ASSERT_TRUE(*encode_image(image_view_of(pixels.data(), width, height), ".jpg", jpeg));
  ASSERT_GT(jpeg.size(), 3u);
  EXPECT_EQ(jpeg[0], 0xFF);
  EXPECT_EQ(jpeg[1], 0xD8);
  RgbaImage back;
  ASSERT_TRUE(*decode_image_rgba(jpeg.data(), jpeg.size(), back));
  ASSERT_EQ(back.width, width);
  ASSERT_EQ(back.height, height);
  double error = 0;
  for (int i = 0; i < width * height; ++i)
    for (int c = 0; c < 3; ++c) error += std::abs(back.rgba[i * 4 + c] - pixels[i * 3 + 2 - c]);
  EXPECT_LT(error / (width * height * 3), 4.0);
}

TEST(ImageCodec, BytesThatAreNoImageAreFalseNotAnError) {
  const std::string junk = "this is not an image";
  RgbaImage image;
  auto decoded = decode_image_rgba(junk.data(), junk.size(), image);
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  EXPECT_FALSE(*decoded);
  EXPECT_EQ(image.width, 0);
  EXPECT_TRUE(image.rgba.empty());
  auto empty = decode_image_rgba(nullptr, 0, image);
  ASSERT_TRUE(empty.ok());
  EXPECT_FALSE(*empty);
}

TEST(ImageCodec, AnUnknownExtensionIsOpenCVsMessage) {
  const std::vector<unsigned char> pixels(4 * 4 * 3, 128);
  std::vector<unsigned char> bytes;
  auto encoded = encode_image(image_view_of(pixels.data(), 4, 4), ".nosuchformat", bytes);
  // cv::imencode throws "could not find encoder for the specified extension".
  ASSERT_FALSE(encoded.ok());
  EXPECT_NE(encoded.error().message.find("encoder"), std::string::npos) << encoded.error().message;
  EXPECT_TRUE(bytes.empty());
}

TEST(ImageCodec, VideoWriterWritesAnMp4) {
  const auto dir = testing::temp_folder();
  const std::string path = (dir / "clip.mp4").string();
  const int width = 64, height = 48;
  VideoWriter writer;
  bool opened = false;
  for (const char* fourcc : {"avc1", "mp4v"}) {
    auto ok = writer.open(path, fourcc, 4, width, height);
    ASSERT_TRUE(ok.ok()) << ok.error().message;
    if ((opened = *ok)) break;
  }
  ASSERT_TRUE(opened) << "neither avc1 nor mp4v: OpenCV without FFmpeg?";
  ASSERT_TRUE(writer.is_open());
  std::vector<unsigned char> frame(width * height * 3);
  for (int k = 0; k < 8; ++k) {
    std::fill(frame.begin(), frame.end(), static_cast<unsigned char>(k * 30));
    writer.write(image_view_of(frame.data(), width, height));
  }
  VideoWriter moved = std::move(writer);
  EXPECT_FALSE(writer.is_open());  // NOLINT(bugprone-use-after-move): moved-from state is defined
  EXPECT_TRUE(moved.is_open());
  moved.release();
  EXPECT_FALSE(moved.is_open());
  EXPECT_GT(fs::file_size(path), 200u);
  // No encoder of that name: false, no Error.
  auto unknown = moved.open((dir / "x.mp4").string(), "zzzz", 4, width, height);
  ASSERT_TRUE(unknown.ok()) << unknown.error().message;
  EXPECT_FALSE(*unknown);
  EXPECT_FALSE(moved.is_open());
  fs::remove_all(dir);
}

// The module is loaded once per process: each of these runs in a fresh one
// (GoogleTest's "threadsafe" death tests re-run this executable) with
// $DATNAV_CODEC set, prints what every entry point said and exits 3 when
// they all said the same.
[[noreturn]] void report_with_codec(const std::string& module) {
  setenv("DATNAV_CODEC", module.c_str(), 1);
  const auto loaded = load_image_codec();
  const std::vector<unsigned char> pixels(4 * 4 * 3, 0);
  std::vector<unsigned char> bytes;
  const auto encoded = encode_image(image_view_of(pixels.data(), 4, 4), ".png", bytes);
  RgbaImage image;
  const auto decoded = decode_image_rgba(pixels.data(), pixels.size(), image);
  VideoWriter writer;
  const auto video = writer.open("/tmp/never.mp4", "mp4v", 4, 4, 4);
  const auto chair = import_mesh(std::string(DATNAV_SHARED_DIR) + "/assets/chair.glb", {});
  if (loaded || encoded || decoded || video || chair) std::_Exit(1);
  const std::string message = loaded.error().message;
  if (encoded.error().message != message || decoded.error().message != message ||
      video.error().message != message)
    std::_Exit(2);
  std::fprintf(stderr, "codec: %s\nchair: %s\n", message.c_str(), chair.error().message.c_str());
  std::fflush(stderr);
  std::_Exit(3);
}

class ImageCodecMissing : public ::testing::Test {
 protected:
  void SetUp() override { GTEST_FLAG_SET(death_test_style, "threadsafe"); }
};

TEST_F(ImageCodecMissing, ANonexistentFileIsOneClearMessage) {
  EXPECT_EXIT(report_with_codec("/no/such/dir/libdatnav_codec.so"), ::testing::ExitedWithCode(3),
              "codec: datnav's image and video codec module libdatnav_codec.so is not at "
              "/no/such/dir/libdatnav_codec.so, where DATNAV_CODEC points \\(set DATNAV_CODEC to "
              "its path, or unset it\\)\nchair: .*/assets/chair.glb: its textures cannot be "
              "decoded: datnav's image and video codec module libdatnav_codec.so is not at "
              "/no/such/dir/libdatnav_codec.so");
}

TEST_F(ImageCodecMissing, AFileThatIsNoLibrarySaysWhyDlopenFailed) {
  const auto dir = testing::temp_folder();
  testing::write_file(dir / "libdatnav_codec.so", "not an ELF file\n");
  EXPECT_EXIT(report_with_codec((dir / "libdatnav_codec.so").string()),
              ::testing::ExitedWithCode(3),
              "codec: datnav's image and video codec module libdatnav_codec.so at "
              ".*/libdatnav_codec.so cannot be loaded: .*; it needs OpenCV's libopencv-imgcodecs "
              "and libopencv-videoio \\(tools/install-deps.sh\\) \\(set DATNAV_CODEC to the path "
              "of libdatnav_codec.so\\)");
}

TEST_F(ImageCodecMissing, ALibraryWithoutTheEntryPointIsNotTheModule) {
  Dl_info libc{};
  ASSERT_TRUE(dladdr(reinterpret_cast<void*>(&std::abort), &libc) && libc.dli_fname);
  EXPECT_EXIT(report_with_codec(libc.dli_fname), ::testing::ExitedWithCode(3),
              "codec: .*libc.* is not datnav's image and video codec module libdatnav_codec.so "
              "\\(it has no datnav_codec_api\\) \\(set DATNAV_CODEC to the path of "
              "libdatnav_codec.so\\)");
}

}  // namespace
}  // namespace datnav
