// `viscell shadows --method occlusion-textures` through the real binary: the
// EXR / PNG against the JSON report and against `--method exact` on the same
// camera and light, and the usage errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

// A ground square [-3, 3]² at z = 0 and an occluder [-0.5, 0.5]² at z = 1, both facing up.
std::string scene(const TempDir& d) { return shadow_cli::ground_and_square(d, 0.5, 1); }

const std::vector<std::string> kView = {"--eye", "0",         "-5", "6",     "--target", "0", "0",
                                        "0",     "--fov-deg", "50", "--res", "96",       "80"};
const std::vector<std::string> kRect = {"--light-rect", "-0.5", "-0.5", "3", "1", "0", "0", "0", "1", "0"};

TEST(OcclusionTexturesCli, ExrAndPngMatchTheReportAndTheExactMethod) {
  TempDir d;
  const std::string s = scene(d), out = d.file("ot.exr"), png = d.file("ot.png"), ex = d.file("ex.exr");
  auto r = viscell(with(with({"shadows", s, "--method", "occlusion-textures", "--slices", "16", "--tex-res", "256",
                              "--filter", "sat", "--out", out, "--json"},
                             kView),
                        kRect));
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json j = json::parse(r.out);
  EXPECT_EQ(j["method"], "occlusion-textures");
  const json& o = j["occlusion_textures"];
  EXPECT_EQ(o["slices"], 16);
  EXPECT_EQ(o["tex_res"], 256);
  EXPECT_EQ(o["filter"], "sat");
  EXPECT_EQ(o["fusion"], "probabilistic");
  EXPECT_EQ(o["depth_range"], json::array({2.0, 3.0}));  // occluder and ground, from the light plane
  EXPECT_GT(o["covered_texels"].get<uint64_t>(), 0u);
  EXPECT_EQ(o["projection"], "perspective");  // auto, for a rect light
  EXPECT_EQ(j["auto"]["projection"]["chosen"], "perspective");
  EXPECT_EQ(o["successor_projection"], false);
  EXPECT_EQ(o["receiver_plane"], true);
  EXPECT_NEAR(o["cop_distance"].get<double>(), 0.6, 1e-9);  // ground corners (±3, ±3) at depth 3: 3 / (2·3 − 1)
  for (const char* k : {"view_samples", "slices", "filter", "shade", "write", "total"})
    EXPECT_TRUE(j["timings_ms"].contains(k)) << k;
  auto exact = viscell(with(with({"shadows", s, "--samples", "1024", "--out", ex}, kView), kRect));
  ASSERT_EQ(exact.exit_code, 0) << exact.describe();
  auto a = vis::read_exr(out), b = vis::read_exr(ex);
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  ASSERT_EQ(a->width, 96);
  ASSERT_EQ(a->height, 80);
  ASSERT_EQ(a->channels.size(), 1u);
  EXPECT_EQ(a->channels[0].name, "V");
  const std::vector<float>&va = a->channels[0].f, &vb = b->channels[0].f;
  size_t n = 0, penumbra = 0;
  double sum = 0, worst = 0, hidden = 0;
  for (size_t i = 0; i < va.size(); ++i) {
    ASSERT_EQ(std::isnan(va[i]), std::isnan(vb[i])) << i;  // the same view samples
    if (std::isnan(va[i])) continue;
    ASSERT_GE(va[i], 0.0f);
    ASSERT_LE(va[i], 1.0f);
    ++n, hidden += 1 - va[i];
    penumbra += va[i] > 0.05 && va[i] < 0.95;
    sum += std::abs(va[i] - vb[i]), worst = std::max(worst, double(std::abs(va[i] - vb[i])));
  }
  std::printf("vs exact (N = 1024): mean |dV| %.5f, max %.4f over %zu pixels\n", sum / double(n), worst, n);
  EXPECT_EQ(j["stats"]["view_samples"], n);
  EXPECT_NEAR(j["hidden_fraction"].get<double>(), hidden / double(n), 1e-6);
  EXPECT_GT(penumbra, 50u);
  EXPECT_LT(sum / double(n), 0.003);  // measured 0.0013 (perspective; orthographic 0.0041: the reference test)
  EXPECT_LT(worst, 0.2);
  auto p = viscell(with(with({"shadows", s, "--method", "occlusion-textures", "--out", png, "--quiet"}, kView), kRect));
  ASSERT_EQ(p.exit_code, 0) << p.describe();
  auto img = vis::read_png(png);
  ASSERT_TRUE(img.is_ok()) << img.status().message();
  EXPECT_EQ(img->width, 96);
  EXPECT_EQ(img->height, 80);
}

// Every filter, fusion and projection through the CLI: reported as asked,
// and near the exact method (N = 1024) on the aligned scene; the fusion rules
// order as they must (sum ≤ probabilistic ≤ max per pixel).
TEST(OcclusionTexturesCli, FiltersFusionsProjectionsAgainstTheExactMethod) {
  TempDir d;
  const std::string s = scene(d), ex = d.file("ex.exr");
  auto exact = viscell(with(with({"shadows", s, "--samples", "1024", "--out", ex}, kView), kRect));
  ASSERT_EQ(exact.exit_code, 0) << exact.describe();
  auto ref = vis::read_exr(ex);
  ASSERT_TRUE(ref.is_ok());
  const std::vector<float>& vr = ref->channels[0].f;
  std::vector<float> by_fusion[3];
  for (const char* filter : {"sat", "nbuffers", "mipmap"})
    for (const char* fusion : {"probabilistic", "sum", "max"})
      for (const char* projection : {"orthographic", "perspective"}) {
        if (std::string(filter) != "sat" && std::string(fusion) != "probabilistic") continue;
        const std::string out = d.file(std::string(filter) + fusion + projection + ".exr");
        auto r = viscell(with(with({"shadows", s, "--method", "occlusion-textures", "--filter", filter, "--fusion",
                                    fusion, "--projection", projection, "--out", out, "--json"},
                                   kView),
                              kRect));
        ASSERT_EQ(r.exit_code, 0) << r.describe();
        const json j = json::parse(r.out);
        const json& o = j["occlusion_textures"];
        EXPECT_EQ(o["filter"], filter);
        EXPECT_EQ(o["fusion"], fusion);
        EXPECT_EQ(o["projection"], projection);
        EXPECT_EQ(o["cop_distance"].is_null(), std::string(projection) == "orthographic");
        EXPECT_EQ(o["levels"].get<int>() == 0, std::string(filter) == "sat");
        auto img = vis::read_exr(out);
        ASSERT_TRUE(img.is_ok());
        const std::vector<float>& v = img->channels[0].f;
        double sum = 0;
        size_t n = 0;
        for (size_t i = 0; i < v.size(); ++i)
          if (!std::isnan(v[i])) sum += std::abs(v[i] - vr[i]), ++n;
        std::printf("%s %s %s: mean |dV| vs exact %.5f\n", filter, fusion, projection, sum / double(n));
        EXPECT_LT(sum / double(n), 0.02) << filter << " " << fusion << " " << projection;
        if (std::string(filter) == "sat" && std::string(projection) == "orthographic")
          by_fusion[std::string(fusion) == "probabilistic" ? 0 : std::string(fusion) == "sum" ? 1 : 2] = v;
      }
  size_t n = 0;
  for (size_t i = 0; i < by_fusion[0].size(); ++i) {
    if (std::isnan(by_fusion[0][i])) continue;
    ++n;
    EXPECT_LE(by_fusion[1][i], by_fusion[0][i] + 1e-6) << i;  // 1 − Σo ≤ Π(1 − o)
    EXPECT_LE(by_fusion[0][i], by_fusion[2][i] + 1e-6) << i;  // Π(1 − o) ≤ 1 − max o
  }
  EXPECT_GT(n, 1000u);
}

// --light-sun: a distant square light against the exact method with a rect
// light 1000 units away of the same angular size (its limit).
TEST(OcclusionTexturesCli, SunAgainstAFarRectLight) {
  TempDir d;
  const std::string s = scene(d), out = d.file("sun.exr"), ex = d.file("far.exr");
  // Angular width 2·atan(0.25) = 28.07 deg: at L = 1000 a rect of side 500 centred on (0, 0, 1000).
  auto r = viscell(with({"shadows", s, "--method", "occlusion-textures", "--light-sun", "0", "0", "-1",
                         "28.072486935852954", "--slices", "16", "--tex-res", "256", "--out", out, "--json"},
                        kView));
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json j = json::parse(r.out);
  EXPECT_EQ(j["light"]["kind"], "sun");
  EXPECT_EQ(j["light"]["direction"], json::array({0.0, 0.0, -1.0}));
  EXPECT_EQ(j["occlusion_textures"]["projection"], "orthographic");  // auto, for a distant light
  auto e = viscell(with({"shadows", s, "--samples", "1024", "--light-rect", "-250", "-250", "1000", "500", "0", "0",
                         "0", "500", "0", "--out", ex},
                        kView));
  ASSERT_EQ(e.exit_code, 0) << e.describe();
  auto a = vis::read_exr(out), b = vis::read_exr(ex);
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  const std::vector<float>&va = a->channels[0].f, &vb = b->channels[0].f;
  double sum = 0, worst = 0;
  size_t n = 0, penumbra = 0;
  for (size_t i = 0; i < va.size(); ++i) {
    ASSERT_EQ(std::isnan(va[i]), std::isnan(vb[i])) << i;
    if (std::isnan(va[i])) continue;
    ++n, penumbra += vb[i] > 0.05 && vb[i] < 0.95;
    sum += std::abs(va[i] - vb[i]), worst = std::max(worst, double(std::abs(va[i] - vb[i])));
  }
  std::printf("sun vs far rect (exact, N = 1024): mean |dV| %.5f, max %.4f over %zu pixels\n", sum / double(n), worst,
              n);
  EXPECT_GT(penumbra, 100u);
  EXPECT_LT(sum / double(n), 0.008);
  EXPECT_LT(worst, 0.2);
}

TEST(OcclusionTexturesCli, UsageErrors) {
  TempDir d;
  const std::string s = scene(d);
  const std::vector<std::string> base = with({"shadows", s, "--method", "occlusion-textures"}, kView);
  auto point = viscell(with(base, {"--light-point", "0", "0", "3"}));
  EXPECT_EQ(point.exit_code, 1) << point.describe();
  EXPECT_NE(point.err.find("--light-rect"), std::string::npos) << point.err;
  auto disc = viscell(with(base, {"--light-disc", "0", "0", "3", "0", "0", "-1", "0.5"}));
  EXPECT_EQ(disc.exit_code, 1) << disc.describe();
  auto slices = viscell(with(with(base, kRect), {"--slices", "0"}));
  EXPECT_EQ(slices.exit_code, 1) << slices.describe();
  EXPECT_NE(slices.err.find("--slices"), std::string::npos) << slices.err;
  auto res = viscell(with(with(base, kRect), {"--tex-res", "8"}));
  EXPECT_EQ(res.exit_code, 1) << res.describe();
  EXPECT_NE(res.err.find("--tex-res"), std::string::npos) << res.err;
  auto filter = viscell(with(with(base, kRect), {"--filter", "box"}));
  EXPECT_EQ(filter.exit_code, 1) << filter.describe();
  auto fusion = viscell(with(with(base, kRect), {"--fusion", "mean"}));
  EXPECT_EQ(fusion.exit_code, 1) << fusion.describe();
  const std::vector<std::string> sun = {"--light-sun", "0", "0", "-1", "20"};
  auto sun_exact = viscell(with(with({"shadows", s}, kView), sun));
  EXPECT_EQ(sun_exact.exit_code, 1) << sun_exact.describe();
  EXPECT_NE(sun_exact.err.find("--light-sun"), std::string::npos) << sun_exact.err;
  auto sun_persp = viscell(with(with(base, sun), {"--projection", "perspective"}));
  EXPECT_EQ(sun_persp.exit_code, 1) << sun_persp.describe();
  auto sun_angle = viscell(with(base, {"--light-sun", "0", "0", "-1", "90"}));
  EXPECT_EQ(sun_angle.exit_code, 1) << sun_angle.describe();
  auto two = viscell(with(with(base, sun), kRect));
  EXPECT_EQ(two.exit_code, 1) << two.describe();  // exactly one light
  auto check = viscell(with(with({"check", "shadows", s, "--method", "occlusion-textures"}, kView), kRect));
  EXPECT_EQ(check.exit_code, 1) << check.describe();  // the Embree check compares light samples only
}

}  // namespace
