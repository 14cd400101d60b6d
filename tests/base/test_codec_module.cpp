// libdatnav_codec.so on its own, through its C interface (codec_abi.h), as
// a program built apart from it would see it.
#include <gtest/gtest.h>

#include <dlfcn.h>

#include <cstring>
#include <string>
#include <vector>

#include "codec_abi.h"

namespace datnav {
namespace {

void append(void* context, const unsigned char* bytes, std::size_t size) {
  auto& out = *static_cast<std::vector<unsigned char>*>(context);
  out.insert(out.end(), bytes, bytes + size);
}

class CodecModule : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    library_ = dlopen(DATNAV_CODEC_MODULE, RTLD_NOW | RTLD_LOCAL);
    ASSERT_NE(library_, nullptr) << dlerror();
    const auto entry =
        reinterpret_cast<const DatnavCodecApi* (*)()>(dlsym(library_, kDatnavCodecEntryPoint));
    ASSERT_NE(entry, nullptr);
    api_ = entry();
    ASSERT_NE(api_, nullptr);
  }
  static void* library_;
  static const DatnavCodecApi* api_;
};
void* CodecModule::library_ = nullptr;
const DatnavCodecApi* CodecModule::api_ = nullptr;

TEST_F(CodecModule, ExportsOneVersionedEntryPoint) {
  EXPECT_EQ(api_->abi_version, kDatnavCodecAbiVersion);
  for (auto* fn :
       {reinterpret_cast<void*>(api_->decode_rgba), reinterpret_cast<void*>(api_->encode),
        reinterpret_cast<void*>(api_->video_open), reinterpret_cast<void*>(api_->video_write),
        reinterpret_cast<void*>(api_->video_close)})
    EXPECT_NE(fn, nullptr);
}

TEST_F(CodecModule, EncodesAndDecodesThroughCallbacks) {
  const unsigned char bgra[2 * 2 * 4] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  const DatnavCodecImage image{bgra, 2, 2, 4, 1, 8};
  std::vector<unsigned char> png;
  char error[128] = "untouched";
  ASSERT_EQ(api_->encode(&image, ".png", append, &png, error, sizeof error), 1);
  EXPECT_STREQ(error, "untouched");
  int width = 0, height = 0;
  std::vector<unsigned char> rgba;
  ASSERT_EQ(api_->decode_rgba(png.data(), png.size(), &width, &height, append, &rgba), 1);
  EXPECT_EQ(width, 2);
  EXPECT_EQ(height, 2);
  const std::vector<unsigned char> expected = {3,  2,  1, 4,  7,  6,  5,  8,
                                               11, 10, 9, 12, 15, 14, 13, 16};
  EXPECT_EQ(rgba, expected);
}

TEST_F(CodecModule, FailuresAreReturnedNotThrown) {
  int width = -1, height = -1;
  std::vector<unsigned char> out;
  const unsigned char junk[] = "GIF89a but not really";
  EXPECT_EQ(api_->decode_rgba(junk, sizeof junk, &width, &height, append, &out), 0);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(width, -1);
  const unsigned char grey[4] = {0, 64, 128, 255};
  const DatnavCodecImage image{grey, 2, 2, 1, 1, 2};
  // An OpenCV exception comes back as -1 and its message, cut to the buffer.
  char error[16];
  std::memset(error, 'x', sizeof error);
  EXPECT_EQ(api_->encode(&image, ".nosuchformat", append, &out, error, sizeof error), -1);
  EXPECT_EQ(std::strlen(error), sizeof error - 1);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(api_->video_open("/no/such/dir/x.mp4", "mp4v", 4, 16, 16), nullptr);
}

}  // namespace
}  // namespace datnav
