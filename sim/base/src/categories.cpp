#include "datnav/base/categories.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <vector>

namespace datnav {
namespace {

constexpr std::array<std::string_view, kNumTargetCategories> kTargets = {
    "AlarmClock",  "Book",        "Bowl",       "CellPhone",  "Chair",  "CoffeeMachine",
    "DeskLamp",    "FloorLamp",   "Fridge",     "GarbageCan", "Kettle", "Laptop",
    "LightSwitch", "Microwave",   "Pan",        "Plate",      "Pot",    "RemoteControl",
    "Sink",        "StoveBurner", "Television", "Toaster"};

// RoboTHOR's ObjectNav targets (AI2-THOR's names), alphabetical.
constexpr std::array<std::string_view, 13> kRobothor = {
    "AlarmClock", "Apple", "BaseballBat",   "BasketBall",  "Bowl",       "GarbageCan", "HousePlant",
    "Laptop",     "Mug",   "RemoteControl", "SprayBottle", "Television", "Vase"};

constexpr TargetSet kAi2thorSet{"ai2thor", kTargets};
constexpr TargetSet kRobothorSet{"robothor", kRobothor};
constexpr std::array<const TargetSet*, 2> kSets = {&kAi2thorSet, &kRobothorSet};

constexpr std::array<std::string_view, 15> kKitchen = {
    "Bowl",       "CellPhone", "Chair",       "CoffeeMachine", "Fridge",
    "GarbageCan", "Kettle",    "LightSwitch", "Microwave",     "Pan",
    "Plate",      "Pot",       "Sink",        "StoveBurner",   "Toaster"};
constexpr std::array<std::string_view, 10> kLivingRoom = {
    "Book",       "CellPhone", "Chair",       "DeskLamp",      "FloorLamp",
    "GarbageCan", "Laptop",    "LightSwitch", "RemoteControl", "Television"};
constexpr std::array<std::string_view, 8> kBedroom = {
    "AlarmClock", "Book", "CellPhone", "Chair", "DeskLamp", "GarbageCan", "Laptop", "LightSwitch"};
constexpr std::array<std::string_view, 3> kBathroom = {"GarbageCan", "LightSwitch", "Sink"};

// Structure, furniture and distractors: what real rooms hold besides targets
// (none of them a target in any set). "Plant" is the older name of a house
// plant, kept so that scenes written before issue 14 still load.
constexpr std::array<std::string_view, 50> kOthers = {
    "Floor",    "Wall",     "Ceiling",     "Door",           "Window",      "Structure",
    "ArmChair", "Bathtub",  "Bed",         "Bench",          "Cabinet",     "CoffeeTable",
    "Counter",  "Desk",     "DiningTable", "Dishwasher",     "Dresser",     "NightStand",
    "Oven",     "Shelf",    "ShowerStall", "SideTable",      "Sofa",        "Stool",
    "TVStand",  "Toilet",   "Vanity",      "WashingMachine", "Bottle",      "Box",
    "Candle",   "Clock",    "Cup",         "Curtains",       "Fork",        "Knife",
    "Mirror",   "Painting", "Pillow",      "Plant",          "Radiator",    "Rug",
    "Spoon",    "Statue",   "Towel",       "TowelRack",      "ToiletPaper", "Lamp",
    "Speaker",  "Decor"};

constexpr std::array<std::string_view, kNumRoomTypes> kRoomNames = {"kitchen", "living_room",
                                                                    "bedroom", "bathroom"};

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const bool same = std::tolower(a[i - 1]) == std::tolower(b[j - 1]);
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string_view room_type_name(RoomType type) { return kRoomNames[static_cast<int>(type)]; }

std::optional<RoomType> parse_room_type(std::string_view name) {
  for (int i = 0; i < kNumRoomTypes; ++i) {
    if (kRoomNames[i] == name) return static_cast<RoomType>(i);
  }
  return std::nullopt;
}

std::optional<int> TargetSet::index(std::string_view category) const {
  const auto it = std::find(categories.begin(), categories.end(), category);
  if (it == categories.end()) return std::nullopt;
  return static_cast<int>(it - categories.begin());
}

const TargetSet& ai2thor_target_set() { return kAi2thorSet; }
const TargetSet& robothor_target_set() { return kRobothorSet; }
std::span<const TargetSet* const> target_sets() { return kSets; }

const TargetSet* find_target_set(std::string_view name) {
  for (const TargetSet* set : kSets) {
    if (set->name == name) return set;
  }
  return nullptr;
}

std::string target_set_names() {
  std::string out;
  for (const TargetSet* set : kSets) {
    if (!out.empty()) out += ", ";
    out += set->name;
  }
  return out;
}

const TargetSet& target_set_of_room_type(std::string_view room_type) {
  return room_type == kApartmentRoomType ? kRobothorSet : kAi2thorSet;
}

std::span<const std::string_view> target_categories() { return kTargets; }

std::optional<int> target_category_index(std::string_view name) { return kAi2thorSet.index(name); }

bool is_target_in_any_set(std::string_view name) {
  for (const TargetSet* set : kSets) {
    if (set->contains(name)) return true;
  }
  return false;
}

std::span<const std::string_view> targets_of(RoomType type) {
  switch (type) {
    case RoomType::Kitchen:
      return kKitchen;
    case RoomType::LivingRoom:
      return kLivingRoom;
    case RoomType::Bedroom:
      return kBedroom;
    case RoomType::Bathroom:
      return kBathroom;
  }
  return {};
}

bool is_scene_room_type(std::string_view name) {
  return name == kApartmentRoomType || parse_room_type(name).has_value();
}

std::span<const std::string_view> targets_of_room_type(std::string_view name) {
  if (name == kApartmentRoomType) return kRobothor;
  if (const auto type = parse_room_type(name)) return targets_of(*type);
  return {};
}

int evaluation_step_limit(std::string_view room_type) {
  if (room_type == kApartmentRoomType) return 300;
  return room_type == "living_room" ? 200 : 100;
}

std::span<const std::string_view> non_target_categories() { return kOthers; }

bool is_known_category(std::string_view name) {
  return is_target_in_any_set(name) ||
         std::find(kOthers.begin(), kOthers.end(), name) != kOthers.end();
}

std::string suggest_category(std::string_view name) {
  std::string_view best;
  std::size_t best_distance = 3;  // suggest only close matches (at most 2 edits)
  auto consider = [&](std::string_view candidate) {
    const std::size_t d = edit_distance(name, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  };
  for (const TargetSet* set : kSets) {
    for (auto c : set->categories) consider(c);
  }
  for (auto c : kOthers) consider(c);
  return std::string(best);
}

}  // namespace datnav
