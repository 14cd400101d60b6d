// Object categories and room types of the benchmark protocol (docs/design.md).
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace datnav {

enum class RoomType { Kitchen, LivingRoom, Bedroom, Bathroom };
inline constexpr int kNumRoomTypes = 4;

// "kitchen", "living_room", "bedroom", "bathroom".
std::string_view room_type_name(RoomType type);
std::optional<RoomType> parse_room_type(std::string_view name);

// A target set: the categories an episode may ask for, in detector-row order
// (a category's index in the set is its detector row and the agent's target
// index). Two sets exist (docs/design.md, issue 14):
//   "ai2thor"  the paper's 22 AI2-THOR targets (alphabetical), single rooms;
//   "robothor" RoboTHOR's 13 targets (alphabetical), apartments.
// A scene's set comes from scene.json's "target_set", else from its room type
// (target_set_of_room_type). Sets never change once published: a set's order
// is part of every state cache, checkpoint and export made with it.
struct TargetSet {
  std::string_view name;
  std::span<const std::string_view> categories;

  int size() const { return static_cast<int>(categories.size()); }
  // Row 0..size()-1 of `category`, or nullopt when the set does not hold it.
  std::optional<int> index(std::string_view category) const;
  bool contains(std::string_view category) const { return index(category).has_value(); }
  // The category of row `row` (0 <= row < size()).
  std::string_view operator[](int row) const { return categories[static_cast<std::size_t>(row)]; }
};

const TargetSet& ai2thor_target_set();   // 22 categories
const TargetSet& robothor_target_set();  // 13 categories
// Every set, "ai2thor" first.
std::span<const TargetSet* const> target_sets();
// The set named `name`, or nullptr.
const TargetSet* find_target_set(std::string_view name);
// "ai2thor, robothor" (for messages and --help).
std::string target_set_names();
// The default set of a scene of room type `room_type`: robothor for
// apartments, ai2thor for single rooms and bare meshes ("").
const TargetSet& target_set_of_room_type(std::string_view room_type);

// The paper's 22 targets (ai2thor_target_set()) and a category's index in
// them; kept for code about single rooms, which always use that set.
inline constexpr int kNumTargetCategories = 22;
std::span<const std::string_view> target_categories();
std::optional<int> target_category_index(std::string_view name);
// Whether `name` is a target in any set.
bool is_target_in_any_set(std::string_view name);

// Targets of one room type (kitchen 15, living_room 10, bedroom 8, bathroom 3).
std::span<const std::string_view> targets_of(RoomType type);

// A multi-room apartment (scenes/apartment_generator.h): a room type a scene
// may carry besides the kNumRoomTypes single-room types, which stay the only
// RoomType values (loops over RoomType cover single rooms only).
inline constexpr std::string_view kApartmentRoomType = "apartment";
// A room type scene.json may name: the 4 single-room names or "apartment".
bool is_scene_room_type(std::string_view name);
// Targets of a scene of room type `name`: targets_of() for a single-room type;
// for an apartment every target of its set (robothor: every apartment holds a
// kitchen, a living room, a bedroom and a bathroom, which between them hold
// all 13); empty for any other name.
std::span<const std::string_view> targets_of_room_type(std::string_view name);

// Evaluation step limit of an episode in a scene of room type `name`
// (docs/design.md): 200 in living rooms, 300 in apartments (their longest L* seen
// is 85 actions, against 30-odd in single rooms), 100 elsewhere.
int evaluation_step_limit(std::string_view room_type);

// Every category a scene may use: the targets of every set plus furniture,
// structure and distractor categories. A scene naming anything else is rejected, so a typo
// cannot silently turn a target into an anonymous object.
bool is_known_category(std::string_view name);
// The categories that are a target in no set.
std::span<const std::string_view> non_target_categories();

// Closest known category to a misspelt name (for error messages), or "".
std::string suggest_category(std::string_view name);

}  // namespace datnav
