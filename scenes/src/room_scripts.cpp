// The room Layout's furnishing scripts (room_layout.h): kitchen, living room,
// bedroom, bathroom, and the RoboTHOR objects of apartment rooms.
#include "room_layout.h"

namespace datnav::scenes::room_layout {

int Layout::desk_corner(std::vector<int>& surfaces) {
  const int desk = place_wall_random("Desk", 40);
  need(desk, "a desk");
  surfaces.push_back(desk);
  // The chair in front of the desk, facing it.
  const SceneObject& d = scene_.objects[desk];
  const int yaw = yaw_[desk];
  const float a = static_cast<float>(yaw) * float(M_PI) / 180.0f;
  const V front(std::sin(a), 0, std::cos(a));
  const float depth = asset("Desk")->size().z();
  const float chair_d = asset("Chair")->size().z();
  const V c = d.transform.translation() + front * (depth / 2 + chair_d / 2 + 0.05f);
  int chair = place_at("Chair", c.x(), c.z(), (yaw + 180) % 360, 0, Mode::Floor);
  if (chair < 0) chair = place_wall_random("Chair", 30);
  need(chair, "a chair");
  return desk;
}

void Layout::kitchen() {
  // Counter run along one wall (and round a corner when it is short).
  std::vector<int> walls = {0, 1, 2, 3};
  rng_.shuffle(walls);
  std::stable_partition(walls.begin(), walls.end(), [&](int w) { return w != door_wall_; });
  const int a = walls[0];
  const int b = (a + (rng_.chance(0.5f) ? 1 : 3)) % 4;
  std::vector<std::string> modules = {"KitchenSink", "Counter", "Counter", "Counter",
                                      "Counter",     "Counter", "Counter", "Counter"};
  rng_.shuffle(modules);
  std::vector<int> counters;
  int sink = -1, fridge = -1;
  auto run = [&](int wall, bool with_fridge) {
    float s = 0.0f;
    const float len = wall_length(wall);
    std::size_t next = 0;
    bool fridge_pending = with_fridge;
    while (s < len && next < modules.size()) {
      const std::string kind = fridge_pending ? "Fridge" : modules[next];
      const float w = asset(kind)->size().x();
      if (s + w > len + 1e-3f) break;
      const int placed = place_wall(kind, wall, s + w / 2 + 0.005f, 0, Mode::Floor);
      if (placed < 0) {
        s += 0.1f;
        continue;
      }
      s += w + 0.01f;
      if (fridge_pending) {
        fridge = placed;
        fridge_pending = false;
        s += 0.02f;
        continue;
      }
      if (kind == "KitchenSink") sink = placed;
      if (kind == "Counter") counters.push_back(placed);
      ++next;
    }
    modules.erase(modules.begin(), modules.begin() + static_cast<long>(next));
  };
  run(a, true);
  if (!modules.empty()) run(b, false);
  if (fridge < 0) fridge = place_wall_random("Fridge");
  if (sink < 0) sink = place_wall_random("KitchenSink");
  need(fridge, "the fridge");
  need(sink, "the sink");
  // The cooktop on a counter wide enough for it.
  const float cooktop_w = asset("Cooktop")->size().x(), cooktop_d = asset("Cooktop")->size().z();
  int cooktop = -1;
  for (std::size_t k = 0; k < counters.size() && cooktop < 0; ++k) {
    const std::size_t idx = (k + counters.size() / 2) % counters.size();
    const int host = counters[idx];
    const V size = asset("Counter")->size();
    if (size.x() < cooktop_w + 0.01f || size.z() < cooktop_d + 0.01f) continue;
    if (!statics_) build_physics();
    const V p = scene_.objects[host].transform.translation();
    const auto hit = statics_->ray_cast(V(p.x(), 2.0f, p.z()), V(p.x(), 0.1f, p.z()));
    if (!hit || hit->object != host) continue;
    cooktop = add_object(*asset("Cooktop"), V(p.x(), hit->point.y() + 0.001f, p.z()), yaw_[host],
                         true, host);
    scene_.objects[cooktop].world_bounds.setEmpty();
    counters.erase(counters.begin() + static_cast<long>(idx));
  }
  need(cooktop, "the cooktop");
  statics_.reset();  // the cooktop is new static geometry
  scene_.compute_bounds();
  need(counters.size() >= 2 ? 0 : -1, "enough counters");

  // Table with chairs, else chairs along a wall.
  int table = place_free("DiningTable", 40);
  std::vector<int> tops = counters;
  int chairs = 0;
  if (table >= 0) {
    tops.push_back(table);
    scene_.compute_bounds();
    const Eigen::AlignedBox3f& tb = scene_.objects[table].world_bounds;
    const float cd = asset("Chair")->size().z();
    const V c = tb.center();
    const float spots[4][3] = {{c.x(), tb.min().z() - cd / 2 - 0.06f, 0},
                               {c.x(), tb.max().z() + cd / 2 + 0.06f, 180},
                               {tb.min().x() - cd / 2 - 0.06f, c.z(), 90},
                               {tb.max().x() + cd / 2 + 0.06f, c.z(), 270}};
    for (const auto& spot : spots) {
      if (place_at("Chair", spot[0], spot[1], static_cast<int>(spot[2]), 0, Mode::Floor) >= 0)
        ++chairs;
    }
  }
  if (chairs == 0) need(place_wall_random("Chair"), "a chair");
  if (rng_.chance(0.4f)) place_wall_random("Stool", 10);
  need(place_wall_random("GarbageCan", 60), "the garbage can");

  scene_.compute_bounds();
  build_physics();
  std::vector<int> on_cooktop = {cooktop};
  for (int c : counters) on_cooktop.push_back(c);
  need(place_on("Microwave", counters), "the microwave");
  need(place_on("CoffeeMachine", counters), "the coffee machine");
  need(place_on("Toaster", counters), "the toaster");
  need(place_on("Kettle", counters), "the kettle");
  need(place_on("Pot", on_cooktop), "the pot");
  need(place_on("Pan", on_cooktop), "the pan");
  need(place_on("Plate", tops), "a plate");
  need(place_on("Bowl", tops), "a bowl");
  need(place_on("CellPhone", tops), "the cell phone");
  if (table >= 0 && rng_.chance(0.6f)) place_on("Plate", {table}, false, 10);
  for (const char* kind : {"Mug", "Bottle", "SmallPlant", "Mug"}) {
    if (rng_.chance(0.6f)) place_on(kind, tops, false, 10);
  }
  surfaces_ = tops;
  counters_ = counters;
}

void Layout::living_room() {
  const int sofa_wall = rng_.below(4);
  const float len = wall_length(sofa_wall);
  int sofa = -1;
  for (int t = 0; t < 20 && sofa < 0; ++t) {
    sofa = place_wall("Sofa", sofa_wall, rng_.range(len * 0.3f, len * 0.7f));
  }
  if (sofa < 0) sofa = place_wall_random("Sofa", 40);
  need(sofa, "the sofa");
  const int wall = [&] {
    const int yaw = yaw_[sofa];
    return yaw == 0 ? 0 : yaw == 270 ? 1 : yaw == 180 ? 2 : 3;
  }();
  const int opposite = (wall + 2) % 4;
  const V sp = scene_.objects[sofa].transform.translation();
  const float s = wall % 2 == 0 ? sp.x() : sp.z();
  int stand = -1;
  for (int t = 0; t < 10 && stand < 0; ++t)
    stand = place_wall("TVStand", opposite, s + rng_.range(-0.5f, 0.5f));
  if (stand < 0) stand = place_wall_random("TVStand", 40);
  need(stand, "the TV stand");
  // Coffee table in front of the sofa.
  const float a = static_cast<float>(yaw_[sofa]) * float(M_PI) / 180.0f;
  const V front(std::sin(a), 0, std::cos(a));
  const V ct =
      sp + front * (asset("Sofa")->size().z() / 2 + 0.45f + asset("CoffeeTable")->size().z() / 2);
  int table = place_at("CoffeeTable", ct.x(), ct.z(), yaw_[sofa], 0, Mode::Floor);
  if (table < 0) table = place_free("CoffeeTable");
  need(table, "the coffee table");
  std::vector<int> surfaces = {table};
  desk_corner(surfaces);
  need(place_wall_random("FloorLamp", 60), "the floor lamp");
  const int shelf = place_wall_random("Shelf", 30);
  need(place_wall_random("GarbageCan", 60), "the garbage can");
  if (rng_.chance(0.7f)) place_wall_random("ArmChair", 20);
  if (rng_.chance(0.7f)) place_wall_random("FloorPlant", 20);
  if (rng_.chance(0.6f)) place_free("Rug", 20, Mode::Flat);
  if (rng_.chance(0.7f)) place_wall_random("Painting", 20, 1.4f, Mode::Mounted);

  scene_.compute_bounds();
  build_physics();
  need(place_on("Television", {stand}, true), "the television");
  need(place_on("Laptop", {surfaces[1]}), "the laptop");
  need(place_on("DeskLamp", {surfaces[1]}), "the desk lamp");
  need(place_on("RemoteControl", {table, sofa}), "the remote control");
  need(place_on("Book", {table}), "a book");
  std::vector<int> book_places = surfaces;
  if (shelf >= 0) book_places.push_back(shelf);
  place_on("Book", book_places, false, 10);
  need(place_on("CellPhone", surfaces), "the cell phone");
  for (const char* kind : {"Mug", "SmallPlant", "Bottle"}) {
    if (rng_.chance(0.5f)) place_on(kind, surfaces, false, 10);
  }
  surfaces_ = book_places;
}

void Layout::bedroom() {
  int bed = -1;
  for (int t = 0; t < 30 && bed < 0; ++t) {
    const int wall = rng_.below(4);
    const float len = wall_length(wall);
    bed = place_wall("Bed", wall, rng_.range(len * 0.3f, len * 0.7f));
  }
  need(bed, "the bed");
  const int wall = [&] {
    const int yaw = yaw_[bed];
    return yaw == 0 ? 0 : yaw == 270 ? 1 : yaw == 180 ? 2 : 3;
  }();
  const V bp = scene_.objects[bed].transform.translation();
  const float s = wall % 2 == 0 ? bp.x() : bp.z();
  const float half = asset("Bed")->size().x() / 2 + asset("NightStand")->size().x() / 2 + 0.05f;
  std::vector<int> stands;
  for (float side : {-1.0f, 1.0f}) {
    const int n = place_wall("NightStand", wall, s + side * half);
    if (n >= 0) stands.push_back(n);
  }
  if (stands.empty()) {
    const int n = place_wall_random("NightStand", 40);
    if (n >= 0) stands.push_back(n);
  }
  need(stands.empty() ? -1 : 0, "a night stand");
  std::vector<int> surfaces = stands;
  desk_corner(surfaces);
  need(place_wall_random("GarbageCan", 60), "the garbage can");
  if (rng_.chance(0.7f)) place_wall_random("Dresser", 20);
  if (rng_.chance(0.4f)) place_wall_random("Shelf", 20);
  if (rng_.chance(0.5f)) place_free("Rug", 20, Mode::Flat);
  if (rng_.chance(0.6f)) place_wall_random("Painting", 20, 1.4f, Mode::Mounted);

  scene_.compute_bounds();
  build_physics();
  const int desk = surfaces[stands.size()];
  need(place_on("AlarmClock", stands), "the alarm clock");
  need(place_on("Laptop", {desk}), "the laptop");
  need(place_on("DeskLamp", {desk}), "the desk lamp");
  if (rng_.chance(0.5f)) place_on("DeskLamp", stands, false, 10);
  need(place_on("Book", surfaces), "a book");
  need(place_on("CellPhone", surfaces), "the cell phone");
  for (const char* kind : {"Mug", "Bottle", "Book"}) {
    if (rng_.chance(0.5f)) place_on(kind, surfaces, false, 10);
  }
  surfaces_ = surfaces;
}

void Layout::bathroom() {
  // Bath (or shower) in a corner first: it is the largest piece.
  const std::string wet = rng_.chance(0.6f) ? "Bathtub" : "ShowerStall";
  int tub = -1;
  for (int t = 0; t < 30 && tub < 0; ++t) {
    const int wall = rng_.below(4);
    const float w = asset(wet)->size().x(), len = wall_length(wall);
    if (w > len) continue;
    tub = place_wall(wet, wall, rng_.chance(0.5f) ? w / 2 + 0.005f : len - w / 2 - 0.005f);
  }
  if (tub < 0) tub = place_wall_random(wet == "Bathtub" ? "ShowerStall" : "Bathtub", 30);
  need(tub, "the bath or shower");
  const int toilet = place_wall_random("Toilet", 60);
  need(toilet, "the toilet");
  const int sink = place_wall_random("BathroomSink", 60);
  need(sink, "the sink");
  // Mirror above the sink, toilet paper beside the toilet.
  {
    const V p = scene_.objects[sink].transform.translation();
    const int yaw = yaw_[sink];
    const int wall = yaw == 0 ? 0 : yaw == 270 ? 1 : yaw == 180 ? 2 : 3;
    place_wall("Mirror", wall, wall % 2 == 0 ? p.x() : p.z(), 1.25f, Mode::Mounted);
    const V q = scene_.objects[toilet].transform.translation();
    const int twall = yaw_[toilet] == 0 ? 0 : yaw_[toilet] == 270 ? 1 : yaw_[toilet] == 180 ? 2 : 3;
    const float ts = twall % 2 == 0 ? q.x() : q.z();
    if (place_wall("ToiletPaper", twall, ts + 0.4f, 0.65f, Mode::Mounted) < 0)
      place_wall("ToiletPaper", twall, ts - 0.4f, 0.65f, Mode::Mounted);
  }
  need(place_wall_random("GarbageCan", 80), "the garbage can");
  if (rng_.chance(0.8f)) place_wall_random("TowelRack", 20, 1.0f, Mode::Mounted);
  if (rng_.chance(0.3f)) place_free("Rug", 10, Mode::Flat);
  surfaces_ = {sink, toilet};
}

// The RoboTHOR targets of an apartment's room that its single-room layout
// does not always hold (robothor_targets_of), placed after that layout so
// that its draws stay as they were: small ones on the surfaces the layout
// used (dropped and settled with the rest), balls and bats on the floor by a
// wall. Every placement here is static floor furniture or a small object on a
// receptacle present when the statics were built, so the statics' object
// indices stay those of the scene.
void Layout::robothor_objects() {
  const bool primary = plan_->primary;
  const auto count = [&](std::string_view category) {
    int n = 0;
    for (const auto& o : scene_.objects) n += o.category == category;
    return n;
  };
  // `place` unless the room already holds `category`; in a primary room it
  // must succeed, elsewhere it is tried with probability `chance`.
  const auto add = [&](std::string_view category, float chance, const auto& place) {
    if (count(category) == 0 && (primary || rng_.chance(chance))) {
      const int object = place();
      if (primary) need(object, "a " + std::string(category));
    }
    if (primary) required_.emplace_back(category);
  };
  switch (config_.type) {
    case RoomType::Kitchen:
      add("Apple", 0.5f, [&] { return place_on("Apple", surfaces_); });
      add("Mug", 0.5f, [&] { return place_on("Mug", surfaces_); });
      add("SprayBottle", 0.5f, [&] { return place_on("SprayBottle", counters_); });
      if (rng_.chance(0.4f)) place_on("Apple", surfaces_, false, 10);
      break;
    case RoomType::LivingRoom:
      add("HousePlant", 0.5f, [&] {
        const int plant = place_wall_random("FloorPlant", 40);
        return plant >= 0 ? plant : place_on("SmallPlant", surfaces_);
      });
      add("Vase", 0.5f, [&] { return place_on("Vase", surfaces_); });
      break;
    case RoomType::Bedroom:
      add("BasketBall", 0.5f, [&] { return place_wall_random("BasketBall", 60); });
      add("BaseballBat", 0.5f, [&] { return place_wall_random("BaseballBat", 60); });
      break;
    case RoomType::Bathroom:
      if (rng_.chance(0.6f)) place_on("SprayBottle", surfaces_, false, 20);
      break;
  }
}

}  // namespace datnav::scenes::room_layout
