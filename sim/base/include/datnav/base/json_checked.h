// JSON parsing and number reading with range checks, for every file a user
// hands to datnav (scene.json, episode files, results files, cache metadata).
//
// A number that does not fit (1e999, or 1e39 for a float, or 3e9 for an int)
// gives an Error naming the file and the field ("episodes[3].start_pose.x"),
// never an exception or a silently wrapped value.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "datnav/base/expected.h"

namespace datnav {

// Parses `text`; on failure the Error names `file`, and for a number out of
// range also the field path and the number as written.
Expected<nlohmann::json> parse_json_checked(std::string_view text, const std::string& file);

// Reads a number in range into `out`; an Error "<file>: <field>: ..." when
// the value is missing, not a number, not finite or out of the type's range.
// Integers must be written as integers (3, not 3.5).
Expected<float> json_float(const nlohmann::json& j, const std::string& file,
                           const std::string& field);
Expected<double> json_double(const nlohmann::json& j, const std::string& file,
                             const std::string& field);
Expected<int> json_int(const nlohmann::json& j, const std::string& file, const std::string& field);
Expected<std::uint64_t> json_uint64(const nlohmann::json& j, const std::string& file,
                                    const std::string& field);

}  // namespace datnav
