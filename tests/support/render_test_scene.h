// Scenes built in code for the renderer tests, with the numbers worked out by hand.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "datnav/assets/scene.h"
#include "datnav/render/renderer.h"

namespace datnav::testing {

// A floor (architecture, top at y = 0, x and z in [-5, 5]) and one red box
// object "Box" (category Bowl) of `size` centred at `centre`.
inline Scene make_box_scene(const Eigen::Vector3f& centre, const Eigen::Vector3f& size) {
  Scene scene;
  scene.name = "box_scene";
  scene.source = "<box scene>";
  Material grey, red;
  grey.base_color = {0.5f, 0.5f, 0.5f, 1};
  red.base_color = {1.0f, 0.0f, 0.0f, 1};
  scene.materials = {grey, red};
  scene.models.push_back(make_box_model({10, 0.1f, 10}, {0, -0.05f, 0}, 0, "<floor>"));
  scene.models.push_back(make_box_model(size, {0, 0, 0}, 1, "<box>"));
  scene.architecture.push_back({0, Eigen::Affine3f::Identity()});
  SceneObject box;
  box.id = "Bowl_0";
  box.category = "Bowl";
  box.model = 1;
  box.transform = Eigen::Translation3f(centre) * Eigen::Affine3f::Identity();
  scene.objects.push_back(box);
  scene.compute_bounds();
  return scene;
}

// A renderer, or a test failure with EGL's diagnostic (a skip instead when
// DATNAV_SKIP_RENDER_TESTS is set, for machines known to lack EGL).
#define DATNAV_RENDERER(var, scene, config)                                                  \
  auto var##_made = ::datnav::Renderer::create(scene, config);                               \
  if (!var##_made) {                                                                         \
    if (std::getenv("DATNAV_SKIP_RENDER_TESTS")) GTEST_SKIP() << var##_made.error().message; \
    FAIL() << var##_made.error().message;                                                    \
  }                                                                                          \
  ::datnav::Renderer& var = *var##_made

}  // namespace datnav::testing
