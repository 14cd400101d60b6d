#include "builtin_geometry.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace datnav::scenes {
namespace {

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

using V = Eigen::Vector3f;

// A builtin model being built for one variant (0 or 1): its shape and the
// palette its builders share.
struct Kit {
  Shape s;
  int variant = 0;
  float v = 0;  // the variant as a float, for colour and size blends
  int wood() { return s.mat(0.50f - 0.12f * v, 0.34f - 0.08f * v, 0.20f - 0.04f * v); }
  int white() { return s.mat(0.90f, 0.90f - 0.03f * v, 0.88f - 0.06f * v); }
  int dark() { return s.mat(0.08f, 0.08f, 0.10f); }
  int metal() { return s.mat(0.70f, 0.71f, 0.73f); }
  int fabric() { return s.mat(0.25f + 0.35f * v, 0.35f, 0.55f - 0.25f * v); }
  void legs4(float w, float d, float h, float t, int m) {
    for (float sx : {-1.0f, 1.0f}) {
      for (float sz : {-1.0f, 1.0f}) s.box(V(t, h, t), V(sx * (w - t) / 2, 0, sz * (d - t) / 2), m);
    }
  }
};

using KitBuilder = void (*)(Kit&);

// Every builtin kind's builder (a table of data: one entry a kind; variant
// changes proportions and colours).
const std::vector<std::pair<std::string_view, KitBuilder>>& builtin_builders() {
  static const std::vector<std::pair<std::string_view, KitBuilder>> table = {
      {"Counter",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const float w = variant ? 0.8f : 0.6f;
         s.box(V(w, 0.86f, 0.58f), V(0, 0, -0.01f), k.white());
         s.box(V(w, 0.04f, 0.6f), V(0, 0.86f, 0), s.mat(0.35f, 0.35f, 0.37f));
         s.box(V(w * 0.3f, 0.02f, 0.02f), V(0, 0.7f, 0.29f), k.metal());
       }},
      {"KitchenSink",
       [](Kit& k) {
         Shape& s = k.s;
         s.box(V(0.8f, 0.86f, 0.58f), V(0, 0, -0.01f), k.white());
         s.box(V(0.8f, 0.04f, 0.6f), V(0, 0.86f, 0), s.mat(0.35f, 0.35f, 0.37f));
         s.box(V(0.5f, 0.01f, 0.38f), V(0, 0.9f, 0.02f), k.metal());
         s.cyl(0.015f, 0.015f, 0.28f, V(0, 0.9f, -0.24f), k.metal(), 8);
         s.box(V(0.03f, 0.03f, 0.18f), V(0, 1.15f, -0.16f), k.metal());
       }},
      {"Cooktop",
       [](Kit& k) {
         Shape& s = k.s;
         s.box(V(0.58f, 0.02f, 0.5f), V(0, 0, 0), k.dark());
         const int red = s.mat(0.45f, 0.1f, 0.08f);
         for (float x : {-0.14f, 0.14f}) {
           for (float z : {-0.12f, 0.12f}) s.cyl(0.08f, 0.08f, 0.01f, V(x, 0.02f, z), red, 12);
         }
       }},
      {"Fridge",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const float h = variant ? 1.85f : 1.7f;
         s.box(V(0.7f, h, 0.68f), V(0, 0, 0), k.white());
         s.box(V(0.03f, 0.5f, 0.04f), V(0.28f, h * 0.55f, 0.36f), k.metal());
       }},
      {"Microwave",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         s.box(V(0.48f, 0.28f, 0.36f), V(0, 0, 0), variant ? k.dark() : k.white());
         s.box(V(0.3f, 0.18f, 0.01f), V(-0.06f, 0.05f, 0.18f), s.mat(0.05f, 0.05f, 0.05f));
       }},
      {"CoffeeMachine",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int body = variant ? k.metal() : k.dark();
         s.box(V(0.22f, 0.04f, 0.28f), V(0, 0, 0), body);
         s.box(V(0.22f, 0.34f, 0.1f), V(0, 0, -0.09f), body);
         s.box(V(0.22f, 0.06f, 0.2f), V(0, 0.28f, -0.04f), body);
         s.cyl(0.035f, 0.04f, 0.08f, V(0, 0.04f, 0.04f), k.white(), 10);
       }},
      {"Toaster",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         s.box(V(0.27f, 0.18f, 0.16f), V(0, 0, 0), variant ? s.mat(0.7f, 0.1f, 0.1f) : k.metal());
         s.box(V(0.2f, 0.005f, 0.03f), V(0, 0.18f, -0.035f), k.dark());
         s.box(V(0.2f, 0.005f, 0.03f), V(0, 0.18f, 0.035f), k.dark());
       }},
      {"Kettle",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int body = variant ? k.white() : k.metal();
         s.cyl(0.09f, 0.07f, 0.2f, V(0, 0, 0), body, 12);
         s.box(V(0.03f, 0.16f, 0.04f), V(0, 0.04f, -0.1f), k.dark());
         s.box(V(0.03f, 0.03f, 0.08f), V(0, 0.12f, 0.1f), body);
       }},
      {"Pot",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int body = variant ? s.mat(0.2f, 0.25f, 0.45f) : k.metal();
         s.cyl(0.12f, 0.12f, 0.14f, V(0, 0, 0), body, 14);
         s.box(V(0.32f, 0.02f, 0.04f), V(0, 0.11f, 0), k.dark());
         s.cyl(0.015f, 0.015f, 0.02f, V(0, 0.14f, 0), k.dark(), 6);
       }},
      {"Pan",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int body = variant ? s.mat(0.15f, 0.15f, 0.15f) : s.mat(0.3f, 0.3f, 0.32f);
         s.cyl(0.12f, 0.14f, 0.05f, V(0, 0, -0.1f), body, 14);
         s.box(V(0.03f, 0.02f, 0.2f), V(0, 0.03f, 0.14f), k.dark());
       }},
      {"Plate",
       [](Kit& k) {
         Shape& s = k.s;
         s.cyl(0.08f, 0.12f, 0.02f, V(0, 0, 0), k.white(), 16);
       }},
      {"Bowl",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         s.cyl(0.05f, 0.08f, 0.07f, V(0, 0, 0), variant ? s.mat(0.8f, 0.6f, 0.2f) : k.white(), 14);
       }},
      {"CellPhone",
       [](Kit& k) {
         Shape& s = k.s;
         s.box(V(0.07f, 0.01f, 0.145f), V(0, 0, 0), k.dark());
         s.box(V(0.06f, 0.002f, 0.12f), V(0, 0.01f, 0), s.mat(0.1f, 0.2f, 0.35f));
       }},
      {"DiningTable",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const float w = variant ? 1.4f : 1.1f, d = variant ? 0.9f : 0.8f;
         const int m = k.wood();
         s.box(V(w, 0.04f, d), V(0, 0.71f, 0), m);
         k.legs4(w - 0.04f, d - 0.04f, 0.71f, 0.05f, m);
       }},
      {"Chair",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int m = variant ? k.wood() : s.mat(0.2f, 0.2f, 0.22f);
         s.box(V(0.45f, 0.05f, 0.45f), V(0, 0.43f, 0), m);
         k.legs4(0.45f, 0.45f, 0.43f, 0.04f, m);
         s.box(V(0.45f, 0.45f, 0.04f), V(0, 0.48f, -0.205f), m);
       }},
      {"GarbageCan",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         s.cyl(0.13f, 0.15f, 0.38f, V(0, 0, 0), variant ? s.mat(0.2f, 0.55f, 0.25f) : k.metal(),
               12);
       }},
      {"LightSwitch",
       [](Kit& k) {
         Shape& s = k.s;
         s.box(V(0.08f, 0.12f, 0.012f), V(0, 0, 0), k.white());
         s.box(V(0.02f, 0.03f, 0.008f), V(0, 0.045f, 0.01f), s.mat(0.75f, 0.75f, 0.72f));
       }},
      {"Mug",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         s.cyl(0.04f, 0.04f, 0.1f, V(0, 0, 0), variant ? s.mat(0.2f, 0.4f, 0.7f) : k.white(), 10);
         s.box(V(0.015f, 0.06f, 0.03f), V(0.048f, 0.02f, 0), k.white());
       }},
      {"Bottle",
       [](Kit& k) {
         Shape& s = k.s;
         const float v = k.v;
         const int m = s.mat(0.15f, 0.45f - 0.2f * v, 0.2f + 0.3f * v);
         s.cyl(0.035f, 0.035f, 0.18f, V(0, 0, 0), m, 10);
         s.cyl(0.035f, 0.013f, 0.07f, V(0, 0.18f, 0), m, 10);
       }},
      {"SmallPlant",
       [](Kit& k) {
         Shape& s = k.s;
         s.cyl(0.06f, 0.08f, 0.1f, V(0, 0, 0), s.mat(0.6f, 0.3f, 0.2f), 10);
         s.cyl(0.1f, 0.05f, 0.16f, V(0, 0.1f, 0), s.mat(0.15f, 0.5f, 0.2f), 10);
       }},
      {"Stool",
       [](Kit& k) {
         Shape& s = k.s;
         const int m = k.wood();
         s.cyl(0.18f, 0.18f, 0.04f, V(0, 0.62f, 0), m, 12);
         k.legs4(0.3f, 0.3f, 0.62f, 0.035f, m);
       }},
      {"Sofa",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const float w = variant ? 2.2f : 1.9f;
         const int m = k.fabric();
         s.box(V(w, 0.42f, 0.9f), V(0, 0, 0), m);
         s.box(V(w, 0.42f, 0.22f), V(0, 0.42f, -0.34f), m);
         s.box(V(0.2f, 0.2f, 0.9f), V(-(w - 0.2f) / 2, 0.42f, 0), m);
         s.box(V(0.2f, 0.2f, 0.9f), V((w - 0.2f) / 2, 0.42f, 0), m);
       }},
      {"TVStand",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         s.box(V(variant ? 1.6f : 1.3f, 0.5f, 0.45f), V(0, 0, 0), variant ? k.dark() : k.wood());
       }},
      {"Television",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const float w = variant ? 1.2f : 1.0f;
         s.box(V(0.35f, 0.03f, 0.22f), V(0, 0, 0), k.dark());
         s.box(V(0.06f, 0.1f, 0.04f), V(0, 0.03f, -0.03f), k.dark());
         s.box(V(w, w * 0.58f, 0.06f), V(0, 0.12f, -0.03f), k.dark());
       }},
      {"CoffeeTable",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int m = k.wood();
         const float w = variant ? 1.2f : 1.0f;
         s.box(V(w, 0.04f, 0.6f), V(0, 0.38f, 0), m);
         k.legs4(w - 0.04f, 0.56f, 0.38f, 0.05f, m);
       }},
      {"RemoteControl",
       [](Kit& k) {
         Shape& s = k.s;
         s.box(V(0.05f, 0.02f, 0.17f), V(0, 0, 0), k.dark());
       }},
      {"Book",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const float c[3][3] = {{0.7f, 0.15f, 0.12f}, {0.15f, 0.3f, 0.6f}, {0.2f, 0.5f, 0.25f}};
         s.box(V(0.17f, 0.03f, 0.23f), V(0, 0, 0),
               s.mat(c[variant % 3][0], c[variant % 3][1], c[variant % 3][2]));
       }},
      {"FloorLamp",
       [](Kit& k) {
         Shape& s = k.s;
         s.cyl(0.15f, 0.15f, 0.03f, V(0, 0, 0), k.dark(), 12);
         s.cyl(0.015f, 0.015f, 1.35f, V(0, 0.03f, 0), k.metal(), 6);
         s.cyl(0.2f, 0.13f, 0.3f, V(0, 1.35f, 0), s.mat(0.95f, 0.9f, 0.75f), 14);
       }},
      {"Desk",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int m = k.wood();
         const float w = variant ? 1.4f : 1.2f;
         s.box(V(w, 0.04f, 0.6f), V(0, 0.71f, 0), m);
         s.box(V(0.04f, 0.71f, 0.6f), V(-(w - 0.04f) / 2, 0, 0), m);
         s.box(V(0.04f, 0.71f, 0.6f), V((w - 0.04f) / 2, 0, 0), m);
       }},
      {"Laptop",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int m = variant ? k.dark() : k.metal();
         s.box(V(0.34f, 0.02f, 0.24f), V(0, 0, 0), m);
         s.box(V(0.34f, 0.22f, 0.01f), V(0, 0.02f, -0.115f), m);
       }},
      {"DeskLamp",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int m = variant ? k.white() : k.dark();
         s.cyl(0.07f, 0.07f, 0.02f, V(0, 0, 0), m, 10);
         s.box(V(0.02f, 0.32f, 0.02f), V(0, 0.02f, -0.03f), m);
         s.cyl(0.07f, 0.03f, 0.08f, V(0, 0.26f, 0.03f), s.mat(0.95f, 0.9f, 0.7f), 10);
       }},
      {"Shelf",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int m = k.wood();
         const float w = variant ? 1.2f : 0.9f, h = variant ? 1.8f : 1.2f;
         s.box(V(0.03f, h, 0.35f), V(-(w - 0.03f) / 2, 0, 0), m);
         s.box(V(0.03f, h, 0.35f), V((w - 0.03f) / 2, 0, 0), m);
         s.box(V(w, h, 0.02f), V(0, 0, -0.165f), m);
         for (float y = 0; y < h; y += 0.4f) s.box(V(w, 0.03f, 0.35f), V(0, y, 0), m);
         s.box(V(w, 0.03f, 0.35f), V(0, h - 0.03f, 0), m);
       }},
      {"ArmChair",
       [](Kit& k) {
         Shape& s = k.s;
         const int m = k.fabric();
         s.box(V(0.85f, 0.42f, 0.85f), V(0, 0, 0), m);
         s.box(V(0.85f, 0.45f, 0.2f), V(0, 0.42f, -0.325f), m);
         s.box(V(0.15f, 0.2f, 0.85f), V(-0.35f, 0.42f, 0), m);
         s.box(V(0.15f, 0.2f, 0.85f), V(0.35f, 0.42f, 0), m);
       }},
      {"FloorPlant",
       [](Kit& k) {
         Shape& s = k.s;
         s.cyl(0.16f, 0.2f, 0.35f, V(0, 0, 0), s.mat(0.55f, 0.3f, 0.2f), 12);
         s.cyl(0.3f, 0.15f, 0.8f, V(0, 0.35f, 0), s.mat(0.12f, 0.45f, 0.18f), 12);
       }},
      {"Vase",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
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
       }},
      {"Apple",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         // About 8 cm across, red or green, with a stem.
         const int m = variant ? s.mat(0.5f, 0.72f, 0.22f) : s.mat(0.72f, 0.1f, 0.08f);
         s.ball(0.04f, V(0, 0, 0), m, 5);
         const float top =
             0.04f * (std::sin(float(M_PI) / 2 - 0.2f) - std::sin(-float(M_PI) / 2 + 0.35f));
         s.cyl(0.003f, 0.002f, 0.015f, V(0, top, 0), s.mat(0.35f, 0.22f, 0.1f), 6);
       }},
      {"BasketBall",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         // A size-7 ball (24 cm), orange with two dark seams.
         const int m = variant ? s.mat(0.75f, 0.33f, 0.12f) : s.mat(0.88f, 0.42f, 0.12f);
         s.ball(0.12f, V(0, 0, 0), m, 7, 0.25f, 16);
         const float mid = 0.12f * (0 - std::sin(-float(M_PI) / 2 + 0.25f));
         s.box(V(0.242f, 0.008f, 0.008f), V(0, mid - 0.004f, 0), k.dark());
         s.box(V(0.008f, 0.008f, 0.242f), V(0, mid - 0.004f, 0), k.dark());
       }},
      {"BaseballBat",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         // An 84 cm bat standing on its barrel, leaning back against the wall.
         const int m = variant ? s.mat(0.6f, 0.62f, 0.66f) : s.mat(0.78f, 0.6f, 0.38f);
         s.cyl(0.028f, 0.033f, 0.03f, V(0, 0, 0), m, 10);
         s.cyl(0.033f, 0.033f, 0.3f, V(0, 0.03f, 0), m, 10);
         s.cyl(0.033f, 0.013f, 0.32f, V(0, 0.33f, 0), m, 10);
         s.cyl(0.013f, 0.013f, 0.175f, V(0, 0.65f, 0), variant ? k.dark() : m, 8);
         s.cyl(0.022f, 0.022f, 0.015f, V(0, 0.825f, 0), variant ? k.dark() : m, 8);
         s.lean_back(12.0f);
       }},
      {"SprayBottle",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         // A 27 cm cleaner bottle with a trigger head.
         const int m = variant ? s.mat(0.25f, 0.6f, 0.3f) : s.mat(0.25f, 0.45f, 0.8f);
         s.cyl(0.04f, 0.04f, 0.17f, V(0, 0, 0), m, 12);
         s.cyl(0.04f, 0.015f, 0.03f, V(0, 0.17f, 0), m, 12);
         const int head = k.white();
         s.box(V(0.03f, 0.05f, 0.07f), V(0, 0.2f, 0.01f), head);
         s.box(V(0.015f, 0.04f, 0.012f), V(0, 0.17f, 0.035f), head);
       }},
      {"Rug",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const float v = k.v;
         s.box(V(variant ? 2.0f : 1.6f, 0.01f, variant ? 1.4f : 1.1f), V(0, 0, 0),
               s.mat(0.6f, 0.25f + 0.2f * v, 0.2f));
       }},
      {"Painting",
       [](Kit& k) {
         Shape& s = k.s;
         const float v = k.v;
         s.box(V(0.8f, 0.6f, 0.03f), V(0, 0, 0), s.mat(0.3f + 0.4f * v, 0.5f, 0.6f - 0.3f * v));
       }},
      {"Bed",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const float w = variant ? 1.6f : 1.4f;
         s.box(V(w, 0.3f, 2.05f), V(0, 0, 0), k.wood());
         s.box(V(w - 0.05f, 0.2f, 2.0f), V(0, 0.3f, 0.01f), k.white());
         s.box(V(w, 1.0f, 0.06f), V(0, 0, -1.0f), k.wood());
         s.box(V(w * 0.8f, 0.1f, 0.35f), V(0, 0.5f, -0.75f), k.white());
         s.box(V(w, 0.04f, 1.3f), V(0, 0.5f, 0.35f), k.fabric());
       }},
      {"NightStand",
       [](Kit& k) {
         Shape& s = k.s;
         s.box(V(0.45f, 0.55f, 0.4f), V(0, 0, 0), k.wood());
         s.box(V(0.1f, 0.02f, 0.02f), V(0, 0.4f, 0.2f), k.metal());
       }},
      {"AlarmClock",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         s.box(V(0.12f, 0.08f, 0.06f), V(0, 0, 0), variant ? s.mat(0.7f, 0.2f, 0.2f) : k.dark());
         s.box(V(0.09f, 0.04f, 0.005f), V(0, 0.02f, 0.03f), s.mat(0.2f, 0.8f, 0.3f));
       }},
      {"Dresser",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         s.box(V(variant ? 1.2f : 1.0f, 0.8f, 0.5f), V(0, 0, 0), k.wood());
         for (float y : {0.15f, 0.4f, 0.65f})
           s.box(V(0.2f, 0.02f, 0.02f), V(0, y, 0.25f), k.metal());
       }},
      {"Toilet",
       [](Kit& k) {
         Shape& s = k.s;
         const int m = k.white();
         s.box(V(0.36f, 0.4f, 0.5f), V(0, 0, 0.05f), m);
         s.box(V(0.4f, 0.4f, 0.18f), V(0, 0.4f, -0.2f), m);
         s.box(V(0.38f, 0.03f, 0.45f), V(0, 0.4f, 0.07f), m);
       }},
      {"BathroomSink",
       [](Kit& k) {
         Shape& s = k.s;
         const int m = k.white();
         s.cyl(0.08f, 0.1f, 0.8f, V(0, 0, -0.08f), m, 10);
         s.box(V(0.56f, 0.14f, 0.44f), V(0, 0.76f, 0), m);
         s.cyl(0.015f, 0.015f, 0.18f, V(0, 0.9f, -0.17f), k.metal(), 8);
       }},
      {"Bathtub",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int m = k.white();
         const float w = variant ? 1.7f : 1.5f;
         s.box(V(w, 0.1f, 0.75f), V(0, 0, 0), m);
         s.box(V(w, 0.45f, 0.08f), V(0, 0.1f, -0.335f), m);
         s.box(V(w, 0.45f, 0.08f), V(0, 0.1f, 0.335f), m);
         s.box(V(0.08f, 0.45f, 0.6f), V(-(w - 0.08f) / 2, 0.1f, 0), m);
         s.box(V(0.08f, 0.45f, 0.6f), V((w - 0.08f) / 2, 0.1f, 0), m);
       }},
      {"ShowerStall",
       [](Kit& k) {
         Shape& s = k.s;
         s.box(V(0.9f, 0.1f, 0.9f), V(0, 0, 0), k.white());
         const int glass = s.mat(0.7f, 0.85f, 0.9f);
         s.box(V(0.9f, 1.9f, 0.02f), V(0, 0.1f, 0.44f), glass);
         s.box(V(0.02f, 1.9f, 0.88f), V(-0.44f, 0.1f, 0), glass);
         s.box(V(0.02f, 1.9f, 0.88f), V(0.44f, 0.1f, 0), glass);
       }},
      {"TowelRack",
       [](Kit& k) {
         Shape& s = k.s;
         const int m = k.metal();
         s.box(V(0.6f, 0.03f, 0.03f), V(0, 0.05f, 0.07f), m);
         s.box(V(0.03f, 0.08f, 0.09f), V(-0.28f, 0, 0.0f), m);
         s.box(V(0.03f, 0.08f, 0.09f), V(0.28f, 0, 0.0f), m);
         s.box(V(0.3f, 0.35f, 0.02f), V(0.05f, -0.28f, 0.09f), s.mat(0.3f, 0.5f, 0.75f));
       }},
      {"ToiletPaper",
       [](Kit& k) {
         Shape& s = k.s;
         s.box(V(0.15f, 0.03f, 0.1f), V(0, 0.09f, 0), k.metal());
         s.cyl(0.055f, 0.055f, 0.1f, V(0, 0, 0.0f), k.white(), 10);
       }},
      {"Mirror",
       [](Kit& k) {
         Shape& s = k.s;
         s.box(V(0.6f, 0.8f, 0.02f), V(0, 0, 0), s.mat(0.75f, 0.82f, 0.88f));
       }},
      {"Door",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         s.box(V(0.9f, 2.05f, 0.04f), V(0, 0, 0), variant ? k.white() : k.wood());
         s.box(V(0.03f, 0.03f, 0.06f), V(0.35f, 1.0f, 0.02f), k.metal());
       }},
      {"Window",
       [](Kit& k) {
         Shape& s = k.s;
         const int variant = k.variant;
         const int frame = k.white();
         const float w = variant ? 1.4f : 1.0f;
         s.box(V(w, 1.2f, 0.02f), V(0, 0, 0), s.mat(0.55f, 0.75f, 0.95f));
         s.box(V(w + 0.08f, 0.06f, 0.05f), V(0, -0.06f, 0), frame);
         s.box(V(w + 0.08f, 0.06f, 0.05f), V(0, 1.2f, 0), frame);
         s.box(V(0.05f, 1.2f, 0.05f), V(0, 0, 0), frame);
       }},
  };
  return table;
}

}  // namespace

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

// Builtin geometry of a kind; variant 0 or 1 changes proportions and colours.
ImportedModel builtin_geometry(std::string_view kind, int variant) {
  Kit k;
  k.variant = variant;
  k.v = static_cast<float>(variant);
  const auto& table = builtin_builders();
  const auto it = std::find_if(table.begin(), table.end(),
                               [&](const auto& entry) { return entry.first == kind; });
  if (it != table.end()) {
    it->second(k);
  } else {
    assert(false && "kind without builtin geometry");
    k.s.box(V(0.2f, 0.2f, 0.2f), V(0, 0, 0), k.white());
  }
  pivot_to_base(k.s.m.model);
  k.s.m.model.source = "builtin:" + std::string(kind);
  return std::move(k.s.m);
}

}  // namespace datnav::scenes
