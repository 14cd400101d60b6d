#include "datnav/sim/categories.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace datnav {
namespace {

TEST(Categories, TwentyTwoTargetsInPaperOrder) {
  const auto targets = target_categories();
  ASSERT_EQ(targets.size(), 22u);
  EXPECT_EQ(targets.front(), "AlarmClock");
  EXPECT_EQ(targets.back(), "Toaster");
  EXPECT_TRUE(std::is_sorted(targets.begin(), targets.end()));
  EXPECT_EQ(target_category_index("Television"), 20);
  EXPECT_FALSE(target_category_index("Sofa").has_value());
}

TEST(Categories, TargetsPerRoomTypeMatchDesign) {
  EXPECT_EQ(targets_of(RoomType::Kitchen).size(), 15u);
  EXPECT_EQ(targets_of(RoomType::LivingRoom).size(), 10u);
  EXPECT_EQ(targets_of(RoomType::Bedroom).size(), 8u);
  EXPECT_EQ(targets_of(RoomType::Bathroom).size(), 3u);
  // Every room target is one of the 22, and the union covers all 22.
  std::set<std::string> all;
  for (int t = 0; t < kNumRoomTypes; ++t) {
    for (auto c : targets_of(static_cast<RoomType>(t))) {
      EXPECT_TRUE(target_category_index(c).has_value()) << c;
      all.insert(std::string(c));
    }
  }
  EXPECT_EQ(all.size(), 22u);
}

TEST(Categories, RoomTypeNamesRoundTrip) {
  for (int t = 0; t < kNumRoomTypes; ++t) {
    const auto type = static_cast<RoomType>(t);
    EXPECT_EQ(parse_room_type(room_type_name(type)), type);
  }
  EXPECT_FALSE(parse_room_type("garage").has_value());
}

TEST(Categories, KnownAndSuggestions) {
  EXPECT_TRUE(is_known_category("Fridge"));
  EXPECT_TRUE(is_known_category("Sofa"));
  EXPECT_FALSE(is_known_category("Toastr"));
  EXPECT_EQ(suggest_category("Toastr"), "Toaster");
  EXPECT_EQ(suggest_category("television"), "Television");
  EXPECT_EQ(suggest_category("Xylophone"), "");
  for (auto c : non_target_categories()) EXPECT_FALSE(target_category_index(c).has_value()) << c;
}

}  // namespace
}  // namespace datnav
