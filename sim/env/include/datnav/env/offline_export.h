// Export of one scene's state cache in the original offline AI2-THOR layout
// read by the DAT, DOA, HOZ, SAVN and VTNet codes (docs/offline.md maps each
// file to what those codes expect).
//
// Frame: the original data is in Unity's left-handed frame, datnav's world is
// right-handed, so the export mirrors x: x_thor = -x, z_thor = z,
// rotation_thor = (360 - rotation) mod 360. With it the original controller's
// move rule (rotation 45 moves +x and +z) holds, and its RotateLeft /
// RotateRight (rotation -45 / +45) are datnav's RotateLeft / RotateRight, so
// action indices (MoveAhead 0, RotateLeft 1, RotateRight 2, LookUp 3,
// LookDown 4, Done 5) and the rendered images agree.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/env/state_cache.h"
#include "datnav/nav/motion.h"

namespace datnav {

// "x|z|rotation|horizon" in the AI2-THOR frame (x, z with 2 decimals, never "-0.00").
std::string thor_state_key(const AgentPose& pose, const ProtocolConfig& protocol);
// AI2-THOR style object id "Category|+x.xx|+y.yy|+z.zz" of the box centre in the
// AI2-THOR frame (the codes take the category as the text before the first '|').
std::string thor_object_id(const CachedObject& object);
// The AI2-THOR scene name of a library room (kitchen n -> FloorPlan{n},
// living_room -> 200 + n, bedroom -> 300 + n, bathroom -> 400 + n), or "" when
// the room type or floorplan is unknown.
std::string thor_scene_name(const std::string& room_type, int floorplan);

inline constexpr const char* kDetectionFeatureFile = "detr_features_22cls.hdf5";
// The same rows under the name the DOA and HOZ codes read (a hard link).
inline constexpr const char* kDetectionFeatureFileDoa = "det_feature_categories.hdf5";
// optimal_action.json's value for a category absent from the scene or
// unreachable from the state (every state lists all 22 categories).
inline constexpr int kOptimalActionAbsent = -1;
inline constexpr int kDetectionFeatureColumns = 264;  // 256 features, score, label, 2 unused, box

struct OfflineExportSummary {
  int states = 0;
  std::uintmax_t bytes = 0;             // of the files written
  std::vector<std::string> files;       // names, in the scene's folder
  std::vector<std::string> object_ids;  // thor_object_id of each cached object (cache order)
};

// Writes graph.json, grid.json, visible_object_map_1.5.json,
// optimal_action.json, detr_features_22cls.hdf5 (and its link
// det_feature_categories.hdf5), images.hdf5 (when the cache
// holds images) and datnav_scene.json into `out_dir` (created).
// `learned_rows`: the detection rows are the learned detector's (cache.learned,
// load_learned_rows()), its appearance embedding in the first feature columns
// (the DETR features' place); otherwise the cache's rule rows with zero
// features.
Expected<OfflineExportSummary> export_offline_scene(const StateCache& cache,
                                                    const std::string& out_dir,
                                                    bool learned_rows = false);

}  // namespace datnav
