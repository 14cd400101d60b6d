#include "datnav/pictures/episode_video.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "datnav/agent/shortest_path_planner.h"
#include "datnav/base/categories.h"
#include "datnav/base/file_io.h"
#include "datnav/base/image_codec.h"
#include "datnav/env/environment.h"
#include "datnav/env/task.h"
#include "figure_drawing.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using namespace figure;

// Where the frames go: the MP4 is written to a hidden sibling and renamed
// over config.out when complete; PNG frames written so far are removed on
// failure.
class FrameSink {
 public:
  explicit FrameSink(const VideoConfig& config) : config_(config) {}
  FrameSink(const FrameSink&) = delete;
  FrameSink& operator=(const FrameSink&) = delete;
  ~FrameSink() {
    if (!finished_) abandon();
  }

  Expected<bool> open(int width, int height) {
    if (!config_.out.empty()) {
      const fs::path out(config_.out);
      if (out.extension() != ".mp4")
        return make_error(config_.out, "the video is written as MP4: name the file *.mp4");
      if (auto ok = writable_folder(out.parent_path(), config_.out); !ok) return ok;
      temporary_ = (out.parent_path() /
                    ("." + out.stem().string() + ".partial." + std::to_string(::getpid()) + ".mp4"))
                       .string();
      // H.264 (avc1: ffmpeg's libx264, which browsers play in the report
      // page); MPEG-4 part 2 (mp4v) where that encoder is missing.
      for (const char* fourcc : {"avc1", "mp4v"}) {
        const auto opened = writer_.open(temporary_, fourcc, config_.fps, width, height);
        if (!opened) return make_error(config_.out, "cannot be written: " + opened.error().message);
        if (*opened) break;
      }
      if (!writer_.is_open()) {
        std::error_code ec;
        fs::remove(temporary_, ec);
        return make_error(config_.out,
                          "cannot be written: OpenCV's video writer has neither an H.264 (avc1) "
                          "nor an MPEG-4 (mp4v) encoder "
                          "(install libopencv-videoio-dev with ffmpeg, tools/install-deps.sh)");
      }
    }
    if (!config_.frames_dir.empty()) {
      std::error_code ec;
      if (!fs::is_directory(config_.frames_dir, ec)) {
        fs::create_directories(config_.frames_dir, ec);
        if (ec) return make_error(config_.frames_dir, "cannot be created: " + ec.message());
        created_dir_ = true;
      }
    }
    return true;
  }

  Expected<bool> add(const cv::Mat& rgb) {
    if (writer_.is_open()) {
      cv::Mat bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      writer_.write(image_view(bgr));
    }
    if (!config_.frames_dir.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%04d.png", frames_);
      const std::string path = (fs::path(config_.frames_dir) / name).string();
      if (auto ok = write_picture_png(path, to_picture(rgb)); !ok) return ok;
      written_.push_back(path);
    }
    ++frames_;
    return true;
  }

  Expected<bool> finish() {
    finished_ = true;
    if (!writer_.is_open()) return true;
    writer_.release();
    std::error_code ec;
    if (fs::file_size(temporary_, ec) == 0 || ec) {
      fs::remove(temporary_, ec);
      return make_error(config_.out, "the video writer wrote nothing (disk full?)");
    }
    return commit_temporary(temporary_, config_.out);
  }

  int frames() const { return frames_; }

 private:
  static Expected<bool> writable_folder(fs::path folder, const std::string& file) {
    if (folder.empty()) folder = ".";
    std::error_code ec;
    if (!fs::is_directory(folder, ec))
      return make_error(file, "cannot be written: folder " + folder.string() + " does not exist");
    if (::access(folder.c_str(), W_OK) != 0)
      return make_error(file, "cannot be written: " + describe_errno(errno));
    return true;
  }

  void abandon() {
    std::error_code ec;
    if (writer_.is_open()) writer_.release();
    if (!temporary_.empty()) fs::remove(temporary_, ec);
    for (const std::string& f : written_) fs::remove(f, ec);
    if (created_dir_) fs::remove(config_.frames_dir, ec);
  }

  const VideoConfig& config_;
  VideoWriter writer_;  // through the codec module (image_codec.h)
  std::string temporary_;
  std::vector<std::string> written_;
  bool created_dir_ = false;
  bool finished_ = false;
  int frames_ = 0;
};

// One video frame: view | map, caption underneath.
class FrameComposer {
 public:
  FrameComposer(const World& world, const BaseMap& map, const std::vector<std::uint8_t>& goal,
                const std::string& target, int size)
      : world_(world),
        map_(map),
        size_(size),
        strokes_(strokes_for(size / 3.0f)),
        map_strokes_(strokes_for(1.0f / map.metres_per_pixel)) {
    caption_height_ = strokes_.text_height + 6;
    if ((size_ + caption_height_) % 2) ++caption_height_;  // even sides for MPEG-4
    base_ = cv::Mat(size_, size_, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::Mat map_image = to_mat(map.picture);
    at_ = MapPlacement{&map_, {(size_ - map_image.cols) / 2, (size_ - map_image.rows) / 2}};
    paste(base_, map_image, at_.offset.x, at_.offset.y);
    draw_scene_marks(base_, at_, world, target, goal, map_strokes_);
  }
  int width() const { return 2 * size_; }
  int height() const { return size_ + caption_height_; }

  cv::Mat compose(const Observation& obs, const PathDrawing& path, const std::string& caption,
                  int target) const {
    cv::Mat frame(height(), width(), CV_8UC3, cv::Scalar(255, 255, 255));
    if (obs.rgb && obs.width > 0) {
      cv::Mat rgb(obs.height, obs.width, CV_8UC3, const_cast<std::uint8_t*>(obs.rgb->data()));
      cv::Mat view;
      cv::resize(rgb, view, cv::Size(size_, size_), 0, 0, cv::INTER_LINEAR);
      const double sx = double(size_) / obs.width, sy = double(size_) / obs.height;
      draw_detections(view, obs.detections, sx, sy, world_.scene->targets(), target, strokes_);
      paste(frame, view, 0, 0);
    }
    cv::Mat map = base_.clone();
    draw_path(map, at_, world_, path, map_strokes_);
    paste(frame, map, size_, 0);
    cv::putText(frame, caption, {4, size_ + caption_height_ - caption_height_ / 3},
                cv::FONT_HERSHEY_SIMPLEX, strokes_.font, cv::Scalar(0, 0, 0),
                strokes_.font_thickness, cv::LINE_AA);
    return frame;
  }

 private:
  const World& world_;
  const BaseMap& map_;
  int size_;
  Strokes strokes_, map_strokes_;
  int caption_height_ = 0;
  cv::Mat base_;
  MapPlacement at_;
};

std::string caption_of(int step, int limit, const std::string& action, const std::string& target,
                       bool navigate, bool visible) {
  char text[256];
  std::snprintf(text, sizeof text, "step %d/%d  %s  target %s  %s  visible: %s", step, limit,
                action.c_str(), target.c_str(), navigate ? "navigate" : "search",
                visible ? "yes" : "no");
  return text;
}

// What differs between a replay and a live run: where actions come from.
struct Source {
  const EpisodePath* replay = nullptr;  // replayed actions and the poses to check
  const EpisodeRecord* record = nullptr;
  Agent* agent = nullptr;
  std::string where;  // names the record in errors
};

Expected<VideoSummary> play(std::unique_ptr<World> world, const EpisodeSpec& spec,
                            const AgentPose& start, int limit, int optimal, const Source& source,
                            const VideoConfig& config) {
  const auto started = std::chrono::steady_clock::now();
  if (config.size < 16 || config.size > 4096)
    return make_error("--size " + std::to_string(config.size), "must be in 16..4096");
  if (config.out.empty() && config.frames_dir.empty())
    return make_error("video", "give an MP4 file (--out) or a frames folder (--frames)");
  const auto& bounds = world->scene->bounds;
  const float extent = std::max(bounds.sizes().x(), bounds.sizes().z()) + 0.5f;
  auto map = render_base_map(*world, float(config.size) / std::max(extent, 0.5f), config.device);
  if (!map) return map.error();

  int render_size = config.render_size > 0 ? config.render_size : config.size;
  if (source.agent && source.agent->image_size() > 0) render_size = source.agent->image_size();
  EnvironmentConfig env_config;
  env_config.render_config.set_image_size(render_size);
  env_config.render_config.egl.device = config.device;
  env_config.detector.seed = spec.seed;
  auto detector = parse_detector_spec(config.detector);
  if (!detector) return detector.error();
  apply_detector_spec(*detector, env_config);
  auto created = Environment::create(std::move(world), env_config);
  if (!created) return created.error();
  Environment env = std::move(created).value();
  const World& w = env.world();
  const std::vector<std::uint8_t>& goal = env.goal_states(spec.target_name);

  EpisodePath path;
  path.goal = goal;
  path.optimal = optimal;
  std::vector<int> planner_distance;
  std::optional<ShortestPathPlanner> planner;
  if (source.agent && source.agent->privileged()) {
    planner_distance = distances_to_goal(env, goal);
    planner.emplace(env, planner_distance);
    source.agent->attach(&*planner);
  }

  FrameComposer composer(w, *map, goal, spec.target_name, config.size);
  FrameSink sink(config);
  if (auto ok = sink.open(composer.width(), composer.height()); !ok) return ok.error();
  // After the reset and each action: the path so far, the replay's pose
  // check, then the frame.
  auto observe = [&](const EpisodeStep& at) -> Expected<bool> {
    const StepTruth& truth = env.truth();
    const int step = at.step;
    if (at.action) {
      path.actions.push_back(*at.action);
      if (truth.collided) path.collision_steps.push_back(step);
    }
    path.poses.push_back(env.pose());
    if (source.replay && at.action && !(env.pose() == source.replay->poses[step]))
      return make_error(source.where, "replaying episode " + spec.episode_id + ", step " +
                                          std::to_string(step) + " reached " +
                                          state_key(env.pose(), w.protocol) +
                                          " but the record says " + source.record->poses[step]);
    const EpisodeRecord& so_far = source.record ? *source.record : *at.record;
    PathDrawing d;
    d.path = &path;
    d.seen_gt = so_far.seen_step_gt;
    d.seen_detector = so_far.seen_step_detector;
    d.phase_step = config.seen == SeenDefinition::Detector ? d.seen_detector : d.seen_gt;
    d.success = step_succeeded(truth);
    const bool navigate = d.phase_step >= 0 && step >= d.phase_step;
    // Future first sights of a replay are not drawn before they happen.
    if (d.seen_gt > step) d.seen_gt = -1;
    if (d.seen_detector > step) d.seen_detector = -1;
    const std::string action = at.action ? std::string(action_name(*at.action)) : "start";
    return sink.add(composer.compose(
        *at.observation, d,
        caption_of(step, limit, action, spec.target_name, navigate, truth.target_visible),
        spec.target));
  };
  Episode episode;
  episode.episode_id = spec.episode_id;
  episode.scene_id = spec.scene_id;
  episode.room_type = spec.room_type;
  episode.object_category = spec.target_name;
  episode.start = start;
  episode.optimal_actions = optimal;
  EpisodeSettings settings;
  settings.seed = spec.seed;
  settings.limit = source.replay ? int(source.replay->actions.size()) : limit;
  settings.protocol = w.protocol;
  EpisodeHooks hooks;
  hooks.observe = observe;
  if (source.replay) hooks.action = [&](int step) { return source.replay->actions[step]; };
  auto played =
      run_episode(env, source.replay ? nullptr : source.agent, episode, spec, settings, hooks);
  if (!played) return played.error();
  const EpisodeRecord r = source.record ? *source.record : *played;
  if (auto ok = sink.finish(); !ok) return ok.error();
  VideoSummary summary;
  summary.frames = sink.frames();
  summary.width = composer.width();
  summary.height = composer.height();
  summary.record = r;
  summary.replayed_seen_detector = played->seen_step_detector;
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return summary;
}

int protocol_limit(const std::string& room_type, int max_steps) {
  return max_steps > 0 ? max_steps : evaluation_step_limit(room_type);
}

}  // namespace

Expected<VideoSummary> write_replay_video(std::unique_ptr<World> world, const EpisodeRecord& record,
                                          const VideoConfig& config, const std::string& where) {
  auto path = episode_path(*world, record, where);
  if (!path) return path.error();
  const TargetSet& targets = world->scene->targets();
  const auto target = targets.index(record.object_category);
  if (!target)
    return make_error(where, "target " + record.object_category + " is not in the scene's " +
                                 std::string(targets.name) + " target set");
  EpisodeSpec spec{record.episode_id,      record.scene_id, record.room_type,         *target,
                   record.object_category, record.seed,     std::string(targets.name)};
  Source source;
  source.replay = &*path;
  source.record = &record;
  source.where = where;
  const int limit = std::max(protocol_limit(record.room_type, 0), record.length);
  return play(std::move(world), spec, path->poses[0], limit, path->optimal, source, config);
}

Expected<VideoSummary> write_live_video(std::unique_ptr<World> world, const Episode& episode,
                                        Agent& agent, std::uint64_t seed, int max_steps,
                                        const VideoConfig& config) {
  const TargetSet& targets = world->scene->targets();
  const auto target = targets.index(episode.object_category);
  if (!target)
    return make_error(episode.episode_id, "target " + episode.object_category +
                                              " is not in the scene's " +
                                              std::string(targets.name) + " target set");
  EpisodeSpec spec{episode.episode_id,       episode.scene_id,
                   episode.room_type,        *target,
                   episode.object_category,  seed,
                   std::string(targets.name)};
  Source source;
  source.agent = &agent;
  return play(std::move(world), spec, episode.start, protocol_limit(episode.room_type, max_steps),
              episode.optimal_actions, source, config);
}

}  // namespace datnav
