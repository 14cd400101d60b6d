#include "zip_io.h"

#include <gtest/gtest.h>
#include <minizip/zip.h>

#include "datnav/assets/mesh_import.h"
#include "test_files.h"

namespace datnav {
namespace {

void write_zip(const std::filesystem::path& zip_path,
               const std::vector<std::pair<std::string, std::string>>& files) {
  zipFile zip = zipOpen64(zip_path.c_str(), 0);
  ASSERT_NE(zip, nullptr);
  for (const auto& [name, text] : files) {
    ASSERT_EQ(zipOpenNewFileInZip64(zip, name.c_str(), nullptr, nullptr, 0, nullptr, 0, nullptr,
                                    Z_DEFLATED, Z_DEFAULT_COMPRESSION, 0),
              ZIP_OK);
    ASSERT_EQ(zipWriteInFileInZip(zip, text.data(), static_cast<unsigned>(text.size())), ZIP_OK);
    zipCloseFileInZip(zip);
  }
  zipClose(zip, nullptr);
}

TEST(ZipIo, NormalisesPaths) {
  EXPECT_EQ(detail::normalise_zip_path("/a/./b/../c.obj"), "a/c.obj");
  EXPECT_EQ(detail::normalise_zip_path("a\\b\\c.mtl"), "a/b/c.mtl");
  EXPECT_EQ(detail::normalise_zip_path("../x"), "x");
}

TEST(ZipIo, ReadsEntriesCaseInsensitively) {
  const auto dir = testing::temp_folder();
  write_zip(dir / "pack.zip", {{"Models/Cube.OBJ", "v 0 0 0\n"}, {"readme.txt", "hello"}});
  detail::ZipIOSystem zip((dir / "pack.zip").string());
  ASSERT_TRUE(zip.is_open());
  EXPECT_TRUE(zip.Exists("models/cube.obj"));
  EXPECT_TRUE(zip.Exists("/Models/./Cube.OBJ"));
  EXPECT_FALSE(zip.Exists("models/other.obj"));
  std::vector<char> bytes;
  ASSERT_TRUE(zip.read("README.TXT", bytes));
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "hello");
  Assimp::IOStream* stream = zip.Open("readme.txt");
  ASSERT_NE(stream, nullptr);
  EXPECT_EQ(stream->FileSize(), 5u);
  char buffer[8] = {};
  EXPECT_EQ(stream->Read(buffer, 1, 8), 5u);
  zip.Close(stream);
}

TEST(ZipIo, MeshAndMaterialLoadFromInsideAnArchive) {
  const auto dir = testing::temp_folder();
  write_zip(dir / "pack.zip", {{"furniture/cube/cube.mtl", "newmtl green\nKd 0 1 0\n"},
                               {"furniture/cube/cube.obj",
                                "mtllib cube.mtl\nusemtl green\nv 0 0 0\nv 2 0 0\nv 2 0 3\nv 0 0 "
                                "3\nv 0 1 0\nf 1 2 3 4\nf 1 2 5\n"}});
  auto model = import_mesh((dir / "pack.zip").string() + "!/furniture/cube/cube.obj", {});
  ASSERT_TRUE(model.ok()) << model.error().message;
  EXPECT_EQ(model->model.triangle_count(), 3u);
  EXPECT_NEAR(model->model.bounds.sizes().x(), 2.0f, 1e-6);
  EXPECT_NEAR(model->model.bounds.sizes().z(), 3.0f, 1e-6);
  bool green = false;
  for (const auto& m : model->materials)
    green |= m.base_color.isApprox(Eigen::Vector4f(0, 1, 0, 1));
  EXPECT_TRUE(green) << "the MTL inside the archive was not read";
  auto missing = import_mesh((dir / "pack.zip").string() + "!/nothing.obj", {});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("no such file inside the archive"), std::string::npos);
}

}  // namespace
}  // namespace datnav
