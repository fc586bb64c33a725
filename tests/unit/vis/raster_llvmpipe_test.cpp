// Tests of the llvmpipe rules of vis/raster.h without a GL driver (tests/gl
// checks them against llvmpipe itself): hand-computed snapping from
// binary32, coverage equal to the gpu rules where both snappings are exact,
// the binary32 plane against the exact plane in long double, and what
// voxelize accepts and refuses under these rules.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "vis/raster.h"
#include "vis/slicemap.h"

namespace {

using geom::Vec3d;
using Tri = std::array<Vec3d, 3>;

std::set<std::pair<int, int>> covered(const vis::TriangleSetup& s, int n) {
  std::set<std::pair<int, int>> c;
  vis::for_each_covered_pixel(s, 0, n - 1, 0, n - 1, [&](int x, int y) { c.insert({x, y}); });
  return c;
}

TEST(RasterLlvmpipe, SnapsTheBinary32CoordinateToNearestEven) {
  // x = 0.5 + 1.5/256 − 2^-40: the double snaps to 129/256 (below the tie),
  // binary32 rounds x to 0.505859375 exactly, (x − 0.5)·256 = 1.5 ties to 2:
  // 128 + 2 = 130 in the gpu rules' 16.8 frame.
  const double x = 0.5 + 1.5 / 256 - std::ldexp(1.0, -40);
  const Tri t = {Vec3d{x, 0.1, 0}, Vec3d{x + 10, 0.1, 0}, Vec3d{x, 10.1, 0}};
  vis::TriangleSetup gpu, lp;
  vis::LlvmpipePlane plane;
  ASSERT_EQ(vis::setup_triangle(t, gpu), vis::SetupResult::kOk);
  ASSERT_EQ(vis::setup_triangle_llvmpipe(t, lp, plane), vis::SetupResult::kOk);
  EXPECT_EQ(std::min({gpu.X[0], gpu.X[1], gpu.X[2]}), 129);
  EXPECT_EQ(std::min({lp.X[0], lp.X[1], lp.X[2]}), 130);
}

TEST(RasterLlvmpipe, CoverageEqualsGpuRulesOnTheFixedGrid) {
  // Vertices on the 1/256 grid are exact in binary32 and in 16.8: both rules
  // snap them to themselves and must cover the same samples, ties included.
  for (uint64_t seed = 0; seed < 300; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<int> q(-512, 40 * 256);
    // Quarter pixels half of the time: many edges through sample points.
    const int step = seed % 2 ? 64 : 1;
    Tri t;
    for (auto& p : t) p = {double(q(rng) / step * step) / 256, double(q(rng) / step * step) / 256, 1.0};
    vis::TriangleSetup gpu, lp;
    vis::LlvmpipePlane plane;
    const auto rg = vis::setup_triangle(t, gpu);
    const auto rl = vis::setup_triangle_llvmpipe(t, lp, plane);
    ASSERT_EQ(rg, rl);
    if (rg != vis::SetupResult::kOk) continue;
    EXPECT_EQ(covered(gpu, 40), covered(lp, 40));
  }
}

TEST(RasterLlvmpipe, Binary32PlaneIsCloseToTheExactPlane) {
  for (uint64_t seed = 0; seed < 200; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 64), z(0, 256);
    Tri t;
    for (auto& p : t) p = {u(rng), u(rng), z(rng)};
    vis::TriangleSetup s;
    vis::LlvmpipePlane plane;
    if (vis::setup_triangle_llvmpipe(t, s, plane) != vis::SetupResult::kOk) continue;
    // The exact plane through the binary32 vertices, in long double.
    long double x[3], y[3], w[3];
    for (int i = 0; i < 3; ++i) x[i] = float(t[i][0]), y[i] = float(t[i][1]), w[i] = float(t[i][2]);
    const long double D = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
    if (std::fabs(double(D)) < 1) continue;  // thin triangles amplify binary32 rounding
    const long double gx = ((w[1] - w[0]) * (y[2] - y[0]) - (w[2] - w[0]) * (y[1] - y[0])) / D;
    const long double gy = ((x[1] - x[0]) * (w[2] - w[0]) - (x[2] - x[0]) * (w[1] - w[0])) / D;
    const double scale = 1 + std::fabs(double(gx)) * 64 + std::fabs(double(gy)) * 64 + 256;
    for (auto [px, py] : {std::pair{3, 5}, std::pair{30, 40}, std::pair{63, 1}}) {
      const long double exact = w[0] + gx * (px + 0.5L - x[0]) + gy * (py + 0.5L - y[0]);
      EXPECT_NEAR(double(plane.at(px, py)), double(exact), 1e-5 * scale);
    }
  }
}

TEST(RasterLlvmpipe, VoxelizeRefusesWhatWasNotMeasured) {
  geom::Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 1}};
  m.triangles = {{0, 1, 2}};
  vis::GridSpec g = vis::grid_around(m, {8, 8, 8});
  vis::VoxelizeOptions o;
  o.rules = vis::RasterRules::kLlvmpipe;
  o.mode = vis::VoxelMode::kConservativeSurface;
  EXPECT_EQ(vis::voxelize(m, g, o).status().error(), geom::Error::kUnsupported);
  o.mode = vis::VoxelMode::kSurface;
  EXPECT_TRUE(vis::voxelize(m, g, o).is_ok());
  // 8193 pixels from the grid's origin: beyond llvmpipe's viewport in the harness.
  vis::GridSpec far = g;
  far.min = {-1024.125, 0, 0};
  far.max = {-1023.125, 1, 1};
  EXPECT_EQ(vis::voxelize(m, far, o).status().error(), geom::Error::kInvalidArgument);
  vis::GridSpec persp;
  persp.perspective = true;
  persp.eye = {0.3, 0.3, -5};
  persp.target = {0.3, 0.3, 0};
  persp.fov_deg = 40;
  persp.near = 1;
  persp.far = 10;
  persp.res = {8, 8, 8};
  EXPECT_TRUE(vis::voxelize(m, persp, o).is_ok());
  // The eye inside the triangle's plane span: a piece clipped at near/1024 projects far beyond 8192 pixels.
  persp.eye = {0.2, 0.2, 0.5};
  persp.target = {0.2, 0.2, 2};
  persp.near = 0.01;  // clip plane at 1e-5: the clipped piece's corners project ~10^5 pixels out
  EXPECT_EQ(vis::voxelize(m, persp, o).status().error(), geom::Error::kInvalidArgument);
}

}  // namespace
