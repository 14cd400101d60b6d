// Configuration of the DAT model family: sizes, the paper's variants as flags,
// and the `paper` / `cpu` presets. Plain data, no LibTorch.
//
// Every row of the paper's ablation table (rows 1-9), of its TAMSA table
// (average pooling, transformer, TCN, A1-A5) and of its structures table
// (partially / completely separated) is a DatConfig; see variant_config().
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "datnav/base/expected.h"

namespace datnav::dat {

inline constexpr int kNumActions = 6;  // MoveAhead ... Done
inline constexpr int kNodeValues = 9;  // a TOMG node: box 4, confidence, x, z, rotation, horizon
inline constexpr int kEgoValues = 11;  // an egocentric node (paper eq. 5)
// The code version of the model family: raised whenever a change makes a
// configuration train or act differently (other logits, another update), so
// that records committed under results/ from an older version are not taken
// for this one's (reproduce --results).
inline constexpr int kModelVersion = 1;

// How navigation thinking aggregates the L memory nodes (TAMSA table rows).
enum class Aggregator {
  AveragePool,  // mean of Y over the valid nodes
  Transformer,  // one transformer encoder layer, then the mean over the valid nodes
  Tcn,          // two temporal convolutions (dilation 1, 2; zero padding), then the mean
  Dynamic,      // TAMSA: dynamic aggregation kernel H (L x implicit_nodes)
};

// Which nodes the TOMG keeps when more than L target-visible nodes were visited.
enum class TomgKeep {
  LatestInPath,    // the L nodes nearest the current one along the path (the most recent L)
  NearestInSpace,  // the L nodes nearest the current position (Euclidean in x, z)
};

// How search thinking reads the image map when Associate is on.
enum class ImageBranch {
  // The paper's eqs. 2-4: the grid x grid cells are the keys and values of an
  // attention queried by the associated semantics; the output has no
  // positions, so the map's layout is lost.
  Attention,
  // As the authors' DAT.py keeps it: the map through a 1 x 1 convolution
  // (baseline_image_channels), flattened with its layout, each cell scaled by
  // the attention eqs. 2-4 pay it (summed over rows and heads, normalised so
  // that a uniform attention leaves the map as it is).
  Spatial,
};

// The dual-thinking structure (paper appendix, structures table).
enum class Structure {
  Dual,                // DAT: search and navigation thinking fused at every step
  PartiallySeparated,  // navigation thinking encodes the search-thinking inputs instead of the TOMG
  CompletelySeparated,  // once the TOMG holds a node, search thinking is switched off
};

// What each memory node stores (the paper's memory figure: TOMG against
// object and image features). Every kind keeps the same nodes (target-visible
// steps, confidence above cf, the L latest) and their pose; only the stored
// content differs.
enum class MemoryFeature {
  Tomg,    // the target's box and confidence (the paper's TOMG: 9 values a node)
  Object,  // every detector row of the step (num_categories x object_dim), no box of its own
  Image,   // the step's image feature map (image_dim)
};

struct DatConfig {
  // --- inputs ---
  // The target set (datnav/base/categories.h) the model's detector rows and
  // target one-hot follow: "ai2thor" (22 rows, the paper's) or "robothor" (13,
  // apartments). Checkpoints written before target sets have none: ai2thor.
  std::string target_set = "ai2thor";
  int num_categories() const;  // rows of target_set (22 for an unknown name)
  // The detector whose rows (and appearance) the model reads: a DetectorSpec
  // text (detector.h: "oracle", "noisy:...", "learned:FILE"), recorded by
  // `datnav train`; eval refuses another. Checkpoints from before it: oracle.
  std::string detector = "oracle";
  int image_channels = 512;     // image feature map channels (ResNet18: 512)
  int image_grid = 7;           // image feature map is image_channels x grid x grid
  int object_appearance = 256;  // appearance embedding per detector row (DETR: 256)
  // An object row is appearance + box (4, normalised) + confidence (1) + target indicator (1).
  int object_dim() const { return object_appearance + 6; }
  int image_dim() const { return image_channels * image_grid * image_grid; }
  // What turns RGB into the image features when the model drives an agent:
  // a spec of image_encoder.h: "cell-colour" (training-free; the paper preset's
  // default), "builtin:encoder-cpu" (the cpu preset's trained CNN), "cnn:FILE",
  // "torchscript:FILE".
  std::string image_encoder = "cell-colour";
  // Side of the square images (pixels) the model was trained on, recorded by
  // `datnav train`; eval follows it (or refuses another --size). 0: unknown
  // (an untrained model, or a checkpoint from before this field).
  int image_size = 0;

  // --- search thinking ---
  bool associate = true;  // DOA object-target association (ablation "Associate")
  bool pretrain = true;   // imitation pretraining of search thinking (training only)
  int object_embed = 49;  // per-row object embedding (authors: 262 -> 128 -> 49)
  int object_hidden = 128;
  int target_embed = 64;  // target one-hot -> 32 -> target_embed (query of the adaptive attention)
  int association_hidden = 512;  // adaptive multi-head attention hidden size
  int association_heads = 8;
  float association_confidence = 0.6f;  // rows below this confidence are zeroed as keys
  ImageBranch image_branch = ImageBranch::Attention;  // checkpoints from before it: attention
  int semantic_embed = 64;           // object semantic embedding (query of the image attention)
  int image_attention_hidden = 512;  // HD (paper eq. 3)
  int image_attention_heads = 8;     // NH
  int image_attention_out = 32;      // per-row output of W^O
  int baseline_image_channels = 64;  // baseline: 1x1 conv of the image map, flattened
  int action_embed = 10;             // previous-action embedding PA
  float attention_dropout = 0.3f;

  // --- navigation thinking ---
  bool tomg = true;              // navigation thinking on the TOMG (ablation "TOMG")
  bool egocentric = true;        // egocentric coordinate transform (ablation "Egocentric")
  int tomg_length = 27;          // L
  float tomg_confidence = 0.4f;  // cf: a node is added when the target confidence exceeds it
  TomgKeep tomg_keep = TomgKeep::LatestInPath;
  Aggregator aggregator = Aggregator::Dynamic;  // ablation "TAMSA" = Dynamic, off = AveragePool
  bool target_aware = true;                     // TAMSA "TA"
  bool multi_scale = true;     // TAMSA "MS": dilations 0, 1, 2 (off: dilation 1 only)
  bool circle_padding = true;  // TAMSA "CP" (off: zero padding)
  int implicit_nodes = 3;      // the paper's pound sign
  int nav_hidden = 32;         // Y channels and NT size (11 -> 16 -> 32)
  float nav_dropout = 0.3f;
  Structure structure = Structure::Dual;
  // What a memory node stores; checkpoints from before it: the TOMG (the text
  // form leaves it out while it is the TOMG, so their configs read the same).
  MemoryFeature memory_feature = MemoryFeature::Tomg;
  // Values a node stores beyond the TOMG's 11 (0, the object rows or the image map).
  int memory_feature_values() const;
  // Inputs a memory node gives navigation thinking: 11 + memory_feature_values()
  // (object and image nodes carry zeros where the TOMG has the target box).
  int memory_node_inputs() const { return kEgoValues + memory_feature_values(); }
  // Bytes of memory an agent's navigation thinking reads: L nodes of what
  // they store (TOMG: box, confidence and pose, 9 floats; object and image:
  // pose, 4 floats, and the features).
  std::int64_t memory_bytes_per_agent() const;

  // --- fusion, memory, heads ---
  bool adaptive_fusion = true;    // DT = (LN(concat(NT, ST))) W (ablation "AF")
  bool fusion_layer_norm = true;  // the LN of eq. 10 (ablation "LN")
  int fusion_out = 512;           // columns of W
  int lstm_hidden = 512;
  int lstm_layers = 2;
  int critic_hidden = 64;

  // Builders of the named presets and variants.
  std::string preset = "paper";
  std::string variant = "dat";
};

// "paper": the authors' sizes (512 x 7 x 7 image features, LSTM 512).
// "cpu": small sizes that train in under an hour on 2 cores.
Expected<DatConfig> preset_config(const std::string& preset);

// Variant names: "dat" (= ablation-9), "ablation-1" ... "ablation-9" (rows of the
// ablation table; ablation-1 is the baseline), "tamsa-avgpool", "tamsa-transformer",
// "tamsa-tcn", "tamsa-a1" ... "tamsa-a5", "partially-separated",
// "completely-separated", and the memory figure's "memory-FEATURE-L" (FEATURE
// tomg, object or image; L the stored nodes, 1-200). Applied on top of a preset.
Expected<DatConfig> variant_config(const std::string& preset, const std::string& variant);
std::vector<std::string> variant_names();

// Text form (one "key=value" a line) for checkpoints; parse refuses unknown keys,
// missing keys and bad values with a message naming the key.
std::string config_to_text(const DatConfig& config);
Expected<DatConfig> config_from_text(const std::string& text);

// A training run's config.txt (datnav train) is the model's text form, then
// the schedule's key=value lines (train_config_to_text() in training.h), whose
// keys are these.
const std::vector<std::string>& run_schedule_keys();
// The model config of a run's config.txt text: its schedule lines left out,
// the rest parsed by config_from_text().
Expected<DatConfig> run_config_from_text(const std::string& text);

// Programmer-facing check of sizes (positive, heads dividing hidden sizes...);
// returns an error naming the first bad field.
Expected<bool> validate_config(const DatConfig& config);

}  // namespace datnav::dat
