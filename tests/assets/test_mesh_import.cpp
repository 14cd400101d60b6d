#include "datnav/assets/mesh_import.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>

#include "test_files.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using testing::shared_asset;

TEST(MeshImport, SimpleRoomZUpComesOutYUpWithFloorAtZero) {
  ImportOptions z_up;
  z_up.up = UpAxis::Z;
  auto room = import_mesh(shared_asset("simple_room.glb"), z_up);
  ASSERT_TRUE(room.ok()) << room.error().message;
  const Eigen::Vector3f size = room->model.bounds.sizes();
  // SOURCES.md: about 10.5 x 10.8 x 2.2 m, floor near z = 0. Measured: the
  // floor slab spans z = -0.061 .. 0.145 m (make_world() puts its top at y = 0).
  EXPECT_NEAR(room->model.bounds.min().y(), -0.061f, 0.005f);
  EXPECT_NEAR(size.y(), 2.2f, 0.15f);
  EXPECT_NEAR(std::max(size.x(), size.z()), 10.8f, 0.3f);
  EXPECT_NEAR(std::min(size.x(), size.z()), 10.5f, 0.3f);
  EXPECT_EQ(room->model.triangle_count(), 84u);
  // Read as y-up the same file stands on its side: the declared axis matters.
  auto wrong = import_mesh(shared_asset("simple_room.glb"), {});
  ASSERT_TRUE(wrong.ok());
  EXPECT_GT(wrong->model.bounds.sizes().y(), 10.0f);
}

TEST(MeshImport, ChairMatchesDocumentedSizeAndKeepsEmbeddedTexture) {
  auto chair = import_mesh(shared_asset("chair.glb"), {});
  ASSERT_TRUE(chair.ok()) << chair.error().message;
  const Eigen::Vector3f size = chair->model.bounds.sizes();
  EXPECT_NEAR(size.x(), 0.52f, 0.01f);
  EXPECT_NEAR(size.y(), 0.90f, 0.01f);
  EXPECT_NEAR(size.z(), 0.43f, 0.01f);
  // The origin is not at the base (SOURCES.md): the model reaches well below y = 0.
  EXPECT_LT(chair->model.bounds.min().y(), -0.3f);
  ASSERT_FALSE(chair->textures.empty());
  EXPECT_GT(chair->textures[0].width, 0);
  EXPECT_EQ(chair->textures[0].rgba.size(),
            std::size_t(chair->textures[0].width) * chair->textures[0].height * 4);
  bool textured = false;
  for (const auto& m : chair->materials) textured |= m.texture >= 0;
  EXPECT_TRUE(textured);
  // Pivot at base: bounds sit on y = 0, centred in x and z.
  ImportOptions base;
  base.pivot_at_base = true;
  auto placed = import_mesh(shared_asset("chair.glb"), base);
  ASSERT_TRUE(placed.ok());
  EXPECT_NEAR(placed->model.bounds.min().y(), 0.0f, 1e-5f);
  EXPECT_NEAR(placed->model.bounds.center().x(), 0.0f, 1e-5f);
  EXPECT_NEAR(placed->model.bounds.center().z(), 0.0f, 1e-5f);
}

TEST(MeshImport, WithoutTextureDecodingTheGeometryIsTheSame) {
  auto with = import_mesh(shared_asset("chair.glb"), {});
  ImportOptions options;
  options.decode_textures = false;
  auto without = import_mesh(shared_asset("chair.glb"), options);
  ASSERT_TRUE(with.ok() && without.ok());
  ASSERT_FALSE(with->textures.empty());
  EXPECT_TRUE(without->textures.empty());
  ASSERT_EQ(without->materials.size(), with->materials.size());
  for (std::size_t i = 0; i < with->materials.size(); ++i) {
    EXPECT_EQ(without->materials[i].texture, -1);
    EXPECT_EQ(without->materials[i].base_color, with->materials[i].base_color);
  }
  ASSERT_EQ(without->model.parts.size(), with->model.parts.size());
  for (std::size_t p = 0; p < with->model.parts.size(); ++p) {
    EXPECT_EQ(without->model.parts[p].positions, with->model.parts[p].positions);
    EXPECT_EQ(without->model.parts[p].indices, with->model.parts[p].indices);
  }
  EXPECT_TRUE(without->model.bounds.isApprox(with->model.bounds));
}

TEST(MeshImport, KitchenCounterSize) {
  auto counter = import_mesh(shared_asset("kitchen_counter.glb"), {});
  ASSERT_TRUE(counter.ok()) << counter.error().message;
  // SOURCES.md lists 3.1 x 0.98 x 0.67 m; in the file the long side runs along z.
  const Eigen::Vector3f size = counter->model.bounds.sizes();
  EXPECT_NEAR(size.z(), 3.1f, 0.1f);
  EXPECT_NEAR(size.y(), 0.98f, 0.05f);
  EXPECT_NEAR(size.x(), 0.67f, 0.05f);
}

TEST(MeshImport, ObjWithMtlUnitScaleAndFit) {
  const auto dir = testing::temp_folder();
  testing::write_cube_obj(dir);
  ImportOptions cm;
  cm.unit_scale = 0.01f;
  auto cube = import_mesh((dir / "cube.obj").string(), cm);
  ASSERT_TRUE(cube.ok()) << cube.error().message;
  EXPECT_EQ(cube->model.triangle_count(), 12u);
  EXPECT_TRUE(cube->model.bounds.sizes().isApprox(Eigen::Vector3f(0.01f, 0.01f, 0.01f), 1e-5f));
  ASSERT_FALSE(cube->materials.empty());
  EXPECT_TRUE(cube->materials[cube->model.parts[0].material].base_color.head<3>().isApprox(
      Eigen::Vector3f(1, 0, 0)));
  ImportOptions fit;
  fit.fit_size = Eigen::Vector3f(0.27f, 0.174f, 0.155f);
  auto fitted = import_mesh((dir / "cube.obj").string(), fit);
  ASSERT_TRUE(fitted.ok());
  EXPECT_TRUE(fitted->model.bounds.sizes().isApprox(*fit.fit_size, 1e-5f));
  for (const auto& n : fitted->model.parts[0].normals) EXPECT_NEAR(n.norm(), 1.0f, 1e-5f);
}

TEST(MeshImport, ZUpIsAProperRotation) {
  const auto dir = testing::temp_folder();
  // One triangle in the z = 1 plane facing +z: after z-up import it faces +y at y = 1.
  testing::write_file(dir / "tri.obj", "v 0 0 1\nv 1 0 1\nv 0 1 1\nvn 0 0 1\nf 1//1 2//1 3//1\n");
  ImportOptions z_up;
  z_up.up = UpAxis::Z;
  auto tri = import_mesh((dir / "tri.obj").string(), z_up);
  ASSERT_TRUE(tri.ok()) << tri.error().message;
  const MeshPart& part = tri->model.parts[0];
  for (const auto& p : part.positions) EXPECT_NEAR(p.y(), 1.0f, 1e-6f);
  EXPECT_TRUE(part.normals[0].isApprox(Eigen::Vector3f(0, 1, 0), 1e-5f));
  // File (0, 1, 1) -> (0, 1, -1): +y of the file becomes -z (right-handed).
  bool found = false;
  for (const auto& p : part.positions) found |= p.isApprox(Eigen::Vector3f(0, 1, -1), 1e-6f);
  EXPECT_TRUE(found);
}

TEST(MeshImport, PlyLoads) {
  const auto dir = testing::temp_folder();
  testing::write_file(dir / "tri.ply",
                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float "
                      "y\nproperty float z\n"
                      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0 0\n2 0 0\n0 0 2\n3 0 1 2\n");
  auto tri = import_mesh((dir / "tri.ply").string(), {});
  ASSERT_TRUE(tri.ok()) << tri.error().message;
  EXPECT_EQ(tri->model.triangle_count(), 1u);
  EXPECT_NEAR(tri->model.bounds.sizes().x(), 2.0f, 1e-6f);
}

// ASCII PLY files with a 4-vertex header and the given header end and faces.
std::string ply(const std::string& end_header, const std::string& faces, int vertices = 4,
                int face_count = 1) {
  return "ply\nformat ascii 1.0\nelement vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
         std::to_string(face_count) + "\nproperty list uchar int vertex_indices\n" + end_header +
         "\n0 0 0\n1 0 0\n0 0 1\n1 0 1\n" + faces;
}

TEST(MeshImport, MalformedPlyFilesNeverHangOrKillTheProcess) {
  const auto dir = testing::temp_folder();
  struct Case {
    const char* name;
    std::string text;
    const char* expected;
  };
  const std::vector<Case> cases = {
      // Hangs assimp 5.2 (it searches for end_header forever).
      {"misspelt_end", ply("end_heade", "3 0 1 2\n"), "unknown keyword \"end_heade\""},
      {"no_end", "ply\nformat ascii 1.0\nelement vertex 3\n", "no end_header"},
      {"bad_format", "ply\nformat text 1.0\nend_header\n", "line 2"},
      {"bad_version", "ply\nformat ascii 2.0\nend_header\n", "line 2"},
      // Hung assimp 5.2.5 (found by fuzz_ply): a vertical tab after end_header.
      {"vertical_tab", ply("end_header\v", "3 0 1 2\n"), "line 9: control character 0x0B"},
      {"too_many", ply("end_header", "3 0 1 2\n", 900), "declares 900 entries"},
      // Made assimp ask for 57 GB (found by fuzz_ply): it reads a name that
      // starts with a digit as a number.
      {"digit_element_name",
       "ply\nformat ascii 1.0\nelement 22222222222222vertex 3\nproperty float x\nend_header\n0\n",
       "line 3: element name \"22222222222222vertex\" must start with a letter"},
      {"digit_property_name",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float 7\nend_header\n0 "
       "0\n",
       "line 5: property name \"7\" must start with a letter"},
      // Aborted assimp 5.2.5 in TriangulateProcess (ai_assert) when it was
      // asked to triangulate inside ReadFile; refused before post-processing now.
      {"empty_face", ply("end_header", "0\n"), "mesh '' face 0 has no vertices"},
      // Crashed assimp (segmentation fault) in its scene preprocessing; its
      // validator refuses it now.
      {"negative_index", ply("end_header", "4 0 1 2 -5\n"), "is out of range"},
      {"index_out_of_range", ply("end_header", "4 0 1 2 9\n"), "is out of range"},
  };
  // The same message with assimp in a child process (the default) and in
  // this one: none of these may reach an assimp crash any more.
  for (const bool isolate : {true, false}) {
    ImportOptions options;
    options.isolate = isolate;
    for (const auto& c : cases) {
      const std::string path =
          (dir / (std::string(c.name) + (isolate ? "_child" : "") + ".ply")).string();
      testing::write_file(path, c.text);
      auto imported = import_mesh(path, options);
      ASSERT_FALSE(imported.ok()) << c.name;
      EXPECT_EQ(imported.error().message.rfind(path + ": ", 0), 0u)
          << c.name << ": " << imported.error().message;
      EXPECT_NE(imported.error().message.find(c.expected), std::string::npos)
          << c.name << ": " << imported.error().message;
      EXPECT_EQ(imported.error().message.find('\n'), std::string::npos)
          << c.name << ": " << imported.error().message;
    }
  }
  // The checks pass good files, and a second import of a checked file is cached.
  const std::string good = (dir / "good.ply").string();
  testing::write_file(good, ply("end_header", "3 0 1 2\n"));
  EXPECT_TRUE(check_ply_header(good).ok());
  EXPECT_TRUE(import_mesh(good, {}).ok());
  EXPECT_TRUE(import_mesh(good, {}).ok());
}

// OBJ files that mix lines with faces (assimp's validator refuses them: its
// OBJ reader leaves the LINE flag out): the lines are dropped, the faces kept.
TEST(MeshImport, ObjLinesBesideFacesAreDropped) {
  const auto dir = testing::temp_folder();
  testing::write_file(dir / "mixed.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nl 1 4\n");
  auto mixed = import_mesh((dir / "mixed.obj").string(), {});
  ASSERT_TRUE(mixed.ok()) << mixed.error().message;
  EXPECT_EQ(mixed->model.triangle_count(), 1u);
  // A real one: the sh3d coffee maker has 400+ faces and line primitives.
  const std::string coffee =
      "/usr/share/sweethome3d/furniture/KatorLegaz.sh3f!/katorlegaz/coffee-maker/coffee-maker.obj";
  auto real = import_mesh(coffee, {});
  ASSERT_TRUE(real.ok()) << real.error().message;
  EXPECT_GT(real->model.triangle_count(), 400u);
}

TEST(MeshImport, AnImportPastTheTimeLimitIsStopped) {
  const auto dir = testing::temp_folder();
  testing::write_cube_obj(dir);
  ImportOptions options;
  options.time_limit_s = 1e-9;  // the child cannot finish in time
  auto slow = import_mesh((dir / "cube.obj").string(), options);
  ASSERT_FALSE(slow.ok());
  EXPECT_NE(slow.error().message.find("did not finish reading it within"), std::string::npos)
      << slow.error().message;
  options.isolate = false;
  EXPECT_TRUE(import_mesh((dir / "cube.obj").string(), options).ok());
}

// The import check runs as a program of its own (datnav-mesh-check), not as
// a fork of this process; stand-in programs named by $DATNAV_MESH_CHECK show
// what the importer makes of each way the check can end.
TEST(MeshImport, TheImportCheckIsAProgramOfItsOwn) {
  const auto dir = testing::temp_folder();
  const std::string real = std::string(DATNAV_BINARY_DIR) + "/tools/datnav-mesh-check";
  ASSERT_EQ(access(real.c_str(), X_OK), 0) << real;
  // The real program reports each file after its begin line, and exits 0.
  testing::write_cube_obj(dir);
  testing::write_file(dir / "bad.ply", "ply\nformat ascii 1.0\nelement vertex 1\nend_header\nx\n");
  const std::string report = (dir / "report.txt").string();
  EXPECT_EQ(std::system((real + " " + (dir / "cube.obj").string() + " " +
                         (dir / "bad.ply").string() + " 2>" + report)
                            .c_str()),
            0);
  const std::string lines = testing::file_text(report);
  EXPECT_EQ(
      lines.find("\036datnav:begin 0\n\036datnav:ok 0\n\036datnav:begin 1\n\036datnav:fail 1 " +
                 (dir / "bad.ply").string() + ": "),
      0u)
      << lines;
  int n = 0;
  const auto check_with = [&](const std::string& script, double limit = 60) {
    const auto program = dir / ("check" + std::to_string(n) + ".sh");
    testing::write_file(program, "#!/bin/sh\n" + script + "\n");
    fs::permissions(program, fs::perms::owner_all);
    const auto mesh =
        dir / ("mesh" + std::to_string(n++) + ".obj");  // a fresh file: no cached result
    fs::copy_file(dir / "cube.obj", mesh);
    setenv("DATNAV_MESH_CHECK", program.c_str(), 1);
    ImportOptions options;
    options.time_limit_s = limit;
    auto imported = import_mesh(mesh.string(), options);
    unsetenv("DATNAV_MESH_CHECK");
    return std::make_pair(mesh.string(), imported ? std::string() : imported.error().message);
  };
  const std::string begin = "printf '\\036datnav:begin 0\\n' >&2; ";
  // The importer really hands the file to the program, and takes its word.
  const auto seen = dir / "seen.txt";
  auto [passed, passed_error] =
      check_with("echo \"$1\" > " + seen.string() + " && exec " + real + " \"$1\"");
  EXPECT_EQ(passed_error, "");
  EXPECT_EQ(testing::file_text(seen), passed + "\n");
  auto [own, own_error] =
      check_with(begin + "printf '\\036datnav:fail 0 %s: its own words\\n' \"$1\" >&2");
  EXPECT_EQ(own_error, own + ": its own words");
  auto [crashed, crashed_error] =
      check_with(begin + "echo 'x.cpp(1): ai_assert failure' >&2; kill -SEGV $$");
  EXPECT_EQ(crashed_error, crashed +
                               ": assimp crashed reading it (Segmentation fault: x.cpp(1): "
                               "ai_assert failure): a malformed file?");
  auto [hung, hung_error] = check_with(begin + "exec sleep 30", 0.5);
  EXPECT_EQ(hung_error,
            hung + ": assimp did not finish reading it within 0.5 s (a malformed file?); stopped");
  auto [odd, odd_error] = check_with(begin + "echo 'SUMMARY: something' >&2; exit 3");
  EXPECT_EQ(odd_error, odd + ": the import check " + (dir / "check4.sh").string() +
                           " exited with status 3: SUMMARY: something");
  auto [silent, silent_error] = check_with("exit 0");  // reported nothing: not a pass
  EXPECT_NE(silent_error.find("exited with status 0 before reading it"), std::string::npos)
      << silent_error;
  setenv("DATNAV_MESH_CHECK", (dir / "no-such-program").c_str(), 1);
  fs::copy_file(dir / "cube.obj", dir / "unchecked.obj");
  auto unstarted = import_mesh((dir / "unchecked.obj").string(), {});
  unsetenv("DATNAV_MESH_CHECK");
  ASSERT_FALSE(unstarted.ok());
  EXPECT_NE(unstarted.error().message.find("cannot start the import check"), std::string::npos)
      << unstarted.error().message;
}

// precheck_meshes: one program for many files; when it dies on one, that
// file gets the crash and a new program goes on with the files after it.
TEST(MeshImport, OneCheckProgramReadsManyFilesAndACrashCostsOnlyItsFile) {
  const auto dir = testing::temp_folder();
  testing::write_cube_obj(dir);
  std::vector<std::string> files;
  for (const char* name : {"a.obj", "crash.obj", "b.obj", "c.obj"}) {
    fs::copy_file(dir / "cube.obj", dir / name);
    files.push_back((dir / name).string());
  }
  // A stand-in that counts its starts and reads every argument as the real
  // one does, except that it dies on a file named crash.obj.
  const auto starts = dir / "starts.txt";
  const auto program = dir / "check.sh";
  testing::write_file(program, "#!/bin/sh\necho start >> " + starts.string() +
                                   "\nk=0\nfor f in \"$@\"; do\n"
                                   "  printf '\\036datnav:begin %d\\n' $k >&2\n"
                                   "  case \"$f\" in *crash.obj) kill -SEGV $$;; esac\n"
                                   "  printf '\\036datnav:ok %d\\n' $k >&2\n  k=$((k+1))\ndone\n");
  fs::permissions(program, fs::perms::owner_all);
  setenv("DATNAV_MESH_CHECK", program.c_str(), 1);
  precheck_meshes(files);
  std::vector<std::string> errors;
  for (const std::string& f : files) {
    auto imported = import_mesh(f, {});  // the remembered result; no new start
    errors.push_back(imported ? "" : imported.error().message);
  }
  unsetenv("DATNAV_MESH_CHECK");
  EXPECT_EQ(testing::file_text(starts), "start\nstart\n");  // once, and once after the crash
  EXPECT_EQ(errors[0], "");
  EXPECT_EQ(errors[1],
            files[1] + ": assimp crashed reading it (Segmentation fault): a malformed file?");
  EXPECT_EQ(errors[2], "");
  EXPECT_EQ(errors[3], "");
}

TEST(MeshImport, BadFilesGiveMessagesNamingTheFile) {
  const auto dir = testing::temp_folder();
  auto missing = import_mesh((dir / "nope.glb").string(), {});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("nope.glb"), std::string::npos);
  EXPECT_NE(missing.error().message.find("not found"), std::string::npos);

  testing::write_file(dir / "garbage.glb", "this is not a mesh");
  auto garbage = import_mesh((dir / "garbage.glb").string(), {});
  ASSERT_FALSE(garbage.ok());
  EXPECT_NE(garbage.error().message.find("garbage.glb"), std::string::npos);

  // Points and a line but no face: nothing to collide with or render.
  testing::write_file(dir / "lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\n");
  auto lines = import_mesh((dir / "lines.obj").string(), {});
  ASSERT_FALSE(lines.ok());
  EXPECT_NE(lines.error().message.find("lines.obj"), std::string::npos);

  // Binary PLY with a NaN coordinate (bit-exact, no text parsing involved).
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float vertices[9] = {0, 0, 0, 1, 0, 0, 0, nan, 1};
  ply.append(reinterpret_cast<const char*>(vertices), sizeof vertices);
  const unsigned char count = 3;
  const int indices[3] = {0, 1, 2};
  ply.append(reinterpret_cast<const char*>(&count), 1);
  ply.append(reinterpret_cast<const char*>(indices), sizeof indices);
  testing::write_file(dir / "nan.ply", ply);
  auto bad = import_mesh((dir / "nan.ply").string(), {});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("nan.ply"), std::string::npos);
  EXPECT_NE(bad.error().message.find("not finite"), std::string::npos) << bad.error().message;
}

TEST(MeshImport, SplitArchivePath) {
  std::string archive, inner;
  EXPECT_TRUE(split_archive_path("/x/Scopia.sh3f!/scopia/toaster/toaster.obj", archive, inner));
  EXPECT_EQ(archive, "/x/Scopia.sh3f");
  EXPECT_EQ(inner, "scopia/toaster/toaster.obj");
  EXPECT_FALSE(split_archive_path("/x/room.glb", archive, inner));
}

TEST(MeshImport, NodeNamesAndTheNodeOfEveryPart) {
  const auto dir = testing::temp_folder();
  // Two OBJ objects, each a triangle: assimp makes a child node per "o".
  testing::write_file(dir / "named.obj",
                      "o Chair_1\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
                      "o Fridge.001\nv 2 0 0\nv 3 0 0\nv 2 1 0\nf 4 5 6\n");
  auto imported = import_mesh((dir / "named.obj").string(), ImportOptions{});
  ASSERT_TRUE(imported.ok()) << imported.error().message;
  ASSERT_EQ(imported->part_nodes.size(), imported->model.parts.size());
  ASSERT_EQ(imported->model.parts.size(), 2u);
  ASSERT_FALSE(imported->nodes.empty());
  EXPECT_EQ(imported->nodes[0].parent, -1);
  std::vector<std::string> names;
  for (std::size_t p = 0; p < imported->model.parts.size(); ++p) {
    const int node = imported->part_nodes[p];
    ASSERT_GE(node, 0);
    ASSERT_LT(node, static_cast<int>(imported->nodes.size()));
    EXPECT_GE(imported->nodes[node].parent, 0);
    names.push_back(imported->nodes[node].name);
    // Each part is the triangle of its own object.
    const float x0 = imported->model.parts[p].positions[0].x();
    EXPECT_NEAR(x0, names.back() == "Chair_1" ? 0.0f : 2.0f, 1e-6f) << names.back();
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"Chair_1", "Fridge.001"}));
}

}  // namespace
}  // namespace datnav
