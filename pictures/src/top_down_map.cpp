#include "datnav/pictures/top_down_map.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "datnav/render/renderer.h"
#include "figure_drawing.h"

namespace datnav {

Expected<TopDownPicture> draw_top_down_map(const World& w, const TopDownPictureConfig& config) {
  RenderConfig render;
  render.set_image_size(16);
  render.egl.device = config.device;
  auto renderer = Renderer::create(*w.scene, render);
  if (!renderer) return renderer.error();
  TopDownConfig td;
  td.pixels_per_metre = config.pixels_per_metre;
  td.cut_height = config.cut_height;
  td.region = map_region(w);
  const TopDownMap map = renderer->render_top_down(td);
  // Drawn in OpenCV's BGR order.
  cv::Mat image;
  cv::cvtColor(cv::Mat(map.frame.height, map.frame.width, CV_8UC3,
                       const_cast<std::uint8_t*>(map.frame.rgb.data())),
               image, cv::COLOR_RGB2BGR);
  const float ppm = 1.0f / map.metres_per_pixel;
  auto to_pixel = [&](float x, float z) {
    const Eigen::Vector2f p = map.pixel_of(x, z);
    return cv::Point(int(std::lround(p.x())), int(std::lround(p.y())));
  };
  for (int o = 0; o < int(w.scene->objects.size()); ++o) {
    const SceneObject& obj = w.scene->objects[o];
    const bool target = w.scene->targets().contains(obj.category);
    const cv::Scalar colour = target ? cv::Scalar(0, 140, 255) : cv::Scalar(255, 120, 40);
    const auto& b = obj.world_bounds;
    cv::rectangle(image, to_pixel(b.min().x(), b.min().z()), to_pixel(b.max().x(), b.max().z()),
                  colour, target ? 2 : 1);
    if (config.labels && target) {
      cv::putText(image, obj.category, to_pixel(b.min().x(), b.min().z()) + cv::Point(2, -3),
                  cv::FONT_HERSHEY_SIMPLEX, std::clamp(ppm / 120.0f, 0.3f, 1.0f), colour, 1,
                  cv::LINE_AA);
    }
  }
  const ProtocolConfig& c = w.protocol;
  const int radius = std::max(1, int(ppm * 0.03f));
  for (int p = 0; p < w.graph.position_count(); ++p) {
    const GridPosition& g = w.graph.position(p);
    cv::circle(image, to_pixel(g.ix * c.grid_size, g.iz * c.grid_size), radius,
               cv::Scalar(60, 200, 60), cv::FILLED, cv::LINE_AA);
  }
  cv::Mat rgb;
  cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  TopDownPicture out;
  out.picture = figure::to_picture(rgb);
  out.metres_per_pixel = map.metres_per_pixel;
  out.origin_x = map.origin.x();
  out.origin_z = map.origin.y();
  return out;
}

}  // namespace datnav
