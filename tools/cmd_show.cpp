// show and video: pictures and videos of episodes from result records
// (pictures/include/datnav/pictures/trajectory_figure.h, episode_video.h).
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>

#include "commands.h"
#include "common.h"
#include "datnav/base/file_io.h"
#include "datnav/eval/episodes.h"
#include "datnav/eval/metrics.h"
#include "datnav/pictures/episode_video.h"
#include "datnav/pictures/trajectory_figure.h"

namespace datnav::cli {
namespace {

namespace fs = std::filesystem;

// Fails before any work when `file` could not be written at the end.
Expected<bool> check_output_file(const std::string& file) {
  fs::path folder = fs::path(file).parent_path();
  if (folder.empty()) folder = ".";
  std::error_code ec;
  if (fs::is_directory(file, ec)) return make_error(file, "is a folder; name the output file");
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec))
    return make_error(file, "cannot be written: " + folder.string() + " is not a folder");
  if (!fs::is_directory(folder, ec))
    return make_error(file, "cannot be written: folder " + folder.string() + " does not exist");
  if (::access(folder.c_str(), W_OK) != 0)
    return make_error(file, "cannot be written: " + describe_errno(errno));
  return true;
}

Expected<std::map<std::string, std::string>> scene_folders(const std::string& library) {
  auto scenes = discover_scenes(library);
  if (!scenes) return scenes.error();
  std::map<std::string, std::string> folders;
  for (const SceneEntry& s : *scenes) folders[s.scene_id] = s.path;
  return folders;
}

Expected<std::string> scene_folder_of(const std::map<std::string, std::string>& folders,
                                      const std::string& library, const std::string& scene_id,
                                      const std::string& where) {
  const auto it = folders.find(scene_id);
  if (it == folders.end())
    return make_error(where, "scene " + scene_id + " is not in the scene library " + library +
                                 " (records from another scene library?)");
  return it->second;
}

Expected<const EpisodeRecord*> find_record(const std::vector<EpisodeRecord>& records,
                                           const std::string& id, const std::string& file) {
  for (const EpisodeRecord& r : records)
    if (r.episode_id == id) return &r;
  std::string examples;
  for (std::size_t i = 0; i < records.size() && i < 3; ++i)
    examples += (i ? ", " : "") + records[i].episode_id;
  return make_error(file, "has no episode \"" + id + "\" (" + std::to_string(records.size()) +
                              " episodes" + (examples.empty() ? "" : ", e.g. " + examples) + ")");
}

Expected<SeenDefinition> parse_seen(const std::string& text) {
  if (text == "detector") return SeenDefinition::Detector;
  if (text == "gt") return SeenDefinition::GroundTruth;
  return make_error("--seen " + text, "expected detector or gt");
}

struct LoadedScene {
  std::unique_ptr<World> world;
  BaseMap map;
};

}  // namespace

namespace {

// The flags of `datnav show`.
struct ShowArgs {
  std::string results, scenes, episode, compare, out, pick = "failures", seen = "detector";
  std::string device = "auto", detector;
  int render_size = 300;
  int episodes = 0;
  int columns = 0;
  std::uint64_t seed = 0;
  float pixels_per_metre = 0;
};

int run_show(ShowArgs& args) {
  if (!args.detector.empty() && args.episode.empty())
    return fail("show: --detector needs --episode ID");
  if (!args.detector.empty() && !args.compare.empty())
    return fail("show: --detector and --compare do not go together");
  if (args.episode.empty() && args.episodes == 0)
    return fail("show: give --episode ID or --episodes N");
  if (!args.compare.empty() && args.episode.empty())
    return fail("show: --compare needs --episode ID");
  auto pick = parse_episode_pick(args.pick);
  if (!pick) return fail(pick.error().message);
  auto seen = parse_seen(args.seen);
  if (!seen) return fail(seen.error().message);
  if (auto ok = check_output_file(args.out); !ok) return fail(ok.error().message);
  auto records = read_results({args.results});
  if (!records) return fail(records.error().message);
  auto folders = scene_folders(args.scenes);
  if (!folders) return fail(folders.error().message);
  FigureStyle style;
  style.seen = *seen;
  style.device = args.device;
  style.pixels_per_metre =
      args.pixels_per_metre > 0 ? args.pixels_per_metre : (args.episodes > 0 ? 50 : 100);
  std::map<std::string, LoadedScene> loaded;
  std::string scene_path;  // of the last scene loaded
  auto scene_of = [&](const EpisodeRecord& r) -> Expected<LoadedScene*> {
    if (auto it = loaded.find(r.scene_id); it != loaded.end()) return &it->second;
    auto folder = scene_folder_of(*folders, args.scenes, r.scene_id, args.results);
    if (!folder) return folder.error();
    scene_path = *folder;
    auto world = open_world(*folder);
    if (!world) return world.error();
    auto map = render_base_map(**world, style.pixels_per_metre, style.device);
    if (!map) return map.error();
    LoadedScene& s = loaded[r.scene_id];
    s.world = std::move(world).value();
    s.map = std::move(map).value();
    return &s;
  };

  Picture picture;
  if (!args.episode.empty()) {
    auto record = find_record(*records, args.episode, args.results);
    if (!record) return fail(record.error().message);
    auto scene = scene_of(**record);
    if (!scene) return fail(scene.error().message);
    if (!args.compare.empty()) {
      auto others = read_results({args.compare});
      if (!others) return fail(others.error().message);
      auto other = find_record(*others, args.episode, args.compare);
      if (!other) return fail(other.error().message);
      auto figure = draw_comparison(*(*scene)->world, (*scene)->map, **record, **other, style,
                                    args.results, args.compare);
      if (!figure) return fail(figure.error().message);
      const int k = first_differing_step(**record, **other);
      std::cout << "episode " << args.episode << ": "
                << (k ? "first differing step " + std::to_string(k)
                      : std::string("the same actions"))
                << "\n";
      picture = std::move(figure->picture);
    } else {
      std::vector<Picture> views;
      if (!args.detector.empty()) {
        auto seen_views = detector_views(*(*scene)->world, scene_path, **record, args.detector,
                                         args.render_size, style, args.results);
        if (!seen_views) return fail(seen_views.error().message);
        views = std::move(seen_views).value();
      }
      auto figure =
          draw_trajectory(*(*scene)->world, (*scene)->map, **record, style, args.results, views);
      if (!figure) return fail(figure.error().message);
      picture = std::move(figure->picture);
    }
  } else {
    const auto chosen = pick_episodes(*records, *pick, args.episodes, args.seed);
    if (chosen.empty())
      return fail(args.results + ": no episode matches --pick " + args.pick + " (" +
                  std::to_string(records->size()) + " episodes in the file)");
    style.legend = false;
    std::vector<Picture> tiles;
    for (const EpisodeRecord* r : chosen) {
      auto scene = scene_of(*r);
      if (!scene) return fail(scene.error().message);
      auto figure = draw_trajectory(*(*scene)->world, (*scene)->map, *r, style, args.results);
      if (!figure) return fail(figure.error().message);
      tiles.push_back(std::move(figure->picture));
    }
    picture = contact_sheet(tiles, args.columns, true, style.pixels_per_metre);
    std::cout << chosen.size() << " episodes (" << args.pick << ")\n";
  }
  if (auto ok = write_picture_png(args.out, picture); !ok) return fail(ok.error().message);
  std::cout << "wrote " << args.out << " (" << picture.width << "x" << picture.height << " px)\n";
  return 0;
}

}  // namespace

Runner add_show(CLI::App& app) {
  auto* command = app.add_subcommand(
      "show",
      "Trajectory figure of an episode from result records: top-down map, the path as arrows "
      "coloured search / navigate, start, target instances, goal positions, first sights, "
      "collisions, legend and caption; --episodes N for a contact sheet, --compare for two "
      "agents on one episode");
  auto args = std::make_shared<ShowArgs>();
  command->add_option("RESULTS", args->results, "Result records (.jsonl) of datnav eval")
      ->required();
  command->add_option("--scenes", args->scenes, "The scene library the records were made on")
      ->required();
  auto* episode = command->add_option("--episode", args->episode, "Episode id to draw");
  command
      ->add_option("--episodes", args->episodes,
                   "Draw N episodes picked by --pick on one contact sheet")
      ->check(CLI::Range(1, 400))
      ->excludes(episode);
  command->add_option("--pick", args->pick, "failures | successes | longest | random")
      ->capture_default_str();
  command->add_option("--seed", args->seed, "Seed of --pick random")->capture_default_str();
  command->add_option("--columns", args->columns, "Contact sheet columns (0: about square)")
      ->check(CLI::Range(0, 64));
  command->add_option("--compare", args->compare,
                      "Result records of a second agent: both paths of --episode on one map, "
                      "the first differing step marked with both agents' views");
  command->add_option("--out", args->out, "Output PNG")->required();
  command
      ->add_option("--pixels-per-metre", args->pixels_per_metre,
                   "Map resolution; lines and text scale with it (default 100, 50 on sheets)")
      ->check(CLI::Range(10.0f, 400.0f));
  command
      ->add_option("--seen", args->seen,
                   "First sight that ends the search phase: detector (confidence > 0.4) or gt")
      ->check(CLI::IsMember({"detector", "gt"}))
      ->capture_default_str();
  command->add_option("--device", args->device, "EGL device: auto, cpu, N or cuda:N")
      ->capture_default_str();
  command->add_option(
      "--detector", args->detector,
      "With --episode: also draw, beside the map, what this detector saw (the run's: oracle, "
      "noisy[:...], learned or learned:FILE): the first-person views at its first sight of the "
      "target and after the last action, with its boxes and confidences, replayed as eval ran "
      "the episode");
  command
      ->add_option("--render-size", args->render_size,
                   "With --detector: the side the eval run rendered at, pixels")
      ->check(CLI::Range(16, 2048))
      ->capture_default_str();
  return [args]() { return run_show(*args); };
}

namespace {

// The flags of `datnav video`.
struct VideoArgs {
  std::string results, scenes, episode, episodes_file, agent, seen = "detector";
  VideoConfig video;
  std::uint64_t seed = 0;
  int max_steps = 0;
  bool sample = false;
};

int run_video(VideoArgs& args, const CLI::App& command) {
  const bool live = !args.agent.empty();
  auto detector = parse_detector_spec(args.video.detector);
  if (!detector) return fail(detector.error().message);
  if (live == !args.results.empty())
    return fail("video: give a RESULTS file to replay, or --agent with --episodes to play live");
  if (live && args.episodes_file.empty()) return fail("video: --agent needs --episodes FILE");
  if (args.video.out.empty() && args.video.frames_dir.empty())
    return fail("video: give --out FILE.mp4 and/or --frames DIR");
  if (!args.video.out.empty()) {
    if (auto ok = check_output_file(args.video.out); !ok) return fail(ok.error().message);
  }
  auto seen = parse_seen(args.seen);
  if (!seen) return fail(seen.error().message);
  args.video.seen = *seen;
  auto folders = scene_folders(args.scenes);
  if (!folders) return fail(folders.error().message);
  Expected<VideoSummary> summary = Error{"unreachable"};
  if (live) {
    auto episodes = read_episodes(args.episodes_file);
    if (!episodes) return fail(episodes.error().message);
    std::vector<Episode> one;
    for (const Episode& e : *episodes)
      if (e.episode_id == args.episode) one.push_back(e);
    if (one.empty()) return fail(args.episodes_file + ": has no episode \"" + args.episode + "\"");
    auto scenes = discover_scenes(args.scenes);
    if (!scenes) return fail(scenes.error().message);
    if (auto ok = validate_against(one, *scenes, ProtocolConfig{}, args.episodes_file); !ok)
      return fail(ok.error().message);
    auto made = make_agent(args.agent, AgentOptions{.sample = args.sample});
    if (!made) return fail(made.error().message);
    if (const std::string trained = (*made)->detector(); !trained.empty()) {
      if (command.count("--detector") == 0) {  // without --detector: the agent's own
        auto own = parse_detector_spec(trained);
        if (!own) return fail(args.agent + ": records a bad detector: " + own.error().message);
        args.video.detector = own->text();
      } else if (auto same = check_same_detector(args.agent, trained, *detector); !same) {
        return fail(same.error().message);
      }
    }
    auto world = open_world(folders->at(one[0].scene_id));
    if (!world) return fail(world.error().message);
    summary = write_live_video(std::move(world).value(), one[0], **made, args.seed, args.max_steps,
                               args.video);
  } else {
    auto records = read_results({args.results});
    if (!records) return fail(records.error().message);
    auto record = find_record(*records, args.episode, args.results);
    if (!record) return fail(record.error().message);
    auto folder = scene_folder_of(*folders, args.scenes, (*record)->scene_id, args.results);
    if (!folder) return fail(folder.error().message);
    auto world = open_world(*folder);
    if (!world) return fail(world.error().message);
    summary = write_replay_video(std::move(world).value(), **record, args.video, args.results);
    if (summary && summary->replayed_seen_detector != (*record)->seen_step_detector)
      std::cerr << "datnav: note: the replayed detector first saw the target at step "
                << summary->replayed_seen_detector << ", the record says "
                << (*record)->seen_step_detector
                << " (pass the eval run's --size as --render-size)\n";
  }
  if (!summary) return fail(summary.error().message);
  const EpisodeRecord& r = summary->record;
  std::cout << "episode " << r.episode_id << " (" << r.agent << ", " << r.object_category
            << "): " << (r.success ? "success" : "failure") << ", L " << r.length << "\n";
  for (const std::string& target : {args.video.out, args.video.frames_dir}) {
    if (target.empty()) continue;
    std::cout << "wrote " << target << " (" << summary->frames << " frames, " << summary->width
              << "x" << summary->height << ", " << std::defaultfloat << args.video.fps
              << " fps) in " << std::fixed << std::setprecision(1) << summary->seconds << " s\n";
  }
  return 0;
}

}  // namespace

Runner add_video(CLI::App& app) {
  auto* command = app.add_subcommand(
      "video",
      "Video of an episode: per step the first-person RGB with the detector's boxes, the map "
      "with the path so far and a caption line; from result records (replayed), or live with "
      "--agent and --episodes");
  auto args = std::make_shared<VideoArgs>();
  command->add_option("RESULTS", args->results, "Result records (.jsonl) to replay");
  command->add_option("--scenes", args->scenes, "Scene library")->required();
  command->add_option("--episode", args->episode, "Episode id")->required();
  auto* agent = command->add_option(
      "--agent", args->agent,
      "Play live instead of replaying: random | oracle | dat:CHECKPOINT | torchscript:FILE");
  command->add_option("--episodes", args->episodes_file, "Episode file (with --agent)")
      ->needs(agent);
  command->add_option("--seed", args->seed, "Seed of the agent and detector (with --agent)")
      ->capture_default_str();
  command
      ->add_option("--max-steps", args->max_steps,
                   "Step limit with --agent (default 100, 200 in living rooms)")
      ->check(CLI::Range(1, 100000));
  command->add_option(
      "--out", args->video.out,
      "Output MP4 (H.264, fourcc avc1; MPEG-4 part 2 where OpenCV has no H.264 encoder)");
  command->add_option("--frames", args->video.frames_dir, "Also write each frame as PNG here");
  command->add_option("--fps", args->video.fps, "Frames per second")
      ->check(CLI::Range(0.1, 120.0))
      ->capture_default_str();
  command->add_option("--size", args->video.size, "Side of the first-person view, pixels")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  command
      ->add_option("--render-size", args->video.render_size,
                   "Side the scene is rendered at for the detector (default --size; a replay "
                   "should use the eval run's --size, a DAT agent renders at its own)")
      ->check(CLI::Range(16, 4096));
  command->add_option("--seen", args->seen, "First sight that starts the navigate phase")
      ->check(CLI::IsMember({"detector", "gt"}))
      ->capture_default_str();
  command->add_option("--device", args->video.device, "EGL device: auto, cpu, N or cuda:N")
      ->capture_default_str();
  add_detector_option(*command, args->video.detector);
  add_sample_flag(*command, args->sample);
  return [args, command]() { return run_video(*args, *command); };
}

namespace {

// plot and report are Python scripts (tools/plot.py, tools/report.py,
// matplotlib): the command runs the script with every argument after its name
// and this binary as $DATNAV.
int run_python_tool(const std::string& script, const std::vector<std::string>& arguments) {
  std::error_code ec;
  const char* front = std::getenv("DATNAV_EXECUTABLE");  // the front end, when it started us
  const fs::path self = front && *front ? fs::path(front) : fs::read_symlink("/proc/self/exe", ec);
  if (!ec) setenv("DATNAV", self.c_str(), 1);
  const fs::path path = fs::path(DATNAV_TOOLS_DIR) / script;
  if (!fs::is_regular_file(path, ec))
    return fail(path.string() + ": not found (the source tree this datnav was built from)");
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  std::vector<std::string> argv = {python, path.string()};
  argv.insert(argv.end(), arguments.begin(), arguments.end());
  std::vector<char*> pointers;
  for (std::string& a : argv) pointers.push_back(a.data());
  pointers.push_back(nullptr);
  std::cout.flush();
  ::execvp(python.c_str(), pointers.data());
  return fail(python + ": cannot be run: " + std::strerror(errno) +
              " (bash tools/install-deps.sh)");
}

Runner add_python_tool(CLI::App& app, const char* name, const char* description,
                       const char* script) {
  auto* command = app.add_subcommand(name, description);
  command->prefix_command();  // every argument goes to the script, --help included
  command->set_help_flag();
  return [command, script]() { return run_python_tool(script, command->remaining()); };
}

}  // namespace

Runner add_plot(CLI::App& app) {
  return add_python_tool(app, "plot",
                         "Training curves (curves RUN...) and SR/SPL by category and room type "
                         "and SR against L* (results NAME=R.jsonl...), the memory figure (memory "
                         "TABLE.csv): tools/plot.py, "
                         "'datnav plot --help' for its options",
                         "plot.py");
}

Runner add_report(CLI::App& app) {
  return add_python_tool(app, "report",
                         "A static HTML report of evaluations (metrics, plots, trajectory "
                         "figures linked to videos, commands): tools/report.py, 'datnav report "
                         "--help' for its options",
                         "report.py");
}

}  // namespace datnav::cli
