#include "datnav/env/state_cache.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>

#include "datnav/base/file_io.h"
#include "datnav/base/json_checked.h"
#include "datnav/nav/world.h"
#include "datnav/render/detector.h"
#include "hdf5_file.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using hdf5::File;
using nlohmann::json;

// cache.json's members, range-checked: an Error names the file and the field.
class MetaReader {
 public:
  explicit MetaReader(const std::string& file) : file_(file) {}
  const std::optional<Error>& error() const { return error_; }

  const json* member(const json& j, const std::string& parent, const char* key) {
    if (error_) return nullptr;
    const std::string field = parent.empty() ? key : parent + "." + key;
    if (!j.is_object()) return fail(parent.empty() ? "the file" : parent, "must be an object");
    const auto it = j.find(key);
    if (it == j.end()) return fail(field, "missing");
    return &*it;
  }
  int integer(const json& j, const std::string& parent, const char* key, int min, int max) {
    const json* v = member(j, parent, key);
    if (!v) return 0;
    const std::string field = parent.empty() ? key : parent + "." + key;
    auto n = json_int(*v, file_, field);
    if (!n) return set(n.error()), 0;
    if (*n < min || *n > max)
      return fail(field, std::to_string(*n) + " is out of range [" + std::to_string(min) + ", " +
                             std::to_string(max) + "]"),
             0;
    return *n;
  }
  float number(const json& j, const std::string& parent, const char* key) {
    const json* v = member(j, parent, key);
    if (!v) return 0;
    auto n = json_float(*v, file_, parent.empty() ? key : parent + "." + key);
    if (!n) return set(n.error()), 0.0f;
    return *n;
  }
  std::string text(const json& j, const std::string& parent, const char* key) {
    const json* v = member(j, parent, key);
    if (!v) return {};
    if (!v->is_string())
      return fail(parent.empty() ? key : parent + "." + key, "must be a string"), "";
    return v->get<std::string>();
  }
  std::nullptr_t fail(const std::string& field, const std::string& what) {
    if (!error_) error_ = make_error(file_, field + ": " + what);
    return nullptr;
  }

 private:
  void set(Error e) {
    if (!error_) error_ = std::move(e);
  }
  std::string file_;
  std::optional<Error> error_;
};

ProtocolConfig protocol_from_json(MetaReader& r, const json& j) {
  ProtocolConfig p;
  const std::string at = "protocol";
  p.grid_size = r.number(j, at, "grid_size");
  p.rotate_step_deg = r.integer(j, at, "rotate_step_deg", 1, 360);
  p.look_step_deg = r.integer(j, at, "look_step_deg", 1, 180);
  p.horizon_min_deg = r.integer(j, at, "horizon_min_deg", -90, 90);
  p.horizon_max_deg = r.integer(j, at, "horizon_max_deg", -90, 90);
  p.max_floor_slope_deg = r.number(j, at, "max_floor_slope_deg");
  p.vertical_fov_deg = r.number(j, at, "vertical_fov_deg");
  p.aspect = r.number(j, at, "aspect");
  p.visibility_distance = r.number(j, at, "visibility_distance");
  if (const json* b = r.member(j, at, "body")) {
    const std::string body = at + ".body";
    p.body.radius = r.number(*b, body, "radius");
    p.body.height = r.number(*b, body, "height");
    p.body.step_height = r.number(*b, body, "step_height");
    p.body.camera_height = r.number(*b, body, "camera_height");
  }
  return p;
}

}  // namespace

const TargetSet& StateCache::targets() const {
  const TargetSet* set = find_target_set(target_set);
  return set ? *set : ai2thor_target_set();
}

int StateCache::state_index(const AgentPose& pose) const {
  const int cx = pose.ix - min_ix, cz = pose.iz - min_iz;
  if (cx < 0 || cz < 0 || cx >= span_x || cz >= span_z) return -1;
  const int first = position_lookup[std::size_t(cx) * span_z + cz];
  if (first < 0) return -1;
  const ProtocolConfig& c = protocol;
  if (pose.rotation < 0 || pose.rotation >= 360 || pose.rotation % c.rotate_step_deg) return -1;
  const int dh = pose.horizon - c.horizon_min_deg;
  if (dh < 0 || dh % c.look_step_deg || dh / c.look_step_deg >= c.horizon_count()) return -1;
  return first + (pose.rotation / c.rotate_step_deg) * c.horizon_count() + dh / c.look_step_deg;
}

Expected<StateCacheMeta> parse_state_cache_meta(std::string_view text, const std::string& file) {
  auto parsed = parse_json_checked(text, file);
  if (!parsed) return parsed.error();
  const json& meta = *parsed;
  MetaReader r(file);
  StateCacheMeta out;
  StateCache& c = out.cache;
  const std::string format = r.text(meta, "", "format");
  if (!r.error() && format != kStateCacheFormat)
    return make_error(file, "format \"" + format + "\", this datnav reads \"" + kStateCacheFormat +
                                "\"; rebuild it with datnav cache");
  c.info.scene_id = r.text(meta, "", "scene_id");
  c.info.room_type = r.text(meta, "", "room_type");
  c.info.split = r.text(meta, "", "split");
  c.info.floorplan = r.integer(meta, "", "floorplan", std::numeric_limits<int>::min(),
                               std::numeric_limits<int>::max());
  if (meta.is_object() && meta.contains("target_set")) {
    c.target_set = r.text(meta, "", "target_set");
    if (!r.error() && !find_target_set(c.target_set))
      r.fail("target_set",
             "\"" + c.target_set + "\" is not a target set (" + target_set_names() + ")");
  }
  c.scene_name = r.text(meta, "", "scene_name");
  c.datnav_version = r.text(meta, "", "datnav_version");
  if (const json* p = r.member(meta, "", "protocol")) c.protocol = protocol_from_json(r, *p);
  constexpr int kMaxSize = 1 << 14;  // pixels a side
  c.render_size = r.integer(meta, "", "render_size", 0, kMaxSize);
  c.image_size = r.integer(meta, "", "image_size", 0, kMaxSize);
  c.feature_size = r.integer(meta, "", "feature_size", 0, 1 << 24);
  c.features_spec = r.text(meta, "", "features_spec");
  // Caches written before learned detectors have neither key.
  if (meta.is_object() && meta.contains("learned_detector")) {
    c.learned_detector = r.text(meta, "", "learned_detector");
    c.learned_appearance = r.integer(meta, "", "learned_appearance", 0, 1 << 16);
  }
  out.states = r.integer(meta, "", "states", 1, std::numeric_limits<int>::max());
  if (const json* objects = r.member(meta, "", "objects")) {
    if (!objects->is_array()) r.fail("objects", "must be an array");
    for (std::size_t i = 0; !r.error() && i < objects->size(); ++i) {
      const json& o = (*objects)[i];
      const std::string at = "objects[" + std::to_string(i) + "]";
      CachedObject obj;
      obj.id = r.text(o, at, "id");
      obj.category = r.text(o, at, "category");
      const auto t = c.targets().index(obj.category);
      obj.target = t ? *t : -1;
      if (const json* centre = r.member(o, at, "centre")) {
        if (!centre->is_array() || centre->size() != 3) {
          r.fail(at + ".centre", "needs 3 numbers");
        } else {
          for (int k = 0; k < 3; ++k) {
            auto v = json_float((*centre)[k], file, at + ".centre[" + std::to_string(k) + "]");
            if (!v) return v.error();
            obj.centre[k] = *v;
          }
        }
      }
      c.objects.push_back(std::move(obj));
    }
    if (!r.error() && c.objects.size() > std::size_t(std::numeric_limits<std::int16_t>::max()))
      r.fail("objects", "more than 32767 objects");
  }
  if (r.error()) return *r.error();
  if (const std::string bad = c.protocol.validate(); !bad.empty())
    return make_error(file, "protocol: " + bad);
  return out;
}

namespace {

// cache.json of `dir` into `c`; returns the state count it gives.
Expected<int> read_cache_meta(const std::string& dir, StateCache& c) {
  const fs::path root(dir);
  const std::string meta_path = (root / "cache.json").string();
  if (!fs::is_directory(root)) return make_error(dir, "no such cache folder");
  if (!fs::exists(meta_path)) {
    if (fs::exists(dir + ".partial"))
      return make_error(meta_path,
                        "missing: the cache of this scene was interrupted; rerun "
                        "datnav cache to finish it");
    return make_error(meta_path, "missing (not a datnav state cache folder)");
  }
  std::string text;
  {
    std::ifstream in(meta_path, std::ios::binary);
    if (!in) return make_error(meta_path, std::string("cannot be read: ") + std::strerror(errno));
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad())
      return make_error(meta_path, std::string("cannot be read: ") + std::strerror(errno));
  }
  auto parsed = parse_state_cache_meta(text, meta_path);
  if (!parsed) return parsed.error();
  const int n = parsed->states;
  c = std::move(parsed->cache);
  c.dir = dir;
  return n;
}

// The per-state pose columns of states.h5 (they become StateCache::poses).
struct PoseColumns {
  std::vector<std::int32_t> ix, iz, rotation, horizon;
  std::vector<float> floor_y;
};

// states.h5's tables of `n` states into `c`; its pose columns returned.
Expected<PoseColumns> read_state_tables(const std::string& states_path, int n, StateCache& c) {
  auto file = File::open(states_path);
  if (!file) return file.error();
  auto format = file->attribute("format");
  if (!format) return format.error();
  if (*format != kStateCacheFormat)
    return make_error(states_path,
                      "format \"" + *format + "\", expected \"" + kStateCacheFormat + "\"");
  const hsize_t N = hsize_t(n), C = hsize_t(c.target_count());
  auto ix = file->read<std::int32_t>("ix", {N});
  auto iz = file->read<std::int32_t>("iz", {N});
  auto rotation = file->read<std::int32_t>("rotation", {N});
  auto horizon = file->read<std::int32_t>("horizon", {N});
  auto floor_y = file->read<float>("floor_y", {N});
  auto transitions = file->read<std::int32_t>("transitions", {N, hsize_t(kNumActions)});
  auto ray_offsets = file->read<std::int32_t>("visible_ray_offsets", {N + 1});
  auto ray_objects = file->read<std::int32_t>("visible_ray_objects");
  auto ray_targets = file->read<std::uint32_t>("visible_ray_targets", {N});
  auto optimal = file->read<std::int8_t>("optimal_action", {N, C});
  auto distance = file->read<std::int16_t>("distance", {N, C});
  for (const Error* e :
       {ix ? nullptr : &ix.error(), iz ? nullptr : &iz.error(),
        rotation ? nullptr : &rotation.error(), horizon ? nullptr : &horizon.error(),
        floor_y ? nullptr : &floor_y.error(), transitions ? nullptr : &transitions.error(),
        ray_offsets ? nullptr : &ray_offsets.error(), ray_objects ? nullptr : &ray_objects.error(),
        ray_targets ? nullptr : &ray_targets.error(), optimal ? nullptr : &optimal.error(),
        distance ? nullptr : &distance.error()}) {
    if (e) return *e;
  }
  c.transitions = std::move(transitions).value();
  c.ray_offsets = std::move(ray_offsets).value();
  c.ray_objects = std::move(ray_objects).value();
  c.ray_targets = std::move(ray_targets).value();
  c.optimal_action = std::move(optimal).value();
  c.distance = std::move(distance).value();
  if (c.render_size > 0) {
    auto po = file->read<std::int32_t>("visible_pixel_offsets", {N + 1});
    auto pv = file->read<std::int32_t>("visible_pixel_objects");
    auto dobj = file->read<std::int16_t>("detection_object", {N, C});
    auto dpix = file->read<std::int32_t>("detection_pixels", {N, C});
    auto dbox = file->read<std::int16_t>("detection_box", {N, C, 4});
    auto dconf = file->read<float>("detection_confidence", {N, C});
    for (const Error* e : {po ? nullptr : &po.error(), pv ? nullptr : &pv.error(),
                           dobj ? nullptr : &dobj.error(), dpix ? nullptr : &dpix.error(),
                           dbox ? nullptr : &dbox.error(), dconf ? nullptr : &dconf.error()}) {
      if (e) return *e;
    }
    c.pixel_offsets = std::move(po).value();
    c.pixel_objects = std::move(pv).value();
    c.det_object = std::move(dobj).value();
    c.det_pixels = std::move(dpix).value();
    c.det_box = std::move(dbox).value();
    c.det_confidence = std::move(dconf).value();
  }
  PoseColumns columns;
  columns.ix = std::move(ix).value();
  columns.iz = std::move(iz).value();
  columns.rotation = std::move(rotation).value();
  columns.horizon = std::move(horizon).value();
  columns.floor_y = std::move(floor_y).value();
  return columns;
}

// Consistency: indices in range, CSR monotone.
Expected<bool> check_state_tables(const StateCache& c, int n, const std::string& states_path) {
  const int objects = static_cast<int>(c.objects.size());
  auto bad = [&](const std::string& what) { return make_error(states_path, what); };
  for (std::int32_t t : c.transitions) {
    if (t < 0 || t >= n) return bad("transitions: state index out of range");
  }
  auto check_csr = [&](const std::vector<std::int32_t>& offsets,
                       const std::vector<std::int32_t>& values) -> bool {
    if (offsets.empty() || offsets.front() != 0 ||
        offsets.back() != static_cast<std::int32_t>(values.size()))
      return false;
    for (std::size_t i = 1; i < offsets.size(); ++i) {
      if (offsets[i] < offsets[i - 1]) return false;
    }
    for (std::int32_t o : values) {
      if (o < 0 || o >= objects) return false;
    }
    return true;
  };
  if (!check_csr(c.ray_offsets, c.ray_objects))
    return bad("visible_ray_offsets/objects: inconsistent");
  if (c.render_size > 0 && !check_csr(c.pixel_offsets, c.pixel_objects))
    return bad("visible_pixel_offsets/objects: inconsistent");
  for (std::int16_t o : c.det_object) {
    if (o < -1 || o >= objects) return bad("detection_object: object index out of range");
  }
  return true;
}

// The poses from their columns (states in NavGraph order, checked) and the
// grid-position lookup.
Expected<bool> index_poses(const PoseColumns& columns, int n, const std::string& states_path,
                           StateCache& c) {
  auto bad = [&](const std::string& what) { return make_error(states_path, what); };
  const int per_position = c.protocol.rotation_count() * c.protocol.horizon_count();
  if (n % per_position) return bad("state count is not a multiple of the states per position");
  c.poses.resize(n);
  int min_x = 1 << 30, min_z = 1 << 30, max_x = -(1 << 30), max_z = -(1 << 30);
  for (int s = 0; s < n; ++s) {
    AgentPose& p = c.poses[s];
    p.ix = columns.ix[s];
    p.iz = columns.iz[s];
    p.rotation = columns.rotation[s];
    p.horizon = columns.horizon[s];
    p.floor_y = columns.floor_y[s];
    const int k = s % per_position;
    const int base = s - k;
    if (p.rotation != (k / c.protocol.horizon_count()) * c.protocol.rotate_step_deg ||
        p.horizon != c.protocol.horizon_min_deg +
                         (k % c.protocol.horizon_count()) * c.protocol.look_step_deg ||
        columns.ix[s] != columns.ix[base] || columns.iz[s] != columns.iz[base])
      return bad("states are not in NavGraph order (corrupt cache)");
    min_x = std::min(min_x, p.ix), max_x = std::max(max_x, p.ix);
    min_z = std::min(min_z, p.iz), max_z = std::max(max_z, p.iz);
  }
  c.min_ix = min_x;
  c.min_iz = min_z;
  c.span_x = max_x - min_x + 1;
  c.span_z = max_z - min_z + 1;
  c.position_lookup.assign(std::size_t(c.span_x) * c.span_z, -1);
  for (int s = 0; s < n; s += per_position) {
    auto& cell =
        c.position_lookup[std::size_t(c.poses[s].ix - min_x) * c.span_z + (c.poses[s].iz - min_z)];
    if (cell >= 0) return bad("a grid position appears twice (corrupt cache)");
    cell = s;
  }
  return true;
}

}  // namespace

Expected<StateCache> read_state_cache(const std::string& dir) {
  StateCache c;
  c.dir = dir;
  auto n = read_cache_meta(dir, c);
  if (!n) return n.error();
  const fs::path root(dir);
  const std::string states_path = (root / "states.h5").string();
  auto columns = read_state_tables(states_path, *n, c);
  if (!columns) return columns.error();
  if (auto checked = check_state_tables(c, *n, states_path); !checked) return checked.error();
  if (auto indexed = index_poses(*columns, *n, states_path, c); !indexed) return indexed.error();
  if (!fs::exists(root / "graph.json"))
    return make_error((root / "graph.json").string(), "missing");
  return c;
}

struct StateImageReader::Impl {
  File file;
  int size = 0;
  int states = 0;
};

StateImageReader::StateImageReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StateImageReader::StateImageReader(StateImageReader&&) noexcept = default;
StateImageReader& StateImageReader::operator=(StateImageReader&&) noexcept = default;
StateImageReader::~StateImageReader() = default;
int StateImageReader::size() const { return impl_->size; }

Expected<StateImageReader> StateImageReader::open(const StateCache& cache) {
  const std::string path = (fs::path(cache.dir) / "images.h5").string();
  if (cache.image_size <= 0)
    return make_error(cache.dir, "this cache holds no images (built with --image-size 0)");
  auto file = File::open(path);
  if (!file) return file.error();
  const hsize_t s = hsize_t(cache.image_size);
  auto shape = file->shape("images");
  if (!shape) return shape.error();
  if (*shape != std::vector<hsize_t>{hsize_t(cache.state_count()), s, s, 3})
    return make_error(path, "images: shape does not match cache.json (states " +
                                std::to_string(cache.state_count()) + ", size " +
                                std::to_string(cache.image_size) + ")");
  auto impl =
      std::make_unique<Impl>(Impl{std::move(file).value(), cache.image_size, cache.state_count()});
  return StateImageReader(std::move(impl));
}

Expected<bool> StateImageReader::read(int state, std::vector<std::uint8_t>& rgb) const {
  if (state < 0 || state >= impl_->states)
    return make_error(impl_->file.path(), "state " + std::to_string(state) + " out of range");
  rgb.resize(std::size_t(impl_->size) * impl_->size * 3);
  return impl_->file.read_rows<std::uint8_t>("images", hsize_t(state), 1, rgb.data());
}

Expected<std::vector<float>> read_state_features(const StateCache& cache) {
  const std::string path = (fs::path(cache.dir) / "features.h5").string();
  if (cache.feature_size <= 0) return make_error(cache.dir, "this cache holds no features");
  auto file = File::open(path);
  if (!file) return file.error();
  return file->read<float>("features", {hsize_t(cache.state_count()), hsize_t(cache.feature_size)});
}

Expected<bool> load_learned_rows(StateCache& cache) {
  if (cache.learned) return true;
  if (cache.learned_detector.empty())
    return make_error(cache.dir, "this cache holds no learned detector's rows");
  const std::string path = (fs::path(cache.dir) / "learned.h5").string();
  auto file = File::open(path);
  if (!file) return file.error();
  const hsize_t N = hsize_t(cache.state_count()), C = hsize_t(cache.target_count());
  auto present = file->read<std::uint8_t>("present", {N, C});
  auto confidence = file->read<float>("confidence", {N, C});
  auto box = file->read<float>("box", {N, C, 4});
  auto appearance = file->read<float>("appearance", {N, C, hsize_t(cache.learned_appearance)});
  for (const Error* e :
       {present ? nullptr : &present.error(), confidence ? nullptr : &confidence.error(),
        box ? nullptr : &box.error(), appearance ? nullptr : &appearance.error()}) {
    if (e) return *e;
  }
  auto rows = std::make_shared<StateCache::LearnedRows>();
  rows->present = std::move(present).value();
  rows->confidence = std::move(confidence).value();
  rows->box = std::move(box).value();
  rows->appearance = std::move(appearance).value();
  cache.learned = std::move(rows);
  return true;
}

Expected<bool> load_feature_rows(StateCache& cache) {
  if (cache.feature_rows) return true;
  auto rows = read_state_features(cache);
  if (!rows) return rows.error();
  cache.feature_rows = std::make_shared<const std::vector<float>>(std::move(rows).value());
  return true;
}

}  // namespace datnav
