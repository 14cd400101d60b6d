#include "datnav/sim/categories.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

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

TEST(Categories, ApartmentIsASceneRoomTypeWithItsRoomsTargets) {
  EXPECT_EQ(kApartmentRoomType, "apartment");
  EXPECT_TRUE(is_scene_room_type("apartment"));
  for (int t = 0; t < kNumRoomTypes; ++t)
    EXPECT_TRUE(is_scene_room_type(room_type_name(static_cast<RoomType>(t))));
  EXPECT_FALSE(is_scene_room_type("garage"));
  EXPECT_FALSE(is_scene_room_type("Apartment"));
  // Not a RoomType: loops over the single-room types stay four.
  EXPECT_FALSE(parse_room_type("apartment").has_value());
  EXPECT_EQ(kNumRoomTypes, 4);
  // Single rooms keep their own targets; an apartment has the union of all
  // four types' targets, in the paper's order.
  for (int t = 0; t < kNumRoomTypes; ++t) {
    const auto type = static_cast<RoomType>(t);
    const auto by_name = targets_of_room_type(room_type_name(type));
    const auto by_type = targets_of(type);
    EXPECT_TRUE(std::equal(by_name.begin(), by_name.end(), by_type.begin(), by_type.end()))
        << room_type_name(type);
  }
  std::vector<std::string_view> union_in_order;
  for (auto c : target_categories()) {
    for (int t = 0; t < kNumRoomTypes; ++t) {
      const auto of = targets_of(static_cast<RoomType>(t));
      if (std::find(of.begin(), of.end(), c) != of.end()) {
        union_in_order.push_back(c);
        break;
      }
    }
  }
  const auto apartment = targets_of_room_type("apartment");
  EXPECT_EQ(std::vector<std::string_view>(apartment.begin(), apartment.end()), union_in_order);
  EXPECT_EQ(apartment.size(), 22u);
  EXPECT_TRUE(targets_of_room_type("garage").empty());
}

TEST(Categories, StepLimitsPerRoomType) {
  // DESIGN.md: 100 steps, 200 in living rooms; apartments 300.
  EXPECT_EQ(evaluation_step_limit("kitchen"), 100);
  EXPECT_EQ(evaluation_step_limit("living_room"), 200);
  EXPECT_EQ(evaluation_step_limit("bedroom"), 100);
  EXPECT_EQ(evaluation_step_limit("bathroom"), 100);
  EXPECT_EQ(evaluation_step_limit("apartment"), 300);
  EXPECT_EQ(evaluation_step_limit(""), 100);  // a bare mesh has no room type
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
