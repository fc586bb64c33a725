// `viscell shadows` and `viscell check shadows` through the real binary: the
// EXR / PNG outputs against the JSON report and the scene's geometry, the
// Embree check, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.h"
#include "shadow_cli.h"
#include "test_files.h"
#include "test_paths.h"
#include "vis/image_io.h"

namespace {

using nlohmann::json;
using testing_files::TempDir;

using shadow_cli::viscell;
using shadow_cli::with;

// A ground square [-3, 3]² at z = 0 and a floating square [-1, 1]² at z = 2, both facing up.
std::string scene(const TempDir& d) { return shadow_cli::ground_and_square(d, 1, 2); }

const std::vector<std::string> kCamera = {"--eye", "0", "-7", "7", "--target", "0", "0", "0", "--fov-deg", "60"};

TEST(ShadowsCli, PointLightExrMatchesReportAndGeometry) {
  TempDir d;
  const std::string out = d.file("v.exr");
  auto r = viscell(with(
      {"shadows", scene(d), "--res", "48", "40", "--light-point", "0", "0", "6", "--out", out, "--json"}, kCamera));
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json j = json::parse(r.out);
  EXPECT_EQ(j["command"], "shadows");
  EXPECT_EQ(j["num_samples"], 1);
  ASSERT_EQ(j["light_samples"].size(), 1u);
  EXPECT_EQ(j["light_samples"][0], json::array({0.0, 0.0, 6.0}));
  EXPECT_EQ(j["auto"]["backface_culling"]["chosen"], false);  // open surfaces
  for (const char* k : {"view_samples", "lists", "regions", "shadows", "total"})
    EXPECT_TRUE(j["timings_ms"].contains(k)) << k;
  for (const char* k : {"early_outs", "empty_lists_skipped", "culled", "fragments"})
    EXPECT_TRUE(j["stats"].contains(k)) << k;
  auto img = vis::read_exr(out);
  ASSERT_TRUE(img.is_ok()) << img.status().message();
  ASSERT_EQ(img->width, 48);
  ASSERT_EQ(img->height, 40);
  ASSERT_EQ(img->channels.size(), 1u);
  EXPECT_EQ(img->channels[0].name, "V");
  size_t nan = 0, zero = 0, one = 0;
  double hidden = 0;
  for (float v : img->channels[0].f) {
    if (std::isnan(v)) {
      ++nan;
      continue;
    }
    ASSERT_TRUE(v == 0.0f || v == 1.0f) << v;  // one light sample
    zero += v == 0, one += v == 1, hidden += 1 - v;
  }
  EXPECT_GT(nan, 0u);  // above the ground's horizon
  EXPECT_GT(zero, 20u);
  EXPECT_GT(one, 200u);
  EXPECT_EQ(j["stats"]["view_samples"], zero + one);
  EXPECT_NEAR(j["hidden_fraction"].get<double>(), hidden / double(zero + one), 1e-12);
  // The floating square's shadow from (0, 0, 6) on the ground is [-1.5, 1.5]²: the ray of
  // the image centre reaches the ground at (0, 0, 0), hidden from the light by the square
  // only if the square does not hide it from the camera first (the camera sees it from
  // (0, -7, 7): the centre ray passes the square's plane z = 2 at y = -2, outside it).
  EXPECT_EQ(img->channels[0].f[size_t(20) * 48 + 24], 0.0f);
}

TEST(ShadowsCli, RectLightPngAndCheckAgreesWithEmbree) {
  TempDir d;
  const std::string out = d.file("v.png");
  const std::vector<std::string> light = {"--light-rect", "-0.5", "-0.5", "5", "1", "0", "0", "0", "1", "0",
                                          "--samples",    "100"};
  auto r = viscell(with(with({"shadows", scene(d), "--res", "40", "32", "--out", out, "--json"}, kCamera), light));
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json j = json::parse(r.out);
  EXPECT_EQ(j["light_samples"].size(), 100u);
  EXPECT_EQ(j["pattern"], "grid");
  auto png = vis::read_png(out);
  ASSERT_TRUE(png.is_ok()) << png.status().message();
  EXPECT_EQ(png->width, 40);
  EXPECT_EQ(png->height, 32);
  bool partial = false;  // a penumbra: values strictly between black and white
  for (float v : png->pixels) partial = partial || (v > 0.05f && v < 0.95f);
  EXPECT_TRUE(partial);
  auto c = viscell(with(with({"check", "shadows", scene(d), "--res", "40", "32", "--json"}, kCamera), light));
  ASSERT_EQ(c.exit_code, 0) << c.describe();
  const json cj = json::parse(c.out);
  EXPECT_EQ(cj["classes"]["ours_wrong"], 0);
  EXPECT_LE(cj["disagreements"].get<uint64_t>(), cj["pairs"].get<uint64_t>() / 1000);
  EXPECT_EQ(cj["stats"]["hidden_bits"], cj["ours_hidden"]);
}

// --method lut: the report names the table, and the image is within the
// table's error of the exact method's (the same scene, camera and samples).
TEST(ShadowsCli, LutMethodCloseToExact) {
  TempDir d;
  const std::vector<std::string> light = {"--light-sphere", "0.4", "0.3", "5", "0.8", "--samples", "256"};
  std::vector<std::vector<float>> v;
  for (const char* method : {"exact", "lut"}) {
    const std::string out = d.file(std::string(method) + ".exr");
    auto r = viscell(with(
        with({"shadows", scene(d), "--res", "40", "32", "--method", method, "--lut-res", "64", "--out", out, "--json"},
             kCamera),
        light));
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    const json j = json::parse(r.out);
    EXPECT_EQ(j["method"], method);
    EXPECT_EQ(j["auto"]["bound"]["chosen"], "kgon:8");  // a sphere light
    EXPECT_EQ(j["bound"], "kgon:8");
    if (std::string(method) == "lut") {
      EXPECT_EQ(j["lut_res"], 64);
      EXPECT_EQ(j["stats"]["lut_res"], 64);
      EXPECT_EQ(j["stats"]["lut_bytes"], 32 * 64 * 64 * 4 * 8);
      EXPECT_GT(j["stats"]["lut_lookups"].get<uint64_t>(), 0u);
      EXPECT_TRUE(j["timings_ms"].contains("lut"));
    } else {
      EXPECT_TRUE(j["lut_res"].is_null());
      EXPECT_EQ(j["stats"]["lut_lookups"], 0);
    }
    auto img = vis::read_exr(out);
    ASSERT_TRUE(img.is_ok()) << img.status().message();
    v.push_back(img->channels[0].f);
  }
  {  // the bound never changes a bit of the exact method
    const std::string out = d.file("exact_bound.exr");
    auto r = viscell(with(
        with({"shadows", scene(d), "--res", "40", "32", "--bound", "exact", "--out", out, "--json"}, kCamera), light));
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    EXPECT_EQ(json::parse(r.out)["bound"], "exact");
    auto img = vis::read_exr(out);
    ASSERT_TRUE(img.is_ok()) << img.status().message();
    for (size_t i = 0; i < v[0].size(); ++i)
      if (!std::isnan(v[0][i])) EXPECT_EQ(img->channels[0].f[i], v[0][i]) << "pixel " << i;
  }
  ASSERT_EQ(v[0].size(), v[1].size());
  double sum = 0, worst = 0;
  size_t n = 0, penumbra = 0;
  for (size_t i = 0; i < v[0].size(); ++i) {
    ASSERT_EQ(std::isnan(v[0][i]), std::isnan(v[1][i]));
    if (std::isnan(v[0][i])) continue;
    const double e = std::fabs(double(v[0][i]) - double(v[1][i]));
    sum += e, worst = std::max(worst, e), ++n;
    penumbra += v[0][i] > 0 && v[0][i] < 1;
  }
  EXPECT_GT(penumbra, 20u);
  EXPECT_LT(sum / double(n), 0.01);
  EXPECT_LT(worst, 0.1);
  auto bad = viscell(
      with(with({"shadows", scene(d), "--res", "8", "8", "--method", "lut", "--lut-res", "33"}, kCamera), light));
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
}

// The silhouette-edge restriction (default) against --no-silhouette-marks: the same image, the counters in the
// report; --shade bent and --edge-filter write the EXR channel "shade", V times a term in [0, 1].
TEST(ShadowsCli, SilhouetteMarksSameImageAndShading) {
  TempDir d;
  const std::vector<std::string> light = {"--light-disc", "0.3", "0.2", "5", "0", "0", "-1", "0.9", "--samples", "200"};
  std::vector<std::vector<float>> v;
  for (bool marks : {true, false}) {
    const std::string out = d.file(marks ? "on.exr" : "off.exr");
    std::vector<std::string> a =
        with(with({"shadows", scene(d), "--res", "40", "32", "--out", out, "--json"}, kCamera), light);
    if (!marks) a.push_back("--no-silhouette-marks");
    auto r = viscell(a);
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    const json j = json::parse(r.out);
    EXPECT_EQ(j["stats"]["restriction"], marks ? "silhouettes" : "off");
    EXPECT_EQ(j["auto"]["bound"]["chosen"], "exact");  // a disc: a polygon light
    if (marks) {
      EXPECT_GT(j["stats"]["uniform_samples"].get<uint64_t>(), 100u);
      EXPECT_GT(j["stats"]["penumbra_samples"].get<uint64_t>(), 10u);
      EXPECT_EQ(j["stats"]["silhouette_edges"], 8);  // the two squares' boundaries
      EXPECT_TRUE(j["timings_ms"].contains("silhouettes"));
    }
    auto img = vis::read_exr(out);
    ASSERT_TRUE(img.is_ok()) << img.status().message();
    v.push_back(img->channels[0].f);
  }
  ASSERT_EQ(v[0].size(), v[1].size());
  for (size_t i = 0; i < v[0].size(); ++i)
    if (!std::isnan(v[0][i]) || !std::isnan(v[1][i])) EXPECT_EQ(v[0][i], v[1][i]) << "pixel " << i;
  const std::string out = d.file("bent.exr");
  auto r = viscell(
      with(with({"shadows", scene(d), "--res", "40", "32", "--out", out, "--shade", "bent", "--edge-filter", "--json"},
                kCamera),
           light));
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(json::parse(r.out)["shade"], "bent");
  auto img = vis::read_exr(out);
  ASSERT_TRUE(img.is_ok()) << img.status().message();
  ASSERT_EQ(img->channels.size(), 1u);
  EXPECT_EQ(img->channels[0].name, "shade");
  size_t lit = 0;
  for (size_t i = 0; i < v[0].size(); ++i) {
    const float s = img->channels[0].f[i];
    ASSERT_EQ(std::isnan(s), std::isnan(v[0][i]));
    if (std::isnan(s)) continue;
    EXPECT_GE(s, 0.0f);
    EXPECT_LE(s, 1.0f);
    lit += s > 0.5f;
  }
  EXPECT_GT(lit, 50u);
  auto bad = viscell(with(with({"shadows", scene(d), "--res", "8", "8", "--shade", "phong"}, kCamera), light));
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
}

// --decorrelate: the check compares each pixel with Embree on its own copy of the samples.
TEST(ShadowsCli, DecorrelatedCheckAgreesWithEmbree) {
  TempDir d;
  const std::vector<std::string> light = {"--light-rect", "-0.5", "-0.5",          "5", "1", "0", "0", "0", "1", "0",
                                          "--samples",    "36",   "--decorrelate", "4"};
  auto c = viscell(with(with({"check", "shadows", scene(d), "--res", "40", "32", "--json"}, kCamera), light));
  ASSERT_EQ(c.exit_code, 0) << c.describe();
  const json j = json::parse(c.out);
  EXPECT_EQ(j["decorrelate"], 4);
  EXPECT_EQ(j["pattern_offsets"].size(), 4u);
  EXPECT_EQ(j["classes"]["ours_wrong"], 0);
  EXPECT_EQ(j["stats"]["hidden_bits"], j["ours_hidden"]);
  EXPECT_GT(j["ours_hidden"].get<uint64_t>(), 1000u);
  auto bad = viscell(with(with({"shadows", scene(d), "--res", "8", "8", "--decorrelate", "0"}, kCamera),
                          {"--light-point", "0", "0", "5"}));
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
}

TEST(ShadowsCli, BadInput) {
  TempDir d;
  const std::string s = scene(d);
  auto no_light = viscell(with({"shadows", s, "--res", "8", "8"}, kCamera));
  EXPECT_EQ(no_light.exit_code, 1) << no_light.describe();
  EXPECT_NE(no_light.err.find("light"), std::string::npos) << no_light.err;
  auto zero = viscell(with({"shadows", s, "--res", "0", "8", "--light-point", "0", "0", "5"}, kCamera));
  EXPECT_EQ(zero.exit_code, 1) << zero.describe();
  EXPECT_NE(zero.err.find("resolution"), std::string::npos) << zero.err;
  auto lut =
      viscell(with({"shadows", s, "--res", "8", "8", "--light-point", "0", "0", "5", "--method", "hough"}, kCamera));
  EXPECT_EQ(lut.exit_code, 1) << lut.describe();  // not a shadow method
  auto radius = viscell(with({"shadows", s, "--res", "8", "8", "--light-sphere", "0", "0", "5", "0"}, kCamera));
  EXPECT_EQ(radius.exit_code, 1) << radius.describe();
  EXPECT_NE(radius.err.find("--light-sphere"), std::string::npos) << radius.err;
  auto missing =
      viscell(with({"shadows", d.file("nope.obj"), "--res", "8", "8", "--light-point", "0", "0", "5"}, kCamera));
  EXPECT_EQ(missing.exit_code, 2) << missing.describe();
  auto culling = viscell(
      with({"shadows", s, "--res", "8", "8", "--light-point", "0", "0", "5", "--backface-culling", "on"}, kCamera));
  EXPECT_EQ(culling.exit_code, 1) << culling.describe();
}

}  // namespace
