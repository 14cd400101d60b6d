#include "datnav/base/categories.h"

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
  // Single rooms keep their own targets; an apartment has every target of
  // RoboTHOR's set, its default set.
  for (int t = 0; t < kNumRoomTypes; ++t) {
    const auto type = static_cast<RoomType>(t);
    const auto by_name = targets_of_room_type(room_type_name(type));
    const auto by_type = targets_of(type);
    EXPECT_TRUE(std::equal(by_name.begin(), by_name.end(), by_type.begin(), by_type.end()))
        << room_type_name(type);
    EXPECT_EQ(&target_set_of_room_type(room_type_name(type)), &ai2thor_target_set());
  }
  const auto apartment = targets_of_room_type("apartment");
  const auto robothor = robothor_target_set().categories;
  EXPECT_TRUE(std::equal(apartment.begin(), apartment.end(), robothor.begin(), robothor.end()));
  EXPECT_EQ(&target_set_of_room_type("apartment"), &robothor_target_set());
  EXPECT_EQ(&target_set_of_room_type(""), &ai2thor_target_set());
  EXPECT_TRUE(targets_of_room_type("garage").empty());
}

TEST(Categories, TargetSetsAreTheDatPapersAndRobothors) {
  const TargetSet& thor = ai2thor_target_set();
  EXPECT_EQ(thor.name, "ai2thor");
  ASSERT_EQ(thor.size(), 22);
  EXPECT_TRUE(std::equal(thor.categories.begin(), thor.categories.end(),
                         target_categories().begin(), target_categories().end()));
  // RoboTHOR's 13 ObjectNav targets, AI2-THOR's names, alphabetical.
  const std::vector<std::string_view> robothor = {
      "AlarmClock",  "Apple",      "BaseballBat", "BasketBall", "Bowl",
      "GarbageCan",  "HousePlant", "Laptop",      "Mug",        "RemoteControl",
      "SprayBottle", "Television", "Vase"};
  const TargetSet& robo = robothor_target_set();
  EXPECT_EQ(robo.name, "robothor");
  EXPECT_EQ(std::vector<std::string_view>(robo.categories.begin(), robo.categories.end()),
            robothor);
  EXPECT_EQ(robo.index("Apple"), 1);
  EXPECT_EQ(robo.index("Vase"), 12);
  EXPECT_EQ(robo[6], "HousePlant");
  EXPECT_FALSE(robo.index("Toaster").has_value());
  EXPECT_EQ(thor.index("Toaster"), 21);
  EXPECT_FALSE(thor.contains("Apple"));
  // Lookup by name, and every set listed once.
  EXPECT_EQ(find_target_set("robothor"), &robo);
  EXPECT_EQ(find_target_set("ai2thor"), &thor);
  EXPECT_EQ(find_target_set("RoboTHOR"), nullptr);
  EXPECT_EQ(find_target_set(""), nullptr);
  EXPECT_EQ(target_set_names(), "ai2thor, robothor");
  ASSERT_EQ(target_sets().size(), 2u);
  // The new categories are known scene categories and targets of some set.
  for (auto c :
       {"Apple", "BaseballBat", "BasketBall", "SprayBottle", "HousePlant", "Mug", "Vase"}) {
    EXPECT_TRUE(is_known_category(c)) << c;
    EXPECT_TRUE(is_target_in_any_set(c)) << c;
  }
  EXPECT_TRUE(is_known_category("Plant"));  // scenes from before the RoboTHOR set
  EXPECT_FALSE(is_target_in_any_set("Plant"));
}

TEST(Categories, StepLimitsPerRoomType) {
  // docs/design.md: 100 steps, 200 in living rooms; apartments 300.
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
  EXPECT_EQ(suggest_category("Baseballbat"), "BaseballBat");
  for (auto c : non_target_categories()) EXPECT_FALSE(is_target_in_any_set(c)) << c;
}

}  // namespace
}  // namespace datnav
