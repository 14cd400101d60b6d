#include "datnav/base/json_checked.h"

#include <cmath>
#include <limits>
#include <vector>

namespace datnav {
namespace {

using nlohmann::json;

// A SAX pass that only tracks where it is, to name the field of a parse error.
class PathTracker : public nlohmann::json_sax<json> {
 public:
  std::string error_path, error_token, error_what;

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override {
    stack_.push_back({false, 0, ""});
    return true;
  }
  bool key(string_t& k) override {
    stack_.back().key = k;
    return true;
  }
  bool end_object() override { return end(); }
  bool start_array(std::size_t) override {
    stack_.push_back({true, 0, ""});
    return true;
  }
  bool end_array() override { return end(); }
  bool parse_error(std::size_t, const std::string& last_token,
                   const nlohmann::detail::exception& ex) override {
    error_path = path();
    error_token = last_token;
    error_what = ex.what();
    return false;
  }

 private:
  struct Level {
    bool array;
    int index;  // elements completed so far = the index of the one being parsed
    std::string key;
  };
  std::vector<Level> stack_;

  bool value() {
    if (!stack_.empty() && stack_.back().array) ++stack_.back().index;
    return true;
  }
  bool end() {
    stack_.pop_back();
    return value();
  }
  std::string path() const {
    std::string p;
    for (const Level& l : stack_) {
      if (l.array) {
        p += "[" + std::to_string(l.index) + "]";
      } else if (!l.key.empty()) {
        p += (p.empty() ? "" : ".") + l.key;
      }
    }
    return p;
  }
};

Error field_error(const std::string& file, const std::string& field, const std::string& what) {
  return make_error(file, (field.empty() ? std::string("value") : field) + ": " + what);
}

}  // namespace

Expected<json> parse_json_checked(std::string_view text, const std::string& file) {
  json root = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (!root.is_discarded()) return root;
  PathTracker tracker;
  json::sax_parse(text.begin(), text.end(), &tracker);
  if (tracker.error_what.find("number overflow") != std::string::npos)
    return field_error(file, tracker.error_path,
                       "number " + tracker.error_token + " is out of range");
  std::string what = tracker.error_what.empty() ? "syntax error" : tracker.error_what;
  if (!tracker.error_path.empty()) what += " (at " + tracker.error_path + ")";
  return make_error(file, "malformed JSON: " + what);
}

Expected<double> json_double(const json& j, const std::string& file, const std::string& field) {
  if (!j.is_number()) return field_error(file, field, "must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) return field_error(file, field, "must be finite");
  return v;
}

Expected<float> json_float(const json& j, const std::string& file, const std::string& field) {
  auto v = json_double(j, file, field);
  if (!v) return v.error();
  if (std::abs(*v) > std::numeric_limits<float>::max())
    return field_error(file, field, "number " + j.dump() + " is out of range");
  return static_cast<float>(*v);
}

Expected<int> json_int(const json& j, const std::string& file, const std::string& field) {
  if (!j.is_number_integer()) return field_error(file, field, "must be an integer");
  if (j.is_number_unsigned()) {
    if (j.get<std::uint64_t>() > std::uint64_t(std::numeric_limits<int>::max()))
      return field_error(file, field, "number " + j.dump() + " is out of range");
    return static_cast<int>(j.get<std::uint64_t>());
  }
  const std::int64_t v = j.get<std::int64_t>();
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    return field_error(file, field, "number " + j.dump() + " is out of range");
  return static_cast<int>(v);
}

Expected<std::uint64_t> json_uint64(const json& j, const std::string& file,
                                    const std::string& field) {
  if (!j.is_number_integer() || (!j.is_number_unsigned() && j.get<std::int64_t>() < 0))
    return field_error(file, field, "must be a non-negative integer");
  return j.get<std::uint64_t>();
}

}  // namespace datnav
