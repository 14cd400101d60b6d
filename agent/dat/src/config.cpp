#include "datnav/dat/config.h"

#include "datnav/base/categories.h"
#include "datnav/render/detector.h"

#include <charconv>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "datnav/dat/image_encoder.h"

namespace datnav::dat {

// Declared in image_encoder.h; defined here so that datnav_dat_config (no
// LibTorch) holds everything a checkpoint header is checked with.
bool is_image_encoder_spec(const std::string& spec) {
  if (spec == "cell-colour") return true;
  for (const char* prefix : {"cnn:", "builtin:", "torchscript:"}) {
    const std::string p = prefix;
    if (spec.size() > p.size() && spec.compare(0, p.size(), p) == 0) return true;
  }
  return false;
}

namespace {

// One entry per serialised field: how to print it and how to parse it.
struct Field {
  std::function<std::string(const DatConfig&)> print;
  std::function<bool(DatConfig&, const std::string&)> parse;
};

bool parse_int(const std::string& text, int& out) {
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end;
}

bool parse_float(const std::string& text, float& out) {
  try {
    std::size_t used = 0;
    out = std::stof(text, &used);
    return used == text.size();
  } catch (...) {
    return false;
  }
}

std::string print_float(float value) {
  std::ostringstream out;
  out.precision(9);
  out << value;
  return out.str();
}

bool parse_bool(const std::string& text, bool& out) {
  if (text != "true" && text != "false") return false;
  out = text == "true";
  return true;
}

template <class E>
struct EnumNames {
  std::vector<std::pair<E, std::string>> names;
  std::string print(E value) const {
    for (const auto& [e, name] : names) {
      if (e == value) return name;
    }
    return "?";
  }
  bool parse(const std::string& text, E& out) const {
    for (const auto& [e, name] : names) {
      if (name == text) {
        out = e;
        return true;
      }
    }
    return false;
  }
};

const EnumNames<Aggregator> kAggregatorNames{{{Aggregator::AveragePool, "avgpool"},
                                              {Aggregator::Transformer, "transformer"},
                                              {Aggregator::Tcn, "tcn"},
                                              {Aggregator::Dynamic, "dynamic"}}};
const EnumNames<TomgKeep> kKeepNames{
    {{TomgKeep::LatestInPath, "latest-in-path"}, {TomgKeep::NearestInSpace, "nearest-in-space"}}};
const EnumNames<ImageBranch> kImageBranchNames{
    {{ImageBranch::Attention, "attention"}, {ImageBranch::Spatial, "spatial"}}};
const EnumNames<MemoryFeature> kMemoryNames{{{MemoryFeature::Tomg, "tomg"},
                                             {MemoryFeature::Object, "object"},
                                             {MemoryFeature::Image, "image"}}};
const EnumNames<Structure> kStructureNames{
    {{Structure::Dual, "dual"},
     {Structure::PartiallySeparated, "partially-separated"},
     {Structure::CompletelySeparated, "completely-separated"}}};

// clang-format off
#define DATNAV_INT(name) \
  {#name, Field{[](const DatConfig& c) { return std::to_string(c.name); }, \
                [](DatConfig& c, const std::string& t) { return parse_int(t, c.name); }}}
#define DATNAV_FLOAT(name) \
  {#name, Field{[](const DatConfig& c) { return print_float(c.name); }, \
                [](DatConfig& c, const std::string& t) { return parse_float(t, c.name); }}}
#define DATNAV_BOOL(name) \
  {#name, Field{[](const DatConfig& c) { return std::string(c.name ? "true" : "false"); }, \
                [](DatConfig& c, const std::string& t) { return parse_bool(t, c.name); }}}
#define DATNAV_ENUM(name, table) \
  {#name, Field{[](const DatConfig& c) { return (table).print(c.name); }, \
                [](DatConfig& c, const std::string& t) { return (table).parse(t, c.name); }}}
#define DATNAV_STRING(name) \
  {#name, Field{[](const DatConfig& c) { return c.name; }, \
                [](DatConfig& c, const std::string& t) { c.name = t; return true; }}}
// clang-format on

const std::map<std::string, Field>& fields() {
  static const std::map<std::string, Field> table = {
      DATNAV_STRING(target_set),
      DATNAV_STRING(detector),
      DATNAV_INT(image_channels),
      DATNAV_INT(image_grid),
      DATNAV_INT(object_appearance),
      DATNAV_STRING(image_encoder),
      DATNAV_INT(image_size),
      DATNAV_BOOL(associate),
      DATNAV_BOOL(pretrain),
      DATNAV_INT(object_embed),
      DATNAV_INT(object_hidden),
      DATNAV_INT(target_embed),
      DATNAV_INT(association_hidden),
      DATNAV_INT(association_heads),
      DATNAV_FLOAT(association_confidence),
      DATNAV_ENUM(image_branch, kImageBranchNames),
      DATNAV_INT(semantic_embed),
      DATNAV_INT(image_attention_hidden),
      DATNAV_INT(image_attention_heads),
      DATNAV_INT(image_attention_out),
      DATNAV_INT(baseline_image_channels),
      DATNAV_INT(action_embed),
      DATNAV_FLOAT(attention_dropout),
      DATNAV_BOOL(tomg),
      DATNAV_BOOL(egocentric),
      DATNAV_INT(tomg_length),
      DATNAV_FLOAT(tomg_confidence),
      DATNAV_ENUM(tomg_keep, kKeepNames),
      DATNAV_ENUM(aggregator, kAggregatorNames),
      DATNAV_BOOL(target_aware),
      DATNAV_BOOL(multi_scale),
      DATNAV_BOOL(circle_padding),
      DATNAV_INT(implicit_nodes),
      DATNAV_INT(nav_hidden),
      DATNAV_FLOAT(nav_dropout),
      DATNAV_ENUM(structure, kStructureNames),
      DATNAV_ENUM(memory_feature, kMemoryNames),
      DATNAV_BOOL(adaptive_fusion),
      DATNAV_BOOL(fusion_layer_norm),
      DATNAV_INT(fusion_out),
      DATNAV_INT(lstm_hidden),
      DATNAV_INT(lstm_layers),
      DATNAV_INT(critic_hidden),
      DATNAV_STRING(preset),
      DATNAV_STRING(variant),
  };
  return table;
}

#undef DATNAV_INT
#undef DATNAV_FLOAT
#undef DATNAV_BOOL
#undef DATNAV_ENUM
#undef DATNAV_STRING

}  // namespace

Expected<DatConfig> preset_config(const std::string& preset) {
  DatConfig config;  // the defaults are the paper preset
  if (preset == "paper") return config;
  if (preset == "cpu") {
    config.image_channels = 32;
    config.object_appearance = 16;
    config.object_embed = 8;
    config.object_hidden = 32;
    config.target_embed = 16;
    config.association_hidden = 32;
    config.association_heads = 4;
    config.semantic_embed = 16;
    config.image_attention_hidden = 32;
    config.image_attention_heads = 4;
    config.image_attention_out = 8;
    config.baseline_image_channels = 8;
    config.fusion_out = 128;
    config.lstm_hidden = 128;
    config.lstm_layers = 1;
    config.critic_hidden = 32;
    config.image_encoder = "builtin:encoder-cpu";  // models/encoder-cpu.pt, docs/image-encoder.md
    config.preset = "cpu";
    return config;
  }
  return make_error("", "unknown DAT preset '" + preset + "' (expected paper or cpu)");
}

std::vector<std::string> variant_names() {
  std::vector<std::string> names = {"dat", "dat-spatial"};
  for (int row = 1; row <= 9; ++row) names.push_back("ablation-" + std::to_string(row));
  for (const char* name :
       {"tamsa-avgpool", "tamsa-transformer", "tamsa-tcn", "tamsa-a1", "tamsa-a2", "tamsa-a3",
        "tamsa-a4", "tamsa-a5", "partially-separated", "completely-separated"}) {
    names.emplace_back(name);
  }
  return names;
}

Expected<DatConfig> variant_config(const std::string& preset, const std::string& variant) {
  auto base = preset_config(preset);
  if (!base) return base.error();
  DatConfig c = *base;
  c.variant = variant;
  auto tamsa = [&c](Aggregator aggregator, bool target_aware, bool multi_scale, bool circle) {
    c.aggregator = aggregator;
    c.target_aware = target_aware;
    c.multi_scale = multi_scale;
    c.circle_padding = circle;
  };
  if (variant == "dat" || variant == "ablation-9" || variant == "tamsa-a5") return c;
  if (variant == "dat-spatial") {  // DAT with the image's layout kept (ImageBranch::Spatial)
    c.image_branch = ImageBranch::Spatial;
    return c;
  }
  if (variant.rfind("memory-", 0) == 0) {
    const auto dash = variant.find('-', 7);
    const std::string feature = variant.substr(7, dash == std::string::npos ? 0 : dash - 7);
    int length = 0;
    if (dash == std::string::npos || !kMemoryNames.parse(feature, c.memory_feature) ||
        !parse_int(variant.substr(dash + 1), length) || length < 1 || length > 200) {
      return make_error("", "unknown DAT variant '" + variant +
                                "' (memory variants are memory-FEATURE-L: FEATURE tomg, object "
                                "or image, L 1-200)");
    }
    c.tomg_length = length;
    return c;
  }
  if (variant.rfind("ablation-", 0) == 0) {
    int row = 0;
    if (!parse_int(variant.substr(9), row) || row < 1 || row > 9) {
      return make_error("", "unknown DAT variant '" + variant + "' (ablation rows are 1-9)");
    }
    // Table 1: Associate, Pretrain, TOMG, Egocentric, TAMSA, AF, LN.
    c.associate = row >= 2;
    c.pretrain = row >= 3;
    c.tomg = row >= 4;
    c.egocentric = row == 5 || row == 7 || row >= 8;
    if (!(row == 6 || row >= 7)) tamsa(Aggregator::AveragePool, false, false, false);
    c.adaptive_fusion = row >= 8;
    c.fusion_layer_norm = row >= 9;
    return c;
  }
  if (variant == "tamsa-avgpool")
    tamsa(Aggregator::AveragePool, false, false, false);
  else if (variant == "tamsa-transformer")
    tamsa(Aggregator::Transformer, false, false, false);
  else if (variant == "tamsa-tcn")
    tamsa(Aggregator::Tcn, false, false, false);
  else if (variant == "tamsa-a1")
    tamsa(Aggregator::Dynamic, false, false, false);
  else if (variant == "tamsa-a2")
    tamsa(Aggregator::Dynamic, true, false, false);
  else if (variant == "tamsa-a3")
    tamsa(Aggregator::Dynamic, false, true, false);
  else if (variant == "tamsa-a4")
    tamsa(Aggregator::Dynamic, true, true, false);
  else if (variant == "partially-separated")
    c.structure = Structure::PartiallySeparated;
  else if (variant == "completely-separated")
    c.structure = Structure::CompletelySeparated;
  else {
    std::string known;
    for (const auto& name : variant_names()) known += (known.empty() ? "" : ", ") + name;
    return make_error("", "unknown DAT variant '" + variant + "' (expected one of " + known + ")");
  }
  return c;
}

std::string config_to_text(const DatConfig& config) {
  std::string text;
  for (const auto& [name, field] : fields()) {
    // Left out while it is the TOMG: configs from before it read the same.
    if (name == "memory_feature" && config.memory_feature == MemoryFeature::Tomg) continue;
    text += name + "=" + field.print(config) + "\n";
  }
  return text;
}

const std::vector<std::string>& run_schedule_keys() {
  static const std::vector<std::string> keys = {"actor_critic_updates", "checkpoint_every",
                                                "validate_every", "log_every"};
  return keys;
}

Expected<DatConfig> run_config_from_text(const std::string& text) {
  std::string model;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    bool schedule = false;
    for (const std::string& key : run_schedule_keys())
      schedule = schedule || line.rfind(key + "=", 0) == 0;
    if (!schedule) model += line + "\n";
  }
  return config_from_text(model);
}

Expected<DatConfig> config_from_text(const std::string& text) {
  DatConfig config;
  std::set<std::string> seen;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) return make_error("config", "line without '=': " + line);
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    const auto it = fields().find(key);
    if (it == fields().end()) return make_error("config", "unknown key '" + key + "'");
    if (!it->second.parse(config, value)) {
      std::string what = "bad value '";
      what += value;
      what += "' for '";
      what += key;
      what += "'";
      return make_error("config", what);
    }
    seen.insert(key);
  }
  for (const auto& [name, field] : fields()) {
    // image_size, target_set, detector and image_branch came later:
    // checkpoints written before them leave the image size unknown (0), have
    // the ai2thor set, were trained with the oracle detector and read the
    // image by attention.
    if (!seen.count(name) && name != "image_size" && name != "target_set" && name != "detector" &&
        name != "image_branch" && name != "memory_feature") {
      return make_error("config", "missing key '" + name + "'");
    }
  }
  auto valid = validate_config(config);
  if (!valid) return valid.error();
  return config;
}

int DatConfig::memory_feature_values() const {
  switch (memory_feature) {
    case MemoryFeature::Object:
      return num_categories() * object_dim();
    case MemoryFeature::Image:
      return image_dim();
    case MemoryFeature::Tomg:
      break;
  }
  return 0;
}

std::int64_t DatConfig::memory_bytes_per_agent() const {
  const std::int64_t node =
      memory_feature == MemoryFeature::Tomg ? kNodeValues : 4 + memory_feature_values();
  return static_cast<std::int64_t>(tomg_length) * node * static_cast<std::int64_t>(sizeof(float));
}

int DatConfig::num_categories() const {
  const TargetSet* set = find_target_set(target_set);
  return set ? set->size() : ai2thor_target_set().size();
}

Expected<bool> validate_config(const DatConfig& c) {
  const std::vector<std::pair<const char*, int>> positive = {
      {"image_channels", c.image_channels},
      {"image_grid", c.image_grid},
      {"object_embed", c.object_embed},
      {"object_hidden", c.object_hidden},
      {"target_embed", c.target_embed},
      {"association_hidden", c.association_hidden},
      {"association_heads", c.association_heads},
      {"semantic_embed", c.semantic_embed},
      {"image_attention_hidden", c.image_attention_hidden},
      {"image_attention_heads", c.image_attention_heads},
      {"image_attention_out", c.image_attention_out},
      {"baseline_image_channels", c.baseline_image_channels},
      {"action_embed", c.action_embed},
      {"tomg_length", c.tomg_length},
      {"implicit_nodes", c.implicit_nodes},
      {"nav_hidden", c.nav_hidden},
      {"fusion_out", c.fusion_out},
      {"lstm_hidden", c.lstm_hidden},
      {"lstm_layers", c.lstm_layers},
      {"critic_hidden", c.critic_hidden}};
  for (const auto& [name, value] : positive) {
    if (value <= 0) return make_error("config", std::string(name) + " must be positive");
  }
  if (!is_image_encoder_spec(c.image_encoder)) {  // files are checked when the encoder is made
    return make_error("config", "unknown image_encoder '" + c.image_encoder +
                                    "' (expected cell-colour, cnn:FILE, builtin:NAME or "
                                    "torchscript:FILE)");
  }
  if (!find_target_set(c.target_set))
    return make_error("config", "unknown target_set '" + c.target_set + "' (expected " +
                                    target_set_names() + ")");
  if (c.object_appearance < 0) return make_error("config", "object_appearance must be >= 0");
  if (auto spec = parse_detector_spec(c.detector); !spec)
    return make_error("config", "bad detector: " + spec.error().message);
  if (c.image_size < 0) return make_error("config", "image_size must be >= 0");
  if (c.association_hidden % c.association_heads != 0) {
    return make_error("config", "association_heads must divide association_hidden");
  }
  if (c.image_attention_hidden % c.image_attention_heads != 0) {
    return make_error("config", "image_attention_heads must divide image_attention_hidden");
  }
  if (c.aggregator == Aggregator::Transformer && c.nav_hidden % 4 != 0) {
    return make_error("config", "the transformer aggregator needs nav_hidden divisible by 4");
  }
  return true;
}

}  // namespace datnav::dat
