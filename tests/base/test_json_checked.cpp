#include "datnav/base/json_checked.h"

#include <gtest/gtest.h>

namespace datnav {
namespace {

using nlohmann::json;

TEST(JsonChecked, ParsesValidJson) {
  auto j = parse_json_checked(R"({"a": [1, 2.5]})", "f.json");
  ASSERT_TRUE(j.ok());
  EXPECT_EQ((*j)["a"][1].get<double>(), 2.5);
}

TEST(JsonChecked, NumberOverflowNamesFileAndField) {
  auto j = parse_json_checked(R"({"objects": [{"id": "a"}, {"t": {"position": [0, 1e999, 0]}}]})",
                              "scene.json");
  ASSERT_FALSE(j.ok());
  const std::string& m = j.error().message;
  EXPECT_EQ(m, "scene.json: objects[1].t.position[1]: number 1e999 is out of range") << m;
}

TEST(JsonChecked, NumberOverflowAtTopLevelObjectField) {
  auto j = parse_json_checked(R"({"x": -1e400})", "r.jsonl:3");
  ASSERT_FALSE(j.ok());
  EXPECT_EQ(j.error().message, "r.jsonl:3: x: number -1e400 is out of range");
}

TEST(JsonChecked, SyntaxErrorsSayMalformed) {
  auto j = parse_json_checked(R"({"x": [1, 2)", "e.json");
  ASSERT_FALSE(j.ok());
  EXPECT_NE(j.error().message.find("e.json: malformed JSON"), std::string::npos);
}

TEST(JsonChecked, FloatRange) {
  EXPECT_EQ(*json_float(json(1.5), "f", "x"), 1.5f);
  auto big = json_float(json(1e39), "f", "start.x");
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.error().message, "f: start.x: number 1e+39 is out of range");
  EXPECT_FALSE(json_float(json("1"), "f", "x").ok());
}

TEST(JsonChecked, IntRange) {
  EXPECT_EQ(*json_int(json(-7), "f", "n"), -7);
  EXPECT_FALSE(json_int(json(3000000000LL), "f", "n").ok());
  EXPECT_FALSE(json_int(json(-3000000000LL), "f", "n").ok());
  EXPECT_FALSE(json_int(json(3.5), "f", "n").ok());
  EXPECT_FALSE(json_int(json(18446744073709551615ULL), "f", "n").ok());
  EXPECT_EQ(*json_uint64(json(18446744073709551615ULL), "f", "s"), 18446744073709551615ULL);
  EXPECT_FALSE(json_uint64(json(-1), "f", "s").ok());
}

}  // namespace
}  // namespace datnav
