// Writing a scene's state cache (datnav cache): every grid state's pose,
// successors, visible objects, rule and learned detections, image and
// features, then the optimal actions, into SCENE.partial, renamed when
// complete. Reading is state_cache.cpp.
#include "datnav/env/state_cache.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "datnav/base/file_io.h"
#include "datnav/nav/shortest_paths.h"
#include "datnav/nav/world.h"
#include "datnav/render/detector.h"
#include "datnav/render/pixel_visibility.h"
#include "datnav/render/renderer.h"
#include "hdf5_file.h"

#ifndef DATNAV_VERSION
#define DATNAV_VERSION "unknown"
#endif

namespace datnav {
namespace {

namespace fs = std::filesystem;
using hdf5::File;
using nlohmann::json;

json protocol_json(const ProtocolConfig& p) {
  return {{"grid_size", p.grid_size},
          {"rotate_step_deg", p.rotate_step_deg},
          {"look_step_deg", p.look_step_deg},
          {"horizon_min_deg", p.horizon_min_deg},
          {"horizon_max_deg", p.horizon_max_deg},
          {"max_floor_slope_deg", p.max_floor_slope_deg},
          {"vertical_fov_deg", p.vertical_fov_deg},
          {"aspect", p.aspect},
          {"visibility_distance", p.visibility_distance},
          {"body",
           {{"radius", p.body.radius},
            {"height", p.body.height},
            {"step_height", p.body.step_height},
            {"camera_height", p.body.camera_height}}}};
}

// Derived per-action flags must match what motion.h's step() reported while
// caching; a cached environment recomputes them from the transition alone.
bool flags_derivable(Action a, int state, int next, const StepResult& r) {
  const bool success = a == Action::Done || next != state;
  const bool collided = a == Action::MoveAhead && next == state;
  return r.success == success && r.collided == collided && r.done == (a == Action::Done);
}

Expected<bool> write_json(const fs::path& path, const json& j) {
  return write_file_atomic(path.string(), j.dump() + "\n");
}

// Writes one results vector's first error, if any.
Expected<bool> first_error(const std::vector<Expected<bool>>& results) {
  for (const auto& r : results) {
    if (!r) return r.error();
  }
  return true;
}

// One scene's cache being written: the tables filled state by state, then
// the files.
class SceneCacheWriter {
 public:
  SceneCacheWriter(const World& world, const std::string& dir, const CacheSceneInfo& info,
                   const StateCacheConfig& config, const StateFeatureFunction& features,
                   const std::string& features_spec)
      : world_(world),
        scene_(*world.scene),
        graph_(world.graph),
        protocol_(world.protocol),
        info_(info),
        config_(config),
        features_(features),
        features_spec_(features_spec),
        final_dir_(dir),
        partial_(dir + ".partial"),
        n_(graph_.state_count()),
        objects_(static_cast<int>(scene_.objects.size())),
        rule_detector_(scene_, DetectorConfig{}),  // noise-free, min_pixels 1
        targets_(scene_.targets()),
        rows_(targets_.size()) {}

  // The settings' checks, the partial folder, the renderer, the learned
  // detector and the images file.
  Expected<bool> open();
  // Every state, then the optimal actions, then the files and the rename.
  Expected<bool> write(const std::function<void(int, int)>& progress);

 private:
  void allocate();
  Expected<bool> record_state(int s);
  Expected<bool> record_frame(int s, const Frame& frame);
  void compute_optimal_actions();
  Expected<bool> write_states_file();
  Expected<bool> write_features_file();
  Expected<bool> write_learned_file();
  Expected<bool> write_graph_json();
  Expected<bool> write_cache_json();

  const World& world_;
  const Scene& scene_;
  const NavGraph& graph_;
  const ProtocolConfig& protocol_;
  const CacheSceneInfo& info_;
  const StateCacheConfig& config_;
  const StateFeatureFunction& features_;
  const std::string& features_spec_;
  const fs::path final_dir_, partial_;
  const int n_, objects_;
  int image_size_ = 0;
  std::optional<Renderer> renderer_;
  const Detector rule_detector_;
  const TargetSet& targets_;
  const int rows_;
  std::unique_ptr<PixelDetector> learned_;
  int learned_dim_ = 0;
  std::vector<std::uint8_t> learned_present_;
  std::vector<float> learned_confidence_, learned_box_, learned_appearance_;
  Detections learned_rows_;
  std::vector<float> learned_values_;
  std::vector<int> target_of_;
  std::optional<File> images_;
  std::vector<std::int32_t> transitions_;
  std::vector<std::int32_t> ray_offsets_{0}, ray_objects_, pixel_offsets_, pixel_objects_;
  std::vector<std::uint32_t> ray_targets_;
  std::vector<std::int16_t> det_object_;
  std::vector<std::int32_t> det_pixels_;
  std::vector<std::int16_t> det_box_;
  std::vector<float> det_confidence_;
  std::vector<float> feature_rows_;
  int feature_size_ = 0;
  std::vector<std::int32_t> ix_, iz_, rotation_, horizon_;
  std::vector<float> floor_y_;
  cv::Mat resized_;
  PixelVisibilityConfig pixel_config_;
  std::vector<std::int8_t> optimal_;
  std::vector<std::int16_t> distance_;
};

Expected<bool> SceneCacheWriter::open() {
  const StateCacheConfig& config = config_;
  if (config.render_size < 0 || config.render_size > 4096)
    return make_error("--size", "must be in 0..4096");
  image_size_ = config.image_size < 0 ? config.render_size : config.image_size;
  if (image_size_ > 0 && config.render_size == 0)
    return make_error("--image-size", "images need rendering (--size > 0)");
  if (image_size_ > 4096) return make_error("--image-size", "must be in 0..4096");
  if (features_ && config.render_size == 0)
    return make_error("--features", "features need rendering (--size > 0)");

  std::error_code ec;
  fs::remove_all(partial_, ec);
  fs::create_directories(partial_, ec);
  if (ec) return make_error(partial_.string(), "cannot be created: " + ec.message());

  if (config.render_size > 0) {
    RenderConfig rc;
    rc.set_image_size(config.render_size);
    rc.egl = config.egl;
    rc.cull_back_faces = config.cull_back_faces;
    auto created = Renderer::create(scene_, rc);
    if (!created) return created.error();
    renderer_.emplace(std::move(created).value());
  }
  if (!config.learned_detector.empty()) {
    if (config.render_size == 0)
      return make_error("--detector", "a learned detector needs rendering (--size > 0)");
    auto made = make_pixel_detector(config.learned_detector, targets_);
    if (!made) return made.error();
    learned_ = std::move(made).value();
  }
  learned_dim_ = learned_ ? learned_->appearance_dim() : 0;
  allocate();

  const std::string images_path = (partial_ / "images.h5").string();
  if (image_size_ > 0) {
    auto created = File::create(images_path);
    if (!created) return created.error();
    images_.emplace(std::move(created).value());
    const hsize_t s = hsize_t(image_size_);
    auto made = images_->create_dataset<std::uint8_t>(
        "images", {hsize_t(n_), s, s, 3}, {1, s, s, 3}, std::clamp(config.compression, 0, 9));
    if (!made) return made.error();
  }
  return true;
}

void SceneCacheWriter::allocate() {
  const std::size_t n = std::size_t(n_), rows = std::size_t(rows_);
  if (learned_) {
    learned_present_.assign(n * rows, 0);
    learned_confidence_.assign(n * rows, 0.0f);
    learned_box_.assign(n * rows * 4, 0.0f);
    learned_appearance_.assign(n * rows * learned_dim_, 0.0f);
  }
  static_assert(sizeof(std::uint32_t) * 8 >= 22, "ray_targets holds one bit per row");
  target_of_.assign(objects_, -1);
  for (int o = 0; o < objects_; ++o) {
    if (auto t = targets_.index(scene_.objects[o].category)) target_of_[o] = *t;
  }
  transitions_.assign(n * kNumActions, 0);
  if (renderer_) pixel_offsets_.push_back(0);
  ray_targets_.assign(n, 0);
  det_object_.assign(n * rows, -1);
  det_pixels_.assign(n * rows, 0);
  det_box_.assign(n * rows * 4, 0);
  det_confidence_.assign(n * rows, 0.0f);
  for (auto* column : {&ix_, &iz_, &rotation_, &horizon_}) column->assign(n, 0);
  floor_y_.assign(n, 0.0f);
  pixel_config_.min_pixels = config_.pixel_min_pixels;
  pixel_config_.max_distance_m = protocol_.visibility_distance;
}

// State s's pose, successors and ray-visible objects, then its frame's.
Expected<bool> SceneCacheWriter::record_state(int s) {
  const AgentPose pose = graph_.pose(s);
  ix_[s] = pose.ix;
  iz_[s] = pose.iz;
  rotation_[s] = pose.rotation;
  horizon_[s] = pose.horizon;
  floor_y_[s] = pose.floor_y;
  for (Action a : kAllActions) {
    AgentPose p = pose;
    const StepResult r = step(world_.physics, protocol_, p, a);
    const int t = graph_.state_of(p);
    if (t < 0 || !flags_derivable(a, s, t, r))
      return make_error(scene_.source, "state " + state_key(pose, protocol_) + ": " +
                                           std::string(action_name(a)) +
                                           " leaves the navigation grid (internal error)");
    transitions_[std::size_t(s) * kNumActions + static_cast<int>(a)] = t;
  }
  for (int o : world_.visibility.visible_objects(world_.physics, pose)) {
    ray_objects_.push_back(o);
    if (target_of_[o] >= 0) ray_targets_[s] |= 1u << target_of_[o];
  }
  ray_offsets_.push_back(static_cast<std::int32_t>(ray_objects_.size()));
  if (!renderer_) return true;
  return record_frame(s, renderer_->render(pose, protocol_, kSensorAll));
}

// What state s's rendered frame gives: pixel-visible objects, the rule's and
// the learned detector's rows, the image and the features.
Expected<bool> SceneCacheWriter::record_frame(int s, const Frame& frame) {
  const int rows = rows_;
  for (int o : pixel_visible_objects(frame, objects_, pixel_config_)) pixel_objects_.push_back(o);
  pixel_offsets_.push_back(static_cast<std::int32_t>(pixel_objects_.size()));
  const Detections d = rule_detector_.detect(frame, 0);
  for (int c = 0; c < rows; ++c) {
    if (!d[c].present) continue;
    const std::size_t k = std::size_t(s) * rows + c;
    det_object_[k] = static_cast<std::int16_t>(d[c].object);
    det_pixels_[k] = d[c].pixels;
    det_confidence_[k] = d[c].confidence;
    for (int j = 0; j < 4; ++j) det_box_[k * 4 + j] = static_cast<std::int16_t>(d[c].box[j]);
  }
  if (learned_) {
    learned_->detect(frame.rgb.data(), frame.width, frame.height, learned_rows_, learned_values_);
    for (int c = 0; c < rows && c < static_cast<int>(learned_rows_.size()); ++c) {
      const std::size_t k = std::size_t(s) * rows + c;
      learned_present_[k] = learned_rows_[c].present ? 1 : 0;
      learned_confidence_[k] = learned_rows_[c].confidence;
      for (int j = 0; j < 4; ++j) learned_box_[k * 4 + j] = learned_rows_[c].box[j];
    }
    if (learned_values_.size() == std::size_t(rows) * learned_dim_)
      std::copy(learned_values_.begin(), learned_values_.end(),
                learned_appearance_.begin() + std::ptrdiff_t(std::size_t(s) * rows * learned_dim_));
  }
  if (images_) {
    const std::uint8_t* rgb = frame.rgb.data();
    if (image_size_ != frame.width || image_size_ != frame.height) {
      const cv::Mat source(frame.height, frame.width, CV_8UC3,
                           const_cast<std::uint8_t*>(frame.rgb.data()));
      cv::resize(source, resized_, cv::Size(image_size_, image_size_), 0, 0, cv::INTER_AREA);
      rgb = resized_.data;
    }
    auto written = images_->write_rows<std::uint8_t>("images", hsize_t(s), 1, rgb);
    if (!written) return written.error();
  }
  if (features_) {
    auto f = features_(frame.rgb.data(), frame.width, frame.height);
    if (!f) return f.error();
    if (s == 0) feature_size_ = static_cast<int>(f->size());
    if (static_cast<int>(f->size()) != feature_size_ || feature_size_ == 0)
      return make_error("--features", "the encoder returned " + std::to_string(f->size()) +
                                          " values for state " + std::to_string(s) + ", not " +
                                          std::to_string(feature_size_));
    if (s == 0) feature_rows_.reserve(std::size_t(n_) * feature_size_);
    feature_rows_.insert(feature_rows_.end(), f->begin(), f->end());
  }
  return true;
}

// Optimal actions towards every target category (the runner's oracle rule).
void SceneCacheWriter::compute_optimal_actions() {
  const int n = n_, rows = rows_;
  optimal_.assign(std::size_t(n) * rows, -1);
  distance_.assign(std::size_t(n) * rows, -1);
  for (int c = 0; c < rows; ++c) {
    std::vector<std::uint8_t> goal(n, 0);
    bool any = false;
    for (int s = 0; s < n; ++s) {
      goal[s] = (ray_targets_[s] >> c) & 1u;
      any = any || goal[s];
    }
    if (!any) continue;
    const std::vector<int> d = distances_to_goal(graph_, goal);
    for (int s = 0; s < n; ++s) {
      const std::size_t k = std::size_t(s) * rows + c;
      if (d[s] < 0) continue;
      distance_[k] = static_cast<std::int16_t>(std::min(d[s], 32767));
      const auto a = detail::first_shortest_path_action(
          [this](int from, Action action) { return graph_.next(from, action); }, d, s);
      if (a) optimal_[k] = static_cast<std::int8_t>(*a);
    }
  }
}

Expected<bool> SceneCacheWriter::write_states_file() {
  auto file = File::create((partial_ / "states.h5").string());
  if (!file) return file.error();
  const hsize_t N = hsize_t(n_), C = hsize_t(rows_);
  std::vector<Expected<bool>> results;
  results.push_back(file->set_attribute("format", kStateCacheFormat));
  results.push_back(file->write("ix", {N}, ix_.data()));
  results.push_back(file->write("iz", {N}, iz_.data()));
  results.push_back(file->write("rotation", {N}, rotation_.data()));
  results.push_back(file->write("horizon", {N}, horizon_.data()));
  results.push_back(file->write("floor_y", {N}, floor_y_.data()));
  results.push_back(file->write("transitions", {N, hsize_t(kNumActions)}, transitions_.data()));
  results.push_back(file->write("visible_ray_offsets", {N + 1}, ray_offsets_.data()));
  results.push_back(
      file->write("visible_ray_objects", {hsize_t(ray_objects_.size())}, ray_objects_.data()));
  results.push_back(file->write("visible_ray_targets", {N}, ray_targets_.data()));
  if (renderer_) {
    results.push_back(file->write("visible_pixel_offsets", {N + 1}, pixel_offsets_.data()));
    results.push_back(file->write("visible_pixel_objects", {hsize_t(pixel_objects_.size())},
                                  pixel_objects_.data()));
    results.push_back(file->write("detection_object", {N, C}, det_object_.data()));
    results.push_back(file->write("detection_pixels", {N, C}, det_pixels_.data()));
    results.push_back(file->write("detection_box", {N, C, 4}, det_box_.data()));
    results.push_back(file->write("detection_confidence", {N, C}, det_confidence_.data()));
  }
  results.push_back(file->write("optimal_action", {N, C}, optimal_.data()));
  results.push_back(file->write("distance", {N, C}, distance_.data()));
  results.push_back(file->close());
  return first_error(results);
}

Expected<bool> SceneCacheWriter::write_features_file() {
  auto file = File::create((partial_ / "features.h5").string());
  if (!file) return file.error();
  auto w = file->write("features", {hsize_t(n_), hsize_t(feature_size_)}, feature_rows_.data(),
                       {std::min<hsize_t>(hsize_t(n_), 64), hsize_t(feature_size_)}, 0);
  if (!w) return w.error();
  auto closed = file->close();
  if (!closed) return closed.error();
  return true;
}

Expected<bool> SceneCacheWriter::write_learned_file() {
  auto file = File::create((partial_ / "learned.h5").string());
  if (!file) return file.error();
  const hsize_t N = hsize_t(n_), C = hsize_t(rows_);
  std::vector<Expected<bool>> results;
  results.push_back(file->write("present", {N, C}, learned_present_.data()));
  results.push_back(file->write("confidence", {N, C}, learned_confidence_.data()));
  results.push_back(file->write("box", {N, C, 4}, learned_box_.data()));
  results.push_back(
      file->write("appearance", {N, C, hsize_t(learned_dim_)}, learned_appearance_.data()));
  results.push_back(file->close());
  return first_error(results);
}

// graph.json: the state graph (keys and successors by action).
Expected<bool> SceneCacheWriter::write_graph_json() {
  json states = json::array(), next = json::array();
  for (int s = 0; s < n_; ++s) {
    states.push_back(state_key(graph_.pose(s), protocol_));
    json row = json::array();
    for (int a = 0; a < kNumActions; ++a)
      row.push_back(transitions_[std::size_t(s) * kNumActions + a]);
    next.push_back(std::move(row));
  }
  json actions = json::array();
  for (Action a : kAllActions) actions.push_back(std::string(action_name(a)));
  return write_json(
      partial_ / "graph.json",
      {{"format", kStateCacheFormat}, {"actions", actions}, {"states", states}, {"next", next}});
}

// cache.json: metadata, written last in the partial folder.
Expected<bool> SceneCacheWriter::write_cache_json() {
  const StateCacheConfig& config = config_;
  json objs = json::array();
  for (const SceneObject& o : scene_.objects) {
    const Eigen::Vector3f c = o.world_bounds.center();
    objs.push_back({{"id", o.id}, {"category", o.category}, {"centre", {c.x(), c.y(), c.z()}}});
  }
  json meta = {
      {"format", kStateCacheFormat},
      {"datnav_version", DATNAV_VERSION},
      {"scene_id", info_.scene_id},
      {"scene_name", scene_.name},
      {"room_type", info_.room_type},
      {"target_set", std::string(targets_.name)},
      {"split", info_.split},
      {"floorplan", info_.floorplan},
      {"source", scene_.source},
      {"states", n_},
      {"positions", graph_.position_count()},
      {"render_size", config.render_size},
      {"cull_back_faces", config.cull_back_faces},
      {"image_size", images_ ? image_size_ : 0},
      {"image_compression", images_ ? std::clamp(config.compression, 0, 9) : 0},
      {"pixel_min_pixels", config.pixel_min_pixels},
      {"feature_size", feature_size_},
      {"features_spec", features_ ? features_spec_ : ""},
      {"learned_detector", learned_ ? learned_->spec() : ""},
      {"learned_appearance", learned_dim_},
      {"protocol", protocol_json(protocol_)},
      {"objects", objs},
      {"state_order", "NavGraph order: position-major, then rotation index, then horizon index"}};
  return write_json(partial_ / "cache.json", meta);
}

Expected<bool> SceneCacheWriter::write(const std::function<void(int, int)>& progress) {
  for (int s = 0; s < n_; ++s) {
    if (auto ok = record_state(s); !ok) return ok;
    if (progress) progress(s + 1, n_);
  }
  compute_optimal_actions();
  if (auto ok = write_states_file(); !ok) return ok;
  if (images_) {
    auto closed = images_->close();
    if (!closed) return closed.error();
  }
  if (features_) {
    if (auto ok = write_features_file(); !ok) return ok;
  }
  if (learned_) {
    if (auto ok = write_learned_file(); !ok) return ok;
  }
  if (auto ok = write_graph_json(); !ok) return ok;
  if (auto ok = write_cache_json(); !ok) return ok;
  std::error_code ec;
  fs::remove_all(final_dir_, ec);
  fs::rename(partial_, final_dir_, ec);
  if (ec)
    return make_error(final_dir_.string(), "cannot rename the finished cache: " + ec.message());
  return true;
}

}  // namespace

Expected<bool> write_state_cache(const World& world, const std::string& dir,
                                 const CacheSceneInfo& info, const StateCacheConfig& config,
                                 const std::function<void(int, int)>& progress,
                                 const StateFeatureFunction& features,
                                 const std::string& features_spec) {
  SceneCacheWriter writer(world, dir, info, config, features, features_spec);
  auto written = writer.open();
  if (written) written = writer.write(progress);
  // A failed scene (disk full, a renderer error) leaves nothing behind: its
  // partial folder is removed, which also gives the space back.
  if (!written) {
    std::error_code ec;
    fs::remove_all(dir + ".partial", ec);
  }
  return written;
}

}  // namespace datnav
