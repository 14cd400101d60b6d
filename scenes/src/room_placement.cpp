// The room Layout's placement primitives (room_layout.h): assets, footprints,
// free-floor checks, objects against walls, on the floor and on receptacles.
#include "room_layout.h"

namespace datnav::scenes::room_layout {

const Asset* Layout::asset(const std::string& kind, int variant) {
  auto a = pack_.get(kind, variant < 0 ? variant_of(kind) : variant);
  if (!a) throw a.error();
  return *a;
}

bool Layout::free_floor_connected(const std::vector<Block>& blocks) const {
  const int nx = static_cast<int>(std::lround(width_ / kGrid));
  const int nz = static_cast<int>(std::lround(depth_ / kGrid));
  std::vector<std::uint8_t> free((nx + 1) * (nz + 1), 0);
  int total = 0, first = -1;
  for (int ix = 1; ix < nx; ++ix) {
    for (int iz = 1; iz < nz; ++iz) {
      const float x = ix * kGrid, z = iz * kGrid;
      bool ok = true;
      for (const auto& b : blocks) {
        if (b.mode == Mode::Floor && b.rect.distance(x, z) < kAgentRadius + 0.03f) {
          ok = false;
          break;
        }
      }
      if (ok) {
        free[ix * (nz + 1) + iz] = 1;
        ++total;
        if (first < 0) first = ix * (nz + 1) + iz;
      }
    }
  }
  if (total < 4) return false;
  std::vector<int> stack = {first};
  free[first] = 2;
  int seen = 1;
  while (!stack.empty()) {
    const int c = stack.back();
    stack.pop_back();
    const int ix = c / (nz + 1), iz = c % (nz + 1);
    const int nb[4][2] = {{ix + 1, iz}, {ix - 1, iz}, {ix, iz + 1}, {ix, iz - 1}};
    for (const auto& n : nb) {
      if (n[0] < 0 || n[0] > nx || n[1] < 0 || n[1] > nz) continue;
      const int k = n[0] * (nz + 1) + n[1];
      if (free[k] == 1) {
        free[k] = 2;
        ++seen;
        stack.push_back(k);
      }
    }
  }
  return seen == total;
}

int Layout::add_object(const Asset& a, const V& position, int yaw, bool is_static, int parent) {
  auto [it, inserted] = model_of_.emplace(&a, -1);
  if (inserted && config_.textures) {
    it->second = add_model(scene_, a.geometry.model, a.geometry.materials, a.geometry.textures);
  } else if (inserted) {
    ImportedModel plain = a.geometry;
    fold_textures(plain);
    it->second = add_model(scene_, std::move(plain.model), std::move(plain.materials), {});
  }
  int count = 0;
  for (const auto& o : scene_.objects) count += o.category == a.category;
  SceneObject o;
  o.id = a.category + "_" + std::to_string(count);
  o.category = a.category;
  o.model = it->second;
  o.transform = Eigen::Translation3f(position) *
                Eigen::AngleAxisf(static_cast<float>(yaw) * float(M_PI) / 180.0f, V::UnitY());
  o.is_static = is_static;
  o.parent = parent;
  scene_.objects.push_back(o);
  source_.push_back(a.source);
  license_.push_back(a.license);
  yaw_.push_back(yaw);
  return static_cast<int>(scene_.objects.size()) - 1;
}

int Layout::place_at(const std::string& kind, float cx, float cz, int yaw, float y0, Mode mode,
                     int variant) {
  const Asset* a = asset(kind, variant);
  const Rect r = footprint(*a, cx, cz, yaw);
  const float y1 = y0 + a->size().y();
  if (!clear_at(r, y0, y1, mode)) return -1;
  Block block{r, y0, y1, mode};
  if (mode == Mode::Floor) {
    blocks_.push_back(block);
    const bool ok = free_floor_connected(blocks_);
    blocks_.pop_back();
    if (!ok) return -1;
  }
  blocks_.push_back(block);
  return add_object(*a, V(cx, y0, cz), yaw, true, -1);
}

bool Layout::clear_at(const Rect& r, float y0, float y1, Mode mode) const {
  constexpr float eps = 1e-3f;
  if (r.x0 < -eps || r.z0 < -eps || r.x1 > width_ + eps || r.z1 > depth_ + eps) return false;
  if (y1 > height_ - 0.05f) return false;
  for (const auto& b : blocks_) {
    if (mode == Mode::Flat || b.mode == Mode::Flat) {
      if (mode == Mode::Flat && b.mode == Mode::Flat && r.overlaps(b.rect, kGap)) return false;
      continue;
    }
    if (b.mode == Mode::Reserved && mode == Mode::Mounted) continue;
    if (r.overlaps(b.rect, kGap) && y0 < b.y1 && b.y0 < y1) return false;
  }
  return true;
}

int Layout::place_wall(const std::string& kind, int wall, float s, float y0, Mode mode,
                       int variant) {
  const Asset* a = asset(kind, variant);
  const float d = a->size().z();
  float x, z;
  wall_point(wall, s, d / 2 + 0.001f, x, z);
  return place_at(kind, x, z, wall_yaw(wall), y0, mode, variant);
}

int Layout::place_wall_random(const std::string& kind, int tries, float y0, Mode mode,
                              int variant) {
  const Asset* a = asset(kind, variant);
  const float w = a->size().x();
  for (int t = 0; t < tries; ++t) {
    const int wall = rng_.below(4);
    const float len = wall_length(wall);
    if (w > len - 0.1f) continue;
    // Corners are as likely as anywhere else.
    const float s = rng_.chance(0.3f) ? (rng_.chance(0.5f) ? w / 2 + 0.01f : len - w / 2 - 0.01f)
                                      : rng_.range(w / 2, len - w / 2);
    const int placed = place_wall(kind, wall, s, y0, mode, variant);
    if (placed >= 0) return placed;
  }
  return -1;
}

int Layout::place_free(const std::string& kind, int tries, Mode mode) {
  const Asset* a = asset(kind);
  for (int t = 0; t < tries; ++t) {
    const int yaw = 90 * rng_.below(4);
    const float r = 0.5f * std::max(a->size().x(), a->size().z());
    if (!(width_ - 2 * r - 0.8f > 0) || !(depth_ - 2 * r - 0.8f > 0)) return -1;
    const float x = rng_.range(r + 0.4f, width_ - r - 0.4f);
    const float z = rng_.range(r + 0.4f, depth_ - r - 0.4f);
    const int placed = place_at(kind, x, z, yaw, 0, mode);
    if (placed >= 0) return placed;
  }
  return -1;
}

void Layout::build_physics() {
  Scene statics = scene_;
  statics.objects.erase(std::remove_if(statics.objects.begin(), statics.objects.end(),
                                       [](const SceneObject& o) { return !o.is_static; }),
                        statics.objects.end());
  // Keep indices: every object placed so far is static (small ones come after).
  statics.compute_bounds();
  auto world = PhysicsWorld::build(statics, AgentBody{});
  if (!world) throw world.error();
  statics_.emplace(std::move(world).value());
}

int Layout::place_on(const std::string& kind, const std::vector<int>& receptacles, bool is_static,
                     int tries) {
  if (receptacles.empty()) return -1;
  if (!statics_) build_physics();
  const Asset* a = asset(kind);
  const V size = a->size();
  for (int t = 0; t < tries; ++t) {
    const int parent = receptacles[rng_.below(static_cast<int>(receptacles.size()))];
    if (parent < 0) continue;
    const SceneObject& p = scene_.objects[parent];
    const Eigen::AlignedBox3f& pb = p.world_bounds;
    const int yaw = (yaw_[parent] + (rng_.chance(0.3f) ? 90 * rng_.below(4) : 0)) % 360;
    const bool swapped = yaw == 90 || yaw == 270;
    const float hx = (swapped ? size.z() : size.x()) / 2 + 0.02f;
    const float hz = (swapped ? size.x() : size.z()) / 2 + 0.02f;
    if (pb.min().x() + hx > pb.max().x() - hx || pb.min().z() + hz > pb.max().z() - hz) continue;
    const float x = rng_.range(pb.min().x() + hx, pb.max().x() - hx);
    const float z = rng_.range(pb.min().z() + hz, pb.max().z() - hz);
    // The support must be the receptacle itself under the centre and all four
    // corners, and flat; nothing may hang over the object.
    float top = -1e9f, bottom = 1e9f;
    bool ok = true;
    const float cx[5] = {0, -0.8f, 0.8f, -0.8f, 0.8f}, cz[5] = {0, -0.8f, -0.8f, 0.8f, 0.8f};
    for (int k = 0; k < 5 && ok; ++k) {
      const float px = x + cx[k] * (hx - 0.02f), pz = z + cz[k] * (hz - 0.02f);
      const auto hit = statics_->ray_cast(V(px, pb.max().y() + 0.5f, pz), V(px, pb.min().y(), pz));
      if (!hit || hit->object != parent || hit->normal.y() < 0.9f) {
        ok = false;
      } else {
        top = std::max(top, hit->point.y());
        bottom = std::min(bottom, hit->point.y());
      }
    }
    if (!ok || top - bottom > 0.02f) continue;
    if (statics_->ray_cast(V(x, top + 0.01f, z), V(x, top + size.y() + 0.05f, z))) continue;
    const Rect r{x - hx + 0.02f, z - hz + 0.02f, x + hx - 0.02f, z + hz - 0.02f};
    const float y0 = top + (is_static ? 0.0f : 0.002f), y1 = y0 + size.y();
    bool clear = true;
    for (const auto& b : small_) {
      if (r.overlaps(b.rect, kGap) && y0 < b.y1 && b.y0 < y1) clear = false;
    }
    // Also clear of furniture standing next to the receptacle.
    for (const auto& b : blocks_) {
      if (b.mode == Mode::Floor && r.overlaps(b.rect, 0) && y0 < b.y1 && b.y0 < y1 &&
          !b.rect.overlaps(Rect{pb.min().x(), pb.min().z(), pb.max().x(), pb.max().z()}, -0.01f)) {
        clear = false;
      }
    }
    if (!clear) continue;
    small_.push_back({r, y0, y1, Mode::Floor});
    const int object = add_object(*a, V(x, y0, z), yaw, is_static, parent);
    scene_.objects[object].world_bounds = Eigen::AlignedBox3f(V(r.x0, y0, r.z0), V(r.x1, y1, r.z1));
    return object;
  }
  return -1;
}

}  // namespace datnav::scenes::room_layout
