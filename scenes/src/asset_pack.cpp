#include "datnav/scenes/asset_pack.h"

#include <meshoptimizer.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <numeric>

#include "datnav/scenes/sh3d_catalog.h"

namespace datnav::scenes {
namespace {

namespace fs = std::filesystem;

// name, category, triangle budget (a few hundred for small objects, under 2k
// for the largest furniture, so that a room stays under 15k).
const std::vector<AssetKind> kKinds = [] {
  std::vector<AssetKind> k = {{"AlarmClock", "AlarmClock", 400},
                              {"Apple", "Apple", 200},
                              {"ArmChair", "ArmChair", 900},
                              {"BaseballBat", "BaseballBat", 200},
                              {"BasketBall", "BasketBall", 300},
                              {"Bathtub", "Bathtub", 900},
                              {"BathroomSink", "Sink", 900},
                              {"Bed", "Bed", 1500},
                              {"Book", "Book", 120},
                              {"Bottle", "Bottle", 120},
                              {"Bowl", "Bowl", 200},
                              {"CellPhone", "CellPhone", 100},
                              {"Chair", "Chair", 500},
                              {"CoffeeMachine", "CoffeeMachine", 400},
                              {"CoffeeTable", "CoffeeTable", 500},
                              {"Cooktop", "StoveBurner", 300},
                              {"Counter", "Counter", 250},
                              {"Desk", "Desk", 700},
                              {"DeskLamp", "DeskLamp", 350},
                              {"DiningTable", "DiningTable", 600},
                              {"Door", "Door", 100},
                              {"Dresser", "Dresser", 700},
                              {"FloorLamp", "FloorLamp", 500},
                              {"FloorPlant", "HousePlant", 700},
                              {"Fridge", "Fridge", 1000},
                              {"GarbageCan", "GarbageCan", 300},
                              {"Kettle", "Kettle", 300},
                              {"KitchenSink", "Sink", 1000},
                              {"Laptop", "Laptop", 450},
                              {"LightSwitch", "LightSwitch", 60},
                              {"Microwave", "Microwave", 300},
                              {"Mirror", "Mirror", 40},
                              {"Mug", "Mug", 150},
                              {"NightStand", "NightStand", 400},
                              {"Painting", "Painting", 40},
                              {"Pan", "Pan", 200},
                              {"Plate", "Plate", 100},
                              {"Pot", "Pot", 300},
                              {"RemoteControl", "RemoteControl", 120},
                              {"Rug", "Rug", 60},
                              {"Shelf", "Shelf", 700},
                              {"ShowerStall", "ShowerStall", 800},
                              {"SmallPlant", "HousePlant", 300},
                              {"Sofa", "Sofa", 1500},
                              {"SprayBottle", "SprayBottle", 250},
                              {"Stool", "Stool", 400},
                              {"TVStand", "TVStand", 500},
                              {"Television", "Television", 400},
                              {"Toaster", "Toaster", 550},
                              {"Toilet", "Toilet", 900},
                              {"ToiletPaper", "ToiletPaper", 150},
                              {"TowelRack", "TowelRack", 200},
                              {"Vase", "Vase", 300},
                              {"Window", "Window", 100}};
  std::sort(k.begin(), k.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return k;
}();

// ---------------------------------------------------------------- builtin --

// A model assembled from boxes and cylinders, one part per primitive.
struct Shape {
  ImportedModel m;
  int mat(float r, float g, float b) {
    Material material;
    material.name = "m" + std::to_string(m.materials.size());
    material.base_color = {r, g, b, 1};
    m.materials.push_back(material);
    return static_cast<int>(m.materials.size()) - 1;
  }
  // Box of `size` whose bottom face is centred at `base`.
  void box(const Eigen::Vector3f& size, const Eigen::Vector3f& base, int material) {
    Model b = make_box_model(size, base + Eigen::Vector3f(0, size.y() / 2, 0), material);
    m.model.parts.push_back(std::move(b.parts[0]));
  }
  // Frustum of radii r0 (bottom) and r1 (top) standing on `base`, capped.
  void cyl(float r0, float r1, float h, const Eigen::Vector3f& base, int material,
           int segments = 12) {
    MeshPart p;
    p.material = material;
    const float slope = (r0 - r1) / h;
    for (int i = 0; i <= segments; ++i) {
      const float a = 2.0f * float(M_PI) * i / segments;
      const Eigen::Vector3f dir(std::sin(a), 0, std::cos(a));
      const Eigen::Vector3f n = (dir + Eigen::Vector3f(0, slope, 0)).normalized();
      p.positions.push_back(base + dir * r0);
      p.positions.push_back(base + dir * r1 + Eigen::Vector3f(0, h, 0));
      p.normals.push_back(n);
      p.normals.push_back(n);
    }
    for (int i = 0; i < segments; ++i) {
      const auto b = static_cast<std::uint32_t>(2 * i);
      p.indices.insert(p.indices.end(), {b, b + 2, b + 1, b + 1, b + 2, b + 3});
    }
    // Caps: a fan around a centre vertex each.
    for (int cap = 0; cap < 2; ++cap) {
      const float y = cap ? h : 0.0f;
      const float r = cap ? r1 : r0;
      const Eigen::Vector3f n(0, cap ? 1.0f : -1.0f, 0);
      const auto centre = static_cast<std::uint32_t>(p.positions.size());
      p.positions.push_back(base + Eigen::Vector3f(0, y, 0));
      p.normals.push_back(n);
      for (int i = 0; i < segments; ++i) {
        const float a = 2.0f * float(M_PI) * i / segments;
        p.positions.push_back(base + Eigen::Vector3f(std::sin(a) * r, y, std::cos(a) * r));
        p.normals.push_back(n);
      }
      for (int i = 0; i < segments; ++i) {
        const std::uint32_t a = centre + 1 + i, b = centre + 1 + (i + 1) % segments;
        if (cap) {
          p.indices.insert(p.indices.end(), {centre, a, b});
        } else {
          p.indices.insert(p.indices.end(), {centre, b, a});
        }
      }
    }
    m.model.parts.push_back(std::move(p));
  }
  // Ball of radius r resting on `base`: `rings` frusta between latitudes, the
  // lowest ring cut flat `flat` radians above the bottom pole so that the ball
  // has a facet to rest on, and the top closed a little below the top pole.
  void ball(float r, const Eigen::Vector3f& base, int material, int rings, float flat = 0.35f,
            int segments = 12) {
    const float lo = -float(M_PI) / 2 + flat, hi = float(M_PI) / 2 - 0.2f;
    const float y0 = r * std::sin(lo);
    for (int k = 0; k < rings; ++k) {
      const float a = lo + (hi - lo) * static_cast<float>(k) / static_cast<float>(rings);
      const float b = lo + (hi - lo) * static_cast<float>(k + 1) / static_cast<float>(rings);
      const float ya = r * std::sin(a), yb = r * std::sin(b);
      cyl(r * std::cos(a), r * std::cos(b), yb - ya, base + Eigen::Vector3f(0, ya - y0, 0),
          material, segments);
    }
  }
  // Leans everything towards -z (the back) by `degrees`: z -= y tan(angle).
  void lean_back(float degrees) {
    const float t = std::tan(degrees * float(M_PI) / 180.0f);
    for (auto& part : m.model.parts) {
      for (auto& p : part.positions) p.z() -= t * p.y();
      for (auto& n : part.normals)
        n = Eigen::Vector3f(n.x(), n.y() + t * n.z(), n.z()).normalized();
    }
  }
};

// Moves a model so that its bounds sit on y = 0, centred in x and z.
void pivot_to_base(Model& model) {
  model.bounds.setEmpty();
  for (const auto& part : model.parts) {
    for (const auto& p : part.positions) model.bounds.extend(p);
  }
  const Eigen::Vector3f c = model.bounds.center();
  const Eigen::Vector3f shift(-c.x(), -model.bounds.min().y(), -c.z());
  for (auto& part : model.parts) {
    for (auto& p : part.positions) p += shift;
  }
  model.bounds.translate(shift);
}

using V = Eigen::Vector3f;

// Builtin geometry of a kind; variant 0 or 1 changes proportions and colours.
ImportedModel builtin_geometry(std::string_view kind, int variant) {
  Shape s;
  const float v = static_cast<float>(variant);
  const auto wood = [&] { return s.mat(0.50f - 0.12f * v, 0.34f - 0.08f * v, 0.20f - 0.04f * v); };
  const auto white = [&] { return s.mat(0.90f, 0.90f - 0.03f * v, 0.88f - 0.06f * v); };
  const auto dark = [&] { return s.mat(0.08f, 0.08f, 0.10f); };
  const auto metal = [&] { return s.mat(0.70f, 0.71f, 0.73f); };
  const auto fabric = [&] { return s.mat(0.25f + 0.35f * v, 0.35f, 0.55f - 0.25f * v); };
  const auto legs4 = [&](float w, float d, float h, float t, int m) {
    for (float sx : {-1.0f, 1.0f}) {
      for (float sz : {-1.0f, 1.0f}) s.box(V(t, h, t), V(sx * (w - t) / 2, 0, sz * (d - t) / 2), m);
    }
  };
  if (kind == "Counter") {
    const float w = variant ? 0.8f : 0.6f;
    s.box(V(w, 0.86f, 0.58f), V(0, 0, -0.01f), white());
    s.box(V(w, 0.04f, 0.6f), V(0, 0.86f, 0), s.mat(0.35f, 0.35f, 0.37f));
    s.box(V(w * 0.3f, 0.02f, 0.02f), V(0, 0.7f, 0.29f), metal());
  } else if (kind == "KitchenSink") {
    s.box(V(0.8f, 0.86f, 0.58f), V(0, 0, -0.01f), white());
    s.box(V(0.8f, 0.04f, 0.6f), V(0, 0.86f, 0), s.mat(0.35f, 0.35f, 0.37f));
    s.box(V(0.5f, 0.01f, 0.38f), V(0, 0.9f, 0.02f), metal());
    s.cyl(0.015f, 0.015f, 0.28f, V(0, 0.9f, -0.24f), metal(), 8);
    s.box(V(0.03f, 0.03f, 0.18f), V(0, 1.15f, -0.16f), metal());
  } else if (kind == "Cooktop") {
    s.box(V(0.58f, 0.02f, 0.5f), V(0, 0, 0), dark());
    const int red = s.mat(0.45f, 0.1f, 0.08f);
    for (float x : {-0.14f, 0.14f}) {
      for (float z : {-0.12f, 0.12f}) s.cyl(0.08f, 0.08f, 0.01f, V(x, 0.02f, z), red, 12);
    }
  } else if (kind == "Fridge") {
    const float h = variant ? 1.85f : 1.7f;
    s.box(V(0.7f, h, 0.68f), V(0, 0, 0), white());
    s.box(V(0.03f, 0.5f, 0.04f), V(0.28f, h * 0.55f, 0.36f), metal());
  } else if (kind == "Microwave") {
    s.box(V(0.48f, 0.28f, 0.36f), V(0, 0, 0), variant ? dark() : white());
    s.box(V(0.3f, 0.18f, 0.01f), V(-0.06f, 0.05f, 0.18f), s.mat(0.05f, 0.05f, 0.05f));
  } else if (kind == "CoffeeMachine") {
    const int body = variant ? metal() : dark();
    s.box(V(0.22f, 0.04f, 0.28f), V(0, 0, 0), body);
    s.box(V(0.22f, 0.34f, 0.1f), V(0, 0, -0.09f), body);
    s.box(V(0.22f, 0.06f, 0.2f), V(0, 0.28f, -0.04f), body);
    s.cyl(0.035f, 0.04f, 0.08f, V(0, 0.04f, 0.04f), white(), 10);
  } else if (kind == "Toaster") {
    s.box(V(0.27f, 0.18f, 0.16f), V(0, 0, 0), variant ? s.mat(0.7f, 0.1f, 0.1f) : metal());
    s.box(V(0.2f, 0.005f, 0.03f), V(0, 0.18f, -0.035f), dark());
    s.box(V(0.2f, 0.005f, 0.03f), V(0, 0.18f, 0.035f), dark());
  } else if (kind == "Kettle") {
    const int body = variant ? white() : metal();
    s.cyl(0.09f, 0.07f, 0.2f, V(0, 0, 0), body, 12);
    s.box(V(0.03f, 0.16f, 0.04f), V(0, 0.04f, -0.1f), dark());
    s.box(V(0.03f, 0.03f, 0.08f), V(0, 0.12f, 0.1f), body);
  } else if (kind == "Pot") {
    const int body = variant ? s.mat(0.2f, 0.25f, 0.45f) : metal();
    s.cyl(0.12f, 0.12f, 0.14f, V(0, 0, 0), body, 14);
    s.box(V(0.32f, 0.02f, 0.04f), V(0, 0.11f, 0), dark());
    s.cyl(0.015f, 0.015f, 0.02f, V(0, 0.14f, 0), dark(), 6);
  } else if (kind == "Pan") {
    const int body = variant ? s.mat(0.15f, 0.15f, 0.15f) : s.mat(0.3f, 0.3f, 0.32f);
    s.cyl(0.12f, 0.14f, 0.05f, V(0, 0, -0.1f), body, 14);
    s.box(V(0.03f, 0.02f, 0.2f), V(0, 0.03f, 0.14f), dark());
  } else if (kind == "Plate") {
    s.cyl(0.08f, 0.12f, 0.02f, V(0, 0, 0), white(), 16);
  } else if (kind == "Bowl") {
    s.cyl(0.05f, 0.08f, 0.07f, V(0, 0, 0), variant ? s.mat(0.8f, 0.6f, 0.2f) : white(), 14);
  } else if (kind == "CellPhone") {
    s.box(V(0.07f, 0.01f, 0.145f), V(0, 0, 0), dark());
    s.box(V(0.06f, 0.002f, 0.12f), V(0, 0.01f, 0), s.mat(0.1f, 0.2f, 0.35f));
  } else if (kind == "DiningTable") {
    const float w = variant ? 1.4f : 1.1f, d = variant ? 0.9f : 0.8f;
    const int m = wood();
    s.box(V(w, 0.04f, d), V(0, 0.71f, 0), m);
    legs4(w - 0.04f, d - 0.04f, 0.71f, 0.05f, m);
  } else if (kind == "Chair") {
    const int m = variant ? wood() : s.mat(0.2f, 0.2f, 0.22f);
    s.box(V(0.45f, 0.05f, 0.45f), V(0, 0.43f, 0), m);
    legs4(0.45f, 0.45f, 0.43f, 0.04f, m);
    s.box(V(0.45f, 0.45f, 0.04f), V(0, 0.48f, -0.205f), m);
  } else if (kind == "GarbageCan") {
    s.cyl(0.13f, 0.15f, 0.38f, V(0, 0, 0), variant ? s.mat(0.2f, 0.55f, 0.25f) : metal(), 12);
  } else if (kind == "LightSwitch") {
    s.box(V(0.08f, 0.12f, 0.012f), V(0, 0, 0), white());
    s.box(V(0.02f, 0.03f, 0.008f), V(0, 0.045f, 0.01f), s.mat(0.75f, 0.75f, 0.72f));
  } else if (kind == "Mug") {
    s.cyl(0.04f, 0.04f, 0.1f, V(0, 0, 0), variant ? s.mat(0.2f, 0.4f, 0.7f) : white(), 10);
    s.box(V(0.015f, 0.06f, 0.03f), V(0.048f, 0.02f, 0), white());
  } else if (kind == "Bottle") {
    const int m = s.mat(0.15f, 0.45f - 0.2f * v, 0.2f + 0.3f * v);
    s.cyl(0.035f, 0.035f, 0.18f, V(0, 0, 0), m, 10);
    s.cyl(0.035f, 0.013f, 0.07f, V(0, 0.18f, 0), m, 10);
  } else if (kind == "SmallPlant") {
    s.cyl(0.06f, 0.08f, 0.1f, V(0, 0, 0), s.mat(0.6f, 0.3f, 0.2f), 10);
    s.cyl(0.1f, 0.05f, 0.16f, V(0, 0.1f, 0), s.mat(0.15f, 0.5f, 0.2f), 10);
  } else if (kind == "Stool") {
    const int m = wood();
    s.cyl(0.18f, 0.18f, 0.04f, V(0, 0.62f, 0), m, 12);
    legs4(0.3f, 0.3f, 0.62f, 0.035f, m);
  } else if (kind == "Sofa") {
    const float w = variant ? 2.2f : 1.9f;
    const int m = fabric();
    s.box(V(w, 0.42f, 0.9f), V(0, 0, 0), m);
    s.box(V(w, 0.42f, 0.22f), V(0, 0.42f, -0.34f), m);
    s.box(V(0.2f, 0.2f, 0.9f), V(-(w - 0.2f) / 2, 0.42f, 0), m);
    s.box(V(0.2f, 0.2f, 0.9f), V((w - 0.2f) / 2, 0.42f, 0), m);
  } else if (kind == "TVStand") {
    s.box(V(variant ? 1.6f : 1.3f, 0.5f, 0.45f), V(0, 0, 0), variant ? dark() : wood());
  } else if (kind == "Television") {
    const float w = variant ? 1.2f : 1.0f;
    s.box(V(0.35f, 0.03f, 0.22f), V(0, 0, 0), dark());
    s.box(V(0.06f, 0.1f, 0.04f), V(0, 0.03f, -0.03f), dark());
    s.box(V(w, w * 0.58f, 0.06f), V(0, 0.12f, -0.03f), dark());
  } else if (kind == "CoffeeTable") {
    const int m = wood();
    const float w = variant ? 1.2f : 1.0f;
    s.box(V(w, 0.04f, 0.6f), V(0, 0.38f, 0), m);
    legs4(w - 0.04f, 0.56f, 0.38f, 0.05f, m);
  } else if (kind == "RemoteControl") {
    s.box(V(0.05f, 0.02f, 0.17f), V(0, 0, 0), dark());
  } else if (kind == "Book") {
    const float c[3][3] = {{0.7f, 0.15f, 0.12f}, {0.15f, 0.3f, 0.6f}, {0.2f, 0.5f, 0.25f}};
    s.box(V(0.17f, 0.03f, 0.23f), V(0, 0, 0),
          s.mat(c[variant % 3][0], c[variant % 3][1], c[variant % 3][2]));
  } else if (kind == "FloorLamp") {
    s.cyl(0.15f, 0.15f, 0.03f, V(0, 0, 0), dark(), 12);
    s.cyl(0.015f, 0.015f, 1.35f, V(0, 0.03f, 0), metal(), 6);
    s.cyl(0.2f, 0.13f, 0.3f, V(0, 1.35f, 0), s.mat(0.95f, 0.9f, 0.75f), 14);
  } else if (kind == "Desk") {
    const int m = wood();
    const float w = variant ? 1.4f : 1.2f;
    s.box(V(w, 0.04f, 0.6f), V(0, 0.71f, 0), m);
    s.box(V(0.04f, 0.71f, 0.6f), V(-(w - 0.04f) / 2, 0, 0), m);
    s.box(V(0.04f, 0.71f, 0.6f), V((w - 0.04f) / 2, 0, 0), m);
  } else if (kind == "Laptop") {
    const int m = variant ? dark() : metal();
    s.box(V(0.34f, 0.02f, 0.24f), V(0, 0, 0), m);
    s.box(V(0.34f, 0.22f, 0.01f), V(0, 0.02f, -0.115f), m);
  } else if (kind == "DeskLamp") {
    const int m = variant ? white() : dark();
    s.cyl(0.07f, 0.07f, 0.02f, V(0, 0, 0), m, 10);
    s.box(V(0.02f, 0.32f, 0.02f), V(0, 0.02f, -0.03f), m);
    s.cyl(0.07f, 0.03f, 0.08f, V(0, 0.26f, 0.03f), s.mat(0.95f, 0.9f, 0.7f), 10);
  } else if (kind == "Shelf") {
    const int m = wood();
    const float w = variant ? 1.2f : 0.9f, h = variant ? 1.8f : 1.2f;
    s.box(V(0.03f, h, 0.35f), V(-(w - 0.03f) / 2, 0, 0), m);
    s.box(V(0.03f, h, 0.35f), V((w - 0.03f) / 2, 0, 0), m);
    s.box(V(w, h, 0.02f), V(0, 0, -0.165f), m);
    for (float y = 0; y < h; y += 0.4f) s.box(V(w, 0.03f, 0.35f), V(0, y, 0), m);
    s.box(V(w, 0.03f, 0.35f), V(0, h - 0.03f, 0), m);
  } else if (kind == "ArmChair") {
    const int m = fabric();
    s.box(V(0.85f, 0.42f, 0.85f), V(0, 0, 0), m);
    s.box(V(0.85f, 0.45f, 0.2f), V(0, 0.42f, -0.325f), m);
    s.box(V(0.15f, 0.2f, 0.85f), V(-0.35f, 0.42f, 0), m);
    s.box(V(0.15f, 0.2f, 0.85f), V(0.35f, 0.42f, 0), m);
  } else if (kind == "FloorPlant") {
    s.cyl(0.16f, 0.2f, 0.35f, V(0, 0, 0), s.mat(0.55f, 0.3f, 0.2f), 12);
    s.cyl(0.3f, 0.15f, 0.8f, V(0, 0.35f, 0), s.mat(0.12f, 0.45f, 0.18f), 12);
  } else if (kind == "Vase") {
    // A bellied ceramic vase, or a tall cylindrical one.
    const int m = variant ? s.mat(0.72f, 0.42f, 0.28f) : s.mat(0.22f, 0.36f, 0.62f);
    if (variant) {
      s.cyl(0.065f, 0.075f, 0.28f, V(0, 0, 0), m, 12);
      s.cyl(0.075f, 0.085f, 0.02f, V(0, 0.28f, 0), m, 12);
    } else {
      s.cyl(0.06f, 0.1f, 0.1f, V(0, 0, 0), m, 12);
      s.cyl(0.1f, 0.045f, 0.13f, V(0, 0.1f, 0), m, 12);
      s.cyl(0.045f, 0.06f, 0.05f, V(0, 0.23f, 0), m, 12);
    }
  } else if (kind == "Apple") {
    // About 8 cm across, red or green, with a stem.
    const int m = variant ? s.mat(0.5f, 0.72f, 0.22f) : s.mat(0.72f, 0.1f, 0.08f);
    s.ball(0.04f, V(0, 0, 0), m, 5);
    const float top =
        0.04f * (std::sin(float(M_PI) / 2 - 0.2f) - std::sin(-float(M_PI) / 2 + 0.35f));
    s.cyl(0.003f, 0.002f, 0.015f, V(0, top, 0), s.mat(0.35f, 0.22f, 0.1f), 6);
  } else if (kind == "BasketBall") {
    // A size-7 ball (24 cm), orange with two dark seams.
    const int m = variant ? s.mat(0.75f, 0.33f, 0.12f) : s.mat(0.88f, 0.42f, 0.12f);
    s.ball(0.12f, V(0, 0, 0), m, 7, 0.25f, 16);
    const float mid = 0.12f * (0 - std::sin(-float(M_PI) / 2 + 0.25f));
    s.box(V(0.242f, 0.008f, 0.008f), V(0, mid - 0.004f, 0), dark());
    s.box(V(0.008f, 0.008f, 0.242f), V(0, mid - 0.004f, 0), dark());
  } else if (kind == "BaseballBat") {
    // An 84 cm bat standing on its barrel, leaning back against the wall.
    const int m = variant ? s.mat(0.6f, 0.62f, 0.66f) : s.mat(0.78f, 0.6f, 0.38f);
    s.cyl(0.028f, 0.033f, 0.03f, V(0, 0, 0), m, 10);
    s.cyl(0.033f, 0.033f, 0.3f, V(0, 0.03f, 0), m, 10);
    s.cyl(0.033f, 0.013f, 0.32f, V(0, 0.33f, 0), m, 10);
    s.cyl(0.013f, 0.013f, 0.175f, V(0, 0.65f, 0), variant ? dark() : m, 8);
    s.cyl(0.022f, 0.022f, 0.015f, V(0, 0.825f, 0), variant ? dark() : m, 8);
    s.lean_back(12.0f);
  } else if (kind == "SprayBottle") {
    // A 27 cm cleaner bottle with a trigger head.
    const int m = variant ? s.mat(0.25f, 0.6f, 0.3f) : s.mat(0.25f, 0.45f, 0.8f);
    s.cyl(0.04f, 0.04f, 0.17f, V(0, 0, 0), m, 12);
    s.cyl(0.04f, 0.015f, 0.03f, V(0, 0.17f, 0), m, 12);
    const int head = white();
    s.box(V(0.03f, 0.05f, 0.07f), V(0, 0.2f, 0.01f), head);
    s.box(V(0.015f, 0.04f, 0.012f), V(0, 0.17f, 0.035f), head);
  } else if (kind == "Rug") {
    s.box(V(variant ? 2.0f : 1.6f, 0.01f, variant ? 1.4f : 1.1f), V(0, 0, 0),
          s.mat(0.6f, 0.25f + 0.2f * v, 0.2f));
  } else if (kind == "Painting") {
    s.box(V(0.8f, 0.6f, 0.03f), V(0, 0, 0), s.mat(0.3f + 0.4f * v, 0.5f, 0.6f - 0.3f * v));
  } else if (kind == "Bed") {
    const float w = variant ? 1.6f : 1.4f;
    s.box(V(w, 0.3f, 2.05f), V(0, 0, 0), wood());
    s.box(V(w - 0.05f, 0.2f, 2.0f), V(0, 0.3f, 0.01f), white());
    s.box(V(w, 1.0f, 0.06f), V(0, 0, -1.0f), wood());
    s.box(V(w * 0.8f, 0.1f, 0.35f), V(0, 0.5f, -0.75f), white());
    s.box(V(w, 0.04f, 1.3f), V(0, 0.5f, 0.35f), fabric());
  } else if (kind == "NightStand") {
    s.box(V(0.45f, 0.55f, 0.4f), V(0, 0, 0), wood());
    s.box(V(0.1f, 0.02f, 0.02f), V(0, 0.4f, 0.2f), metal());
  } else if (kind == "AlarmClock") {
    s.box(V(0.12f, 0.08f, 0.06f), V(0, 0, 0), variant ? s.mat(0.7f, 0.2f, 0.2f) : dark());
    s.box(V(0.09f, 0.04f, 0.005f), V(0, 0.02f, 0.03f), s.mat(0.2f, 0.8f, 0.3f));
  } else if (kind == "Dresser") {
    s.box(V(variant ? 1.2f : 1.0f, 0.8f, 0.5f), V(0, 0, 0), wood());
    for (float y : {0.15f, 0.4f, 0.65f}) s.box(V(0.2f, 0.02f, 0.02f), V(0, y, 0.25f), metal());
  } else if (kind == "Toilet") {
    const int m = white();
    s.box(V(0.36f, 0.4f, 0.5f), V(0, 0, 0.05f), m);
    s.box(V(0.4f, 0.4f, 0.18f), V(0, 0.4f, -0.2f), m);
    s.box(V(0.38f, 0.03f, 0.45f), V(0, 0.4f, 0.07f), m);
  } else if (kind == "BathroomSink") {
    const int m = white();
    s.cyl(0.08f, 0.1f, 0.8f, V(0, 0, -0.08f), m, 10);
    s.box(V(0.56f, 0.14f, 0.44f), V(0, 0.76f, 0), m);
    s.cyl(0.015f, 0.015f, 0.18f, V(0, 0.9f, -0.17f), metal(), 8);
  } else if (kind == "Bathtub") {
    const int m = white();
    const float w = variant ? 1.7f : 1.5f;
    s.box(V(w, 0.1f, 0.75f), V(0, 0, 0), m);
    s.box(V(w, 0.45f, 0.08f), V(0, 0.1f, -0.335f), m);
    s.box(V(w, 0.45f, 0.08f), V(0, 0.1f, 0.335f), m);
    s.box(V(0.08f, 0.45f, 0.6f), V(-(w - 0.08f) / 2, 0.1f, 0), m);
    s.box(V(0.08f, 0.45f, 0.6f), V((w - 0.08f) / 2, 0.1f, 0), m);
  } else if (kind == "ShowerStall") {
    s.box(V(0.9f, 0.1f, 0.9f), V(0, 0, 0), white());
    const int glass = s.mat(0.7f, 0.85f, 0.9f);
    s.box(V(0.9f, 1.9f, 0.02f), V(0, 0.1f, 0.44f), glass);
    s.box(V(0.02f, 1.9f, 0.88f), V(-0.44f, 0.1f, 0), glass);
    s.box(V(0.02f, 1.9f, 0.88f), V(0.44f, 0.1f, 0), glass);
  } else if (kind == "TowelRack") {
    const int m = metal();
    s.box(V(0.6f, 0.03f, 0.03f), V(0, 0.05f, 0.07f), m);
    s.box(V(0.03f, 0.08f, 0.09f), V(-0.28f, 0, 0.0f), m);
    s.box(V(0.03f, 0.08f, 0.09f), V(0.28f, 0, 0.0f), m);
    s.box(V(0.3f, 0.35f, 0.02f), V(0.05f, -0.28f, 0.09f), s.mat(0.3f, 0.5f, 0.75f));
  } else if (kind == "ToiletPaper") {
    s.box(V(0.15f, 0.03f, 0.1f), V(0, 0.09f, 0), metal());
    s.cyl(0.055f, 0.055f, 0.1f, V(0, 0, 0.0f), white(), 10);
  } else if (kind == "Mirror") {
    s.box(V(0.6f, 0.8f, 0.02f), V(0, 0, 0), s.mat(0.75f, 0.82f, 0.88f));
  } else if (kind == "Door") {
    s.box(V(0.9f, 2.05f, 0.04f), V(0, 0, 0), variant ? white() : wood());
    s.box(V(0.03f, 0.03f, 0.06f), V(0.35f, 1.0f, 0.02f), metal());
  } else if (kind == "Window") {
    const int frame = white();
    const float w = variant ? 1.4f : 1.0f;
    s.box(V(w, 1.2f, 0.02f), V(0, 0, 0), s.mat(0.55f, 0.75f, 0.95f));
    s.box(V(w + 0.08f, 0.06f, 0.05f), V(0, -0.06f, 0), frame);
    s.box(V(w + 0.08f, 0.06f, 0.05f), V(0, 1.2f, 0), frame);
    s.box(V(0.05f, 1.2f, 0.05f), V(0, 0, 0), frame);
  } else {
    assert(false && "kind without builtin geometry");
    s.box(V(0.2f, 0.2f, 0.2f), V(0, 0, 0), white());
  }
  pivot_to_base(s.m.model);
  s.m.model.source = "builtin:" + std::string(kind);
  return std::move(s.m);
}

class BuiltinPack : public AssetPack {
 public:
  std::string name() const override { return "builtin"; }
  int variants(std::string_view) const override { return 2; }
  Expected<const Asset*> get(std::string_view kind, int variant) override {
    const AssetKind* k = find_asset_kind(kind);
    if (!k) return make_error(std::string(kind), "unknown asset kind");
    variant = ((variant % 2) + 2) % 2;
    std::lock_guard lock(mutex_);
    auto& slot = cache_[{std::string(kind), variant}];
    if (!slot) {
      slot = std::make_unique<Asset>();
      slot->kind = kind;
      slot->category = k->category;
      slot->geometry = builtin_geometry(kind, variant);
      slot->source =
          "datnav builtin primitive " + std::string(kind) + " v" + std::to_string(variant);
      slot->license = "CC0-1.0";
    }
    return static_cast<const Asset*>(slot.get());
  }

 private:
  std::mutex mutex_;
  std::map<std::pair<std::string, int>, std::unique_ptr<Asset>> cache_;
};

// ------------------------------------------------------------------- sh3d --

// Catalogue names (exact, any archive) that stand for a kind, with size
// limits in cm (0 = none) that keep odd entries out.
struct Sh3dRule {
  std::string_view kind;
  std::vector<std::string_view> names;
  float min_height = 0, max_height = 0, max_width = 0;
};

const std::vector<Sh3dRule> kSh3dRules = {
    {"AlarmClock", {"Clock"}, 0, 20, 0},
    // No Apple: the catalogue's "Apples" (Scopia) is a 26 cm heap of several;
    // no BaseballBat ("Table tennis bat" is a paddle): both use the builtin model.
    {"ArmChair", {"Armchair"}, 0, 110, 110},
    {"Bathtub", {"Bath"}},
    {"BathroomSink", {"Washbasin"}, 80, 100, 0},
    {"BasketBall", {"Basketball"}},
    {"Bed", {"Bed"}, 0, 0, 210},
    {"Book", {"Book"}},
    {"Bottle", {"Milk", "Beer bottle", "Yogurt bottle"}},
    {"Bowl", {"Bowl"}},
    {"CellPhone", {"Mobile phone", "Apple iPhone"}},
    {"Chair", {"Chair", "Oak chair", "Chair with cushion", "Osaka chair"}, 0, 110, 60},
    {"CoffeeMachine", {"Coffee maker", "Coffee brewer", "Coffee machine"}},
    {"CoffeeTable", {"Coffee table"}, 0, 0, 130},
    {"Cooktop", {"Cooktop", "Induction cooker 4 zones"}},
    {"Counter", {"Lower cabinet", "Drawers cabinet", "Small lower cabinet"}},
    {"Desk", {"Desk", "Wooden desk", "Desk table"}, 0, 80, 165},
    {"DeskLamp", {"Desk lamp"}},
    {"DiningTable", {"Table with tablecloth", "Round table", "Oak table"}, 0, 0, 125},
    {"Dresser", {"Dresser with drawers", "Chest"}},
    {"FloorLamp", {"Lamp"}, 120, 0, 0},
    {"FloorPlant", {"Plant", "Decorative plant", "Indoor plant"}, 30, 0, 90},
    {"Fridge", {"Fridge", "Refrigerator", "Large fridge"}},
    {"GarbageCan", {"Dustbin", "Recycling bin", "Bullet trash can"}},
    {"Kettle", {"Espresso kettle", "Teapot"}},
    {"KitchenSink", {"Sink cabinet", "Sink"}},
    {"Laptop", {"Laptop", "Apple iBook"}},
    {"LightSwitch", {"Wall switch", "Square switch", "Rounded switch"}},
    {"Microwave", {"Microwave"}},
    {"Mug", {"Coffee mug", "Coffee cup"}},
    {"NightStand", {"Bedside table"}},
    {"Plate", {"Plate", "Oval plate"}},
    {"Pot", {"Large pan"}},
    {"RemoteControl", {"TV remote control"}},
    {"Rug", {"Oriental rug", "Round carpet"}},
    {"Shelf", {"Shelves", "Bookcase"}, 0, 190, 170},
    {"ShowerStall", {"Shower stall"}},
    {"SmallPlant", {"Little plant", "Cactus", "Succulent plant"}},
    {"Sofa", {"Sofa", "Couch", "Sofa 2 seats"}, 0, 0, 230},
    {"SprayBottle", {"Spray bottle"}},
    {"Stool", {"Stool"}},
    {"TVStand", {"TV stand"}},
    {"Television", {"TV", "TV 16:9"}},
    {"Toaster", {"Toaster"}},
    {"Toilet", {"Toilets unit"}},
    {"ToiletPaper", {"Toilet paper dispenser"}},
    {"TowelRack", {"Towel rack"}, 20, 0, 0},
    {"Vase", {"Vase"}, 0, 55, 0},  // table vases (30-51 cm), not the 87 cm one with flowers
};

// The mean colour of a texture times a material's colour (opaque).
Eigen::Vector4f folded_colour(const Material& material, const Texture& t) {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  const std::size_t n = t.rgba.size() / 4;
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 4; ++c) sum[c] += t.rgba[4 * i + c];
  }
  if (n == 0) return material.base_color;
  Eigen::Vector4f colour =
      material.base_color.cwiseProduct((sum / (255.0 * static_cast<double>(n))).cast<float>());
  colour[3] = 1.0f;
  return colour;
}

// Parts without uvs cannot show their material's texture: they get a copy of
// the material with the texture folded into its colour (what they looked like
// before textures were kept), instead of the bare base colour.
void fold_textures_of_parts_without_uvs(ImportedModel& m) {
  std::map<int, int> folded;  // textured material -> its folded copy
  for (auto& part : m.model.parts) {
    if (part.material < 0 || !part.uvs.empty()) continue;
    const Material& material = m.materials[static_cast<std::size_t>(part.material)];
    if (material.texture < 0 || material.texture >= static_cast<int>(m.textures.size())) continue;
    auto [it, inserted] = folded.emplace(part.material, static_cast<int>(m.materials.size()));
    if (inserted) {
      Material copy = material;
      copy.base_color = folded_colour(material, m.textures[material.texture]);
      copy.texture = -1;
      m.materials.push_back(copy);
    }
    part.material = it->second;
  }
}

class Sh3dPack : public AssetPack {
 public:
  explicit Sh3dPack(std::vector<CatalogEntry> entries) : entries_(std::move(entries)) {
    for (const auto& rule : kSh3dRules) {
      auto& list = variants_[std::string(rule.kind)];
      for (std::size_t i = 0; i < entries_.size(); ++i) {
        const CatalogEntry& e = entries_[i];
        if (std::find(rule.names.begin(), rule.names.end(), e.name) == rule.names.end()) continue;
        if (rule.min_height > 0 && e.height_cm < rule.min_height) continue;
        if (rule.max_height > 0 && e.height_cm > rule.max_height) continue;
        if (rule.max_width > 0 && std::max(e.width_cm, e.depth_cm) > rule.max_width) continue;
        list.push_back(i);
      }
    }
  }
  std::string name() const override { return "sh3d"; }
  int variants(std::string_view kind) const override {
    const auto it = variants_.find(std::string(kind));
    return it == variants_.end() || it->second.empty() ? builtin_.variants(kind)
                                                       : static_cast<int>(it->second.size());
  }
  // Variant `variant` of a kind, or the next one whose simplified model keeps
  // within 1.5 x the kind's triangle budget (the smallest when none does; the
  // builtin model when even that one needs more than 3 x the budget).
  Expected<const Asset*> get(std::string_view kind, int variant) override {
    const AssetKind* k = find_asset_kind(kind);
    if (!k) return make_error(std::string(kind), "unknown asset kind");
    const auto it = variants_.find(std::string(kind));
    if (it == variants_.end() || it->second.empty()) return builtin_.get(kind, variant);
    const int n = static_cast<int>(it->second.size());
    variant = ((variant % n) + n) % n;
    std::lock_guard lock(mutex_);
    const Asset* best = nullptr;
    for (int step = 0; step < n; ++step) {
      auto a = load(*k, it->second[(variant + step) % n]);
      if (!a) return a.error();
      if (!best || (*a)->triangles() < best->triangles()) best = *a;
      if ((*a)->triangles() * 2 <= static_cast<std::size_t>(k->triangle_budget) * 3) return *a;
    }
    if (best->triangles() > static_cast<std::size_t>(k->triangle_budget) * 3)
      return builtin_.get(kind, variant);
    return best;
  }

 private:
  Expected<const Asset*> load(const AssetKind& k, std::size_t entry) {
    auto& slot = cache_[{std::string(k.name), static_cast<int>(entry)}];
    if (!slot) {
      const CatalogEntry& e = entries_[entry];
      auto imported = import_mesh(e.mesh_path(), e.import_options());
      if (!imported) return imported.error();
      auto asset = std::make_unique<Asset>();
      asset->kind = k.name;
      asset->category = k.category;
      asset->geometry = std::move(imported.value());
      fit_textures(asset->geometry, kMaxTextureSide);
      fold_textures_of_parts_without_uvs(asset->geometry);
      simplify_model(asset->geometry.model, static_cast<std::size_t>(k.triangle_budget));
      pivot_to_base(asset->geometry.model);
      asset->source = "sweethome3d-furniture " + fs::path(e.archive).filename().string() + " #" +
                      std::to_string(e.number) + " \"" + e.name + "\"" +
                      (e.creator.empty() ? "" : " by " + e.creator);
      asset->license = e.license;
      slot = std::move(asset);
    }
    return static_cast<const Asset*>(slot.get());
  }

  std::vector<CatalogEntry> entries_;
  std::map<std::string, std::vector<std::size_t>> variants_;
  BuiltinPack builtin_;
  std::mutex mutex_;
  std::map<std::pair<std::string, int>, std::unique_ptr<Asset>> cache_;
};

}  // namespace

const std::vector<AssetKind>& asset_kinds() { return kKinds; }

const AssetKind* find_asset_kind(std::string_view name) {
  const auto it =
      std::lower_bound(kKinds.begin(), kKinds.end(), name,
                       [](const AssetKind& k, std::string_view n) { return k.name < n; });
  return it != kKinds.end() && it->name == name ? &*it : nullptr;
}

void fold_textures(ImportedModel& m) {
  for (auto& material : m.materials) {
    if (material.texture < 0 || material.texture >= static_cast<int>(m.textures.size())) continue;
    material.base_color = folded_colour(material, m.textures[material.texture]);
    material.texture = -1;
  }
  m.textures.clear();
  for (auto& part : m.model.parts) part.uvs.clear();
}

void fit_texture(Texture& texture, int max_side) {
  const int longest = std::max(texture.width, texture.height);
  if (longest <= max_side || texture.width <= 0 || texture.height <= 0) return;
  const double scale = static_cast<double>(max_side) / longest;
  const int w = std::max(1, static_cast<int>(std::lround(texture.width * scale)));
  const int h = std::max(1, static_cast<int>(std::lround(texture.height * scale)));
  const cv::Mat source(texture.height, texture.width, CV_8UC4, texture.rgba.data());
  cv::Mat resized;
  // Area averaging: each texel is the mean of the source texels it covers, so
  // fine patterns become their local colour instead of aliasing.
  cv::resize(source, resized, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  texture.width = w;
  texture.height = h;
  texture.rgba.assign(resized.data, resized.data + resized.total() * resized.elemSize());
}

void fit_textures(ImportedModel& m, int max_side) {
  for (auto& texture : m.textures) fit_texture(texture, max_side);
}

std::unique_ptr<AssetPack> make_builtin_pack() { return std::make_unique<BuiltinPack>(); }

Expected<std::unique_ptr<AssetPack>> make_sh3d_pack(const std::string& folder) {
  const auto archives = sh3d_archives(folder);
  if (archives.empty()) {
    return make_error(folder,
                      "no Sweet Home 3D furniture archives (.sh3f) found "
                      "(install the Debian package sweethome3d-furniture)");
  }
  std::vector<CatalogEntry> entries;
  for (const auto& archive : archives) {
    auto catalog = read_sh3d_catalog(archive);
    if (!catalog) return catalog.error();
    for (auto& e : *catalog) entries.push_back(std::move(e));
  }
  return std::unique_ptr<AssetPack>(std::make_unique<Sh3dPack>(std::move(entries)));
}

namespace {

Eigen::AlignedBox3f index_bounds(const std::vector<Eigen::Vector3f>& positions,
                                 const std::vector<std::uint32_t>& indices, std::size_t count) {
  Eigen::AlignedBox3f b;
  for (std::size_t i = 0; i < count; ++i) b.extend(positions[indices[i]]);
  return b;
}

// Drops triangles of (near) zero area.
std::size_t drop_degenerate(const std::vector<Eigen::Vector3f>& positions,
                            std::vector<std::uint32_t>& indices, std::size_t count) {
  std::size_t out = 0;
  for (std::size_t t = 0; t + 2 < count; t += 3) {
    const auto &a = positions[indices[t]], &b = positions[indices[t + 1]],
               &c = positions[indices[t + 2]];
    if ((b - a).cross(c - a).norm() <= 1e-12f) continue;
    for (int k = 0; k < 3; ++k) indices[out++] = indices[t + k];
  }
  return out;
}

// Simplified index list of one part, at most about `target` indices where
// that keeps the part's silhouette: its bounds may shrink by at most 5%.
std::vector<std::uint32_t> simplify_part(const MeshPart& part, std::size_t target) {
  const std::size_t count = part.indices.size();
  const std::size_t vertices = part.positions.size();
  constexpr std::size_t stride = sizeof(Eigen::Vector3f);
  const float* xyz = part.positions.front().data();
  // Weld by position only, so that normal seams do not lock edges; a textured
  // part is welded by position and uv, so that the simplified triangles keep
  // their own texture coordinates (uv seams stay borders).
  std::vector<std::uint32_t> shadow(count);
  if (part.uvs.size() == vertices) {
    std::vector<float> keys;
    keys.reserve(vertices * 5);
    for (std::size_t v = 0; v < vertices; ++v) {
      keys.insert(keys.end(), {part.positions[v].x(), part.positions[v].y(), part.positions[v].z(),
                               part.uvs[v].x(), part.uvs[v].y()});
    }
    meshopt_generateShadowIndexBuffer(shadow.data(), part.indices.data(), count, keys.data(),
                                      vertices, 5 * sizeof(float), 5 * sizeof(float));
  } else {
    meshopt_generateShadowIndexBuffer(shadow.data(), part.indices.data(), count, xyz, vertices,
                                      stride, stride);
  }
  const Eigen::AlignedBox3f before = index_bounds(part.positions, part.indices, count);
  const auto keeps_shape = [&](const std::vector<std::uint32_t>& idx, std::size_t n) {
    if (n == 0) return false;
    const Eigen::Vector3f a = before.sizes(), b = index_bounds(part.positions, idx, n).sizes();
    for (int k = 0; k < 3; ++k) {
      if (b[k] < 0.95f * a[k] - 1e-4f) return false;
    }
    return true;
  };
  std::vector<std::uint32_t> best = part.indices;
  std::vector<std::uint32_t> out(count);
  for (const float error : {0.01f, 0.05f, 0.15f}) {
    std::size_t n =
        meshopt_simplify(out.data(), shadow.data(), count, xyz, vertices, stride, target, error);
    n = drop_degenerate(part.positions, out, n);
    if (keeps_shape(out, n) && n < best.size()) best.assign(out.begin(), out.begin() + n);
    if (best.size() <= target + target / 2) return best;
  }
  for (const float error : {0.005f, 0.01f, 0.02f, 0.04f, 0.08f}) {
    std::size_t n = meshopt_simplifySloppy(out.data(), shadow.data(), count, xyz, vertices, stride,
                                           target, error);
    n = drop_degenerate(part.positions, out, n);
    if (keeps_shape(out, n) && n < best.size()) best.assign(out.begin(), out.begin() + n);
    if (best.size() <= target + target / 2) break;
  }
  return best;
}

// Keeps only the vertices `indices` use, in first-use order.
void compact_part(MeshPart& part, std::vector<std::uint32_t> indices) {
  std::vector<std::uint32_t> remap(part.positions.size(), UINT32_MAX);
  MeshPart compact;
  compact.material = part.material;
  for (auto& index : indices) {
    if (remap[index] == UINT32_MAX) {
      remap[index] = static_cast<std::uint32_t>(compact.positions.size());
      compact.positions.push_back(part.positions[index]);
      compact.normals.push_back(part.normals[index]);
      if (!part.uvs.empty()) compact.uvs.push_back(part.uvs[index]);
    }
    index = remap[index];
  }
  compact.indices = std::move(indices);
  part = std::move(compact);
}

}  // namespace

void simplify_model(Model& model, std::size_t max_triangles) {
  // Unused vertices would count in bounds and convex hulls: drop them first.
  for (auto& part : model.parts) compact_part(part, part.indices);
  const std::size_t total = model.triangle_count();
  if (total <= max_triangles || total == 0) {
    model.bounds.setEmpty();
    for (const auto& part : model.parts) {
      for (const auto& p : part.positions) model.bounds.extend(p);
    }
    return;
  }
  const double ratio = static_cast<double>(max_triangles) / static_cast<double>(total);
  for (auto& part : model.parts) {
    if (part.indices.empty()) continue;
    const std::size_t target =
        3 * std::max<std::size_t>(2, static_cast<std::size_t>(part.triangle_count() * ratio));
    std::vector<std::uint32_t> out = simplify_part(part, target);
    compact_part(part, std::move(out));
  }
  std::erase_if(model.parts, [](const MeshPart& p) { return p.indices.empty(); });
  model.bounds.setEmpty();
  for (const auto& part : model.parts) {
    for (const auto& p : part.positions) model.bounds.extend(p);
  }
}

}  // namespace datnav::scenes
