// Where datnav finds datnav-mesh-check and libdatnav_codec.so.
#include "datnav/base/helper_files.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "test_files.h"

namespace datnav::detail {
namespace {

namespace fs = std::filesystem;

constexpr const char* kVar = "DATNAV_TEST_HELPER_FILE";

class HelperFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    unsetenv(kVar);
    dir_ = testing::temp_folder();
    testing::write_file(dir_ / "build" / "helper", "#!/bin/sh\n");
    testing::write_file(dir_ / "install" / "helper", "#!/bin/sh\n");
    fs::permissions(dir_ / "build" / "helper", fs::perms::owner_all);
    fs::permissions(dir_ / "install" / "helper", fs::perms::owner_all);
  }
  void TearDown() override {
    unsetenv(kVar);
    fs::remove_all(dir_);
  }
  std::string find(const char* name, const fs::path& build, const fs::path& install,
                   int mode = X_OK) {
    return find_helper_file({name, kVar, build.c_str(), install.c_str(), mode});
  }
  fs::path dir_;
};

TEST_F(HelperFiles, TheVariableWinsAsGivenEvenWhenNothingIsThere) {
  setenv(kVar, "/no/such/helper", 1);
  EXPECT_EQ(find("helper", dir_ / "build" / "helper", dir_ / "install" / "helper"),
            "/no/such/helper");
  setenv(kVar, "", 1);  // empty: as if unset
  EXPECT_EQ(find("helper", dir_ / "build" / "helper", dir_ / "install" / "helper"),
            (dir_ / "build" / "helper").string());
}

TEST_F(HelperFiles, BesideTheProgramComesFirst) {
  // This test program is beside itself: its own name is found there, before
  // the build and install paths.
  const fs::path self = fs::read_symlink("/proc/self/exe");
  EXPECT_EQ(find(self.filename().c_str(), dir_ / "build" / "helper", dir_ / "install" / "helper"),
            self.string());
}

TEST_F(HelperFiles, ThenTheBuildTreeThenTheInstall) {
  EXPECT_EQ(find("helper", dir_ / "build" / "helper", dir_ / "install" / "helper"),
            (dir_ / "build" / "helper").string());
  EXPECT_EQ(find("helper", dir_ / "nowhere", dir_ / "install" / "helper"),
            (dir_ / "install" / "helper").string());
  EXPECT_EQ(find("helper", dir_ / "nowhere", dir_ / "nowhere either"), "");
}

TEST_F(HelperFiles, TheAccessModeDecides) {
  testing::write_file(dir_ / "module.so", "");
  fs::permissions(dir_ / "module.so", fs::perms::owner_read);
  EXPECT_EQ(find("module.so", dir_ / "module.so", dir_ / "nowhere"), "");  // not executable
  EXPECT_EQ(find("module.so", dir_ / "module.so", dir_ / "nowhere", R_OK),
            (dir_ / "module.so").string());
}

}  // namespace
}  // namespace datnav::detail
