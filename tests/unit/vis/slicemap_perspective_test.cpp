// Perspective grids of vis/slicemap.h against brute force: every frustum
// cell centre (computed here from the camera definition of SPEC.md / grid.h)
// classified by a point-in-convex test of the polyhedron's face planes; gpu
// differences bounded by the snapping displacement; the eye inside a volume
// (clipping at the eye); thread independence; camera conventions by hand.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <random>

#include "geom/vec.h"
#include "test_meshes.h"
#include "vis/slicemap.h"

namespace {

using geom::Vec3d;
using test_meshes::box_between;

// A rotated copy (rotation about the axis (1, 2, 3) by `angle`) moved by t.
geom::Mesh rotated(const geom::Mesh& m, double angle, Vec3d t) {
  const double n = std::sqrt(14.0), x = 1 / n, y = 2 / n, z = 3 / n, c = std::cos(angle), s = std::sin(angle);
  const std::array<Vec3d, 3> R{Vec3d{c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s},
                               Vec3d{y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s},
                               Vec3d{z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)}};
  return test_meshes::transformed(m, R, t);
}

// A UV sphere (its vertices on the sphere, so the mesh is convex).
geom::Mesh sphere(Vec3d c, double r, int nu, int nv) {
  geom::Mesh m;
  const double pi = geom::kPi;
  m.positions.push_back({c[0], c[1], c[2] + r});
  for (int j = 1; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double th = pi * j / nv, ph = 2 * pi * i / nu;
      m.positions.push_back(
          {c[0] + r * std::sin(th) * std::cos(ph), c[1] + r * std::sin(th) * std::sin(ph), c[2] + r * std::cos(th)});
    }
  m.positions.push_back({c[0], c[1], c[2] - r});
  const uint32_t south = uint32_t(m.positions.size() - 1);
  auto ring = [&](int j, int i) { return uint32_t(1 + (j - 1) * nu + (i % nu)); };
  for (int i = 0; i < nu; ++i) m.triangles.push_back({0, ring(1, i), ring(1, i + 1)});
  for (int j = 1; j < nv - 1; ++j)
    for (int i = 0; i < nu; ++i) {
      m.triangles.push_back({ring(j, i), ring(j + 1, i), ring(j + 1, i + 1)});
      m.triangles.push_back({ring(j, i), ring(j + 1, i + 1), ring(j, i + 1)});
    }
  for (int i = 0; i < nu; ++i) m.triangles.push_back({south, ring(nv - 1, i + 1), ring(nv - 1, i)});
  return m;
}

// Signed distance of q to the convex mesh's face planes: max over faces of
// the distance on the outer side (the centroid's side is inner); < 0 inside.
double convex_distance(const geom::Mesh& m, const Vec3d& q, double* nearest_plane) {
  Vec3d cen{0, 0, 0};
  for (auto& p : m.positions)
    for (int a = 0; a < 3; ++a) cen[a] += p[a] / double(m.positions.size());
  double worst = -1e300, nearest = 1e300;
  for (auto& t : m.triangles) {
    const Vec3d &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    const Vec3d n = geom::cross(geom::sub(b, a), geom::sub(c, a));
    const double sc = geom::dot(n, geom::sub(cen, a)) > 0 ? -1 : 1;
    const double d = sc * geom::dot(n, geom::sub(q, a)) / geom::norm(n);
    worst = std::max(worst, d);
    nearest = std::min(nearest, std::fabs(d));
  }
  *nearest_plane = nearest;
  return worst;
}

// The frustum cell centre of voxel (i, j, k), written from the camera
// definition independently of GridSpec::center: a look-at frame with x
// right, y down, z forward, vertical field of view, square pixels, slices
// uniform in view depth.
Vec3d cell_centre(const vis::GridSpec& g, int i, int j, int k) {
  Vec3d f = geom::sub(g.target, g.eye);
  const double fl = std::hypot(f[0], f[1], f[2]);
  for (double& c : f) c /= fl;
  Vec3d up = g.up;
  if (up == Vec3d{0, 0, 0}) up = std::fabs(f[2]) > 1 - 1e-9 ? Vec3d{0, 1, 0} : Vec3d{0, 0, 1};
  Vec3d r = geom::cross(f, up);
  const double rl = std::hypot(r[0], r[1], r[2]);
  for (double& c : r) c /= rl;
  const Vec3d d = geom::cross(f, r);
  const double ty = std::tan(g.fov_deg * geom::kPi / 360), tx = ty * g.res[0] / g.res[1];
  const double depth = g.near + (k + 0.5) * (g.far - g.near) / g.res[2];
  const double a = tx * ((2.0 * i + 1) / g.res[0] - 1), b = ty * ((2.0 * j + 1) / g.res[1] - 1);
  Vec3d p;
  for (int c = 0; c < 3; ++c) p[c] = g.eye[c] + depth * (f[c] + a * r[c] + b * d[c]);
  return p;
}

vis::Slicemap voxelize(const geom::Mesh& m, const vis::GridSpec& g, vis::VoxelMode mode, vis::RasterRules rules,
                       vis::VoxelizeStats* st = nullptr) {
  vis::VoxelizeOptions o;
  o.mode = mode;
  o.rules = rules;
  auto r = vis::voxelize(m, g, o, st);
  EXPECT_TRUE(r.is_ok()) << r.status().to_string();
  return std::move(r).value();
}

// Solid voxelization of a convex mesh against the brute force. Exact rules:
// equal except at centres within 1e-9 of a face plane. gpu rules: the result
// is the exact one of the mesh with each vertex moved sideways by at most
// √2/512 pixel at its depth, so a differing centre lies within that
// displacement (at the farthest vertex) of a face plane.
void check_convex(const geom::Mesh& m, const vis::GridSpec& g, vis::RasterRules rules, int* differ) {
  auto sm = voxelize(m, g, vis::VoxelMode::kSolid, rules);
  double zmax = 0;
  const vis::PerspectiveFrame f = g.frame();
  for (auto& p : m.positions) zmax = std::max(zmax, f.to_camera(p)[2]);
  const double pixel_at_zmax = zmax * 2 * std::tan(g.fov_deg * geom::kPi / 360) / g.res[1];
  const double tie = 1e-9 * g.far;
  const double snap = rules == vis::RasterRules::kGpu ? 1.01 * std::sqrt(2.0) / 512 * pixel_at_zmax : 0.0;
  int inside = 0, bad = 0;
  for (int i = 0; i < g.res[0]; ++i)
    for (int j = 0; j < g.res[1]; ++j)
      for (int k = 0; k < g.res[2]; ++k) {
        double nearest;
        const double d = convex_distance(m, cell_centre(g, i, j, k), &nearest);
        const bool in = d < 0;
        inside += in;
        if (in == sm.voxel(i, j, k)) continue;
        ++bad;
        EXPECT_LE(nearest, snap + tie) << "voxel " << i << " " << j << " " << k << " differs from brute force "
                                       << nearest << " from the nearest face plane";
      }
  EXPECT_GT(inside, 50);
  *differ = bad;
}

vis::GridSpec camera(Vec3d eye, Vec3d target, double fov, std::array<int, 3> res, double near, double far) {
  vis::GridSpec g;
  g.perspective = true;
  g.eye = eye;
  g.target = target;
  g.fov_deg = fov;
  g.res = res;
  g.near = near;
  g.far = far;
  return g;
}

TEST(SlicemapPerspective, CameraConventionsByHand) {
  // Looking along +Y from (0, -5, 0): right +X, down -Z, so row 0 is at the top (+Z).
  auto g = camera({0, -5, 0}, {0, 0, 0}, 90, {4, 2, 10}, 1, 11);
  ASSERT_TRUE(vis::validate_grid(g).is_ok());
  const vis::PerspectiveFrame f = g.frame();
  EXPECT_NEAR(f.right[0], 1, 1e-15);
  EXPECT_NEAR(f.down[2], -1, 1e-15);
  EXPECT_NEAR(f.forward[1], 1, 1e-15);
  EXPECT_NEAR(f.sy, 1, 1e-15);  // tan 45°
  EXPECT_NEAR(f.sx, 2, 1e-15);  // square pixels: aspect 4:2
  // Voxel (0, 0, 0): depth 1.5, direction (-2 + 1/2 · 2, -1 + 1/2, 1) → x = -1.5, z = +0.75.
  const Vec3d c = g.center(0, 0, 0);
  EXPECT_NEAR(c[0], -1.5 * 1.5, 1e-12);
  EXPECT_NEAR(c[1], -5 + 1.5, 1e-12);
  EXPECT_NEAR(c[2], 0.5 * 1.5, 1e-12);
  // Looking along -Z: the default up becomes +Y.
  auto h = camera({0, 0, 5}, {0, 0, 0}, 60, {8, 8, 8}, 1, 2);
  const vis::PerspectiveFrame fh = h.frame();
  EXPECT_NEAR(fh.right[0], 1, 1e-15);  // -Z × +Y = +X
  EXPECT_NEAR(fh.down[1], -1, 1e-15);
  // Defaults of perspective_grid_around: the mesh's view-depth range.
  auto cube = box_between({-1, -1, -1}, {1, 1, 1});
  auto d = vis::perspective_grid_around(cube, {0, 0, 5}, {0, 0, 0}, {0, 0, 0}, 50, {8, 8, 8});
  ASSERT_TRUE(d.is_ok()) << d.status().to_string();
  EXPECT_DOUBLE_EQ(d->near, 4);
  EXPECT_DOUBLE_EQ(d->far, 6);
  EXPECT_FALSE(vis::perspective_grid_around(cube, {0, 0, 5}, {0, 0, 9}, {0, 0, 0}, 50, {8, 8, 8}).is_ok());  // behind
  auto around = vis::perspective_grid_around(cube, {0, 0, 0.5}, {0, 0, -1}, {0, 0, 0}, 50, {8, 8, 8});
  ASSERT_TRUE(around.is_ok());
  EXPECT_DOUBLE_EQ(around->far, 1.5);
  EXPECT_DOUBLE_EQ(around->near, 1.5 / 1024);  // vertices behind the eye
  for (double fov : {0.0, 180.0, -3.0})
    EXPECT_FALSE(vis::validate_grid(camera({0, 0, 5}, {0, 0, 0}, fov, {8, 8, 8}, 1, 2)).is_ok());
  EXPECT_FALSE(vis::validate_grid(camera({0, 0, 5}, {0, 0, 0}, 40, {8, 8, 8}, 2, 2)).is_ok());
  EXPECT_FALSE(vis::validate_grid(camera({0, 0, 5}, {0, 0, 5}, 40, {8, 8, 8}, 1, 2)).is_ok());
  auto par = camera({0, 0, 5}, {0, 0, 0}, 40, {8, 8, 8}, 1, 2);
  par.up = {0, 0, 3};
  EXPECT_FALSE(vis::validate_grid(par).is_ok());
  vis::VoxelizeOptions o;
  o.rules = vis::RasterRules::kExact;
  o.mode = vis::VoxelMode::kConservativeSurface;
  auto r = vis::voxelize(cube, *d, o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().error(), geom::Error::kUnsupported);
}

TEST(SlicemapPerspective, CubeAndSphereAgainstPointInConvex) {
  struct Scene {
    const char* name;
    geom::Mesh mesh;
    vis::GridSpec grid;
  };
  std::vector<Scene> scenes;
  scenes.push_back({"rotated cube", rotated(box_between({-1, -1, -1}, {1, 1, 1}), 0.7, {0.1, 0.2, -0.1}),
                    camera({3.1, -4.2, 2.3}, {0, 0, 0}, 40, {48, 40, 56}, 3.0, 7.8)});
  scenes.push_back({"sphere", sphere({0.2, -0.1, 0.3}, 1.2, 24, 12),
                    camera({-0.5, 4.5, 1.0}, {0.2, -0.1, 0.3}, 35, {44, 52, 40}, 2.9, 6.0)});
  // Seen from inside: every face straddles the eye plane or lies behind it.
  scenes.push_back({"eye inside a box", rotated(box_between({-2, -1.5, -1}, {2, 1.5, 1}), 0.3, {0, 0, 0}),
                    camera({0.3, 0.2, 0.1}, {1, 0.5, -0.2}, 70, {40, 36, 48}, 0.05, 3.0)});
  for (auto& sc : scenes) {
    ASSERT_TRUE(vis::validate_grid(sc.grid).is_ok()) << sc.name;
    for (auto rules : {vis::RasterRules::kExact, vis::RasterRules::kGpu}) {
      SCOPED_TRACE(std::string(sc.name) + (rules == vis::RasterRules::kGpu ? " gpu" : " exact"));
      int differ = 0;
      check_convex(sc.mesh, sc.grid, rules, &differ);
      if (rules == vis::RasterRules::kExact) {
        EXPECT_EQ(differ, 0);
      }
      RecordProperty(std::string(sc.name) + (rules == vis::RasterRules::kGpu ? "_gpu" : "_exact"), differ);
    }
  }
}

// A box whose front and back faces are fans around their centres, seen
// straight on with an odd image: the middle column's rays run exactly along
// the fans' edges and the middle ray through their centre vertices, so the
// exact rules must break ties (top-left) with exact arithmetic; a triangle
// almost in a plane through the eye forces the rational orientation path.
TEST(SlicemapPerspective, ExactTiesOnRaysThroughEdgesAndVertices) {
  geom::Mesh m;
  const double lo = -1, hi = 1;
  for (double z : {2.0, 4.0}) {
    const uint32_t b = uint32_t(m.positions.size());
    m.positions.push_back({0, 0, z});
    m.positions.push_back({lo, lo, z});
    m.positions.push_back({0, lo, z});
    m.positions.push_back({hi, lo, z});
    m.positions.push_back({hi, 0, z});
    m.positions.push_back({hi, hi, z});
    m.positions.push_back({0, hi, z});
    m.positions.push_back({lo, hi, z});
    m.positions.push_back({lo, 0, z});
    for (uint32_t i = 0; i < 8; ++i) m.triangles.push_back({b, b + 1 + i, b + 1 + (i + 1) % 8});
  }
  // Side walls between the two rings (ring vertex i at index 1 + i and 10 + i).
  for (uint32_t i = 0; i < 8; ++i) {
    const uint32_t a = 1 + i, c = 1 + (i + 1) % 8;
    m.triangles.push_back({a, c, a + 9});
    m.triangles.push_back({c, c + 9, a + 9});
  }
  auto g = camera({0, 0, 0}, {0, 0, 1}, 60, {9, 9, 12}, 1.5, 4.5);
  for (auto rules : {vis::RasterRules::kExact, vis::RasterRules::kGpu}) {
    SCOPED_TRACE(rules == vis::RasterRules::kGpu ? "gpu" : "exact");
    int differ = 0;
    check_convex(m, g, rules, &differ);
    if (rules == vis::RasterRules::kExact) {
      EXPECT_EQ(differ, 0);
    }
  }
  vis::VoxelizeStats st;
  auto sm = voxelize(m, g, vis::VoxelMode::kSolid, vis::RasterRules::kExact, &st);
  EXPECT_GT(st.exact_fallbacks, 0u);  // the ties went to the exact predicates
  // Columns whose ray meets the front face |x|, |y| <= 1 at depth 2: |tan 30° ·
  // ((2i+1)/9 − 1)| <= 1/2 for i = 1..7, 7 × 7 of them, two crossings each.
  EXPECT_EQ(st.fragments, 2u * 7 * 7);
  geom::Mesh edge_on;
  edge_on.positions = {{0.1, 0.2, 0.7}, {0.3, 0.1, 0.9}, {0.1 + 0.3, 0.2 + 0.1, 0.7 + 0.9}};
  edge_on.triangles = {{0, 1, 2}};
  auto eg = camera({0, 0, 0}, {0.2, 0.15, 1}, 60, {16, 16, 16}, 0.5, 2);
  for (auto mode : {vis::VoxelMode::kSolid, vis::VoxelMode::kSurface}) {
    vis::VoxelizeOptions o;
    o.mode = mode;
    o.rules = vis::RasterRules::kExact;
    EXPECT_TRUE(vis::voxelize(edge_on, eg, o).is_ok());
  }
}

TEST(SlicemapPerspective, SurfaceWithinConservativeAndLocalSlicing) {
  auto m = sphere({0, 0, 0}, 1, 16, 8);
  auto g = camera({0, -4, 0.5}, {0, 0, 0}, 40, {32, 32, 48}, 2.5, 5.5);
  auto surf = voxelize(m, g, vis::VoxelMode::kSurface, vis::RasterRules::kGpu);
  auto cons = voxelize(m, g, vis::VoxelMode::kConservativeSurface, vis::RasterRules::kGpu);
  auto solid = voxelize(m, g, vis::VoxelMode::kSolid, vis::RasterRules::kGpu);
  auto csol = voxelize(m, g, vis::VoxelMode::kConservativeSolid, vis::RasterRules::kGpu);
  auto exs = voxelize(m, g, vis::VoxelMode::kSurface, vis::RasterRules::kExact);
  uint64_t surf_n = 0, exact_diff = 0;
  for (uint64_t w = 0; w < surf.word_count(); ++w) {
    EXPECT_EQ(surf.data()[w] & ~cons.data()[w], 0u) << "surface cell outside the conservative surface";
    EXPECT_EQ(solid.data()[w] & ~csol.data()[w], 0u) << "solid cell outside the conservative solid";
    surf_n += surf.data()[w] != 0;
    exact_diff += surf.data()[w] != exs.data()[w];
  }
  EXPECT_GT(surf_n, 100u);
  EXPECT_LT(exact_diff, surf_n / 10);  // gpu and exact surfaces differ only at a few snapped cells
  // Local slicing: each occupied column's near / far is its fragments' range,
  // in uniform slice units, and its set cells span the column.
  vis::VoxelizeOptions o;
  o.mode = vis::VoxelMode::kSolid;
  o.slicing = vis::Slicing::kLocal;
  auto loc = vis::voxelize(m, g, o);
  ASSERT_TRUE(loc.is_ok()) << loc.status().to_string();
  int columns = 0;
  for (int v = 0; v < 32; ++v)
    for (int u = 0; u < 32; ++u) {
      const double nd = loc->near_depth()[size_t(v) * 32 + u], fd = loc->far_depth()[size_t(v) * 32 + u];
      if (!(nd < fd)) continue;
      ++columns;
      EXPECT_GE(nd, -1e-9);
      EXPECT_LE(fd, 48 + 1e-9);
      EXPECT_TRUE(loc->cell(u, v, 0) && loc->cell(u, v, 47)) << u << " " << v;
    }
  EXPECT_GT(columns, 100);
}

TEST(SlicemapPerspective, ThreadsDoNotChangeBits) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  geom::Mesh soup;  // a soup around the eye: some triangles straddle the eye plane or lie behind it
  for (int t = 0; t < 300; ++t) {
    for (int k = 0; k < 3; ++k) soup.positions.push_back({U(rng), U(rng), U(rng)});
    soup.triangles.push_back({uint32_t(3 * t), uint32_t(3 * t + 1), uint32_t(3 * t + 2)});
  }
  auto g = camera({0.1, -0.6, 0.05}, {0, 1, 0}, 80, {64, 48, 70}, 0.02, 1.8);
  for (auto [mode, rules] : {std::pair{vis::VoxelMode::kSolid, vis::RasterRules::kGpu},
                             std::pair{vis::VoxelMode::kSurface, vis::RasterRules::kGpu},
                             std::pair{vis::VoxelMode::kConservativeSolid, vis::RasterRules::kGpu},
                             std::pair{vis::VoxelMode::kSolid, vis::RasterRules::kExact}}) {
    SCOPED_TRACE(std::string(vis::to_string(mode)) + " " + std::to_string(int(rules)));
    vis::VoxelizeStats s1, s2;
    vis::Slicemap a, b;
    tbb::task_arena one(1), two(2);
    one.execute([&] { a = voxelize(soup, g, mode, rules, &s1); });
    two.execute([&] { b = voxelize(soup, g, mode, rules, &s2); });
    ASSERT_EQ(a.word_count(), b.word_count());
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.word_count() * 8));
    EXPECT_EQ(s1.fragments, s2.fragments);
    EXPECT_GT(s1.set_voxels, 0u);
  }
}

}  // namespace
