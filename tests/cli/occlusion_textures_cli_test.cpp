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
#include "test_files.h"
#include "test_paths.h"
#include "vis/image_io.h"

namespace {

using nlohmann::json;
using testing_files::TempDir;

testing_cmd::CommandResult viscell(std::vector<std::string> args) {
  args.insert(args.begin(), testing_paths::viscell());
  return testing_cmd::run_command(args, testing_cmd::with_timeout(120));
}

// A ground square [-3, 3]² at z = 0 and an occluder [-0.5, 0.5]² at z = 1, both facing up.
std::string scene(const TempDir& d) {
  const std::string path = d.file("scene.obj");
  testing_files::write_bytes(path,
                             "v -3 -3 0\nv 3 -3 0\nv 3 3 0\nv -3 3 0\n"
                             "v -0.5 -0.5 1\nv 0.5 -0.5 1\nv 0.5 0.5 1\nv -0.5 0.5 1\n"
                             "f 1 2 3\nf 1 3 4\nf 5 6 7\nf 5 7 8\n");
  return path;
}

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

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
  for (const char* k : {"view_samples", "slices", "sat", "shade", "write", "total"})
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
  EXPECT_LT(sum / double(n), 0.008);  // measured 0.0041 (the slicing's bias: the reference test)
  EXPECT_LT(worst, 0.2);              // measured 0.123
  auto p = viscell(with(with({"shadows", s, "--method", "occlusion-textures", "--out", png, "--quiet"}, kView), kRect));
  ASSERT_EQ(p.exit_code, 0) << p.describe();
  auto img = vis::read_png(png);
  ASSERT_TRUE(img.is_ok()) << img.status().message();
  EXPECT_EQ(img->width, 96);
  EXPECT_EQ(img->height, 80);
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
  auto filter = viscell(with(with(base, kRect), {"--filter", "mipmap"}));
  EXPECT_EQ(filter.exit_code, 1) << filter.describe();  // not implemented yet
  auto check = viscell(with(with({"check", "shadows", s, "--method", "occlusion-textures"}, kView), kRect));
  EXPECT_EQ(check.exit_code, 1) << check.describe();  // the Embree check compares light samples only
}

}  // namespace
