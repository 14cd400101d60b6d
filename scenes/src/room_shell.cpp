// The room Layout's shell (room_layout.h): materials and textures, the box
// shell, the door and window openings, the open walls, apartment rooms and hallways.
#include "room_layout.h"

namespace datnav::scenes::room_layout {
namespace {

// A generated window: its model, its two materials (frame, glass) and the
// glass texture when there is one.
struct WindowModel {
  Model model;
  std::vector<Material> materials;
  std::vector<Texture> textures;
};

// The window: frame and glazing bars in the wall's thickness t (a sill proud
// of it), and the glass between them, for an opening ow x oh m; model frame as
// an asset's (pivot at the base centre on the wall's inner face, front +z
// into the room). Textured glass (highlights, the rest cut out) when asked.
WindowModel make_window_model(float ow, float oh, float t, bool with_textures) {
  WindowModel w;
  Model& model = w.model;
  model.source = "window_opening";
  std::vector<Material>& materials = w.materials;
  materials.resize(2);
  materials[0].name = "window_frame";
  materials[0].base_color = {0.93f, 0.93f, 0.91f, 1};
  materials[1].name = "window_glass";
  materials[1].base_color = {0.80f, 0.88f, 0.94f, 1};
  MeshPart frame;
  frame.material = 0;
  const auto box = [](MeshPart& part, const V& box_size, const V& centre) {
    MeshPart b = std::move(make_box_model(box_size, centre, part.material).parts[0]);
    const auto base = static_cast<std::uint32_t>(part.positions.size());
    part.positions.insert(part.positions.end(), b.positions.begin(), b.positions.end());
    part.normals.insert(part.normals.end(), b.normals.begin(), b.normals.end());
    for (const auto index : b.indices) part.indices.push_back(base + index);
  };
  constexpr float f = 0.05f, bar = 0.03f;
  box(frame, V(ow + 0.08f, 0.04f, t + 0.06f), V(0, 0.02f, 0.06f - (t + 0.06f) / 2));  // sill
  box(frame, V(ow, f, t), V(0, oh - f / 2, -t / 2));
  box(frame, V(f, oh - 0.04f, t), V(-ow / 2 + f / 2, 0.04f + (oh - 0.04f) / 2, -t / 2));
  box(frame, V(f, oh - 0.04f, t), V(ow / 2 - f / 2, 0.04f + (oh - 0.04f) / 2, -t / 2));
  box(frame, V(bar, oh - f - 0.04f, bar), V(0, 0.04f + (oh - f - 0.04f) / 2, -t / 2));
  box(frame, V(ow - 2 * f, bar, bar), V(0, 0.04f + 0.6f * (oh - f - 0.04f), -t / 2));
  model.parts.push_back(std::move(frame));
  std::vector<Texture>& textures = w.textures;
  if (with_textures) {
    // Clear glass with a few opaque highlights: texels of alpha 0 are cut out
    // (the renderer draws no blending), so the backdrop shows through.
    constexpr int kSide = 32;
    Texture glass;
    glass.source = "datnav window glass";
    glass.width = glass.height = kSide;
    glass.rgba.assign(std::size_t(kSide) * kSide * 4, 0);
    for (int row = 0; row < kSide; ++row) {
      for (int col = 0; col < kSide; ++col) {
        const int diagonal = (row + col) % kSide;
        if (diagonal < 9 || diagonal > 12) continue;
        std::uint8_t* texel = &glass.rgba[(std::size_t(row) * kSide + col) * 4];
        texel[0] = 225, texel[1] = 238, texel[2] = 246, texel[3] = 255;
      }
    }
    textures.push_back(std::move(glass));
    materials[1].texture = 0;
    materials[1].base_color = {1, 1, 1, 1};
    MeshPart pane =
        std::move(make_box_model(V(ow - 2 * f, oh - f - 0.04f, 0.006f),
                                 V(0, 0.04f + (oh - f - 0.04f) / 2, -t / 2 - bar / 2 - 0.004f), 1)
                      .parts[0]);
    planar_uvs(pane, V::Zero(), std::max(ow, oh));
    model.parts.push_back(std::move(pane));
  }
  for (const auto& part : model.parts)
    for (const auto& q : part.positions) model.bounds.extend(q);
  return w;
}

}  // namespace

// ------------------------------------------------------------------ rooms --

struct Palette {
  float r, g, b;
};
constexpr Palette kFloors[] = {{0.55f, 0.40f, 0.26f}, {0.70f, 0.55f, 0.38f}, {0.42f, 0.30f, 0.20f},
                               {0.62f, 0.62f, 0.60f}, {0.80f, 0.78f, 0.72f}, {0.35f, 0.36f, 0.40f},
                               {0.72f, 0.60f, 0.50f}, {0.50f, 0.52f, 0.45f}};
constexpr Palette kWalls[] = {{0.90f, 0.88f, 0.82f}, {0.85f, 0.87f, 0.90f}, {0.80f, 0.86f, 0.78f},
                              {0.92f, 0.84f, 0.74f}, {0.78f, 0.80f, 0.85f}, {0.95f, 0.93f, 0.90f},
                              {0.86f, 0.78f, 0.80f}, {0.70f, 0.76f, 0.80f}};

int Layout::shell_material(const char* name, float r, float g, float b) {
  Material m;
  m.name = name;
  const float j = rng_.range(0.92f, 1.05f);
  m.base_color = {std::min(1.0f, r * j), std::min(1.0f, g * j), std::min(1.0f, b * j), 1};
  scene_.materials.push_back(m);
  return static_cast<int>(scene_.materials.size()) - 1;
}

// Floor and wall textures of a room: a style by room type and a texture in
// the material's colour (the layout's palette draw), the style and the
// texture's key drawn from a stream of their own, keyed by (seed, room type,
// floorplan) for a single room and by the plan's look_key for a room of an
// apartment, so that the layout's draws, and with them the layout, are the
// same with textures on and off. The material's colour moves into the
// texture. A hallway takes the living rooms' and bedrooms' styles.
void Layout::texture_shell(int floor_mat, int wall_mat) {
  Rng look;
  look.key = plan_ ? plan_->look_key
                   : mix(mix(mix(config_.seed) ^ (0x200u + static_cast<unsigned>(config_.type))) ^
                         static_cast<std::uint64_t>(config_.floorplan));
  using S = ShellStyle;
  S floor = S::Planks, wall = S::Paint;
  const float f = look.uniform(), w = look.uniform();
  switch (plan_ && plan_->hallway ? RoomType::LivingRoom : config_.type) {
    case RoomType::Bathroom:
      floor = f < 0.7f ? S::Tiles : S::Planks;
      wall = w < 0.6f ? S::Tiles : S::Paint;
      break;
    case RoomType::Kitchen:
      floor = f < 0.5f ? S::Tiles : S::Planks;
      wall = w < 0.7f ? S::Paint : (w < 0.85f ? S::Tiles : S::Wallpaper);
      break;
    default:
      floor = f < 0.75f ? S::Planks : S::Tiles;
      wall = w < 0.6f ? S::Paint : S::Wallpaper;
      break;
  }
  for (const auto& [material, style] : {std::pair{floor_mat, floor}, std::pair{wall_mat, wall}}) {
    Material& m = scene_.materials[static_cast<std::size_t>(material)];
    ShellTexture t = make_shell_texture(style, m.base_color.head<3>(), look.next());
    m.texture = static_cast<int>(scene_.textures.size());
    m.base_color = {1, 1, 1, 1};
    scene_.textures.push_back(std::move(t.texture));
    shell_metres_[material] = t.metres;
  }
  floor_style_ = shell_style_name(floor);
  wall_style_ = shell_style_name(wall);
}

Layout::ShellMaterials Layout::shell_materials() {
  const Palette& floor = kFloors[rng_.below(std::size(kFloors))];
  const int floor_mat = shell_material("floor", floor.r, floor.g, floor.b);
  const Palette& wall = kWalls[rng_.below(std::size(kWalls))];
  const int wall_mat = shell_material("wall", wall.r, wall.g, wall.b);
  const int ceiling_mat = shell_material("ceiling", 0.95f, 0.95f, 0.93f);
  if (config_.textures) texture_shell(floor_mat, wall_mat);
  return {floor_mat, wall_mat, ceiling_mat};
}

void Layout::shell_piece(const std::string& name, const V& size, const V& centre, int material) {
  scene_.models.push_back(make_box_model(size, V::Zero(), material, "shell_" + name));
  if (const auto it = shell_metres_.find(material); it != shell_metres_.end())
    planar_uvs(scene_.models.back().parts[0], centre, it->second);
  ArchitecturePiece a;
  a.model = static_cast<int>(scene_.models.size()) - 1;
  a.transform = Eigen::Translation3f(centre);
  scene_.architecture.push_back(a);
}

// Floor, ceiling and (unless a door or window opens) four closed walls 0.1 m
// thick around the interior; open_walls() builds walls with openings later.
void Layout::box_shell(int floor_mat, int wall_mat, int ceiling_mat) {
  const float t = kRoomWallThickness;
  const auto piece = [&](const char* name, const V& size, const V& centre, int material) {
    shell_piece(name, size, centre, material);
  };
  const float w = width_, d = depth_, h = height_;
  piece("floor", V(w + 2 * t, t, d + 2 * t), V(w / 2, -t / 2, d / 2), floor_mat);
  piece("ceiling", V(w + 2 * t, t, d + 2 * t), V(w / 2, h + t / 2, d / 2), ceiling_mat);
  if (open_door() || open_window()) return;
  piece("wall_south", V(w + 2 * t, h, t), V(w / 2, h / 2, -t / 2), wall_mat);
  piece("wall_north", V(w + 2 * t, h, t), V(w / 2, h / 2, d + t / 2), wall_mat);
  piece("wall_west", V(t, h, d), V(-t / 2, h / 2, d / 2), wall_mat);
  piece("wall_east", V(t, h, d), V(w + t / 2, h / 2, d / 2), wall_mat);
}

void Layout::shell() {
  float lo_w, hi_w, lo_d, hi_d;
  switch (config_.type) {
    case RoomType::Kitchen:
      lo_w = 3.5f, hi_w = 6.0f, lo_d = 3.5f, hi_d = 6.5f;
      break;
    case RoomType::LivingRoom:
      lo_w = 4.5f, hi_w = 9.0f, lo_d = 4.0f, hi_d = 8.0f;
      break;
    case RoomType::Bedroom:
      lo_w = 3.5f, hi_w = 5.5f, lo_d = 3.5f, hi_d = 6.0f;
      break;
    default:
      lo_w = 2.25f, hi_w = 3.75f, lo_d = 2.5f, hi_d = 4.0f;
      break;
  }
  width_ = rng_.grid(lo_w, hi_w, kGrid);
  depth_ = rng_.grid(lo_d, hi_d, kGrid);
  height_ = rng_.grid(2.5f, 3.0f, 0.1f);
  const auto [floor_mat, wall_mat, ceiling_mat] = shell_materials();
  floor_mat_ = floor_mat, wall_mat_ = wall_mat, ceiling_mat_ = ceiling_mat;
  box_shell(floor_mat, wall_mat, ceiling_mat);

  // Door (a panel, or an opening onto a corridor stub) with free floor in
  // front of it, a light switch beside it.
  door_wall_ = rng_.below(4);
  const float len = wall_length(door_wall_);
  door_s_ = rng_.range(0.7f, len - 0.7f);
  if (open_door()) {
    door_opening(*asset("Door"));
  } else {
    need(place_wall("Door", door_wall_, door_s_, 0, Mode::Mounted), "the door");
  }
  {
    float x, z;
    wall_point(door_wall_, door_s_, 0.5f, x, z);
    const Rect r{x - 0.5f, z - 0.5f, x + 0.5f, z + 0.5f};
    blocks_.push_back({r, 0, 2.2f, Mode::Reserved});
    scene_.agent_start =
        Eigen::Vector2f(std::round(x / kGrid) * kGrid, std::round(z / kGrid) * kGrid);
  }
  const float side = rng_.chance(0.5f) ? 1.0f : -1.0f;
  int sw = place_wall("LightSwitch", door_wall_, door_s_ + side * 0.65f, 1.15f, Mode::Mounted);
  if (sw < 0)
    sw = place_wall("LightSwitch", door_wall_, door_s_ - side * 0.65f, 1.15f, Mode::Mounted);
  need(sw, "the light switch");
  // A window on another wall (bathrooms: high up).
  const int window_wall = (door_wall_ + 1 + rng_.below(3)) % 4;
  const float wlen = wall_length(window_wall);
  const float y = config_.type == RoomType::Bathroom ? 1.4f : 0.95f;
  if (wlen > 1.8f) {
    const float s = rng_.range(0.9f, wlen - 0.9f);
    if (open_window()) {
      window_opening(window_wall, s, y);
    } else {
      place_wall("Window", window_wall, s, y, Mode::Mounted);
    }
  }
  if (open_door() || open_window()) open_walls();
}

// The door as an opening kRoomDoorWidth wide centred on the grid line nearest
// the drawn spot (so the capsule passes it on that line with 0.25 m to each
// jamb), kept clear of wall-mounted things like the panel it replaces, onto
// a corridor stub: floor, ceiling, two side walls and an end wall outside the
// room, in the room's shell materials, and the door panel (the "Door" object)
// closing its far end, facing the room.
void Layout::door_opening(const Asset& door) {
  const float len = wall_length(door_wall_), t = kRoomWallThickness;
  door_s_ = std::clamp(std::round(door_s_ / kGrid) * kGrid, 3 * kGrid, len - 3 * kGrid);
  const int wall = door_wall_;
  const float s = door_s_, half = kRoomDoorWidth / 2;
  door_ = {wall, s - half, s + half, 0, kRoomDoorHeight};
  openings_.push_back({wall, s - half, s + half, 0, kRoomDoorHeight});
  {
    const V c = wall_frame(wall, s, 0.02f, 0);
    const V size = wall_size(wall, kRoomDoorWidth + 0.1f, 0, 0.04f);
    blocks_.push_back(
        {{c.x() - size.x() / 2, c.z() - size.z() / 2, c.x() + size.x() / 2, c.z() + size.z() / 2},
         0,
         kRoomDoorHeight,
         Mode::Mounted});
  }
  const V panel = door.size();
  const float inner = std::max(kRoomDoorStubWidth, panel.x() + 0.1f);
  const float stub_h = std::min(height_, std::max(kRoomDoorHeight + 0.2f, panel.y() + 0.15f));
  const float depth = kRoomDoorStubDepth;
  const float mid = -(t + depth / 2);  // offsets of the stub's interior, m into the room
  const float outer = inner + 2 * t;
  shell_piece("stub_floor", wall_size(wall, outer, t, depth + t),
              wall_frame(wall, s, -(t + (depth + t) / 2), -t / 2), floor_mat_);
  shell_piece("stub_ceiling", wall_size(wall, outer, t, depth + t),
              wall_frame(wall, s, -(t + (depth + t) / 2), stub_h + t / 2), ceiling_mat_);
  for (const float side : {-1.0f, 1.0f}) {
    shell_piece(side < 0 ? "stub_wall_a" : "stub_wall_b", wall_size(wall, t, stub_h, depth),
                wall_frame(wall, s + side * (inner + t) / 2, mid, stub_h / 2), wall_mat_);
  }
  shell_piece("stub_end", wall_size(wall, outer, stub_h, t),
              wall_frame(wall, s, -(t + depth + t / 2), stub_h / 2), wall_mat_);
  add_object(door, wall_frame(wall, s, -(t + depth) + panel.z() / 2 + 0.001f, 0), wall_yaw(wall),
             true, -1);
  const V a = wall_frame(wall, s - inner / 2, 0, 0),
          b = wall_frame(wall, s + inner / 2, -(t + depth), 0);
  stub_ = {std::min(a.x(), b.x()), std::min(a.z(), b.z()), std::max(a.x(), b.x()),
           std::max(a.z(), b.z())};
}

// The window as an opening the size of the pack's window at height y (when
// a panel of that size would fit there), framed by a generated "Window"
// object, with the outdoor backdrop beyond it.
void Layout::window_opening(int wall, float s, float y) {
  const Asset* a = asset("Window");
  const float ow = a->size().x(), oh = std::min(a->size().y(), height_ - 0.2f - y);
  if (oh < 0.4f) return;
  const V c = wall_frame(wall, s, 0.03f, 0);
  const V size = wall_size(wall, ow, 0, 0.06f);
  const Rect r{c.x() - size.x() / 2, c.z() - size.z() / 2, c.x() + size.x() / 2,
               c.z() + size.z() / 2};
  if (!clear_at(r, y, y + oh, Mode::Mounted)) return;
  blocks_.push_back({r, y, y + oh, Mode::Mounted});
  window_ = {wall, s - ow / 2, s + ow / 2, y, y + oh};
  openings_.push_back({wall, s - ow / 2, s + ow / 2, y, y + oh});

  WindowModel w = make_window_model(ow, oh, kRoomWallThickness, config_.textures);
  const int m =
      add_model(scene_, std::move(w.model), std::move(w.materials), std::move(w.textures));
  int count = 0;
  for (const auto& o : scene_.objects) count += o.category == "Window";
  SceneObject o;
  o.id = "Window_" + std::to_string(count);
  o.category = "Window";
  o.model = m;
  o.transform =
      Eigen::Translation3f(wall_frame(wall, s, 0, y)) *
      Eigen::AngleAxisf(static_cast<float>(wall_yaw(wall)) * float(M_PI) / 180.0f, V::UnitY());
  scene_.objects.push_back(o);
  source_.push_back("datnav window opening (frame and glass)");
  license_.push_back("CC0-1.0");
  yaw_.push_back(wall_yaw(wall));
  window_backdrop(wall, s, ow);
}

// The backdrop of a window ow m wide at s on `wall`: a back plane kBack
// beyond the wall and two side planes joining it to the wall, facing the
// window, tall and wide enough that every view out through the opening ends
// on them (a view that grazes the wall runs sideways onto a side plane):
// bands of ground, a hedge and sky. Vertical planes only, so that no floor
// lies outside.
void Layout::window_backdrop(int wall, float s, float ow) {
  const float t = kRoomWallThickness;
  constexpr float kBack = 2.0f, kSide = 3.0f, kBottom = -5.0f;
  const float top = height_ + 6.0f, horizon = 1.1f, hedge = 1.9f;
  Model backdrop;
  backdrop.source = "window_backdrop";
  const float bands[4] = {kBottom, horizon, hedge, top};
  const Eigen::Vector3f colours[3] = {
      {0.45f, 0.55f, 0.36f}, {0.22f, 0.40f, 0.22f}, {0.66f, 0.80f, 0.93f}};
  const int first_material = static_cast<int>(scene_.materials.size());
  for (int band = 0; band < 3; ++band) {
    Material mat;
    mat.name = band == 0 ? "backdrop_ground" : band == 1 ? "backdrop_hedge" : "backdrop_sky";
    mat.base_color = {colours[band].x(), colours[band].y(), colours[band].z(), 1};
    scene_.materials.push_back(mat);
    MeshPart part;
    part.material = first_material + band;
    const float y0 = bands[band], y1 = bands[band + 1];
    // Quad corners as (along offset from s, outward distance beyond the
    // outer face), a back plane and the two sides, each facing the window.
    const float half = ow / 2 + kSide;
    const float quads[3][4] = {
        {-half, kBack, half, kBack}, {-half, 0, -half, kBack}, {half, kBack, half, 0}};
    for (const auto& q : quads) {
      const V a0 = wall_frame(wall, s + q[0], -(t + q[1]), y0) - wall_frame(wall, s, -t, 0);
      const V a1 = wall_frame(wall, s + q[2], -(t + q[3]), y0) - wall_frame(wall, s, -t, 0);
      const V up(0, y1 - y0, 0);
      V normal = (a1 - a0).cross(up).normalized();
      if (normal.dot(-a0) < 0) normal = -normal;  // walls 2 and 3 mirror (s, offset)
      const auto base = static_cast<std::uint32_t>(part.positions.size());
      for (const V& p : {a0, a1, V(a1 + up), V(a0 + up)}) {
        part.positions.push_back(p);
        part.normals.push_back(normal);
      }
      for (const std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) part.indices.push_back(base + i);
    }
    backdrop.parts.push_back(std::move(part));
  }
  for (const auto& part : backdrop.parts)
    for (const auto& q : part.positions) backdrop.bounds.extend(q);
  scene_.models.push_back(std::move(backdrop));
  ArchitecturePiece piece;
  piece.model = static_cast<int>(scene_.models.size()) - 1;
  piece.transform = Eigen::Translation3f(wall_frame(wall, s, -t, 0));
  scene_.architecture.push_back(piece);
}

// The four walls of a single room with its door's and window's openings cut
// through them: one model, like an apartment room's walls.
void Layout::open_walls() {
  const float t = kRoomWallThickness;
  MeshPart walls = detail::walls_with_openings(width_, depth_, height_, t, openings_, wall_mat_);
  if (const auto it = shell_metres_.find(wall_mat_); it != shell_metres_.end())
    planar_uvs(walls, V::Zero(), it->second);
  Model model;
  model.source = "shell_walls";
  model.parts.push_back(std::move(walls));
  for (const auto& q : model.parts[0].positions) model.bounds.extend(q);
  scene_.models.push_back(std::move(model));
  ArchitecturePiece a;
  a.model = static_cast<int>(scene_.models.size()) - 1;
  a.transform = Eigen::Translation3f(V::Zero());
  scene_.architecture.push_back(a);
}

// A room of an apartment: its size comes from the plan; while it is
// furnished it stands alone behind closed walls (the apartment's walls with
// their doorways replace them later), with the floor and wall in front of
// every doorway kept clear, the light switch beside the first doorway and a
// window on an outside wall.
void Layout::apartment_shell() {
  width_ = plan_->width;
  depth_ = plan_->depth;
  height_ = plan_->height;
  const auto [floor_mat, wall_mat, ceiling_mat] = shell_materials();
  box_shell(floor_mat, wall_mat, ceiling_mat);
  assert(!plan_->openings.empty());
  for (const auto& o : plan_->openings) {
    constexpr float kMouth = 0.8f, kSide = 0.1f;
    Rect r;
    switch (o.wall) {
      case 0:
        r = {o.s0 - kSide, 0, o.s1 + kSide, kMouth};
        break;
      case 1:
        r = {width_ - kMouth, o.s0 - kSide, width_, o.s1 + kSide};
        break;
      case 2:
        r = {o.s0 - kSide, depth_ - kMouth, o.s1 + kSide, depth_};
        break;
      default:
        r = {0, o.s0 - kSide, kMouth, o.s1 + kSide};
        break;
    }
    blocks_.push_back({r, 0, height_, Mode::Opening});
  }
  const auto& main = plan_->openings.front();
  door_wall_ = main.wall;
  door_s_ = (main.s0 + main.s1) / 2;
  {
    float x, z;
    wall_point(door_wall_, door_s_, 0.5f, x, z);
    scene_.agent_start =
        Eigen::Vector2f(std::round(x / kGrid) * kGrid, std::round(z / kGrid) * kGrid);
  }
  const bool after = rng_.chance(0.5f);
  int sw = place_wall("LightSwitch", main.wall, after ? main.s1 + 0.2f : main.s0 - 0.2f, 1.15f,
                      Mode::Mounted);
  if (sw < 0)
    sw = place_wall("LightSwitch", main.wall, after ? main.s0 - 0.2f : main.s1 + 0.2f, 1.15f,
                    Mode::Mounted);
  need(sw, "the light switch");
  if (plan_->entrance_wall >= 0) {
    const float len = wall_length(plan_->entrance_wall);
    place_wall("Door", plan_->entrance_wall, len / 2, 0, Mode::Mounted);  // decoration only
  }
  std::vector<int> outside = plan_->exterior_walls;
  rng_.shuffle(outside);
  const float y = config_.type == RoomType::Bathroom && !plan_->hallway ? 1.4f : 0.95f;
  bool window = false;
  for (int w : outside) {
    const float wlen = wall_length(w);
    for (int t = 0; t < 6 && !window && wlen > 1.8f; ++t)
      window = place_wall("Window", w, rng_.range(0.9f, wlen - 0.9f), y, Mode::Mounted) >= 0;
  }
}

// A hallway keeps its floor free: pictures on the walls, perhaps a rug and a
// plant at a blind end.
void Layout::hallway() {
  for (int k = 0; k < 2; ++k) {
    if (rng_.chance(0.6f)) place_wall_random("Painting", 20, 1.4f, Mode::Mounted);
  }
  if (rng_.chance(0.5f)) place_free("Rug", 20, Mode::Flat);
  if (rng_.chance(0.5f)) place_wall_random("FloorPlant", 10);
}

}  // namespace datnav::scenes::room_layout
