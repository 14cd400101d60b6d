// Apartments: several rooms of the scene library joined by open doorways.
//
// An apartment is a pure function of (seed, floorplan, asset pack). Its plan
// is a rectangle on the 0.25 m grid: a hallway across the middle with a row of
// rooms on either side (5-8 rooms in all: the hallway, a kitchen, a living
// room, a bedroom and a bathroom, and up to three more bedrooms or
// bathrooms). Every room opens onto the hallway through a doorway 0.75 or
// 1.0 m wide cut through the 0.25 m wall between them (a real opening in the
// wall mesh, with a lintel above it at 2.1 m), and a kitchen or living room
// may open onto its neighbour in the row as well. Each room is furnished by
// the single-room generator's layouts (room_generator.h) behind closed walls,
// settled with Bullet, then moved into place; the apartment is kept only when
// every free floor cell of every room is reachable from the hallway, every
// RoboTHOR target (the apartment's target set) is present and visible from a
// reachable state, and its settled objects stay at rest once written and
// loaded back. The first kitchen, living room and bedroom hold the RoboTHOR
// targets the single-room layouts lack (Apple, Mug, SprayBottle; HousePlant,
// Vase; BaseballBat, BasketBall).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "datnav/assets/scene.h"
#include "datnav/base/categories.h"
#include "datnav/base/expected.h"
#include "datnav/scenes/asset_pack.h"
#include "datnav/scenes/room_generator.h"

namespace datnav::scenes {

// Floorplans 1-89, split like RoboTHOR's 89 apartments: train 1-60,
// val 61-75, test 76-89.
inline constexpr int kApartmentFloorplans = 89;
std::string_view apartment_split(int floorplan);
// Folder name of an apartment, e.g. "apartment_07".
std::string apartment_folder_name(int floorplan);
// The room type an apartment's scene.json and metadata carry (categories.h).
inline constexpr std::string_view kApartmentType = kApartmentRoomType;

enum class ApartmentRoomKind { Kitchen, LivingRoom, Bedroom, Bathroom, Hallway };
// "kitchen", "living_room", "bedroom", "bathroom", "hallway".
std::string_view apartment_room_kind_name(ApartmentRoomKind kind);

// Interior of a room or a doorway's opening through a wall, world frame, m.
struct FloorRect {
  float x0 = 0, z0 = 0, x1 = 0, z1 = 0;
  bool contains(float x, float z) const { return x > x0 && x < x1 && z > z0 && z < z1; }
};

struct ApartmentRoom {
  ApartmentRoomKind kind = ApartmentRoomKind::Hallway;
  FloorRect interior;
  int attempt = 0;  // furnishing attempt that passed its checks
  // Every target of its room type and the RoboTHOR targets the room must hold
  // (none in hallways), each visible from inside the room.
  std::vector<TargetVisibility> targets;
  std::string floor_style, wall_style;  // shell_style_name(), or "" for plain colours
};

struct ApartmentDoorway {
  int room_a = -1, room_b = -1;  // indices into GeneratedApartment::rooms
  FloorRect opening;             // the gap through the wall, floor to 2.1 m
};

struct ApartmentConfig {
  int floorplan = 1;  // 1..kApartmentFloorplans
  std::uint64_t seed = 0;
  int max_attempts = 6;        // plans tried before giving up
  int room_max_attempts = 40;  // furnishing attempts per room
  // Furniture keeps its textures and every room (the hallway too) gets its own
  // floor and wall textures (GenerateConfig::textures); off: plain colours.
  bool textures = true;
};

struct GeneratedApartment {
  Scene scene;
  std::vector<std::string> object_source;   // per scene object: model attribution
  std::vector<std::string> object_license;  // per scene object
  std::string pack;
  std::string split;
  int floorplan = 0;
  std::uint64_t seed = 0;
  int attempt = 0;
  float width = 0, depth = 0, height = 0;  // outer size of the plan and ceiling height, m
  std::vector<ApartmentRoom> rooms;
  std::vector<ApartmentDoorway> doorways;
  // Every target of the apartment's set (robothor, categories.h), with its
  // instances and the reachable states of the whole apartment seeing one.
  std::vector<TargetVisibility> targets;
  float doorway_height = 0;  // m
  int positions = 0;         // reachable grid positions of the whole apartment
  int settle_steps = 0;
  float max_settle_displacement = 0;  // m
  float floor_area() const;           // sum of the rooms' interiors, m^2
};

// Fails with a message naming the apartment when the floorplan is out of
// range, no plan passes the checks, or an asset cannot be read.
Expected<GeneratedApartment> generate_apartment(AssetPack& pack, const ApartmentConfig& config);

// Writes the apartment as a scene folder `parent/<apartment_folder_name>`
// (temporary folder renamed into place when complete). scene.json's
// room_type is "apartment", as is its metadata's, which lists the rooms and
// doorways.
Expected<std::string> write_apartment(const GeneratedApartment& apartment,
                                      const std::string& parent);

}  // namespace datnav::scenes
