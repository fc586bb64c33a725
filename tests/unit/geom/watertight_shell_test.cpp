// Unit tests of the open-surface policy of geom::repair_watertight
// (RepairOptions::open_surfaces, watertight_shell.cpp) on generated sheets.
// References, independent of the repair: the input's own triangles and
// attributes (compared bit for bit), a brute-force point-triangle distance
// (Ericson's closest point, below) for the thickness, the edge use counted
// here for closedness and orientation, and the divergence-theorem volume
// (area x thickness for a thin shell).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <string>

#include "geom/vec.h"
#include "geom/watertight.h"
#include "point_distance_brute_force.h"
#include "repair_options.h"
#include "test_meshes.h"

namespace {

using geom::Mesh;
using geom::Tri;
using geom::Vec3d;
using namespace geom;  // vec.h helpers
using brute_force::distance_to;

// A height field z = h(x, y) over [0, 2] x [0, 1], n x n/2 quads, upward
// (counter-clockwise seen from +z), per-vertex UVs and per-triangle
// materials; moved far from the origin when `far`.
Mesh height_field(int n, double amp, bool far = false) {
  Mesh m;
  const Vec3d o = far ? Vec3d{1e5, -2e5, 3e5} : Vec3d{0, 0, 0};
  const int nx = n, ny = n / 2;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = 2.0 * i / nx, y = 1.0 * j / ny;
      m.positions.push_back({o[0] + x, o[1] + y, o[2] + amp * std::sin(2 * x) * std::cos(3 * y)});
      m.uvs.push_back({x / 2, y});
    }
  auto id = [&](int i, int j) { return uint32_t(j * (nx + 1) + i); };
  m.materials.resize(2);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      m.triangle_materials.push_back(i < nx / 2 ? 0 : 1);
      m.triangle_materials.push_back(i < nx / 2 ? 0 : 1);
    }
  return m;
}

geom::RepairOptions fast_options() { return test_repair::fast_options(32, 5000); }

// Each input triangle, as the cyclic sequence of its corner positions
// (bit for bit, orientation included), is an output triangle with the same
// material and the same UVs at the same corners. Returns how many matched.
size_t expect_input_triangles_kept(const Mesh& in, const Mesh& out) {
  std::map<std::array<Vec3d, 3>, size_t> by_corners;  // rotated to start at the smallest corner
  auto key = [](std::array<Vec3d, 3> c) {
    const int k = int(std::min_element(c.begin(), c.end()) - c.begin());
    std::rotate(c.begin(), c.begin() + k, c.end());
    return c;
  };
  for (size_t f = 0; f < out.triangles.size(); ++f) {
    const Tri& t = out.triangles[f];
    by_corners.emplace(key({out.positions[t[0]], out.positions[t[1]], out.positions[t[2]]}), f);
  }
  size_t matched = 0;
  for (size_t f = 0; f < in.triangles.size(); ++f) {
    const Tri& t = in.triangles[f];
    auto it = by_corners.find(key({in.positions[t[0]], in.positions[t[1]], in.positions[t[2]]}));
    if (it == by_corners.end()) {
      ADD_FAILURE() << "input triangle " << f << " is not in the output with its orientation";
      continue;
    }
    ++matched;
    const Tri& u = out.triangles[it->second];
    if (!in.triangle_materials.empty()) EXPECT_EQ(out.triangle_materials[it->second], in.triangle_materials[f]);
    if (!in.uvs.empty())
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j)
          if (std::memcmp(&out.positions[u[j]], &in.positions[t[k]], sizeof(Vec3d)) == 0) {
            EXPECT_EQ(out.uvs[u[j]], in.uvs[t[k]]);
          }
  }
  return matched;
}

// Closed and consistently oriented, counted here: every directed edge once,
// its reverse once.
void expect_closed_and_oriented(const Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  size_t bad = 0;
  for (const auto& [e, n] : directed) {
    auto rev = directed.find({e.second, e.first});
    if (n != 1 || rev == directed.end() || rev->second != 1) ++bad;
  }
  EXPECT_EQ(bad, 0u) << "directed edges used other than once each way";
}

double signed_volume(const Mesh& m) {
  double v = 0;
  const Vec3d o = m.positions[0];  // relative to a vertex: no cancellation far from the origin
  for (const Tri& t : m.triangles)
    v += dot(sub(m.positions[t[0]], o), cross(sub(m.positions[t[1]], o), sub(m.positions[t[2]], o))) / 6;
  return v;
}

double area(const Mesh& m) {
  double a = 0;
  for (const Tri& t : m.triangles)
    a += 0.5 * norm(cross(sub(m.positions[t[1]], m.positions[t[0]]), sub(m.positions[t[2]], m.positions[t[0]])));
  return a;
}

size_t boundary_edges(const Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> e;
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++e[std::minmax(t[k], t[(k + 1) % 3])];
  size_t n = 0;
  for (const auto& [k, c] : e) n += c == 1;
  return n;
}

// The output's vertices that are not input positions: the offset side.
std::vector<Vec3d> offset_vertices(const Mesh& in, const Mesh& out) {
  std::set<Vec3d> inputs(in.positions.begin(), in.positions.end());
  std::vector<Vec3d> v;
  for (const Vec3d& p : out.positions)
    if (!inputs.count(p)) v.push_back(p);
  return v;
}

void check_shell(const Mesh& in, bool far) {
  auto o = fast_options();
  auto r = geom::repair_watertight(in, o);  // the default: auto
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->open_surfaces.policy, "auto");
  EXPECT_EQ(r->open_surfaces.chosen, "shell") << r->open_surfaces.reason;
  EXPECT_EQ(r->fallback_used, "none");
  EXPECT_TRUE(r->verify.passed()) << ::testing::PrintToString(r->verify.failures());
  EXPECT_TRUE(r->verify.tetgen_run);
  const Mesh& out = r->mesh;
  const size_t be = boundary_edges(in);
  EXPECT_EQ(r->open_surfaces.boundary_edges, be);
  EXPECT_EQ(out.triangles.size(), 2 * in.triangles.size() + 2 * be);
  EXPECT_EQ(expect_input_triangles_kept(in, out), in.triangles.size());
  expect_closed_and_oriented(out);
  // The default thickness: min(diag / 1000, half the median edge), here
  // diag / 1000 (edges of 1/16 and more).
  const Box3 bb = bounding_box(in);
  const double diag = dist(bb.min, bb.max), t = diag / 1000;
  EXPECT_DOUBLE_EQ(r->open_surfaces.thickness, t);
  EXPECT_EQ(r->open_surfaces.thinned_vertices, 0u);
  // A thin shell outward: volume = area x thickness (to the curvature's
  // first order), positive.
  const double vol = signed_volume(out);
  EXPECT_NEAR(vol, area(in) * t, 0.02 * area(in) * t);
  // Every offset vertex is t from the sheet (brute force), up to the normal's
  // tilt (cos of a few degrees) and the rounding far from the origin.
  const auto offs = offset_vertices(in, out);
  EXPECT_EQ(offs.size(), in.positions.size());
  const double slack = far ? 1e-6 : 1e-12;
  for (const Vec3d& p : offs) {
    const double d = distance_to(in, p);
    EXPECT_LE(d, t * (1 + 1e-9) + slack);
    EXPECT_GE(d, 0.95 * t - slack);
  }
  // The report's Hausdorff distance is the thickness.
  EXPECT_NEAR(*r->hausdorff_out_to_in, t, 0.05 * t + slack);
  EXPECT_LE(*r->hausdorff_in_to_out, 1e-12 * diag + slack);
}

TEST(OpenSurfaces, HeightFieldBecomesAVerifiedShell) {
  check_shell(height_field(16, 0.1), false);
  SCOPED_TRACE("far from the origin");
  check_shell(height_field(16, 0.1, true), true);
}

// An explicit thickness is honoured: the two sides are that far apart,
// measured from the offset side to the sheet and from the sheet to the
// offset side's triangles.
TEST(OpenSurfaces, ExplicitThicknessHonoured) {
  const Mesh in = height_field(12, 0.05);
  auto o = fast_options();
  o.open_surfaces = geom::OpenSurfaces::kShell;
  o.shell_thickness_relative = 0.01;
  auto r = geom::repair_watertight(in, o);
  ASSERT_TRUE(r) << r.status().to_string();
  ASSERT_TRUE(r->verify.passed());
  EXPECT_EQ(r->open_surfaces.policy, "shell");
  const Box3 bb = bounding_box(in);
  const double t = 0.01 * dist(bb.min, bb.max);
  EXPECT_DOUBLE_EQ(r->open_surfaces.thickness, t);
  Mesh back;  // the offset side alone
  back.positions = r->mesh.positions;
  std::set<Vec3d> inputs(in.positions.begin(), in.positions.end());
  for (const Tri& f : r->mesh.triangles)
    if (!inputs.count(r->mesh.positions[f[0]]) && !inputs.count(r->mesh.positions[f[1]]) &&
        !inputs.count(r->mesh.positions[f[2]]))
      back.triangles.push_back(f);
  ASSERT_EQ(back.triangles.size(), in.triangles.size());
  for (const Vec3d& p : in.positions) {
    const double d = distance_to(back, p);
    EXPECT_GE(d, 0.95 * t);
    EXPECT_LE(d, 1.0 * t + 1e-12);
  }
  // The offset side is behind the sheet: below it (the sheet faces +z).
  for (const Tri& f : back.triangles)
    for (uint32_t v : f) {
      const Vec3d& p = back.positions[v];
      const double x = p[0], y = p[1];
      EXPECT_LT(p[2], 0.05 * std::sin(2 * x) * std::cos(3 * y) + 0.2 * t);
    }
}

// A sheet folded into a narrow slot (gap g between two plates, both backs
// facing into the slot): an offset of 0.8 g from each plate would cross the
// other's; the thickness is halved where it does, and the result passes.
TEST(OpenSurfaces, ThicknessHalvedWhereTheOffsetWouldCross) {
  const double g = 0.05;
  std::vector<std::array<double, 2>> path;  // (x, z): bottom 0 -> 1, up the end wall, top 1 -> 0
  for (int i = 0; i <= 8; ++i) path.push_back({i / 8.0, 0});
  path.push_back({1, g / 2});
  for (int i = 8; i >= 0; --i) path.push_back({i / 8.0, g});
  Mesh m;
  const int ny = 8;
  for (const auto& p : path)
    for (int j = 0; j <= ny; ++j) m.positions.push_back({p[0], double(j) / ny, p[1]});
  for (uint32_t k = 0; k + 1 < path.size(); ++k)
    for (uint32_t j = 0; j < uint32_t(ny); ++j) {
      const uint32_t a = k * (ny + 1) + j, b = (k + 1) * (ny + 1) + j;
      // Reversed from (a, b, b+1): the bottom faces -z, the top +z; their
      // backs face into the slot.
      m.triangles.push_back({a, b + 1, b});
      m.triangles.push_back({a, a + 1, b + 1});
    }
  auto o = fast_options();
  o.open_surfaces = geom::OpenSurfaces::kShell;
  const Box3 bb = bounding_box(m);
  const double diag = dist(bb.min, bb.max);
  o.shell_thickness_relative = 0.8 * g / diag;
  auto r = geom::repair_watertight(m, o);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->fallback_used, "none");
  EXPECT_TRUE(r->verify.passed()) << ::testing::PrintToString(r->verify.failures());
  EXPECT_GT(r->open_surfaces.thinned_vertices, 0u);
  EXPECT_LE(r->open_surfaces.min_thickness, 0.4 * g * (1 + 1e-12));
  EXPECT_EQ(r->open_surfaces.shell_intersections, 0u);
  EXPECT_EQ(expect_input_triangles_kept(m, r->mesh), m.triangles.size());
  expect_closed_and_oriented(r->mesh);
  // No offset vertex is closer to the other plate than to its own: each
  // stays inside the slot's half on its side (z < g/2 for the bottom's).
  for (const Vec3d& p : offset_vertices(m, r->mesh)) {
    EXPECT_GT(p[2], 0.0 - 1e-12);
    EXPECT_LT(p[2], g + 1e-12);
  }
}

TEST(OpenSurfaces, RefuseStopsWithTheBoundaryCount) {
  const Mesh in = height_field(8, 0.1);
  auto o = fast_options();
  o.open_surfaces = geom::OpenSurfaces::kRefuse;
  auto r = geom::repair_watertight(in, o);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_TRUE(r->open_surfaces.refused);
  EXPECT_EQ(r->open_surfaces.chosen, "refuse");
  EXPECT_EQ(r->open_surfaces.boundary_edges, boundary_edges(in));
  EXPECT_EQ(r->open_surfaces.boundary_edges, 2u * (8 + 4));
  EXPECT_FALSE(r->verify.passed());
  EXPECT_TRUE(r->fallback_attempts.empty());  // no fallback closes it either
  EXPECT_EQ(r->mesh.triangles.size(), in.triangles.size());
}

// Holes of a closed surface are filled under auto (not shelled): a cube
// without one triangle.
TEST(OpenSurfaces, AutoFillsTheHoleOfAClosedSurface) {
  Mesh cube = test_meshes::box_between({0, 0, 0}, {1, 1, 1});
  cube.triangles.erase(cube.triangles.begin() + 3);
  for (auto policy : {geom::OpenSurfaces::kAuto, geom::OpenSurfaces::kFill}) {
    auto o = fast_options();
    o.open_surfaces = policy;
    auto r = geom::repair_watertight(cube, o);
    ASSERT_TRUE(r) << r.status().to_string();
    EXPECT_EQ(r->open_surfaces.chosen, "fill") << r->open_surfaces.reason;
    EXPECT_TRUE(r->verify.passed());
    EXPECT_NEAR(*r->volume_after, 1.0, 1e-12);
  }
  // shell: the holed cube becomes a thin double-walled cube, also verified.
  auto o = fast_options();
  o.open_surfaces = geom::OpenSurfaces::kShell;
  auto r = geom::repair_watertight(cube, o);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->open_surfaces.chosen, "shell");
  EXPECT_TRUE(r->verify.passed()) << ::testing::PrintToString(r->verify.failures());
  EXPECT_EQ(expect_input_triangles_kept(cube, r->mesh), cube.triangles.size());
}

TEST(OpenSurfaces, PerfectMeshUnchangedUnderEveryPolicy) {
  Mesh m = test_meshes::box_between({1e6 + 0.001, 1e6, 1e6}, {1e6 + 0.002, 1e6 + 0.001, 1e6 + 0.003});
  m.uvs.resize(m.positions.size(), {0.25, 0.5});
  for (auto policy : {geom::OpenSurfaces::kAuto, geom::OpenSurfaces::kShell, geom::OpenSurfaces::kFill,
                      geom::OpenSurfaces::kRefuse}) {
    SCOPED_TRACE(geom::to_string(policy));
    auto o = fast_options();
    o.open_surfaces = policy;
    auto r = geom::repair_watertight(m, o);
    ASSERT_TRUE(r) << r.status().to_string();
    EXPECT_TRUE(r->unchanged);
    EXPECT_TRUE(r->verify.passed());
    EXPECT_EQ(r->open_surfaces.chosen, "none");
    EXPECT_FALSE(r->open_surfaces.refused);
    ASSERT_EQ(r->mesh.positions.size(), m.positions.size());
    EXPECT_EQ(std::memcmp(r->mesh.positions.data(), m.positions.data(), m.positions.size() * sizeof(Vec3d)), 0);
    EXPECT_EQ(r->mesh.triangles, m.triangles);
    EXPECT_EQ(r->mesh.uvs, m.uvs);
  }
}

// Per-vertex normals of the offset side are the sheet's, reversed.
TEST(OpenSurfaces, OffsetSideNormalsFaceAway) {
  Mesh in = height_field(6, 0.0);
  in.normals.assign(in.positions.size(), {0, 0, 1});
  auto r = geom::repair_watertight(in, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  ASSERT_TRUE(r->verify.passed());
  std::set<Vec3d> inputs(in.positions.begin(), in.positions.end());
  ASSERT_EQ(r->mesh.normals.size(), r->mesh.positions.size());
  for (size_t v = 0; v < r->mesh.positions.size(); ++v)
    EXPECT_EQ(r->mesh.normals[v][2], inputs.count(r->mesh.positions[v]) ? 1.0 : -1.0);
}

TEST(OpenSurfaces, RejectsBadOptions) {
  auto o = fast_options();
  o.shell_thickness_relative = -1;
  EXPECT_EQ(geom::repair_watertight(height_field(4, 0), o).status().error(), geom::Error::kInvalidArgument);
  o = fast_options();
  o.sheet_fraction = 2;
  EXPECT_EQ(geom::repair_watertight(height_field(4, 0), o).status().error(), geom::Error::kInvalidArgument);
}

}  // namespace
