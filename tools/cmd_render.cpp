// render, topdown and egl-info: headless EGL rendering from the command line.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "commands.h"
#include "common.h"
#include "datnav/base/categories.h"
#include "datnav/base/file_io.h"
#include "datnav/base/image_codec.h"
#include "datnav/pictures/top_down_map.h"
#include "datnav/render/pixel_visibility.h"
#include "datnav/render/renderer.h"

namespace datnav::cli {
namespace {

// A stable, well-separated colour per object index (golden-ratio hue steps).
cv::Vec3b instance_colour(int id) {
  if (id == kInstanceBackground) return {0, 0, 0};
  if (id == kInstanceArchitecture) return {90, 90, 90};
  cv::Mat hsv(1, 1, CV_8UC3,
              cv::Scalar((id * 0.618034 - int(id * 0.618034)) * 180, 200 + (id % 3) * 25,
                         255 - (id % 2) * 60));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr.at<cv::Vec3b>(0, 0);
}

Expected<bool> write_png(const std::string& path, const cv::Mat& image) {
  // Encoded in memory, then written atomically and checked (cv::imwrite does
  // not report a full disk).
  std::vector<unsigned char> bytes;
  const std::string extension = std::filesystem::path(path).extension().string();
  const auto encoded =
      encode_image(image_view(image), extension.empty() ? ".png" : extension, bytes);
  if (!encoded) return make_error(path, "cannot write PNG: " + encoded.error().message);
  if (!*encoded) return make_error(path, "cannot write PNG (unsupported extension?)");
  return write_file_atomic(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

cv::Mat rgb_image(const Frame& f) {
  cv::Mat rgb(f.height, f.width, CV_8UC3, const_cast<std::uint8_t*>(f.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

// 16-bit PNG, millimetres along the view axis, 0 where nothing was drawn.
cv::Mat depth_image(const Frame& f) {
  cv::Mat out(f.height, f.width, CV_16UC1);
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u)
      out.at<std::uint16_t>(v, u) =
          std::uint16_t(std::min(65535.0f, std::round(f.depth_at(u, v) * 1000.0f)));
  return out;
}

cv::Mat instance_image(const Frame& f) {
  cv::Mat out(f.height, f.width, CV_8UC3);
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u)
      out.at<cv::Vec3b>(v, u) = instance_colour(f.instance_at(u, v));
  return out;
}

void add_device_option(CLI::App& command, std::string& device) {
  command
      .add_option("--device", device,
                  "EGL device: auto (first GPU, else Mesa on the CPU), cpu, an EGL device index "
                  "N (see 'datnav egl-info'), or cuda:N")
      ->capture_default_str();
}

}  // namespace

Runner add_render(CLI::App& app) {
  auto* command = app.add_subcommand(
      "render",
      "Render the first-person RGB, depth and instance views of a pose headlessly (EGL) and "
      "list the objects in view with their pixel counts and pixel-based visibility");
  struct Args {
    SceneArgs scene;
    std::string pose, rgb, depth, instance, device = "auto";
    int size = 300;
    int min_pixels = 1;
    bool cull_back_faces = false;
  };
  auto args = std::make_shared<Args>();
  add_scene_args(*command, args->scene);
  add_cull_back_faces_flag(*command, args->cull_back_faces);
  command->add_option("--pose", args->pose, "Pose x,z,rotation,horizon (m, m, degrees, degrees)")
      ->required();
  command->add_option("--size", args->size, "Image width and height, pixels")
      ->check(CLI::Range(1, 8192))
      ->capture_default_str();
  command->add_option("--rgb", args->rgb, "Write the RGB view to this PNG");
  command->add_option("--depth", args->depth,
                      "Write the depth view to this 16-bit PNG (millimetres, 0 = nothing)");
  command->add_option("--instance", args->instance,
                      "Write the instance mask to this PNG (a colour per object, architecture "
                      "grey, background black)");
  command
      ->add_option("--min-pixels", args->min_pixels,
                   "Pixels within the success radius that make an object visible")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  add_device_option(*command, args->device);
  return [args]() {
    auto options = world_options(args->scene);
    if (!options) return fail(options.error().message);
    auto world = open_world(args->scene.path, *options);
    if (!world) return fail(world.error().message);
    auto pose = parse_pose(**world, args->pose);
    if (!pose) return fail(pose.error().message);
    RenderConfig config;
    config.set_image_size(args->size);
    config.egl.device = args->device;
    config.cull_back_faces = args->cull_back_faces;
    auto renderer = Renderer::create(*(*world)->scene, config);
    if (!renderer) return fail(renderer.error().message);
    const World& w = **world;
    const Frame& frame = renderer->render(*pose, w.protocol);
    for (const auto& [path, image] :
         {std::pair{args->rgb, &rgb_image}, std::pair{args->depth, &depth_image},
          std::pair{args->instance, &instance_image}}) {
      if (path.empty()) continue;
      if (auto ok = write_png(path, image(frame)); !ok) return fail(ok.error().message);
      std::cout << "wrote " << path << "\n";
    }
    const RenderStats& stats = renderer->stats();
    std::cout << "rendered " << frame.width << "x" << frame.height << " at "
              << state_key(*pose, w.protocol) << " on " << renderer->context_info().gl_renderer
              << " (" << renderer->context_info().platform << "): " << stats.triangles
              << " triangles (" << stats.face_culled_triangles << " with back faces culled), "
              << stats.objects_drawn << " objects drawn\n";
    const int objects = int(w.scene->objects.size());
    const PixelVisibilityConfig pv{args->min_pixels, w.protocol.visibility_distance};
    const auto counts = count_object_pixels(frame, objects, pv.max_distance_m);
    bool header = false;
    for (int o = 0; o < objects; ++o) {
      if (counts[o].pixels == 0) continue;
      if (!header) {
        std::cout << "  " << std::left << std::setw(24) << "object" << std::right << std::setw(8)
                  << "pixels" << std::setw(14) << "within 1.5 m"
                  << "  visible\n";
        header = true;
      }
      std::cout << "  " << std::left << std::setw(24) << w.scene->objects[o].id << std::right
                << std::setw(8) << counts[o].pixels << std::setw(14) << counts[o].near_pixels
                << (counts[o].near_pixels >= pv.min_pixels ? "  yes" : "") << "\n";
    }
    if (!header) std::cout << "  no objects in view\n";
    return 0;
  };
}

Runner add_topdown(CLI::App& app) {
  auto* command = app.add_subcommand(
      "topdown",
      "Write a top-down map: an orthographic render with the ceiling cut away, the reachable "
      "grid positions (green dots) and the objects' boxes (targets orange, others blue)");
  struct Args {
    SceneArgs scene;
    std::string out, device = "auto";
    float pixels_per_metre = 50;
    float cut_height = 2.0f;
    bool labels = true;
  };
  auto args = std::make_shared<Args>();
  add_scene_args(*command, args->scene);
  command->add_option("--out", args->out, "Output PNG")->required();
  command->add_option("--pixels-per-metre", args->pixels_per_metre, "Map resolution")
      ->check(CLI::Range(1.0f, 500.0f))
      ->capture_default_str();
  command
      ->add_option("--cut-height", args->cut_height, "Geometry above this height (m) is cut away")
      ->capture_default_str();
  command->add_flag("!--no-labels", args->labels, "Do not write category names");
  add_device_option(*command, args->device);
  return [args]() {
    auto options = world_options(args->scene);
    if (!options) return fail(options.error().message);
    auto world = open_world(args->scene.path, *options);
    if (!world) return fail(world.error().message);
    const World& w = **world;
    TopDownPictureConfig config;
    config.pixels_per_metre = args->pixels_per_metre;
    config.cut_height = args->cut_height;
    config.labels = args->labels;
    config.device = args->device;
    auto map = draw_top_down_map(w, config);
    if (!map) return fail(map.error().message);
    cv::Mat image;
    cv::cvtColor(cv::Mat(map->picture.height, map->picture.width, CV_8UC3, map->picture.rgb.data()),
                 image, cv::COLOR_RGB2BGR);
    if (auto ok = write_png(args->out, image); !ok) return fail(ok.error().message);
    std::cout << "wrote " << args->out << " (" << map->picture.width << "x" << map->picture.height
              << " px, " << std::setprecision(3) << map->metres_per_pixel * 100
              << " cm per pixel, origin x " << map->origin_x << " z " << map->origin_z << ", "
              << w.graph.position_count() << " reachable positions)\n";
    return 0;
  };
}

Runner add_egl_info(CLI::App& app) {
  auto* command = app.add_subcommand(
      "egl-info",
      "List the EGL devices, then the platform, vendor, renderer and GL version that rendering "
      "would use; on failure say what is missing and how to fix it");
  auto device = std::make_shared<std::string>("auto");
  add_device_option(*command, *device);
  return [device]() {
    if (auto spec = parse_egl_device_spec(*device); !spec) return fail(spec.error().message);
    auto devices = list_egl_devices();
    if (devices) {
      std::cout << "EGL devices (EGL_EXT_device_enumeration): " << devices->size() << "\n";
      for (const auto& d : *devices) {
        std::cout << "  " << d.index << "  " << std::left << std::setw(9) << d.kind << std::right;
        if (d.cuda_device) std::cout << "  cuda " << *d.cuda_device;
        if (!d.drm_file.empty()) std::cout << "  " << d.drm_file;
        std::cout << "\n";
      }
    } else {
      std::cout << "EGL devices: " << devices.error().message << "\n";
    }
    EglContextConfig config;
    config.device = *device;
    auto context = EglContext::create(config);
    if (!context) return fail(context.error().message);
    const EglContextInfo& info = context->info();
    std::cout << "selected (--device " << *device << "): " << info.platform << "\n"
              << "  EGL vendor    " << info.egl_vendor << "\n"
              << "  EGL version   " << info.egl_version << "\n"
              << "  GL vendor     " << info.gl_vendor << "\n"
              << "  GL renderer   " << info.gl_renderer << (info.software ? "  (CPU)" : "") << "\n"
              << "  GL version    " << info.gl_version << "\n"
              << "environment:\n"
              << egl_diagnostics() << "\n";
    return 0;
  };
}

}  // namespace datnav::cli
