// Object categories and room types of the benchmark protocol (DESIGN.md).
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

// The 22 target categories, in the paper's (alphabetical) order; a category's
// index in this list is its detector row.
inline constexpr int kNumTargetCategories = 22;
std::span<const std::string_view> target_categories();
// Index 0..21 of a target category, or nullopt for any other name.
std::optional<int> target_category_index(std::string_view name);

// Targets of one room type (kitchen 15, living_room 10, bedroom 8, bathroom 3).
std::span<const std::string_view> targets_of(RoomType type);

// A multi-room apartment (scenes/apartment_generator.h): a room type a scene
// may carry besides the kNumRoomTypes single-room types, which stay the only
// RoomType values (loops over RoomType cover single rooms only).
inline constexpr std::string_view kApartmentRoomType = "apartment";
// A room type scene.json may name: the 4 single-room names or "apartment".
bool is_scene_room_type(std::string_view name);
// Targets of a scene of room type `name`: targets_of() for a single-room type;
// for an apartment the union of its rooms' targets (every apartment holds a
// kitchen, a living room, a bedroom and a bathroom), i.e. all 22 targets in
// the paper's order; empty for any other name.
std::span<const std::string_view> targets_of_room_type(std::string_view name);

// Evaluation step limit of an episode in a scene of room type `name`
// (DESIGN.md): 200 in living rooms, 300 in apartments (their longest L* seen
// is 85 actions, against 30-odd in single rooms), 100 elsewhere.
int evaluation_step_limit(std::string_view room_type);

// Every category a scene may use: the 22 targets plus furniture, structure and
// distractor categories. A scene naming anything else is rejected, so a typo
// cannot silently turn a target into an anonymous object.
bool is_known_category(std::string_view name);
std::span<const std::string_view> non_target_categories();

// Closest known category to a misspelt name (for error messages), or "".
std::string suggest_category(std::string_view name);

}  // namespace datnav
