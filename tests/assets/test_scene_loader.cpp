#include "datnav/assets/scene_loader.h"

#include <gtest/gtest.h>

#include <cstdint>

#include "test_files.h"

namespace datnav {
namespace {

using testing::write_file;

std::string scene_json(const std::string& objects, const std::string& extra = "") {
  return R"({"format": "datnav-scene/1", "name": "t", "room_type": "kitchen", )" + extra +
         R"("architecture": [{"mesh": "cube.obj", "transform": {"scale": [4, 0.1, 4], "position": [0, -0.1, 0]}}],
            "objects": [)" +
         objects + "]}";
}

class SceneLoader : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::temp_folder();
    testing::write_cube_obj(dir_);
  }
  Expected<Scene> load(const std::string& json) {
    write_file(dir_ / "scene.json", json);
    return load_scene(dir_.string());
  }
  std::filesystem::path dir_;
};

TEST_F(SceneLoader, TransformsAndSharedModels) {
  auto scene = load(scene_json(
      R"({"id": "Toaster_0", "category": "Toaster", "mesh": "cube.obj", "static": false, "parent": "Counter_0",
          "transform": {"position": [1, 0.9, 2], "yaw_deg": 90, "scale": [0.3, 0.2, 0.1]}},
         {"id": "Counter_0", "category": "Counter", "mesh": "cube.obj",
          "transform": {"scale": [2, 0.9, 0.6]}})"));
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_EQ(scene->name, "t");
  EXPECT_EQ(scene->room_type, "kitchen");
  EXPECT_EQ(scene->models.size(), 1u) << "the same mesh file is imported once";
  ASSERT_EQ(scene->objects.size(), 2u);
  const SceneObject& toaster = scene->objects[0];
  EXPECT_FALSE(toaster.is_static);
  EXPECT_EQ(toaster.parent, 1);
  // Unit cube scaled (0.3, 0.2, 0.1), then yaw 90 (x -> -z, z -> x), then moved:
  // x spans 1 + [0, 0.1], y 0.9 + [0, 0.2], z 2 - [0, 0.3].
  EXPECT_TRUE(toaster.world_bounds.min().isApprox(Eigen::Vector3f(1.0f, 0.9f, 1.7f), 1e-5f));
  EXPECT_TRUE(toaster.world_bounds.max().isApprox(Eigen::Vector3f(1.1f, 1.1f, 2.0f), 1e-5f));
  EXPECT_NEAR(scene->bounds.min().y(), -0.1f, 1e-6f);
  EXPECT_NEAR(scene->bounds.max().x(), 4.0f, 1e-6f);
}

TEST_F(SceneLoader, AcceptsEveryRoomTypeAndApartments) {
  for (const std::string type : {"kitchen", "living_room", "bedroom", "bathroom", "apartment"}) {
    std::string json = scene_json(R"({"id": "a", "category": "Bowl", "mesh": "cube.obj"})");
    json.replace(json.find("\"kitchen\""), 9, "\"" + type + "\"");
    auto scene = load(json);
    ASSERT_TRUE(scene.ok()) << type << ": " << scene.error().message;
    EXPECT_EQ(scene->room_type, type);
  }
  auto wrong_case = load(R"({"room_type": "Apartment", "architecture": []})");
  ASSERT_FALSE(wrong_case.ok());
  EXPECT_NE(wrong_case.error().message.find("apartment"), std::string::npos)
      << "the message lists apartment among the room types: " << wrong_case.error().message;
}

TEST_F(SceneLoader, AgentStartAndQuaternion) {
  auto scene = load(scene_json(
      R"({"id": "a", "category": "Bowl", "mesh": "cube.obj", "transform": {"rotation": [0, 0.7071068, 0, 0.7071068]}})",
      R"("agent_start": [1.5, 2.0], )"));
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  ASSERT_TRUE(scene->agent_start.has_value());
  EXPECT_FLOAT_EQ(scene->agent_start->x(), 1.5f);
  // Quaternion of yaw 90: the cube's x extent moves to -z.
  EXPECT_NEAR(scene->objects[0].world_bounds.min().z(), -1.0f, 1e-5f);
}

TEST_F(SceneLoader, BareMeshBecomesArchitecture) {
  SceneLoadOptions z_up;
  z_up.up = UpAxis::Z;
  auto scene = load_scene(testing::shared_asset("simple_room.glb"), z_up);
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_EQ(scene->name, "simple_room");
  EXPECT_TRUE(scene->objects.empty());
  EXPECT_EQ(scene->architecture.size(), 1u);
  EXPECT_TRUE(scene->from_bare_mesh);
  EXPECT_NEAR(scene->bounds.min().y(), -0.061f,
              0.005f);  // as in the file; make_world() moves the floor to 0
}

struct BadCase {
  const char* name;
  std::string json;
  const char* expected;  // part of the message
};

TEST_F(SceneLoader, BadInputNamesTheFileAndTheProblem) {
  const std::vector<BadCase> cases = {
      {"malformed", R"({"architecture": [)", "malformed JSON"},
      {"missing mesh", scene_json(R"({"id": "a", "category": "Bowl", "mesh": "gone.glb"})"),
       "gone.glb"},
      {"unknown category", scene_json(R"({"id": "a", "category": "Toastr", "mesh": "cube.obj"})"),
       "unknown category \"Toastr\" (did you mean \"Toaster\"?)"},
      {"unknown field",
       scene_json(R"({"id": "a", "category": "Bowl", "mesh": "cube.obj", "positon": [0,0,0]})"),
       "unknown field \"positon\""},
      {"duplicate id", scene_json(R"({"id": "a", "category": "Bowl", "mesh": "cube.obj"},
                                     {"id": "a", "category": "Pan", "mesh": "cube.obj"})"),
       "duplicate id"},
      {"bad parent",
       scene_json(R"({"id": "a", "category": "Bowl", "mesh": "cube.obj", "parent": "b"})"),
       "no other object has id \"b\""},
      {"bad room type", R"({"room_type": "garage", "architecture": []})", "room_type"},
      {"nan position", scene_json(R"({"id": "a", "category": "Bowl", "mesh": "cube.obj",
                                     "transform": {"position": [0, "x", 0]}})"),
       "must be a number"},
      {"no architecture", R"({"objects": []})", "architecture"},
      {"both rotations", scene_json(R"({"id": "a", "category": "Bowl", "mesh": "cube.obj",
                                       "transform": {"yaw_deg": 1, "rotation": [0, 0, 0, 1]}})"),
       "either yaw_deg or rotation"},
      {"negative scale", scene_json(R"({"id": "a", "category": "Bowl", "mesh": "cube.obj",
                                       "transform": {"scale": -1}})"),
       "must be positive"},
      {"number overflow", scene_json(R"({"id": "a", "category": "Bowl", "mesh": "cube.obj",
                                        "transform": {"position": [0, 1e999, 0]}})"),
       "objects[0].transform.position[1]: number 1e999 is out of range"},
      {"too big for a float", scene_json(R"({"id": "a", "category": "Bowl", "mesh": "cube.obj",
                                            "transform": {"yaw_deg": 1e39}})"),
       "transform.yaw_deg: number 1e+39 is out of range"},
  };
  for (const auto& c : cases) {
    auto scene = load(c.json);
    ASSERT_FALSE(scene.ok()) << c.name;
    EXPECT_NE(scene.error().message.find("scene.json"), std::string::npos)
        << c.name << ": " << scene.error().message;
    EXPECT_NE(scene.error().message.find(c.expected), std::string::npos)
        << c.name << ": " << scene.error().message;
  }
}

TEST_F(SceneLoader, MissingFiles) {
  auto none = load_scene((dir_ / "nope").string());
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("nope"), std::string::npos);
  std::filesystem::create_directories(dir_ / "empty");
  auto empty = load_scene((dir_ / "empty").string());
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.error().message.find("no scene.json"), std::string::npos);
  EXPECT_TRUE(is_scene_description(dir_.string()));
  EXPECT_FALSE(is_scene_description((dir_ / "cube.obj").string()));
}

TEST(CategoryFromNodeName, NamesAndSuffixes) {
  EXPECT_EQ(category_from_node_name("Chair"), "Chair");
  EXPECT_EQ(category_from_node_name("chair"), "Chair");
  EXPECT_EQ(category_from_node_name("Chair_2"), "Chair");
  EXPECT_EQ(category_from_node_name("Chair2"), "Chair");
  EXPECT_EQ(category_from_node_name("Fridge.001"), "Fridge");
  EXPECT_EQ(category_from_node_name("FRIDGE 3"), "Fridge");
  EXPECT_EQ(category_from_node_name("garbage_can.004"), "GarbageCan");
  EXPECT_EQ(category_from_node_name("Coffee Table"), "CoffeeTable");
  EXPECT_EQ(category_from_node_name("Chair_Cushion"), "Chair");
  EXPECT_EQ(category_from_node_name("IfcFurnishingElement_Sofa_2O2Fr$t4X7Zf8NOew3FLOH"), "Sofa");
  EXPECT_EQ(category_from_node_name("IfcFurnishingElement/Sofa"), "Sofa");
  EXPECT_EQ(category_from_node_name("IfcDoor_3cUkl32yn9qRSPvBJVyWYp"), "Door");
  EXPECT_EQ(category_from_node_name("IfcFurnishingElement_Unnamed"), "");
  // Unknown names, and the building shell, stay plain geometry.
  EXPECT_EQ(category_from_node_name("Cube.001"), "");
  EXPECT_EQ(category_from_node_name("Kitchen Chair"), "");
  EXPECT_EQ(category_from_node_name("Wall_12"), "");
  EXPECT_EQ(category_from_node_name("Floor"), "");
  EXPECT_EQ(category_from_node_name("IfcWall"), "");
  EXPECT_EQ(category_from_node_name(""), "");
  EXPECT_EQ(category_from_node_name("001"), "");
}

// An OBJ box from min to max, as object `name` (vertex numbers from `first`).
std::string obj_box(const std::string& name, Eigen::Vector3f a, Eigen::Vector3f b, int& first) {
  std::string text = "o " + name + "\n";
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3f v((k & 1) ? b.x() : a.x(), (k & 2) ? b.y() : a.y(),
                            (k & 4) ? b.z() : a.z());
    text += "v " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " +
            std::to_string(v.z()) + "\n";
  }
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    text += "f";
    for (int i : f) text += " " + std::to_string(first + i);
    text += "\n";
  }
  first += 8;
  return text;
}

TEST(SceneLoaderNodes, NamedNodesBecomeObjectsWithTheirBounds) {
  const auto dir = testing::temp_folder();
  int v = 1;
  std::string obj;
  obj += obj_box("Floor", {-1, -0.1f, -1}, {5, 0, 5}, v);
  obj += obj_box("Chair_1", {0.5f, 0, 0.5f}, {1.0f, 0.9f, 1.1f}, v);
  obj += obj_box("Chair_2", {2.0f, 0, 0.5f}, {2.5f, 0.9f, 1.0f}, v);
  obj += obj_box("Fridge.001", {3.0f, 0, 3.0f}, {3.7f, 1.8f, 3.6f}, v);
  obj +=
      obj_box("IfcFurnishingElement_Sofa_2O2FrT4X7Zf8NOew3FLOH", {0, 0, 3.5f}, {2, 0.8f, 4.4f}, v);
  obj += obj_box("Cube.003", {4, 0, 0}, {4.5f, 0.5f, 0.5f}, v);
  testing::write_file(dir / "house.obj", obj);
  SceneLoadOptions options;
  options.objects_from_nodes = true;
  auto scene = load_scene((dir / "house.obj").string(), options);
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  ASSERT_EQ(scene->objects.size(), 4u);
  struct Expected {
    const char* id;
    const char* category;
    Eigen::Vector3f min, max;
  };
  const Expected expected[] = {{"Chair_0", "Chair", {0.5f, 0, 0.5f}, {1.0f, 0.9f, 1.1f}},
                               {"Chair_1", "Chair", {2.0f, 0, 0.5f}, {2.5f, 0.9f, 1.0f}},
                               {"Fridge_0", "Fridge", {3.0f, 0, 3.0f}, {3.7f, 1.8f, 3.6f}},
                               {"Sofa_0", "Sofa", {0, 0, 3.5f}, {2, 0.8f, 4.4f}}};
  for (std::size_t i = 0; i < 4; ++i) {
    const SceneObject& o = scene->objects[i];
    EXPECT_EQ(o.id, expected[i].id);
    EXPECT_EQ(o.category, expected[i].category);
    EXPECT_TRUE(o.is_static);
    EXPECT_TRUE(o.world_bounds.min().isApprox(expected[i].min, 1e-5f))
        << o.id << " " << o.world_bounds.min().transpose();
    EXPECT_TRUE(o.world_bounds.max().isApprox(expected[i].max, 1e-5f))
        << o.id << " " << o.world_bounds.max().transpose();
  }
  // The floor and the unnamed cube stay architecture: 2 boxes, 24 triangles.
  ASSERT_EQ(scene->architecture.size(), 1u);
  const Model& shell = scene->models[scene->architecture[0].model];
  EXPECT_EQ(shell.triangle_count(), 24u);
  EXPECT_EQ(scene->triangle_count(), 6u * 12u);
  EXPECT_TRUE(scene->bounds.min().isApprox(Eigen::Vector3f(-1, -0.1f, -1), 1e-5f));
  // Without the option the whole file is architecture, as before.
  auto plain = load_scene((dir / "house.obj").string());
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  EXPECT_TRUE(plain->objects.empty());
  EXPECT_EQ(plain->triangle_count(), 6u * 12u);
}

TEST(SceneLoaderNodes, GltfNodeTransformsGiveWorldBounds) {
  // A unit cube mesh (0..1 on every axis) used by three glTF nodes: a floor
  // slab, and a "Chair.001" node moved to (2, 0, 3) whose child "Seat" (not a
  // category: it belongs to the chair above it) is moved up 0.5 and scaled.
  const auto dir = testing::temp_folder();
  std::string bin;
  auto put = [&](const void* data, std::size_t n) {
    bin.append(static_cast<const char*>(data), n);
  };
  for (int k = 0; k < 8; ++k) {
    const float v[3] = {float(k & 1), float((k >> 1) & 1), float((k >> 2) & 1)};
    put(v, sizeof v);
  }
  const std::uint16_t faces[36] = {0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
                                   2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5};
  put(faces, sizeof faces);
  testing::write_file(dir / "cube.bin", bin);
  testing::write_file(dir / "room.gltf", R"({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [
      {"name": "House", "children": [1, 2]},
      {"name": "Floor slab", "mesh": 0, "translation": [-1, -0.1, -1], "scale": [6, 0.1, 6]},
      {"name": "Chair.001", "translation": [2, 0, 3], "children": [3]},
      {"name": "Seat", "mesh": 0, "translation": [0, 0.5, 0], "scale": [0.5, 0.4, 0.5]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "buffers": [{"uri": "cube.bin", "byteLength": 168}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 96},
                    {"buffer": 0, "byteOffset": 96, "byteLength": 72}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3",
       "min": [0, 0, 0], "max": [1, 1, 1]},
      {"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"}]})");
  SceneLoadOptions options;
  options.objects_from_nodes = true;
  auto scene = load_scene((dir / "room.gltf").string(), options);
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  ASSERT_EQ(scene->objects.size(), 1u);
  const SceneObject& chair = scene->objects[0];
  EXPECT_EQ(chair.id, "Chair_0");
  EXPECT_EQ(chair.category, "Chair");
  // x 2 + [0, 0.5], y 0.5 + [0, 0.4], z 3 + [0, 0.5].
  EXPECT_TRUE(chair.world_bounds.min().isApprox(Eigen::Vector3f(2.0f, 0.5f, 3.0f), 1e-5f))
      << chair.world_bounds.min().transpose();
  EXPECT_TRUE(chair.world_bounds.max().isApprox(Eigen::Vector3f(2.5f, 0.9f, 3.5f), 1e-5f))
      << chair.world_bounds.max().transpose();
  ASSERT_EQ(scene->architecture.size(), 1u);
  const Model& slab = scene->models[scene->architecture[0].model];
  EXPECT_TRUE(slab.bounds.min().isApprox(Eigen::Vector3f(-1, -0.1f, -1), 1e-5f));
  EXPECT_TRUE(slab.bounds.max().isApprox(Eigen::Vector3f(5, 0, 5), 1e-5f));
}

TEST(SceneLoaderNodes, ObjectsFromNodesIsRefusedForSceneFolders) {
  const auto dir = testing::temp_folder();
  testing::write_cube_obj(dir);
  testing::write_file(dir / "scene.json", scene_json(""));
  SceneLoadOptions options;
  options.objects_from_nodes = true;
  auto scene = load_scene(dir.string(), options);
  ASSERT_FALSE(scene.ok());
  EXPECT_NE(scene.error().message.find("bare mesh files only"), std::string::npos)
      << scene.error().message;
  EXPECT_TRUE(load_scene(dir.string()).ok());
}

}  // namespace
}  // namespace datnav
