#include "datnav/scenes/sh3d_catalog.h"

#include <minizip/unzip.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

namespace datnav::scenes {
namespace {

namespace fs = std::filesystem;

void append_utf8(std::string& out, unsigned code) {
  if (code < 0x80) {
    out += static_cast<char>(code);
  } else if (code < 0x800) {
    out += static_cast<char>(0xC0 | (code >> 6));
    out += static_cast<char>(0x80 | (code & 0x3F));
  } else {
    out += static_cast<char>(0xE0 | (code >> 12));
    out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (code & 0x3F));
  }
}

// Java properties files are ISO 8859-1 with \uXXXX escapes.
std::string unescape(const std::string& raw) {
  std::string out;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(raw[i]);
    if (c == '\\' && i + 1 < raw.size()) {
      const char e = raw[++i];
      if (e == 'u' && i + 4 < raw.size() + 0) {
        unsigned code = 0;
        if (std::sscanf(raw.substr(i + 1, 4).c_str(), "%4x", &code) == 1) append_utf8(out, code);
        i += 4;
      } else if (e == 'n') {
        out += '\n';
      } else if (e == 't') {
        out += '\t';
      } else {
        out += e;
      }
    } else if (c >= 0x80) {
      append_utf8(out, c);
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\f");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\f");
  return s.substr(b, e - b + 1);
}

bool read_entry(const std::string& archive, const std::string& name, std::string& out) {
  unzFile zip = unzOpen64(archive.c_str());
  if (!zip) return false;
  bool ok = false;
  if (unzLocateFile(zip, name.c_str(), 1) == UNZ_OK && unzOpenCurrentFile(zip) == UNZ_OK) {
    char buffer[1 << 15];
    int n;
    while ((n = unzReadCurrentFile(zip, buffer, sizeof buffer)) > 0) out.append(buffer, n);
    ok = n == 0;
    unzCloseCurrentFile(zip);
  }
  unzClose(zip);
  return ok;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> parse_properties(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream in(text);
  std::string line, logical;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = logical.empty()
                              ? trim(line)
                              : line.substr(std::min(line.find_first_not_of(" \t"), line.size()));
    if (logical.empty() && (t.empty() || t[0] == '#' || t[0] == '!')) continue;
    // An odd number of trailing backslashes continues the line.
    std::size_t slashes = 0;
    while (slashes < t.size() && t[t.size() - 1 - slashes] == '\\') ++slashes;
    if (slashes % 2 == 1) {
      logical += t.substr(0, t.size() - 1);
      continue;
    }
    logical += t;
    std::size_t split = std::string::npos;
    for (std::size_t i = 0; i < logical.size(); ++i) {
      if (logical[i] == '\\') {
        ++i;
      } else if (logical[i] == '=' || logical[i] == ':') {
        split = i;
        break;
      }
    }
    if (split != std::string::npos) {
      out.emplace_back(unescape(trim(logical.substr(0, split))),
                       unescape(trim(logical.substr(split + 1))));
    }
    logical.clear();
  }
  return out;
}

std::string CatalogEntry::mesh_path() const { return archive + "!/" + model; }

ImportOptions CatalogEntry::import_options() const {
  ImportOptions options;
  options.model_rotation = model_rotation;
  options.fit_size = size_m();
  options.pivot_at_base = true;
  return options;
}

Expected<std::vector<CatalogEntry>> read_sh3d_catalog(const std::string& archive) {
  if (!fs::is_regular_file(archive)) return make_error(archive, "catalogue archive not found");
  std::string text;
  if (!read_entry(archive, "PluginFurnitureCatalog.properties", text)) {
    return make_error(archive, "not a zip archive with a PluginFurnitureCatalog.properties");
  }
  std::map<int, std::map<std::string, std::string>> fields;
  std::string license;
  for (const auto& [key, value] : parse_properties(text)) {
    const auto hash = key.find('#');
    if (hash == std::string::npos) {
      if (key == "license") license = value;
      continue;
    }
    int number = 0;
    if (std::sscanf(key.c_str() + hash + 1, "%d", &number) == 1)
      fields[number][key.substr(0, hash)] = value;
  }
  std::vector<CatalogEntry> entries;
  for (auto& [number, f] : fields) {
    CatalogEntry e;
    e.archive = archive;
    e.number = number;
    e.id = f["id"];
    e.name = f["name"];
    e.category = f["category"];
    e.model = f["model"];
    while (!e.model.empty() && e.model.front() == '/') e.model.erase(0, 1);
    e.creator = f["creator"];
    e.license = license;
    const std::string where = "entry #" + std::to_string(number) + " (" + e.name + ")";
    if (e.model.empty()) return make_error(archive, where + " has no model");
    if (std::sscanf(f["width"].c_str(), "%f", &e.width_cm) != 1 ||
        std::sscanf(f["depth"].c_str(), "%f", &e.depth_cm) != 1 ||
        std::sscanf(f["height"].c_str(), "%f", &e.height_cm) != 1 || !(e.width_cm > 0) ||
        !(e.depth_cm > 0) || !(e.height_cm > 0)) {
      return make_error(archive, where + " lacks a positive width, depth and height");
    }
    if (f.count("modelRotation")) {
      float m[9];
      if (std::sscanf(f["modelRotation"].c_str(), "%f %f %f %f %f %f %f %f %f", &m[0], &m[1], &m[2],
                      &m[3], &m[4], &m[5], &m[6], &m[7], &m[8]) != 9) {
        return make_error(archive, where + " has a malformed modelRotation");
      }
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) e.model_rotation(r, c) = m[3 * r + c];
      }
    }
    entries.push_back(std::move(e));
  }
  return entries;
}

std::vector<std::string> sh3d_archives(const std::string& folder) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.path().extension() == ".sh3f") out.push_back(entry.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace datnav::scenes
