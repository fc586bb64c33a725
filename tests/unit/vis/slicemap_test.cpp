// Tests of vis/slicemap.h against brute force: point-in-convex-polyhedron
// classification of every voxel centre, box/cell overlap for conservative
// modes, bit-level identities between modes, thread and tile independence.
#include "vis/slicemap.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <map>
#include <random>

#include "geom/vec.h"
#include "test_meshes.h"
#include "vis/image_io.h"

namespace {

using geom::Vec3d;

// Brute force for a convex closed mesh: +1 inside, 0 outside, -1 within `tol` of a face plane.
int classify_convex(const geom::Mesh& m, const Vec3d& q, double tol) {
  int res = 1;
  for (auto& t : m.triangles) {
    const Vec3d &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    const Vec3d n = geom::cross(geom::sub(b, a), geom::sub(c, a));
    const double d = geom::dot(n, geom::sub(q, a)) / geom::norm(n);
    if (std::fabs(d) <= tol) res = -1;
    else if (d > 0) return 0;  // outward normals (counter-clockwise faces)
  }
  return res;
}

vis::GridSpec grid(Vec3d lo, Vec3d hi, std::array<int, 3> res, int axis = 2) {
  vis::GridSpec g;
  g.min = lo;
  g.max = hi;
  g.res = res;
  g.axis = axis;
  return g;
}

vis::Slicemap run(const geom::Mesh& m, const vis::GridSpec& g, vis::VoxelMode mode, vis::RasterRules rules,
                  vis::VoxelizeStats* st = nullptr, int tile = 0) {
  vis::VoxelizeOptions o;
  o.mode = mode;
  o.rules = rules;
  o.tile_size = tile;
  auto r = vis::voxelize(m, g, o, st);
  EXPECT_TRUE(r.is_ok()) << r.status().to_string();
  return std::move(r).value();
}

// Every voxel of a solid voxelization of a convex mesh against brute force.
// Exact rules: no mismatch away from ties. gpu rules: each mismatch's column
// centre lies within snapping distance (2/256 pixel, generous for 1/512) of
// a projected edge.
void check_convex_solid(const geom::Mesh& m, const vis::GridSpec& g, vis::RasterRules rules,
                        int* mismatches = nullptr) {
  auto sm = run(m, g, vis::VoxelMode::kSolid, rules);
  const double tol = 1e-9 * (1 + std::fabs(g.min[0]) + std::fabs(g.max[0]));
  int bad = 0, inside = 0;
  for (int i = 0; i < g.res[0]; ++i)
    for (int j = 0; j < g.res[1]; ++j)
      for (int k = 0; k < g.res[2]; ++k) {
        const int c = classify_convex(m, g.center(i, j, k), tol);
        if (c < 0) continue;
        inside += c;
        if (bool(c) == sm.voxel(i, j, k)) continue;
        ++bad;
        ASSERT_EQ(rules, vis::RasterRules::kGpu) << "exact rules mismatch at " << i << " " << j << " " << k;
        // Distance of the column centre to the nearest projected edge, in pixels.
        auto im = g.to_image(i, j, k);
        const double px = im[0] + 0.5, py = im[1] + 0.5;
        double best = 1e300;
        for (auto& t : m.triangles)
          for (int e = 0; e < 3; ++e) {
            Vec3d a = g.to_grid_space(m.positions[t[e]]), b = g.to_grid_space(m.positions[t[(e + 1) % 3]]);
            const double dx = b[0] - a[0], dy = b[1] - a[1], L2 = dx * dx + dy * dy;
            double s = L2 > 0 ? ((px - a[0]) * dx + (py - a[1]) * dy) / L2 : 0;
            s = std::clamp(s, 0.0, 1.0);
            best = std::min(best, std::hypot(px - a[0] - s * dx, py - a[1] - s * dy));
          }
        if (best <= 2.0 / 256) continue;
        // Otherwise the centre must lie within snapping distance of the surface
        // in depth: |crossing − centre| ≤ |∇z| · 2/256 for a triangle covering the column.
        bool near_surface = false;
        const double cz = im[2] + 0.5;
        for (auto& t : m.triangles) {
          std::array<Vec3d, 3> v{g.to_grid_space(m.positions[t[0]]), g.to_grid_space(m.positions[t[1]]),
                                 g.to_grid_space(m.positions[t[2]])};
          vis::TriangleSetup st;
          if (vis::setup_triangle(v, st) != vis::SetupResult::kOk) continue;
          bool covered = false;
          vis::for_each_covered_pixel(st, im[0], im[0], im[1], im[1], [&](int, int) { covered = true; });
          if (!covered) continue;
          const double d = vis::depth_at_pixel(st, im[0], im[1]);
          if (std::fabs(d - cz) <= (std::fabs(st.plane.gx) + std::fabs(st.plane.gy) + 1) * (2.0 / 256))
            near_surface = true;
        }
        EXPECT_TRUE(near_surface) << "gpu mismatch away from an edge and the surface at " << i << " " << j << " " << k
                                  << " (edge distance " << best << " px)";
      }
  EXPECT_GT(inside, 0);
  if (mismatches) *mismatches = bad;
}

TEST(Slicemap, AxisAlignedBoxSolidAllModes) {
  auto m = test_meshes::box_between({0.13, 0.21, 0.37}, {0.71, 0.83, 0.64});
  auto g = grid({0, 0, 0}, {1, 1, 1}, {20, 20, 20});
  for (auto rules : {vis::RasterRules::kGpu, vis::RasterRules::kExact}) {
    SCOPED_TRACE(int(rules));
    check_convex_solid(m, g, rules);
    // Conservative surface: cells whose closed box meets the box's boundary.
    auto cs = run(m, g, vis::VoxelMode::kConservativeSurface, rules);
    auto csol = run(m, g, vis::VoxelMode::kConservativeSolid, rules);
    auto inter = run(m, g, vis::VoxelMode::kInterior, rules);
    auto sol = run(m, g, vis::VoxelMode::kSolid, rules);
    for (int i = 0; i < 20; ++i)
      for (int j = 0; j < 20; ++j)
        for (int k = 0; k < 20; ++k) {
          const int idx[3] = {i, j, k};
          bool overlap = true, strictly_inside = true;
          for (int a = 0; a < 3; ++a) {
            const double lo = idx[a] * 0.05, hi = (idx[a] + 1) * 0.05;
            const double blo = m.positions[0][a], bhi = m.positions[7][a];
            if (hi < blo || lo > bhi) overlap = false;
            if (!(lo > blo && hi < bhi)) strictly_inside = false;
          }
          const bool want = overlap && !strictly_inside;
          ASSERT_EQ(cs.voxel(i, j, k), want) << i << " " << j << " " << k;
          ASSERT_EQ(csol.voxel(i, j, k), sol.voxel(i, j, k) || want);
          ASSERT_EQ(inter.voxel(i, j, k), sol.voxel(i, j, k) && !want);
        }
  }
}

TEST(Slicemap, RotatedCubesGpuAndExact) {
  auto cube = test_meshes::box_between({-1, -1, -1}, {1, 1, 1});
  int gpu_mismatch_total = 0;
  for (int it = 0; it < 6; ++it) {
    std::mt19937_64 rng(300 + it);
    SCOPED_TRACE(it);
    std::uniform_real_distribution<double> A(0, 6.283);
    auto m = test_meshes::transformed(cube, test_meshes::rotation(A(rng), A(rng), A(rng)), {0.03, -0.02, 0.01}, 0.8);
    std::array<int, 3> res{24 + it, 20, 28 - it};  // non-cubic
    auto g = grid({-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5}, res, it % 3);
    check_convex_solid(m, g, vis::RasterRules::kExact);
    int mm = 0;
    check_convex_solid(m, g, vis::RasterRules::kGpu, &mm);
    gpu_mismatch_total += mm;
  }
  RecordProperty("gpu_mismatches", gpu_mismatch_total);
}

TEST(Slicemap, FarFromOriginAndTiny) {
  auto cube = test_meshes::box_between({-1, -1, -1}, {1, 1, 1});
  auto R = test_meshes::rotation(0.3, 0.7, 1.1);
  for (double scale : {1e-5, 1.0}) {
    const Vec3d off = scale == 1.0 ? Vec3d{1e5, -2e5, 3e5} : Vec3d{0.001, 0.002, -0.003};
    SCOPED_TRACE(scale);
    auto m = test_meshes::transformed(cube, R, off, 0.9 * scale);
    auto g = grid({off[0] - 1.6 * scale, off[1] - 1.6 * scale, off[2] - 1.6 * scale},
                  {off[0] + 1.6 * scale, off[1] + 1.6 * scale, off[2] + 1.6 * scale}, {22, 22, 22});
    check_convex_solid(m, g, vis::RasterRules::kExact);
    check_convex_solid(m, g, vis::RasterRules::kGpu);
  }
}

TEST(Slicemap, NestedShellsHollowAndIntersectingSymmetricDifference) {
  auto outer = test_meshes::box_between({0.1, 0.1, 0.1}, {0.9, 0.9, 0.9});
  auto inner = test_meshes::box_between({0.3, 0.3, 0.3}, {0.7, 0.7, 0.7});
  geom::Mesh nested = outer;
  test_meshes::append(nested, inner);
  auto g = grid({0, 0, 0}, {1, 1, 1}, {10, 10, 10});
  auto a = test_meshes::box_between({0.12, 0.12, 0.12}, {0.62, 0.62, 0.62});
  auto b = test_meshes::box_between({0.38, 0.38, 0.38}, {0.88, 0.88, 0.88});
  geom::Mesh both = a;
  test_meshes::append(both, b);
  for (auto rules : {vis::RasterRules::kGpu, vis::RasterRules::kExact}) {
    auto s = run(nested, g, vis::VoxelMode::kSolid, rules);
    auto sx = run(both, g, vis::VoxelMode::kSolid, rules);
    for (int i = 0; i < 10; ++i)
      for (int j = 0; j < 10; ++j)
        for (int k = 0; k < 10; ++k) {
          auto c = g.center(i, j, k);
          const bool in_o = classify_convex(outer, c, 0) == 1, in_i = classify_convex(inner, c, 0) == 1;
          EXPECT_EQ(s.voxel(i, j, k), in_o && !in_i);
          const bool in_a = classify_convex(a, c, 0) == 1, in_b = classify_convex(b, c, 0) == 1;
          EXPECT_EQ(sx.voxel(i, j, k), in_a != in_b);
        }
  }
}

// Centres exactly on faces and columns exactly through edges and vertices:
// the half-open rules (a crossing at a centre counts as behind it, the
// top-left rule on the projection).
TEST(Slicemap, TiesAtCentresAndEdges) {
  // Box faces at voxel centres (0.25 = centre of cell 2 of 10 on [0.0, 1.0]... use 0.05 + 0.1k).
  auto m = test_meshes::box_between({0.25, 0.25, 0.25}, {0.75, 0.75, 0.75});
  auto g = grid({0, 0, 0}, {1, 1, 1}, {10, 10, 10});
  for (auto rules : {vis::RasterRules::kGpu, vis::RasterRules::kExact}) {
    auto s = run(m, g, vis::VoxelMode::kSolid, rules);
    // Columns: centres 0.25 and 0.75 lie on the side faces; the top-left rule
    // (left and top edges of the projected square) makes [0.25, 0.75)
    // half-open in both image axes. Depth: a crossing at a centre counts as
    // behind it, so centre 0.25 sees two crossings (not solid) and centre
    // 0.75 one (solid): (0.25, 0.75].
    for (int i = 0; i < 10; ++i)
      for (int j = 0; j < 10; ++j)
        for (int k = 0; k < 10; ++k) {
          auto in = [](int q) { return q >= 2 && q <= 6; };  // centres 0.25 .. 0.65
          const bool in_k = k >= 3 && k <= 7;                // centres 0.35 .. 0.75
          EXPECT_EQ(s.voxel(i, j, k), in(i) && in(j) && in_k) << i << j << k << " rules " << int(rules);
        }
  }
}

TEST(Slicemap, ThreeAxesAgreeOnWatertightMesh) {
  // A closed, rotated, subdivided octahedron (watertight, generic positions).
  geom::Mesh m;
  m.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  m = test_meshes::subdivided_on_sphere(m, 2);
  m = test_meshes::transformed(m, test_meshes::rotation(0.4, 1.3, 2.2), {0.011, 0.007, -0.013}, 0.93);
  for (auto rules : {vis::RasterRules::kExact, vis::RasterRules::kGpu}) {
    auto gz = grid({-1, -1, -1}, {1, 1, 1}, {18, 22, 26}, 2);
    auto gx = gz, gy = gz;
    gx.axis = 0;
    gy.axis = 1;
    auto sz = run(m, gz, vis::VoxelMode::kSolid, rules).to_dense();
    auto sx = run(m, gx, vis::VoxelMode::kSolid, rules).to_dense();
    auto sy = run(m, gy, vis::VoxelMode::kSolid, rules).to_dense();
    size_t dx = 0, dy = 0, set = 0;
    for (size_t i = 0; i < sz.size(); ++i) dx += sz[i] != sx[i], dy += sz[i] != sy[i], set += sz[i];
    EXPECT_GT(set, 1000u);
    if (rules == vis::RasterRules::kExact) {
      EXPECT_EQ(dx, 0u);  // exact rules: the thesis' definition of watertight holds voxel for voxel
      EXPECT_EQ(dy, 0u);
    } else {
      // gpu rules snap differently in each projection: a few voxels near silhouettes may differ.
      EXPECT_LE(dx + dy, set / 100) << dx << " " << dy;
      RecordProperty("gpu_axis_disagreements", int(dx + dy));
    }
  }
}

TEST(Slicemap, ThreadsAndTilesDoNotChangeBits) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> U(-1, 1);
  geom::Mesh soup;  // a random triangle soup (not closed): parity still deterministic
  for (int t = 0; t < 400; ++t) {
    for (int k = 0; k < 3; ++k) soup.positions.push_back({U(rng), U(rng), U(rng)});
    soup.triangles.push_back({uint32_t(3 * t), uint32_t(3 * t + 1), uint32_t(3 * t + 2)});
  }
  auto g = grid({-1, -1, -1}, {1, 1, 1}, {70, 50, 130});
  for (auto mode : {vis::VoxelMode::kSolid, vis::VoxelMode::kSurface, vis::VoxelMode::kConservativeSolid,
                    vis::VoxelMode::kInterior}) {
    for (auto rules : {vis::RasterRules::kGpu, vis::RasterRules::kExact}) {
      SCOPED_TRACE(std::string(vis::to_string(mode)) + " " + std::to_string(int(rules)));
      vis::VoxelizeStats s1, s2, s3;
      vis::Slicemap a, b;
      tbb::task_arena one(1), two(2);
      one.execute([&] { a = run(soup, g, mode, rules, &s1, 8); });
      two.execute([&] { b = run(soup, g, mode, rules, &s2); });
      auto c = run(soup, g, mode, rules, &s3, 32);
      ASSERT_EQ(a.word_count(), b.word_count());
      EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.word_count() * 8));
      EXPECT_EQ(0, std::memcmp(a.data(), c.data(), a.word_count() * 8));
      EXPECT_EQ(s1.fragments, s2.fragments);
      EXPECT_EQ(s1.set_voxels, s2.set_voxels);
      EXPECT_EQ(s1.set_voxels, a.count_set());
      EXPECT_EQ(s1.occupied_columns, s3.occupied_columns);
    }
  }
}

TEST(Slicemap, SolidIsXorOfPrefixMasksPerColumn) {
  // Independent per-column reference: for each covered column, the prefix
  // masks of its fragments XOR-ed one by one (the thesis' blending).
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> U(-1.2, 1.2);
  geom::Mesh soup;
  for (int t = 0; t < 60; ++t) {
    for (int k = 0; k < 3; ++k) soup.positions.push_back({U(rng), U(rng), U(rng)});
    soup.triangles.push_back({uint32_t(3 * t), uint32_t(3 * t + 1), uint32_t(3 * t + 2)});
  }
  auto g = grid({-1, -1, -1}, {1, 1, 1}, {16, 16, 100});
  auto s = run(soup, g, vis::VoxelMode::kSolid, vis::RasterRules::kGpu);
  std::vector<std::vector<uint8_t>> ref(16 * 16, std::vector<uint8_t>(100, 0));
  for (auto& t : soup.triangles) {
    std::array<Vec3d, 3> v{g.to_grid_space(soup.positions[t[0]]), g.to_grid_space(soup.positions[t[1]]),
                           g.to_grid_space(soup.positions[t[2]])};
    vis::TriangleSetup st;
    if (vis::setup_triangle(v, st) != vis::SetupResult::kOk) continue;
    vis::for_each_covered_pixel(st, 0, 15, 0, 15, [&](int x, int y) {
      const double d = vis::depth_at_pixel(st, x, y);
      for (int k = 0; k < 100; ++k)
        if (k + 0.5 <= d) ref[y * 16 + x][k] ^= 1;
    });
  }
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      for (int k = 0; k < 100; ++k) ASSERT_EQ(s.cell(x, y, k), bool(ref[y * 16 + x][k])) << x << " " << y << " " << k;
}

TEST(Slicemap, SurfaceCellsOfAPlane) {
  // A tilted quad z = 0.3 + 0.2x + 0.1y over the whole grid: the surface cell
  // of column (i, j) is floor(z(centre) / dz) (gpu and exact agree here).
  geom::Mesh m;
  auto z = [](double x, double y) { return 0.3 + 0.2 * x + 0.1 * y; };
  m.positions = {
      {-0.1, -0.1, z(-0.1, -0.1)}, {1.1, -0.1, z(1.1, -0.1)}, {-0.1, 1.1, z(-0.1, 1.1)}, {1.1, 1.1, z(1.1, 1.1)}};
  m.triangles = {{0, 1, 2}, {1, 3, 2}};
  auto g = grid({0, 0, 0}, {1, 1, 1}, {12, 12, 40});
  for (auto rules : {vis::RasterRules::kGpu, vis::RasterRules::kExact}) {
    auto s = run(m, g, vis::VoxelMode::kSurface, rules);
    for (int i = 0; i < 12; ++i)
      for (int j = 0; j < 12; ++j) {
        const auto c = g.center(i, j, 0);
        const int want = int(std::floor(z(c[0], c[1]) * 40));
        for (int k = 0; k < 40; ++k) ASSERT_EQ(s.voxel(i, j, k), k == want) << i << " " << j << " " << k;
      }
  }
}

TEST(Slicemap, GrazingTrianglesAndSlivers) {
  // A triangle parallel to the columns: no solid crossing, but conservative
  // surface catches the cells it passes through.
  geom::Mesh wall;
  wall.positions = {{0.5, 0.1, 0.1}, {0.5, 0.9, 0.1}, {0.5, 0.5, 0.9}};
  wall.triangles = {{0, 1, 2}};
  auto g = grid({0, 0, 0}, {1, 1, 1}, {8, 8, 8});
  for (auto rules : {vis::RasterRules::kGpu, vis::RasterRules::kExact}) {
    vis::VoxelizeStats st;
    auto s = run(wall, g, vis::VoxelMode::kSolid, rules, &st);
    EXPECT_EQ(s.count_set(), 0u);
    EXPECT_EQ(st.fragments, 0u);
    auto c = run(wall, g, vis::VoxelMode::kConservativeSurface, rules);
    // x = 0.5 is the boundary between cells 3 and 4: both touch it (closed cells).
    EXPECT_TRUE(c.voxel(3, 4, 4) && c.voxel(4, 4, 4));
    EXPECT_FALSE(c.voxel(2, 4, 4));
    // The zero-area triangle's depth interval is its whole [min z, max z] (a documented overestimate).
    EXPECT_TRUE(c.voxel(3, 0, 7));
    EXPECT_FALSE(c.voxel(5, 0, 0));
  }
  // A sliver between two pixel centres covers nothing.
  geom::Mesh sliver;
  sliver.positions = {{0.1, 0.01, 0.5}, {0.9, 0.02, 0.5}, {0.5, 0.011, 0.6}};
  sliver.triangles = {{0, 1, 2}};
  EXPECT_EQ(run(sliver, g, vis::VoxelMode::kSurface, vis::RasterRules::kExact).count_set(), 0u);
  EXPECT_EQ(run(sliver, g, vis::VoxelMode::kSurface, vis::RasterRules::kGpu).count_set(), 0u);
}

TEST(Slicemap, LocalSlicingFillsColumnsBetweenNearAndFar) {
  auto m = test_meshes::box_between({0.2, 0.2, 0.3}, {0.8, 0.8, 0.45});
  auto g = grid({0, 0, 0}, {1, 1, 1}, {10, 10, 64});
  vis::VoxelizeOptions o;
  o.slicing = vis::Slicing::kLocal;
  auto r = vis::voxelize(m, g, o);
  ASSERT_TRUE(r.is_ok());
  const auto& s = *r;
  for (int u = 0; u < 10; ++u)
    for (int v = 0; v < 10; ++v) {
      const bool in = u >= 2 && u <= 7 && v >= 2 && v <= 7;
      const size_t c = size_t(v) * 10 + u;
      if (!in) {
        EXPECT_TRUE(std::isnan(s.near_depth()[c]));
        continue;
      }
      EXPECT_DOUBLE_EQ(s.near_depth()[c], 0.3 * 64);
      EXPECT_DOUBLE_EQ(s.far_depth()[c], 0.45 * 64);
      for (int k = 0; k < 64; ++k) EXPECT_TRUE(s.cell(u, v, k));  // the whole local column is inside
    }
}

TEST(Slicemap, GpuLayoutChannels) {
  auto m = test_meshes::box_between({0.1, 0.1, 0.05}, {0.9, 0.9, 0.97});
  auto g = grid({0, 0, 0}, {1, 1, 1}, {4, 3, 70});
  auto s = run(m, g, vis::VoxelMode::kSolid, vis::RasterRules::kGpu);
  for (bool skip : {false, true}) {
    const int per = skip ? 31 : 32;
    auto ch = s.gpu_channels(skip);
    ASSERT_EQ(int(ch.size()), (70 + per - 1) / per);
    for (int v = 0; v < 3; ++v)
      for (int u = 0; u < 4; ++u)
        for (int k = 0; k < 70; ++k) EXPECT_EQ(bool((ch[k / per][v * 4 + u] >> (k % per)) & 1), s.cell(u, v, k));
    if (skip) {
      for (auto& c : ch)
        for (uint32_t w : c) EXPECT_EQ(w >> 31, 0u);
    }
  }
  // Dense (NX, NY, NZ) order.
  auto d = s.to_dense();
  EXPECT_EQ(d[(1 * 3 + 2) * 70 + 10], s.voxel(1, 2, 10) ? 1 : 0);
}

// The GPU layout written as UINT channels S0, S1, ... reads back through
// image_io's independent slicemap reader as the same 64-bit words.
TEST(Slicemap, GpuLayoutRoundTripsThroughImageIo) {
  auto m = test_meshes::box_between({0.1, 0.2, 0.05}, {0.9, 0.7, 0.97});
  auto g = grid({0, 0, 0}, {1, 1, 1}, {5, 3, 96});  // 3 channels: an odd multiple of 32
  auto s = run(m, g, vis::VoxelMode::kSolid, vis::RasterRules::kExact);
  vis::Image img;
  img.width = s.width();
  img.height = s.height();
  auto ch = s.gpu_channels();
  ASSERT_EQ(ch.size(), 3u);
  for (size_t c = 0; c < ch.size(); ++c) img.add_channel("S" + std::to_string(c), vis::PixelType::kUint).u = ch[c];
  auto bytes = vis::encode_exr(img);
  ASSERT_TRUE(bytes.is_ok()) << bytes.status().to_string();
  auto back = vis::decode_slicemap_exr(*bytes, "mem.exr");
  ASSERT_TRUE(back.is_ok()) << back.status().to_string();
  ASSERT_EQ(back->words_per_column, s.words_per_column());
  ASSERT_EQ(back->bits.size(), s.word_count());
  EXPECT_EQ(0, std::memcmp(back->bits.data(), s.data(), s.word_count() * 8));
  EXPECT_GT(s.count_set(), 0u);
}

TEST(Slicemap, MemoryLimitAndBadArguments) {
  auto m = test_meshes::box_between({0, 0, 0}, {1, 1, 1});
  vis::VoxelizeOptions o;
  o.max_memory = 1 << 20;
  auto r = vis::voxelize(m, grid({0, 0, 0}, {1, 1, 1}, {1024, 1024, 1024}), o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().error(), geom::Error::kResourceLimit);
  EXPECT_NE(r.status().message().find("MiB"), std::string::npos);
  auto bad = vis::voxelize(m, grid({0, 0, 0}, {0, 1, 1}, {4, 4, 4}));
  EXPECT_EQ(bad.status().error(), geom::Error::kInvalidArgument);
  vis::VoxelizeOptions le;
  le.slicing = vis::Slicing::kLocal;
  le.rules = vis::RasterRules::kExact;
  EXPECT_EQ(vis::voxelize(m, grid({0, 0, 0}, {1, 1, 1}, {4, 4, 4}), le).status().error(),
            geom::Error::kInvalidArgument);
}

}  // namespace
