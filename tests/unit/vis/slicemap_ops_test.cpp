// Tests of vis/slicemap_ops.h against the naive references of
// tests/support/slicemap_brute_force.h (one voxel at a time), on random
// grids of word-boundary sizes and on voxelized real and generated meshes,
// and against closed forms (sphere volume and area, the 4034 directions).
#include "vis/slicemap_ops.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numeric>
#include <random>
#include <set>
#include <tuple>

#include "geom/io.h"
#include "slicemap_brute_force.h"
#include "test_meshes.h"
#include "test_paths.h"

namespace {

using geom::Vec3d;

vis::GridSpec grid(std::array<int, 3> res, int axis = 2, Vec3d lo = {0, 0, 0}, Vec3d hi = {1, 1, 1}) {
  vis::GridSpec g;
  g.min = lo;
  g.max = hi;
  g.res = res;
  g.axis = axis;
  return g;
}

// Sizes around the 64-bit words and the halving: 1, 2^k − 1, 2^k, 2^k + 1.
const std::vector<std::array<int, 3>> kSizes = {{1, 1, 1},   {3, 5, 63}, {4, 4, 64}, {5, 3, 65},  {2, 7, 127},
                                                {7, 2, 129}, {9, 9, 1},  {6, 5, 33}, {3, 3, 200}, {1, 8, 128}};

std::vector<uint8_t> dense_of(const vis::DensityMap& d) { return d.to_dense(); }

// Both builds of the kernel (baseline x86-64 and, where the CPU has it, AVX2).
TEST(SlicemapDensity, EqualsTheSumOfEightVoxelsOnRandomGrids) {
  for (bool avx2 : {false, true}) {
    if (!vis::detail::use_avx2_density(avx2)) continue;  // no AVX2 here: the baseline only
    uint32_t seed = 1;
    for (const auto& res : kSizes)
      for (int axis = 0; axis < 3; ++axis)
        for (double p : {0.5, 0.97}) {
          const vis::Slicemap s = brute::random_slicemap(grid(res, axis), p, seed++);
          auto d = vis::density_map(s);
          ASSERT_TRUE(d.is_ok()) << d.status().message();
          const std::vector<uint8_t> want = brute::density(s);
          ASSERT_EQ(dense_of(*d), want) << "res " << res[0] << "x" << res[1] << "x" << res[2] << " axis " << axis
                                        << " avx2 " << avx2;
          EXPECT_EQ(d->sum(), s.count_set());
          const auto r = d->res();
          EXPECT_EQ(r[0], (res[0] + 1) / 2);
          EXPECT_EQ(r[2], (res[2] + 1) / 2);
        }
  }
  vis::detail::use_avx2_density(__builtin_cpu_supports("avx2"));  // back to the default
}

TEST(SlicemapDensity, AllBitsSetGivesEightInsideAndFewerOnOddBorders) {
  vis::Slicemap s = brute::random_slicemap(grid({5, 4, 129}), 1.0, 3);
  ASSERT_EQ(s.count_set(), 5u * 4 * 129);
  auto d = vis::density_map(s);
  ASSERT_TRUE(d.is_ok());
  EXPECT_EQ(d->voxel(0, 0, 0), 8);
  EXPECT_EQ(d->voxel(2, 1, 63), 4);  // x = 4 is the last layer: 1 × 2 × 2
  EXPECT_EQ(d->voxel(2, 1, 64), 2);  // and z = 128 too: 1 × 2 × 1
  EXPECT_EQ(dense_of(*d), brute::density(s));
}

TEST(SlicemapDensity, EqualsTheNaiveSumOnVoxelizedRealMeshes) {
  for (const char* rel : {"cad/spot.obj", "scans/bunny-closed.off"}) {
    auto mesh = geom::read_mesh(testing_paths::shared(rel));
    ASSERT_TRUE(mesh.is_ok()) << rel << ": " << mesh.status().message();
    for (int axis : {0, 2}) {
      const vis::GridSpec g = vis::grid_around(*mesh, {65, 70, 129}, axis);
      auto s = vis::voxelize(*mesh, g);
      ASSERT_TRUE(s.is_ok());
      auto d = vis::density_map(*s);
      ASSERT_TRUE(d.is_ok());
      EXPECT_EQ(dense_of(*d), brute::density(*s)) << rel << " axis " << axis;
    }
  }
}

// A wall 0.3 voxels thick between voxel centres: solid mode loses it (the
// thesis' remark), conservative-solid keeps it, and so do its density and volume.
TEST(SlicemapDensity, ThinWallsSurviveInConservativeModes) {
  const geom::Mesh wall = test_meshes::box({0.2, 0.2, 0.501}, {0.6, 0.6, 0.3 / 32});
  const vis::GridSpec g = grid({32, 32, 32});
  vis::VoxelizeOptions opt;
  auto solid = vis::voxelize(wall, g, opt);
  opt.mode = vis::VoxelMode::kConservativeSolid;
  auto cons = vis::voxelize(wall, g, opt);
  ASSERT_TRUE(solid.is_ok() && cons.is_ok());
  EXPECT_EQ(solid->count_set(), 0u);
  EXPECT_GE(cons->count_set(), 19u * 19);  // the wall's columns, at least one cell each
  auto d = vis::density_map(*cons);
  ASSERT_TRUE(d.is_ok());
  EXPECT_EQ(d->sum(), cons->count_set());
  EXPECT_GT(vis::slicemap_volume(*cons), 0.6 * 0.6 * 0.3 / 32);  // an overestimate, never zero
}

TEST(SlicemapDensity, LocalSlicingIsRefused) {
  const geom::Mesh m = test_meshes::unit_cube();
  vis::VoxelizeOptions opt;
  opt.slicing = vis::Slicing::kLocal;
  auto s = vis::voxelize(m, vis::grid_around(m, {8, 8, 8}), opt);
  ASSERT_TRUE(s.is_ok());
  auto d = vis::density_map(*s);
  ASSERT_FALSE(d.is_ok());
  EXPECT_EQ(d.status().error(), geom::Error::kUnsupported);
}

TEST(SlicemapDensity, DyadicBoxFilterEqualsBlockSums) {
  uint32_t seed = 100;
  for (const auto& res : {std::array<int, 3>{9, 17, 130}, std::array<int, 3>{16, 16, 64}, std::array<int, 3>{5, 1, 33}})
    for (int levels = 1; levels <= 3; ++levels) {
      const vis::Slicemap s = brute::random_slicemap(grid(res, 1), 0.6, seed++);
      auto b = vis::box_density(s, levels);
      ASSERT_TRUE(b.is_ok());
      const std::vector<uint32_t> want = brute::box_sum(s, levels);
      ASSERT_EQ(b->values.size(), want.size());
      for (size_t i = 0; i < want.size(); ++i) ASSERT_EQ(b->values[i], want[i]) << "levels " << levels << " at " << i;
    }
  EXPECT_FALSE(vis::box_density(brute::random_slicemap(grid({4, 4, 4}), 0.5, 1), 0).is_ok());
}

// Every gradient the 6-neighbour kernel can produce, (gx, gy, gz) ∈ [−8, 8]³ \ 0,
// made by a 3×3×3 density map around its centre; the directions counted exactly
// (gradients reduced by their gcd) are the thesis' 4034.
TEST(SlicemapNormals, TheKernelGivesTheThesisDirectionCount) {
  std::set<std::array<int, 3>> directions;
  int checked = 0;
  for (int gx = -8; gx <= 8; ++gx)
    for (int gy = -8; gy <= 8; ++gy)
      for (int gz = -8; gz <= 8; ++gz) {
        if (gx == 0 && gy == 0 && gz == 0) continue;
        vis::DensityMap d(grid({6, 6, 6}), 3, 3, 3);
        auto set = [&](int i, int j, int k, int value) { d.column(i, j)[0] |= uint64_t(value) << (4 * k); };
        const int g[3] = {gx, gy, gz};
        for (int a = 0; a < 3; ++a) {
          int hi[3] = {1, 1, 1}, lo[3] = {1, 1, 1};
          hi[a] = 2;
          lo[a] = 0;
          set(hi[0], hi[1], hi[2], std::max(g[a], 0));
          set(lo[0], lo[1], lo[2], std::max(-g[a], 0));
        }
        const auto got = vis::density_gradient(d, 1, 1, 1);
        ASSERT_EQ(got, (std::array<int, 3>{gx, gy, gz}));
        const Vec3d n = vis::density_normal(d, 1, 1, 1);
        const double len = std::sqrt(double(gx * gx + gy * gy + gz * gz));
        for (int a = 0; a < 3; ++a) ASSERT_NEAR(n[a], -g[a] / len, 1e-15);
        const int c = std::gcd(std::gcd(std::abs(gx), std::abs(gy)), std::abs(gz));
        directions.insert({gx / c, gy / c, gz / c});
        ++checked;
      }
  EXPECT_EQ(checked, 17 * 17 * 17 - 1);
  EXPECT_EQ(directions.size(), 4034u);
}

// On a voxelized sphere the density normals point away from the centre.
TEST(SlicemapNormals, PointOutwardOnASphere) {
  const geom::Mesh m = test_meshes::icosphere(4);
  const vis::GridSpec g = grid({96, 96, 96}, 2, {-1.1, -1.1, -1.1}, {1.1, 1.1, 1.1});
  auto s = vis::voxelize(m, g);
  ASSERT_TRUE(s.is_ok());
  auto d = vis::density_map(*s);
  ASSERT_TRUE(d.is_ok());
  const std::vector<float> normals = vis::density_normals(*d);
  const auto r = d->res();
  double sum_angle = 0, max_angle = 0;
  int n = 0;
  for (int i = 0; i < r[0]; ++i)
    for (int j = 0; j < r[1]; ++j)
      for (int k = 0; k < r[2]; ++k) {
        const int v = d->voxel(i, j, k);
        if (v == 0 || v == 8) continue;  // boundary cells only
        const float* nn = &normals[((size_t(i) * r[1] + j) * r[2] + k) * 3];
        if (nn[0] == 0 && nn[1] == 0 && nn[2] == 0) continue;
        Vec3d c{-1.1 + (i + 0.5) * 2.2 / r[0], -1.1 + (j + 0.5) * 2.2 / r[1], -1.1 + (k + 0.5) * 2.2 / r[2]};
        const double cl = geom::norm(c);
        const double cosang = (nn[0] * c[0] + nn[1] * c[1] + nn[2] * c[2]) / cl;
        const double ang = std::acos(std::clamp(cosang, -1.0, 1.0)) * 180 / geom::kPi;
        sum_angle += ang;
        max_angle = std::max(max_angle, ang);
        ++n;
      }
  ASSERT_GT(n, 1000);
  std::printf("sphere 96^3 (density 48^3): %d boundary cells, normal error mean %.2f deg, max %.2f deg\n", n,
              sum_angle / n, max_angle);
  // Measured 10.6° mean, 25.1° max: the integer gradients of a 2×2×2 box filter.
  EXPECT_LT(sum_angle / n, 12.0);
  EXPECT_LT(max_angle, 30.0);
}

TEST(SlicemapMorphology, EqualsTheNaiveKernelOnRandomGrids) {
  uint32_t seed = 7;
  const std::vector<std::array<int, 3>> radii = {{0, 0, 0}, {1, 0, 0},  {0, 1, 0}, {0, 0, 1}, {1, 2, 3},
                                                 {2, 2, 2}, {0, 0, 70}, {5, 0, 0}, {3, 1, 64}};
  for (const auto& res : {std::array<int, 3>{6, 5, 130}, std::array<int, 3>{3, 7, 63}, std::array<int, 3>{4, 4, 1},
                          std::array<int, 3>{5, 6, 65}})
    for (int axis = 0; axis < 3; ++axis)
      for (const auto& rad : radii)
        for (bool erode : {true, false}) {
          const vis::Slicemap s = brute::random_slicemap(grid(res, axis), erode ? 0.9 : 0.08, seed++);
          auto got = vis::morphology(s, erode ? vis::MorphOp::kErode : vis::MorphOp::kDilate, rad);
          ASSERT_TRUE(got.is_ok());
          const std::vector<uint8_t> dense = got->to_dense();
          ASSERT_EQ(dense, brute::morphology(s, erode, rad))
              << (erode ? "erode" : "dilate") << " r " << rad[0] << "," << rad[1] << "," << rad[2] << " res " << res[0]
              << "x" << res[1] << "x" << res[2] << " axis " << axis;
          // Nothing past the column's depth.
          EXPECT_EQ(got->count_set(), uint64_t(std::count(dense.begin(), dense.end(), 1)));
        }
}

// Kernels larger than the grid: erosion empties it, dilation fills it when any voxel is set.
TEST(SlicemapMorphology, KernelsLargerThanTheGrid) {
  for (int axis = 0; axis < 3; ++axis) {
    const vis::Slicemap s = brute::random_slicemap(grid({3, 4, 70}, axis), 0.95, 90 + axis);
    for (bool erode : {true, false}) {
      auto got = vis::morphology(s, erode ? vis::MorphOp::kErode : vis::MorphOp::kDilate, {5, 6, 100});
      ASSERT_TRUE(got.is_ok());
      EXPECT_EQ(got->to_dense(), brute::morphology(s, erode, {5, 6, 100}));
      EXPECT_EQ(got->count_set(), erode ? 0u : 3u * 4 * 70);
    }
  }
  vis::Slicemap full = brute::random_slicemap(grid({4, 4, 128}), 1.0, 1);
  auto e = vis::morphology(full, vis::MorphOp::kErode, {0, 0, 1});
  EXPECT_EQ(e->count_set(), 4u * 4 * 126);  // a full column loses its two end cells
  EXPECT_FALSE(vis::morphology(full, vis::MorphOp::kErode, {0, -1, 0}).is_ok());
}

TEST(SlicemapMorphology, SameBitsForAnyThreadCount) {
  const vis::Slicemap s = brute::random_slicemap(grid({40, 33, 200}), 0.7, 11);
  std::vector<uint8_t> one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = vis::morphology(s, vis::MorphOp::kErode, {1, 2, 3})->to_dense();
  }
  two = vis::morphology(s, vis::MorphOp::kErode, {1, 2, 3})->to_dense();
  EXPECT_EQ(one, two);
}

TEST(SlicemapCsg, EqualsVoxelwiseBooleansAndIdenticalMeshesCancel) {
  const vis::GridSpec g = grid({17, 9, 130}, 0);
  const vis::Slicemap a = brute::random_slicemap(g, 0.5, 21), b = brute::random_slicemap(g, 0.5, 22);
  const auto da = a.to_dense(), db = b.to_dense();
  for (vis::CsgOp op : {vis::CsgOp::kUnion, vis::CsgOp::kIntersection, vis::CsgOp::kDifference, vis::CsgOp::kXor}) {
    auto c = vis::combine(a, b, op);
    ASSERT_TRUE(c.is_ok());
    const auto dc = c->to_dense();
    for (size_t i = 0; i < dc.size(); ++i) {
      const bool x = da[i], y = db[i];
      const bool want = op == vis::CsgOp::kUnion          ? (x || y)
                        : op == vis::CsgOp::kIntersection ? (x && y)
                        : op == vis::CsgOp::kDifference   ? (x && !y)
                                                          : (x != y);
      ASSERT_EQ(dc[i], want ? 1 : 0) << vis::to_string(op) << " at " << i;
    }
  }
  auto mesh = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  ASSERT_TRUE(mesh.is_ok());
  const vis::GridSpec gm = vis::grid_around(*mesh, {64, 64, 64});
  auto s1 = vis::voxelize(*mesh, gm), s2 = vis::voxelize(*mesh, gm);
  ASSERT_TRUE(s1.is_ok() && s2.is_ok());
  EXPECT_EQ(vis::combine(*s1, *s2, vis::CsgOp::kDifference)->count_set(), 0u);
  EXPECT_EQ(vis::combine(*s1, *s2, vis::CsgOp::kXor)->count_set(), 0u);
  EXPECT_EQ(vis::combine(*s1, *s2, vis::CsgOp::kUnion)->count_set(), s1->count_set());
  vis::GridSpec other = gm;
  other.res = {64, 64, 65};
  auto s3 = vis::voxelize(*mesh, other);
  EXPECT_EQ(vis::combine(*s1, *s3, vis::CsgOp::kUnion).status().error(), geom::Error::kInvalidArgument);
}

// Sphere of radius 1 (icosphere level 5): volume and area of the mesh itself
// as the reference (the icosphere is inscribed, slightly under 4π/3 and 4π).
TEST(SlicemapMeasures, VolumeAndAreaConvergeOnASphereAndABox) {
  const geom::Mesh sphere = test_meshes::icosphere(5);
  double vol = 0, area = 0;
  for (const auto& t : sphere.triangles) {
    const Vec3d &a = sphere.positions[t[0]], &b = sphere.positions[t[1]], &c = sphere.positions[t[2]];
    vol += geom::dot(a, geom::cross(b, c)) / 6;
    area += geom::norm(geom::cross(geom::sub(b, a), geom::sub(c, a))) / 2;
  }
  for (int n : {64, 128}) {
    const vis::GridSpec g = grid({n, n, n}, 2, {-1.05, -1.05, -1.05}, {1.05, 1.05, 1.05});
    auto s = vis::voxelize(sphere, g);
    ASSERT_TRUE(s.is_ok());
    const double v = vis::slicemap_volume(*s);
    auto a = vis::slicemap_surface_area(*s);
    ASSERT_TRUE(a.is_ok());
    EXPECT_NEAR(v / vol, 1.0, 0.01) << n;
    const double area_error = std::fabs(*a / area - 1);
    EXPECT_LT(area_error, 0.03) << n << ": " << *a << " vs " << area;
    std::printf("sphere %d^3: volume error %.2e, area error %.2e\n", n, v / vol - 1, *a / area - 1);
  }
  // An axis-aligned box: the volume is exact; the area loses (2 − √2)·h per unit length of edge
  // (edge voxels see a diagonal normal), an O(h) bias: halving h halves the error.
  const geom::Mesh box = test_meshes::box({0.1, 0.2, 0.3}, {0.5, 0.4, 0.2});
  const double box_area = 2 * (0.5 * 0.4 + 0.5 * 0.2 + 0.4 * 0.2);
  std::vector<double> box_errors;
  for (int n : {50, 100}) {
    auto s = vis::voxelize(box, grid({n, n, n}, 1));
    ASSERT_TRUE(s.is_ok());
    EXPECT_NEAR(vis::slicemap_volume(*s), 0.5 * 0.4 * 0.2, 1e-12);
    auto a = vis::slicemap_surface_area(*s);
    ASSERT_TRUE(a.is_ok());
    const double edge_loss = (2 - std::sqrt(2.0)) * (1.0 / n) * 4 * (0.5 + 0.4 + 0.2);
    EXPECT_NEAR(*a, box_area - edge_loss, 0.15 * edge_loss) << n;
    box_errors.push_back(std::fabs(*a / box_area - 1));
  }
  EXPECT_LT(box_errors[1], 0.6 * box_errors[0]);
}

TEST(SlicemapQueries, FirstCrossingEqualsTheEarliestVoxelEntry) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> coord(-0.3, 1.3);
  for (const auto& res : {std::array<int, 3>{7, 5, 9}, std::array<int, 3>{4, 4, 70}})
    for (int axis = 0; axis < 3; ++axis) {
      const vis::Slicemap s = brute::random_slicemap(grid(res, axis, {-1, 0, 2}, {1, 3, 3}), 0.3, 40 + axis);
      for (int q = 0; q < 300; ++q) {
        const Vec3d a{-1 + 2 * coord(rng), 3 * coord(rng), 2 + coord(rng)};
        const Vec3d b{-1 + 2 * coord(rng), 3 * coord(rng), 2 + coord(rng)};
        auto c = vis::first_crossing(s, a, b);
        ASSERT_TRUE(c.is_ok());
        const double want = brute::first_crossing_t(s, a, b);
        if (!std::isfinite(want)) {
          EXPECT_FALSE(c->hit) << "t " << c->t;
          continue;
        }
        ASSERT_TRUE(c->hit) << "want t " << want;
        EXPECT_NEAR(c->t, want, 1e-12);
        EXPECT_EQ(c->start_inside, vis::inside(s, a));
      }
    }
}

TEST(SlicemapQueries, InsideAgreesWithTheVoxelOfThePoint) {
  const vis::Slicemap s = brute::random_slicemap(grid({9, 8, 67}, 1, {0, 0, 0}, {9, 8, 67}), 0.5, 77);
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 8; ++j)
      for (int k = 0; k < 67; ++k) ASSERT_EQ(vis::inside(s, {i + 0.5, j + 0.5, k + 0.5}), s.voxel(i, j, k));
  EXPECT_FALSE(vis::inside(s, {-0.5, 1, 1}));
  EXPECT_FALSE(vis::inside(s, {1, 1, 67.5}));
}

TEST(SlicemapQueries, FilledCellsBeforeCountsTheBitsBelowThePointsCell) {
  const vis::Slicemap s = brute::random_slicemap(grid({3, 4, 150}, 2, {0, 0, 0}, {3, 4, 150}), 0.4, 78);
  std::vector<geom::Vec3d> pts;
  std::vector<int> want;
  for (int u = 0; u < 3; ++u)
    for (int v = 0; v < 4; ++v) {
      int count = 0;
      for (int k = 0; k < 150; ++k) {
        EXPECT_EQ(vis::filled_cells_before(s, {u + 0.5, v + 0.5, k + 0.5}), count);
        pts.push_back({u + 0.5, v + 0.5, k + 0.5});
        want.push_back(count);
        count += s.voxel(u, v, k);
      }
      EXPECT_EQ(vis::filled_cells_before(s, {u + 0.5, v + 0.5, 151}), count);
      EXPECT_EQ(vis::filled_cells_before(s, {u + 0.5, v + 0.5, -1}), 0);
    }
  EXPECT_EQ(vis::filled_cells_before(s, pts), want);  // the batch form, over threads
}

}  // namespace
