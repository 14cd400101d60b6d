#include "datnav/assets/mesh_import.h"

#include <assimp/DefaultIOSystem.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <assimp/Importer.hpp>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <vector>

#include "datnav/base/helper_files.h"
#include "datnav/base/image_codec.h"
#include "mesh_read.h"
#include "zip_io.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

Eigen::Matrix4f to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4f out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return out;
}

struct ImportContext {
  const aiScene* ai = nullptr;
  std::string path;       // as given, for messages
  std::string directory;  // for resolving texture paths (inside the archive or on disk)
  detail::ZipIOSystem* zip = nullptr;
  std::map<std::string, int> texture_index;  // resolved path -> texture
  std::optional<Error> codec_missing;        // a texture needed the codec module, which is missing
  bool decode_textures = true;               // ImportOptions::decode_textures
  ImportedModel out;
};

// Decodes an image file's bytes to RGBA (through the codec module,
// image_codec.h); false when OpenCV cannot read them or the module is missing
// (remembered for import_mesh).
bool decode_texture(ImportContext& ctx, const void* data, std::size_t size, Texture& out) {
  RgbaImage image;
  auto decoded = decode_image_rgba(data, size, image);
  if (!decoded) {
    if (!ctx.codec_missing) ctx.codec_missing = decoded.error();
    return false;
  }
  if (!*decoded) return false;
  out.width = image.width;
  out.height = image.height;
  out.rgba = std::move(image.rgba);
  return true;
}

int load_texture(ImportContext& ctx, const std::string& reference) {
  if (reference.empty()) return -1;
  if (const auto it = ctx.texture_index.find(reference); it != ctx.texture_index.end()) {
    return it->second;
  }
  Texture texture;
  bool ok = false;
  if (const aiTexture* embedded = ctx.ai->GetEmbeddedTexture(reference.c_str())) {
    texture.source = "<embedded " + reference + "> in " + ctx.path;
    if (embedded->mHeight == 0) {
      ok = decode_texture(ctx, embedded->pcData, embedded->mWidth, texture);
    } else {
      texture.width = static_cast<int>(embedded->mWidth);
      texture.height = static_cast<int>(embedded->mHeight);
      texture.rgba.reserve(std::size_t(texture.width) * texture.height * 4);
      for (unsigned i = 0; i < embedded->mWidth * embedded->mHeight; ++i) {
        const aiTexel& t = embedded->pcData[i];
        texture.rgba.insert(texture.rgba.end(), {t.r, t.g, t.b, t.a});
      }
      ok = true;
    }
  } else {
    std::string file = reference;
    std::replace(file.begin(), file.end(), '\\', '/');
    std::vector<char> bytes;
    if (ctx.zip) {
      const std::string inner = detail::normalise_zip_path(ctx.directory + "/" + file);
      ok = ctx.zip->read(inner, bytes);
      texture.source = ctx.path.substr(0, ctx.path.find('!')) + "!/" + inner;
    } else {
      const fs::path resolved =
          fs::path(file).is_absolute() ? fs::path(file) : fs::path(ctx.directory) / file;
      texture.source = resolved.string();
      std::FILE* f = std::fopen(texture.source.c_str(), "rb");
      if (f) {
        char buffer[1 << 16];
        std::size_t n;
        while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0)
          bytes.insert(bytes.end(), buffer, buffer + n);
        std::fclose(f);
        ok = true;
      }
    }
    ok = ok && decode_texture(ctx, bytes.data(), bytes.size(), texture);
  }
  // A missing or unreadable texture is not fatal: the material keeps its base
  // colour (real model packs often reference textures they do not ship). A
  // missing codec module is (import_mesh).
  const int index = ok ? static_cast<int>(ctx.out.textures.size()) : -1;
  if (ok) ctx.out.textures.push_back(std::move(texture));
  ctx.texture_index[reference] = index;
  return index;
}

Material convert_material(ImportContext& ctx, const aiMaterial& m) {
  Material material;
  aiString name;
  if (m.Get(AI_MATKEY_NAME, name) == AI_SUCCESS) material.name = name.C_Str();
  aiColor4D colour;
  if (m.Get(AI_MATKEY_BASE_COLOR, colour) == AI_SUCCESS ||
      m.Get(AI_MATKEY_COLOR_DIFFUSE, colour) == AI_SUCCESS) {
    material.base_color = {colour.r, colour.g, colour.b, colour.a};
  }
  float opacity = 1;
  if (m.Get(AI_MATKEY_OPACITY, opacity) == AI_SUCCESS && opacity < material.base_color[3]) {
    material.base_color[3] = opacity;
  }
  aiString texture;
  if (m.GetTexture(aiTextureType_BASE_COLOR, 0, &texture) == AI_SUCCESS ||
      m.GetTexture(aiTextureType_DIFFUSE, 0, &texture) == AI_SUCCESS) {
    if (ctx.decode_textures) material.texture = load_texture(ctx, texture.C_Str());
  }
  return material;
}

// Appends the meshes of `node` and its children, transformed to the model frame.
Error* walk(ImportContext& ctx, const aiNode& node, const Eigen::Matrix4f& parent,
            const Eigen::Matrix4f& axis_and_scale, Error& error, int parent_node = -1) {
  const int node_index = static_cast<int>(ctx.out.nodes.size());
  ctx.out.nodes.push_back({node.mName.C_Str(), parent_node});
  const Eigen::Matrix4f local = parent * to_eigen(node.mTransformation);
  const Eigen::Matrix4f full = axis_and_scale * local;
  const Eigen::Matrix3f linear = full.topLeftCorner<3, 3>();
  const Eigen::Matrix3f normal_matrix = linear.inverse().transpose();
  for (unsigned k = 0; k < node.mNumMeshes; ++k) {
    const aiMesh& mesh = *ctx.ai->mMeshes[node.mMeshes[k]];
    if (!(mesh.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    MeshPart part;
    part.material = static_cast<int>(mesh.mMaterialIndex);
    part.positions.reserve(mesh.mNumVertices);
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      const Eigen::Vector4f q = full * Eigen::Vector4f(p.x, p.y, p.z, 1);
      part.positions.push_back(q.head<3>());
      Eigen::Vector3f n(0, 1, 0);
      if (mesh.mNormals) {
        const aiVector3D& a = mesh.mNormals[v];
        n = normal_matrix * Eigen::Vector3f(a.x, a.y, a.z);
        if (!n.allFinite() || n.norm() < 1e-12f) n = Eigen::Vector3f(0, 1, 0);
        n.normalize();
      }
      part.normals.push_back(n);
      if (mesh.mTextureCoords[0]) {
        const aiVector3D& t = mesh.mTextureCoords[0][v];
        part.uvs.emplace_back(t.x, t.y);
      }
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;
      part.indices.insert(part.indices.end(),
                          {face.mIndices[0], face.mIndices[1], face.mIndices[2]});
    }
    // A mirroring node transform (negative determinant) flips the winding.
    if (linear.determinant() < 0) {
      for (std::size_t i = 0; i + 2 < part.indices.size(); i += 3)
        std::swap(part.indices[i + 1], part.indices[i + 2]);
    }
    if (!part.indices.empty()) {
      ctx.out.model.parts.push_back(std::move(part));
      ctx.out.part_nodes.push_back(node_index);
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    if (Error* e = walk(ctx, *node.mChildren[c], local, axis_and_scale, error, node_index))
      return e;
  }
  return nullptr;
}

// The import check program (datnav-mesh-check): $DATNAV_MESH_CHECK if set,
// else the one beside the executable or shared object this code is linked
// into (the datnav CLI, a test, the Python module), else the build tree's,
// else the installed one. Empty when none exists.
std::string mesh_check_program() {
  return detail::find_helper_file({"datnav-mesh-check", "DATNAV_MESH_CHECK",
                                   DATNAV_MESH_CHECK_BUILD_PATH, DATNAV_MESH_CHECK_INSTALL_PATH,
                                   X_OK});
}

// The key of a file's check result: its path, size and modification time.
std::string check_key(const std::string& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  const auto mtime = fs::last_write_time(path, ec).time_since_epoch().count();
  return path + "\n" + std::to_string(size) + "\n" + std::to_string(mtime);
}

// Check results for the life of the process.
std::mutex g_checked_mutex;
std::map<std::string, std::optional<Error>> g_checked;

// Runs the check program once over `paths` (from the first) and records each
// result it reports in `results`. Returns the index of the file it was reading
// when it crashed or overran the time limit (that file's result is recorded
// too), or paths.size() when it got through them all.
std::size_t run_check_program(const std::string& program, const std::vector<std::string>& paths,
                              std::size_t first, double time_limit_s,
                              std::vector<std::optional<Error>>& results) {
  const auto fail_from = [&](std::size_t from, const Error& error) {
    for (std::size_t k = from; k < paths.size(); ++k)
      results[k] = make_error(paths[k], error.message);
    return paths.size();
  };
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0)
    return fail_from(first,
                     Error{"cannot start the import check: " + std::string(std::strerror(errno))});
  // What assimp prints on its way down (an ai_assert's text) comes back
  // through the pipe into the one message of the file it was reading, not onto
  // the user's terminal. The pipe's ends are close-on-exec; dup2 clears that.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
  std::vector<char*> argv = {const_cast<char*>(program.c_str())};
  for (std::size_t k = first; k < paths.size(); ++k)
    argv.push_back(const_cast<char*>(paths[k].c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (spawned != 0) {
    close(fds[0]);
    return fail_from(
        first, Error{"cannot start the import check " + program + ": " + std::strerror(spawned)});
  }
  const std::string mark = detail::kCheckMessageMark;
  std::size_t current = first;  // the file being read (its "begin" seen, no result yet)
  bool reading = false;
  std::string said;     // what the program printed since the current file began
  std::string pending;  // an unfinished line
  bool timed_out = false;
  auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(time_limit_s);
  const auto take_line = [&](const std::string& line) {
    if (line.rfind(mark, 0) != 0) {
      said += line + "\n";
      if (said.size() > (1u << 16)) said.erase(0, said.size() - (1u << 12));
      return;
    }
    std::istringstream words(line.substr(mark.size()));
    std::string what;
    std::size_t k = 0;
    words >> what >> k;
    k += first;
    if (k >= paths.size()) return;
    deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(time_limit_s);
    if (what == "begin") {
      current = k;
      reading = true;
      said.clear();
    } else if (what == "ok" || what == "fail") {
      std::string message;
      std::getline(words, message);
      if (!message.empty() && message.front() == ' ') message.erase(0, 1);
      results[k] = what == "ok" ? std::nullopt : std::optional<Error>(Error{message});
      current = k + 1;
      reading = false;
    }
  };
  while (true) {
    const double left =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int ready = poll(&p, 1, static_cast<int>(std::min(left * 1000.0 + 1, 1e9)));
    if (ready <= 0) continue;  // EINTR or the time is up (checked above)
    char buffer[4096];
    const ssize_t n = read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the program is gone
    pending.append(buffer, static_cast<std::size_t>(n));
    for (std::size_t end; (end = pending.find('\n')) != std::string::npos;) {
      take_line(pending.substr(0, end));
      pending.erase(0, end + 1);
    }
  }
  if (!pending.empty()) take_line(pending);
  close(fds[0]);
  if (timed_out) kill(pid, SIGKILL);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (current >= paths.size()) return paths.size();  // every file has its result
  // The last line the program printed while reading the current file (an
  // ai_assert's file, line and test, or a sanitizer's summary), if any.
  while (!said.empty() && std::isspace(static_cast<unsigned char>(said.back()))) said.pop_back();
  said = said.substr(said.find_last_of('\n') + 1);
  if (said.size() > 200) said.resize(200);
  const std::string& path = paths[current];
  if (timed_out) {
    char limit[32];
    std::snprintf(limit, sizeof limit, "%g", time_limit_s);
    results[current] = make_error(path, std::string("assimp did not finish reading it within ") +
                                            limit + " s (a malformed file?); stopped");
  } else if (WIFSIGNALED(status)) {
    results[current] =
        make_error(path, std::string("assimp crashed reading it (") + strsignal(WTERMSIG(status)) +
                             (said.empty() ? "" : ": ") + said + "): a malformed file?");
  } else {
    results[current] = make_error(
        path, "the import check " + program + " exited with status " +
                  std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                  (reading ? "" : " before reading it") + (said.empty() ? "" : ": " + said));
  }
  return current;
}

}  // namespace

// Reads files with assimp in a process of its own, as import_mesh() will: an
// assimp hang or crash on a malformed file ends that process, not this one.
// The check is a fresh program (datnav-mesh-check), not a fork of this
// process: a fork of a multithreaded process may inherit a lock another
// thread held (seen as a hang of the check under AddressSanitizer while
// several workers built caches). One program reads every file given; when it
// crashes or hangs on one, that file gets the error and a new one goes on
// with the rest.
void precheck_meshes(const std::vector<std::string>& paths, double time_limit_s) {
  std::vector<std::string> todo;
  std::vector<std::string> keys;
  {
    std::lock_guard<std::mutex> lock(g_checked_mutex);
    std::set<std::string> seen;
    for (const std::string& path : paths) {
      // What import_mesh refuses before its check is left to import_mesh (a
      // malformed PLY header would hang the check program).
      std::error_code ec;
      if (!fs::is_regular_file(path, ec) || !check_ply_header(path)) continue;
      std::string key = check_key(path);
      if (g_checked.count(key) || !seen.insert(key).second) continue;
      todo.push_back(path);
      keys.push_back(std::move(key));
    }
  }
  if (todo.empty()) return;
  const std::string program = mesh_check_program();
  if (program.empty()) return;  // import_mesh says so, file by file (nothing is recorded)
  std::vector<std::optional<Error>> results(todo.size());
  for (std::size_t next = 0; next < todo.size();) {
    const std::size_t stopped = run_check_program(program, todo, next, time_limit_s, results);
    next = stopped + 1;
  }
  std::lock_guard<std::mutex> lock(g_checked_mutex);
  for (std::size_t k = 0; k < todo.size(); ++k) g_checked[keys[k]] = results[k];
}

namespace {

std::optional<Error> probe_in_child(const std::string& path, double time_limit_s) {
  const std::string key = check_key(path);
  {
    std::lock_guard<std::mutex> lock(g_checked_mutex);
    if (const auto it = g_checked.find(key); it != g_checked.end()) return it->second;
  }
  if (mesh_check_program().empty()) {
    // Not recorded: the program may be built or pointed to later.
    return make_error(path,
                      "cannot check it: the import check program datnav-mesh-check was not found "
                      "(build it, or set DATNAV_MESH_CHECK to its path)");
  }
  precheck_meshes({path}, time_limit_s);
  std::lock_guard<std::mutex> lock(g_checked_mutex);
  return g_checked[key];
}

}  // namespace

Expected<bool> check_ply_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(path, std::string("cannot be read: ") + std::strerror(errno));
  std::string head(1 << 16, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  std::string extension = fs::path(path).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const bool magic =
      head.rfind("ply", 0) == 0 && head.size() > 3 && (head[3] == '\n' || head[3] == '\r');
  if (!magic) {
    if (extension == ".ply") return make_error(path, "not a PLY file (no \"ply\" first line)");
    return true;
  }
  static const std::map<std::string, int> kTypes = {
      {"char", 1},  {"uchar", 1},   {"int8", 1},   {"uint8", 1},  {"short", 2}, {"ushort", 2},
      {"int16", 2}, {"uint16", 2},  {"int", 4},    {"uint", 4},   {"int32", 4}, {"uint32", 4},
      {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  struct Element {
    std::string name;
    unsigned long long count = 0;
    int min_bytes = 0;  // per entry: binary sizes, or 2 characters a value in ASCII
  };
  std::vector<Element> elements;
  std::string format;
  std::size_t pos = head.find('\n') + 1, header_end = 0;
  int number = 1;
  auto bad = [&](const std::string& what) {
    return make_error(path, "PLY header line " + std::to_string(number) + ": " + what);
  };
  while (header_end == 0) {
    const std::size_t newline = head.find('\n', pos);
    ++number;
    if (newline == std::string::npos)
      return make_error(path, "PLY header has no end_header line (misspelt or missing?)");
    std::string line = head.substr(pos, newline - pos);
    pos = newline + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // assimp separates header words by spaces and tabs only: a vertical tab
    // after end_header (tests/fuzz/crashes/ply/timeout-4aa02c49...) made it
    // search for the end of the header for ever.
    for (const char ch : line) {
      const auto u = static_cast<unsigned char>(ch);
      if ((u < 0x20 && ch != '\t') || u == 0x7f) {
        char code[8];
        std::snprintf(code, sizeof code, "0x%02X", u);
        return bad(std::string("control character ") + code +
                   " (only spaces and tabs separate words)");
      }
    }
    std::istringstream tokens(line);
    std::vector<std::string> t;
    for (std::string word; tokens >> word;) t.push_back(word);
    if (t.empty()) return bad("empty line");
    const bool ascii = format == "ascii";
    if (t[0] == "format") {
      if (t.size() != 3 || t[2] != "1.0" ||
          (t[1] != "ascii" && t[1] != "binary_little_endian" && t[1] != "binary_big_endian"))
        return bad("expected \"format ascii|binary_little_endian|binary_big_endian 1.0\"");
      format = t[1];
    } else if (t[0] == "comment" || t[0] == "obj_info") {
      continue;
    } else if (t[0] == "element") {
      if (t.size() != 3 || t[2].find_first_not_of("0123456789") != std::string::npos ||
          t[2].size() > 15)
        return bad("expected \"element NAME COUNT\"");
      // assimp reads a name that starts with a digit as the start of a number
      // (tests/fuzz/crashes/ply/crash-3eccd2a7..., crash-d5089182...: it then
      // asked for 57 GB for a list), so names must start like a word.
      if (!std::isalpha(static_cast<unsigned char>(t[1][0])) && t[1][0] != '_')
        return bad("element name \"" + t[1] + "\" must start with a letter or '_'");
      elements.push_back({t[1], std::stoull(t[2]), 0});
    } else if (t[0] == "property") {
      if (elements.empty()) return bad("property before any element");
      const std::string& name = t.back();
      if (!std::isalpha(static_cast<unsigned char>(name[0])) && name[0] != '_')
        return bad("property name \"" + name + "\" must start with a letter or '_'");
      if (t.size() == 5 && t[1] == "list") {
        if (!kTypes.count(t[2]) || !kTypes.count(t[3])) return bad("unknown property type");
        elements.back().min_bytes += ascii ? 2 : kTypes.at(t[2]);
      } else if (t.size() == 3 && kTypes.count(t[1])) {
        elements.back().min_bytes += ascii ? 2 : kTypes.at(t[1]);
      } else {
        return bad("expected \"property TYPE NAME\" or \"property list TYPE TYPE NAME\"");
      }
    } else if (t[0] == "end_header") {
      header_end = pos;
    } else {
      return bad("unknown keyword \"" + t[0] +
                 "\" (expected format, element, property, comment or end_header)");
    }
  }
  if (format.empty()) return make_error(path, "PLY header has no format line");
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  const unsigned long long body = size > header_end ? size - header_end : 0;
  unsigned long long needed = 0;
  for (const Element& e : elements) {
    const unsigned long long min = static_cast<unsigned long long>(std::max(e.min_bytes, 1));
    if (e.count > body / min || needed + e.count * min > body)
      return make_error(path, "PLY element \"" + e.name + "\" declares " + std::to_string(e.count) +
                                  " entries, more than the " + std::to_string(body) +
                                  " bytes after the header can hold");
    needed += e.count * min;
  }
  return true;
}

bool split_archive_path(const std::string& path, std::string& archive, std::string& inner) {
  const auto bang = path.find('!');
  if (bang == std::string::npos) return false;
  archive = path.substr(0, bang);
  inner = detail::normalise_zip_path(path.substr(bang + 1));
  return true;
}

Expected<ImportedModel> import_mesh(const std::string& path, const ImportOptions& options) {
  if (!(options.unit_scale > 0) || !std::isfinite(options.unit_scale)) {
    return make_error(path, "unit_scale must be a positive number");
  }
  Assimp::Importer importer;
  ImportContext ctx;
  ctx.path = path;
  ctx.decode_textures = options.decode_textures;
  std::string archive, inner;
  std::string file_to_read = path;
  if (split_archive_path(path, archive, inner)) {
    if (!fs::is_regular_file(archive)) return make_error(archive, "archive not found");
    auto zip = std::make_unique<detail::ZipIOSystem>(archive);
    if (!zip->is_open()) return make_error(archive, "not a readable zip archive");
    if (!zip->Exists(inner.c_str())) return make_error(path, "no such file inside the archive");
    ctx.zip = zip.get();
    ctx.directory = fs::path(inner).parent_path().string();
    file_to_read = inner;
    importer.SetIOHandler(zip.release());  // the importer owns it from here
  } else {
    if (!fs::exists(path)) return make_error(path, "mesh file not found");
    if (!fs::is_regular_file(path)) return make_error(path, "not a regular file");
    ctx.directory = fs::path(path).parent_path().string();
    auto header = check_ply_header(path);
    if (!header) return header.error();
    if (options.isolate) {
      if (auto failed = probe_in_child(path, options.time_limit_s)) return *failed;
    }
  }
  detail::configure(importer);
  if (auto failed = detail::read_checked(importer, file_to_read, path)) return *failed;
  ctx.ai = importer.GetScene();
  for (unsigned i = 0; i < ctx.ai->mNumMaterials; ++i) {
    ctx.out.materials.push_back(convert_material(ctx, *ctx.ai->mMaterials[i]));
  }
  if (ctx.codec_missing) {
    return make_error(path, "its textures cannot be decoded: " + ctx.codec_missing->message);
  }
  Eigen::Matrix4f axis_and_scale = Eigen::Matrix4f::Identity();
  if (options.up == UpAxis::Z) {
    // (x, y, z) -> (x, z, -y): the file's +z becomes +y, a proper rotation.
    axis_and_scale << 1, 0, 0, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1;
  }
  axis_and_scale.topLeftCorner<3, 3>() =
      options.model_rotation * axis_and_scale.topLeftCorner<3, 3>() * options.unit_scale;
  Error error;
  if (walk(ctx, *ctx.ai->mRootNode, Eigen::Matrix4f::Identity(), axis_and_scale, error)) {
    return error;
  }
  Model& model = ctx.out.model;
  model.source = path;
  if (model.triangle_count() == 0) return make_error(path, "the mesh has no triangles");
  for (const auto& part : model.parts) {
    for (const auto& p : part.positions) model.bounds.extend(p);
  }
  if (options.fit_size) {
    const Eigen::Vector3f size = model.bounds.sizes();
    if (!(options.fit_size->minCoeff() > 0) || !(size.minCoeff() > 1e-9f)) {
      return make_error(path, "cannot fit a flat or empty model to a size");
    }
    const Eigen::Vector3f factor = options.fit_size->cwiseQuotient(size);
    for (auto& part : model.parts) {
      for (auto& p : part.positions) p = p.cwiseProduct(factor);
      // Normals transform with the inverse scale.
      for (auto& n : part.normals) n = n.cwiseQuotient(factor).normalized();
    }
    model.bounds = Eigen::AlignedBox3f(model.bounds.min().cwiseProduct(factor),
                                       model.bounds.max().cwiseProduct(factor));
  }
  if (options.pivot_at_base) {
    const Eigen::Vector3f centre = model.bounds.center();
    const Eigen::Vector3f shift(-centre.x(), -model.bounds.min().y(), -centre.z());
    for (auto& part : model.parts) {
      for (auto& p : part.positions) p += shift;
    }
    model.bounds.translate(shift);
  }
  for (const auto& part : model.parts) {
    if (part.material < 0 || part.material >= static_cast<int>(ctx.out.materials.size())) {
      return make_error(path, "a mesh refers to a material that does not exist");
    }
  }
  return std::move(ctx.out);
}

}  // namespace datnav
