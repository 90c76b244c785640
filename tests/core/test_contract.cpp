#include <gtest/gtest.h>

#include "graspflow/core/contract.hpp"

using gf::Json;

TEST(ParamSpec, ChecksTypesAndRanges) {
  gf::Contract c{"x", "doc"};
  c.param_int("min_area_px", 150, 1, 1000, "px", "smallest blob");
  c.param_double("d_max_m", 0.15, 0.0, 1.0, "m", "reach");
  c.param_int_range("hue", 170, 10, 0, 179, "", "hue", /*ordered=*/false);
  c.param_choice("mode", "top", {"top", "side"}, "mode");
  c.param_bool("on", true, "flag");
  c.param_double_vec("axis", {0, 0, 1}, 3, "", "direction");
  const auto& p = c.params;
  EXPECT_EQ(p[0].check(Json(10)), "");
  EXPECT_EQ(p[0].check(Json(1.5)), "expected an integer, got 1.5");
  EXPECT_EQ(p[0].check(Json(0)), "0 is below the minimum 1 (range [1, 1000])");
  EXPECT_EQ(p[0].check(Json("10")), "expected an integer, got \"10\"");
  EXPECT_EQ(p[1].check(Json(2.0)), "2 is above the maximum 1 (range [0, 1])");
  EXPECT_EQ(p[2].check(Json::array({170, 10})), "");  // wraps: allowed, unordered
  EXPECT_EQ(p[2].check(Json::array({170, 200})), "200 is above the maximum 179 (range [0, 179])");
  EXPECT_EQ(p[2].check(Json::array({1})), "expected [lo, hi], got [1]");
  EXPECT_EQ(p[3].check(Json("side")), "");
  EXPECT_EQ(p[3].check(Json("sde")), "`sde` is not a valid choice; one of: top, side");
  EXPECT_EQ(p[4].check(Json(1)), "expected true or false, got 1");
  EXPECT_EQ(p[5].check(Json::array({0, 1})), "expected 3 numbers, got [0,1]");
}

TEST(ParamSpec, OrderedRangesRequireLoBelowHi) {
  gf::Contract c{"x", ""};
  c.param_double_range("radius_range_m", 0.02, 0.1, 0, 1, "m", "radius window");
  EXPECT_EQ(c.params[0].check(Json::array({0.1, 0.02})), "expected lo <= hi, got [0.1,0.02]");
}

TEST(Contract, IndicesNamesAndJson) {
  gf::Contract c{"blob_detect", "blobs"};
  c.input("mask", "mask", "in").output("blobs", "blobs", "out");
  c.param_int("min_area_px", 150, 1, 1000, "px", "smallest");
  EXPECT_EQ(c.input_index("mask"), 0);
  EXPECT_EQ(c.input_index("nope"), -1);
  EXPECT_EQ(c.output_index("blobs"), 0);
  Json j = c.to_json();
  EXPECT_EQ(j["params"][0]["name"], "min_area_px");
  EXPECT_EQ(j["params"][0]["unit"], "px");
  EXPECT_EQ(j["params"][0]["min"], 1.0);
  EXPECT_EQ(j["inputs"][0]["type"], "mask");
}

TEST(Params, DefaultsOverlaidByValues) {
  gf::Contract c{"x", ""};
  c.param_int("a", 1, 0, 10, "", "").param_double("b", 0.5, 0, 1, "", "").param_string("s", "hi", "");
  gf::Params p(c, Json{{"a", 7}});
  EXPECT_EQ(p.get_int("a"), 7);
  EXPECT_DOUBLE_EQ(p.get_double("b"), 0.5);
  EXPECT_EQ(p.get_string("s"), "hi");
  EXPECT_THROW(p.get_int("missing"), std::invalid_argument);
}
