// The cached environment: the EnvironmentInterface of environment.h served by
// table lookup from a scene's state cache (state_cache.h, `datnav cache`), no
// physics and no rendering. For the same episode it gives exactly what the live
// Environment gives: the same poses, StepTruth, relative pose,
// last_action_success, target and detections (the detector's seeded noise is
// re-applied at run time to the stored noise-free rows, with the same keys),
// and the cached RGB image when the cache holds images.
//
// Differences, by design (checked when opening, never silently):
//  - config.render asks for detections (and RGB when cached); it needs a cache
//    rendered at config.render_config's width and height (square), else the
//    detector rows would differ from the live ones; without images in the
//    cache the observation's rgb is null.
//  - depth and the instance mask are not cached: config.depth or
//    config.instance_to_agent is refused.
//  - images stored at another size than the render size (--image-size) are
//    returned at that size: Observation::width/height are the image's, while
//    detection boxes stay in render-size pixels.
// Without rendering a step is a handful of array reads (docs/offline.md gives
// the measured steps per second).
#pragma once

#include <memory>
#include <string>

#include "datnav/base/expected.h"
#include "datnav/env/environment.h"
#include "datnav/env/state_cache.h"

namespace datnav {

// Opens the cache of one scene, `cache_scene_dir` = CACHE_DIR/SCENE_ID (a
// folder written by `datnav cache`), as an environment. Fails with a message
// naming the file and the problem for a missing, interrupted, corrupt or
// other-format cache and for a config the cache cannot serve (see above).
// The returned object owns everything it needs; one per thread.
Expected<std::unique_ptr<EnvironmentInterface>> open_cached_environment(
    const std::string& cache_scene_dir, const EnvironmentConfig& config);

// The same from a cache already read (read_state_cache()), shared and never
// written: N environments on one scene hold one copy of its tables. Tables the
// config needs and the cache has not loaded (features, learned rows) are read
// into a private copy; load_cache_tables() first avoids that.
Expected<std::unique_ptr<EnvironmentInterface>> make_cached_environment(
    std::shared_ptr<const StateCache> cache, const EnvironmentConfig& config);
// The same from a cache that is copied.
Expected<std::unique_ptr<EnvironmentInterface>> make_cached_environment(
    const StateCache& cache, const EnvironmentConfig& config);
// Loads into `cache` the tables an environment with `config` serves (the
// features of config.cached_features_spec, the learned rows), once; true when
// there is nothing to load.
Expected<bool> load_cache_tables(StateCache& cache, const EnvironmentConfig& config);

}  // namespace datnav
