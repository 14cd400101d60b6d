#include "datnav/base/protocol.h"

#include <gtest/gtest.h>

namespace datnav {
namespace {

TEST(Protocol, DefaultsFollowDesign) {
  const ProtocolConfig c;
  EXPECT_EQ(c.validate(), "");
  EXPECT_FLOAT_EQ(c.grid_size, 0.25f);
  EXPECT_EQ(c.rotation_count(), 8);
  EXPECT_EQ(c.horizon_count(), 2);
  EXPECT_FLOAT_EQ(c.body.radius, 0.2f);
  EXPECT_FLOAT_EQ(c.body.height, 1.8f);
  EXPECT_FLOAT_EQ(c.body.camera_height, 1.5f);
  EXPECT_FLOAT_EQ(c.visibility_distance, 1.5f);
}

TEST(Protocol, RejectsImpossibleSettings) {
  ProtocolConfig c;
  c.rotate_step_deg = 30;
  EXPECT_NE(c.validate().find("rotate_step_deg"), std::string::npos);
  c = {};
  c.horizon_max_deg = 45;
  EXPECT_NE(c.validate().find("horizon"), std::string::npos);
  c = {};
  c.body.camera_height = 2.0f;
  EXPECT_NE(c.validate().find("camera_height"), std::string::npos);
  c = {};
  c.grid_size = 0;
  EXPECT_NE(c.validate().find("grid_size"), std::string::npos);
  c = {};
  c.rotate_step_deg = 90;
  EXPECT_EQ(c.validate(), "");
  EXPECT_EQ(c.rotation_count(), 4);
}

}  // namespace
}  // namespace datnav
