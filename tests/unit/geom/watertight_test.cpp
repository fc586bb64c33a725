// Unit tests of geom::check_watertight / repair_watertight /
// verify_watertight / parity_voxelize (watertight.h) on small generated
// meshes. References: analytic point-in-box classification, hand-computed
// volumes and counts, and the generalized winding number's known values.
#include "geom/watertight.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>
#include <string>

#include "geom/diagnostics.h"
#include "repair_options.h"
#include "test_meshes.h"

namespace {

using geom::Mesh;
using geom::Vec3d;
using test_meshes::append;
using test_meshes::box_between;
using test_meshes::flipped;

// A unit cube with a square sheet at x = 0.5 inside it, not touching it.
Mesh inner_wall() {
  Mesh m = box_between({0, 0, 0}, {1, 1, 1});
  const uint32_t b = uint32_t(m.positions.size());
  m.positions.push_back({0.5, 0.01, 0.01});
  m.positions.push_back({0.5, 0.99, 0.01});
  m.positions.push_back({0.5, 0.99, 0.99});
  m.positions.push_back({0.5, 0.01, 0.99});
  m.triangles.push_back({b, b + 1, b + 2});
  m.triangles.push_back({b, b + 2, b + 3});
  return m;
}

geom::RepairOptions fast_options() { return test_repair::fast_options(16, 5000); }

TEST(ParityVoxelize, BoxMatchesAnalyticInsideOnEveryAxis) {
  // Bounds off the voxel-centre lattice, so the analytic strict test is exact.
  const Vec3d lo{0.1037, 0.2113, 0.3071}, hi{1.3019, 0.9131, 1.1093};
  auto g = geom::parity_voxelize(box_between(lo, hi), 24);
  ASSERT_TRUE(g) << g.status().to_string();
  size_t inside = 0;
  for (int k = 0; k < g->nz; ++k)
    for (int j = 0; j < g->ny; ++j)
      for (int i = 0; i < g->nx; ++i) {
        const Vec3d c{g->origin[0] + (i + 0.5) * g->h, g->origin[1] + (j + 0.5) * g->h,
                      g->origin[2] + (k + 0.5) * g->h};
        const bool in = c[0] > lo[0] && c[0] < hi[0] && c[1] > lo[1] && c[1] < hi[1] && c[2] > lo[2] && c[2] < hi[2];
        const size_t v = i + size_t(g->nx) * (j + size_t(g->ny) * k);
        inside += in;
        for (int a = 0; a < 3; ++a) {
          ASSERT_EQ(g->inside[a][v], in) << "axis " << a << " voxel " << i << "," << j << "," << k;
          ASSERT_EQ(g->winding[a][v], in ? 1 : 0);
        }
      }
  EXPECT_GT(inside, 100u);
}

// Columns through the face diagonals and corners of the cube: the symbolic
// perturbation must count each shared edge once.
TEST(ParityVoxelize, ColumnsThroughSharedEdgesAndVertices) {
  // bbox [0,1]^3 at resolution 2: h = 0.5, centres at -0.25, 0.25, 0.75,
  // 1.25; the face diagonals (x + y = 1 on the z faces, y + z = 1 and
  // x + z = 1 on the others) pass through the columns (0.25, 0.75), (0.75, 0.25).
  auto g = geom::parity_voxelize(box_between({0, 0, 0}, {1, 1, 1}), 2);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->nx, 4);
  // bbox [-0.25, 0.75]^3 at resolution 4: centres at -0.375 + 0.25 k, so the
  // face diagonals (coordinate sums 0.5) pass exactly through voxel-centre columns.
  Mesh m = box_between({-0.25, -0.25, -0.25}, {0.75, 0.75, 0.75});
  auto g2 = geom::parity_voxelize(m, 4);
  ASSERT_TRUE(g2);
  for (const auto* gg : {&*g, &*g2})
    for (size_t v = 0; v < gg->size(); ++v) {
      EXPECT_EQ(gg->inside[0][v], gg->inside[1][v]);
      EXPECT_EQ(gg->inside[1][v], gg->inside[2][v]);
    }
}

TEST(ParityVoxelize, RejectsBadArguments) {
  EXPECT_EQ(geom::parity_voxelize(Mesh{}, 8).status().error(), geom::Error::kBadInput);
  EXPECT_EQ(geom::parity_voxelize(box_between({0, 0, 0}, {1, 1, 1}), 0).status().error(),
            geom::Error::kInvalidArgument);
}

TEST(WindingNumber, KnownValuesForACube) {
  Mesh m = box_between({0, 0, 0}, {1, 1, 1});
  EXPECT_NEAR(geom::generalized_winding_number(m, {0.5, 0.3, 0.7}), 1.0, 1e-12);
  EXPECT_NEAR(geom::generalized_winding_number(m, {1.5, 0.3, 0.7}), 0.0, 1e-12);
  // One face alone: the centre sees it under 1/6 of the full solid angle.
  m.triangles.resize(2);  // keep only the z = 0 face
  EXPECT_NEAR(geom::generalized_winding_number(m, {0.5, 0.5, 0.5}), 1.0 / 6, 1e-12);
}

TEST(CheckWatertight, PerfectCubeAndNestedShell) {
  auto r = geom::check_watertight(box_between({0, 0, 0}, {1, 1, 1}));
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->watertight());
  EXPECT_TRUE(r->defects().empty());
  // A box in a box with the inner one inward: a cavity, watertight.
  Mesh nested = box_between({0, 0, 0}, {1, 1, 1});
  append(nested, flipped(box_between({0.25, 0.25, 0.25}, {0.75, 0.75, 0.75})));
  auto n = geom::check_watertight(nested);
  ASSERT_TRUE(n);
  EXPECT_TRUE(n->watertight());
  EXPECT_NEAR(*n->diag.volume, 1.0 - 0.125, 1e-12);
  // Inner box outward too: winding 2 inside it, not "bounding a volume".
  Mesh wrong = box_between({0, 0, 0}, {1, 1, 1});
  append(wrong, box_between({0.25, 0.25, 0.25}, {0.75, 0.75, 0.75}));
  auto w = geom::check_watertight(wrong);
  ASSERT_TRUE(w);
  EXPECT_FALSE(w->watertight());
  EXPECT_GT(w->winding_violations, 0u);
  EXPECT_EQ(w->voxel_disagreements, 0u);  // parity is fine: only the orientation is wrong
}

TEST(CheckWatertight, LocatesHoleFlipAndInnerWall) {
  Mesh m = box_between({0, 0, 0}, {1, 1, 1});
  m.triangles.erase(m.triangles.begin() + 1);       // one triangle of the z = 0 face
  std::swap(m.triangles[4][1], m.triangles[4][2]);  // a flipped triangle on y = 0
  auto r = geom::check_watertight(m);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->diag.boundary_loops, 1u);
  auto loop = std::find_if(r->sites.begin(), r->sites.end(), [](auto& s) { return s.kind == "boundary_loop"; });
  ASSERT_NE(loop, r->sites.end());
  EXPECT_EQ(loop->size, 3u);
  EXPECT_EQ(loop->point[2], 0.0);  // on the z = 0 face
  EXPECT_EQ(std::count_if(r->sites.begin(), r->sites.end(), [](auto& s) { return s.kind == "inconsistent_edge"; }), 3);
  EXPECT_GT(r->voxel_disagreements, 0u);  // the hole makes the axes disagree

  // Inner wall (the thesis' middle example): rays along x cross it, rays
  // along y and z do not, so the axes disagree on both halves.
  auto rw = geom::check_watertight(inner_wall());
  ASSERT_TRUE(rw);
  EXPECT_GT(rw->voxel_disagreements, 0u);
  EXPECT_EQ(rw->diag.boundary_loops, 1u);  // the wall's border
}

TEST(CheckWatertight, DegenerateKindsAndSelfIntersections) {
  Mesh m = box_between({0, 0, 0}, {1, 1, 1});
  const uint32_t b = uint32_t(m.positions.size());
  m.positions.push_back({3, 0, 0});
  m.positions.push_back({4, 0, 0});
  m.positions.push_back({5, 0, 0});  // collinear: zero area
  m.positions.push_back({3, 1, 0});
  m.positions.push_back({4, 1, 1e-12});
  m.positions.push_back({3, 1, 2e-12});  // sliver of width 1e-12: a needle
  m.triangles.push_back({b, b + 1, b + 2});
  m.triangles.push_back({b + 3, b + 4, b + 5});
  auto r = geom::check_watertight(m);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->zero_area_triangles, 1u);
  EXPECT_EQ(r->needle_triangles, 1u);
  // Two overlapping boxes: every reported pair joins the two boxes.
  Mesh two = box_between({0, 0, 0}, {1, 1, 1});
  append(two, box_between({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}));
  auto s = geom::check_watertight(two);
  ASSERT_TRUE(s);
  EXPECT_GT(s->self_intersecting_pairs, 0u);
  for (const auto& site : s->sites)
    if (site.kind == "self_intersection") {
      EXPECT_TRUE(site.element < 12 && site.other >= 12);
    }
  EXPECT_FALSE(s->watertight());
}

TEST(RepairWatertight, PerfectMeshUnchangedBitForBit) {
  Mesh m = box_between({1e6 + 0.001, 1e6, 1e6}, {1e6 + 0.002, 1e6 + 0.001, 1e6 + 0.003});  // far offset, tiny features
  m.uvs.resize(m.positions.size(), {0.25, 0.5});
  auto r = geom::repair_watertight(m, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_TRUE(r->unchanged);
  EXPECT_TRUE(r->verify.passed()) << r->verify.failures().size();
  ASSERT_EQ(r->mesh.positions.size(), m.positions.size());
  for (size_t i = 0; i < m.positions.size(); ++i)
    for (int a = 0; a < 3; ++a) EXPECT_EQ(std::memcmp(&r->mesh.positions[i][a], &m.positions[i][a], sizeof(double)), 0);
  EXPECT_EQ(r->mesh.triangles, m.triangles);
  EXPECT_EQ(r->mesh.uvs, m.uvs);
  EXPECT_EQ(r->verify.tets > 0, true);
}

TEST(RepairWatertight, EmptyMeshIsBadInput) {
  EXPECT_EQ(geom::repair_watertight(Mesh{}).status().error(), geom::Error::kBadInput);
  auto r = geom::check_watertight(Mesh{});
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->watertight());
}

TEST(RepairWatertight, FillsHoleFixesFlipAndCarriesAttributes) {
  Mesh m = box_between({0, 0, 0}, {1, 1, 1});
  m.triangle_materials.resize(12);
  for (int f = 0; f < 12; ++f) m.triangle_materials[f] = f / 2;  // one material per face
  m.corner_uvs.resize(36);
  for (size_t c = 0; c < 36; ++c) m.corner_uvs[c] = {double(c), 0.5};
  Mesh in = m;
  in.triangles.erase(in.triangles.begin() + 1);
  in.triangle_materials.erase(in.triangle_materials.begin() + 1);
  in.corner_uvs.erase(in.corner_uvs.begin() + 3, in.corner_uvs.begin() + 6);
  std::swap(in.triangles[4][1], in.triangles[4][2]);
  std::swap(in.corner_uvs[13], in.corner_uvs[14]);
  auto r = geom::repair_watertight(in, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  ASSERT_TRUE(r->verify.passed());
  EXPECT_NEAR(*r->volume_after, 1.0, 1e-12);
  EXPECT_NEAR(*r->hausdorff_in_to_out, 0.0, 1e-12);
  // The fill covers the hole, a right triangle with unit legs: no point of
  // it is farther from the input than the hole's inradius (2 - sqrt 2) / 2.
  EXPECT_LE(*r->hausdorff_out_to_in, (2 - std::sqrt(2.0)) / 2 + 1e-12);
  EXPECT_GE(*r->hausdorff_out_to_in, 0.2);
  // Every output triangle that matches an input one (as a vertex set) has
  // its material and, corner by corner, its uv.
  size_t matched = 0;
  for (size_t f = 0; f < r->mesh.triangles.size(); ++f) {
    const auto& t = r->mesh.triangles[f];
    std::set<Vec3d> key{r->mesh.positions[t[0]], r->mesh.positions[t[1]], r->mesh.positions[t[2]]};
    for (size_t g = 0; g < in.triangles.size(); ++g) {
      const auto& s = in.triangles[g];
      if (key != std::set<Vec3d>{in.positions[s[0]], in.positions[s[1]], in.positions[s[2]]}) continue;
      ++matched;
      EXPECT_EQ(r->mesh.triangle_materials[f], in.triangle_materials[g]);
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j)
          if (r->mesh.positions[t[k]] == in.positions[s[j]]) {
            EXPECT_EQ(r->mesh.corner_uvs[f * 3 + k], in.corner_uvs[g * 3 + j]);
          }
    }
  }
  EXPECT_EQ(matched, 11u);
  // New triangles take a neighbour's material: the hole borders the faces
  // z = 0 (id 0), y = 1 (id 3) and x = 1 (id 5).
  for (size_t f = 0; f < r->mesh.triangles.size(); ++f) {
    const int mid = r->mesh.triangle_materials[f];
    EXPECT_TRUE(mid >= 0 && mid < 6);
  }
  EXPECT_EQ(r->mesh.triangle_materials.size(), r->mesh.triangles.size());
}

TEST(RepairWatertight, InwardSoupOfSeparateTriangles) {
  // STL-like: every triangle with its own three vertices, all inward.
  Mesh b = flipped(box_between({0, 0, 0}, {2, 1, 1}));
  Mesh soup;
  for (const auto& t : b.triangles) {
    const uint32_t o = uint32_t(soup.positions.size());
    for (uint32_t v : t) soup.positions.push_back(b.positions[v]);
    soup.triangles.push_back({o, o + 1, o + 2});
  }
  auto r = geom::repair_watertight(soup, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_TRUE(r->verify.passed());
  EXPECT_EQ(r->mesh.positions.size(), 8u);
  EXPECT_NEAR(*r->volume_after, 2.0, 1e-12);
  EXPECT_FALSE(r->volume_before.has_value());  // the input soup is not closed: no volume
}

TEST(RepairWatertight, NestedShellKeptAsCavity) {
  // Both shells outward: orientation must flip the inner one, keep both.
  Mesh m = box_between({0, 0, 0}, {1, 1, 1});
  append(m, box_between({0.25, 0.25, 0.25}, {0.75, 0.75, 0.75}));
  auto r = geom::repair_watertight(m, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_TRUE(r->verify.passed());
  EXPECT_EQ(r->mesh.triangles.size(), 24u);
  EXPECT_NEAR(*r->volume_after, 0.875, 1e-12);
  // TetGen, given no hole point, meshes the cavity too.
  EXPECT_NEAR(r->verify.tet_volume, 1.0, 1e-9);
  EXPECT_NEAR(r->verify.tetgen_expected_volume, 1.0, 1e-12);
}

TEST(RepairWatertight, OpenSheetNeedsAFallback) {
  Mesh sheet;
  sheet.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  auto o = fast_options();
  o.fill_holes_max_edges = 0;  // filling the sheet's border would make a flat double sheet
  o.fallback = geom::RepairFallback::kOff;
  // The default open-surface policy (auto) shells the sheet
  // (watertight_shell_test.cpp); fill keeps it open for the fallback.
  o.open_surfaces = geom::OpenSurfaces::kFill;
  auto r = geom::repair_watertight(sheet, o);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->verify.passed());
  o.fallback = geom::RepairFallback::kAlphaWrap;
  o.alpha_relative = 0.1;
  o.offset_relative = 0.02;
  auto w = geom::repair_watertight(sheet, o);
  ASSERT_TRUE(w) << w.status().to_string();
  EXPECT_EQ(w->fallback_used, "alpha-wrap");
  EXPECT_TRUE(w->verify.passed());
  // The wrap lies within offset (+ sampling slack) of the sheet.
  const double diag = std::sqrt(2.0);
  EXPECT_LE(*w->hausdorff_out_to_in, 0.02 * diag * 1.5);
  EXPECT_GT(*w->hausdorff_out_to_in, 0.0);
}

// repair_watertight(m) by `fallback` alone (no hole filling: filling the
// border of an open sheet would leave a flat double wall) at resolution 12;
// the result must say it used `name` and pass its verification.
geom::Result<geom::RepairResult> repaired_by(const Mesh& m, geom::RepairFallback fallback, const std::string& name) {
  auto o = fast_options();
  o.fill_holes_max_edges = 0;
  o.fallback = fallback;
  o.resolution = 12;
  auto r = geom::repair_watertight(m, o);
  if (r) {
    EXPECT_EQ(r->fallback_used, name);
    EXPECT_TRUE(r->verify.passed());
  }
  return r;
}

// More intersecting pairs than the time limit allows at 0.5 ms each: the arrangement is not
// started (its reason says how many pairs) and auto goes on to the next fallback; with the default
// limit the same cubes take the arrangement.
TEST(RepairWatertight, ArrangementDeclinesMorePairsThanItsTimeLimitAllows) {
  Mesh m = box_between({0, 0, 0}, {2, 2, 2});
  append(m, box_between({1, 1, 1}, {3, 3, 3}));
  auto o = fast_options();
  o.arrangement_time_limit_s = 0.001;  // 2 pairs; the cubes' faces meet in more
  auto r = geom::repair_watertight(m, o);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_NE(r->fallback_used, "arrangement");
  bool declined = false;
  for (const std::string& a : r->fallback_attempts)
    declined |= a.rfind("arrangement:", 0) == 0 && a.find("intersecting pairs: more than") != std::string::npos;
  EXPECT_TRUE(declined) << ::testing::PrintToString(r->fallback_attempts);
}

// Two unit-overlapping cubes [0,2]^3 and [1,3]^3 in one mesh: their union
// has volume 8 + 8 - 1 = 15, and every output triangle lies on its boundary
// (analytic reference: a point of the union's boundary has a coordinate at
// a face of one box and lies in the closed other box's complement or face).
TEST(RepairWatertight, ArrangementKeepsTheUnionOfIntersectingCubes) {
  Mesh m = box_between({0, 0, 0}, {2, 2, 2});
  append(m, box_between({1, 1, 1}, {3, 3, 3}));
  // Per-vertex UVs and per-triangle materials, to see them carried over.
  for (size_t v = 0; v < m.positions.size(); ++v) m.uvs.push_back({double(v), 0.5});
  m.materials.resize(2);
  for (size_t f = 0; f < m.triangles.size(); ++f) m.triangle_materials.push_back(f < 12 ? 0 : 1);
  auto o = fast_options();
  auto r = geom::repair_watertight(m, o);  // the default: auto
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->fallback_used, "arrangement");
  ASSERT_FALSE(r->fallback_attempts.empty());
  EXPECT_EQ(r->fallback_attempts.back(), "arrangement: verified");
  EXPECT_TRUE(r->verify.passed()) << [&] {
    std::string f;
    for (const auto& x : r->verify.failures()) f += x + " ";
    return f;
  }();
  EXPECT_NEAR(*r->volume_after, 15.0, 1e-9);
  auto in_box = [](const Vec3d& p, double lo, double hi) {
    return p[0] >= lo && p[0] <= hi && p[1] >= lo && p[1] <= hi && p[2] >= lo && p[2] <= hi;
  };
  auto strictly_in = [](const Vec3d& p, double lo, double hi) {
    return p[0] > lo && p[0] < hi && p[1] > lo && p[1] < hi && p[2] > lo && p[2] < hi;
  };
  for (const auto& t : r->mesh.triangles) {
    const Vec3d& a = r->mesh.positions[t[0]];
    const Vec3d& b = r->mesh.positions[t[1]];
    const Vec3d& c = r->mesh.positions[t[2]];
    const Vec3d g{(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
    EXPECT_TRUE(in_box(g, 0, 2) || in_box(g, 1, 3));
    EXPECT_FALSE(strictly_in(g, 0, 2) || strictly_in(g, 1, 3)) << g[0] << " " << g[1] << " " << g[2];
  }
  // The faces no intersection touches (x, y or z = 0 of the first cube) stay
  // the input's triangles, bit for bit.
  size_t kept = 0;
  for (size_t f = 0; f < 12; ++f) {
    const auto& t = m.triangles[f];
    bool at_zero = false;
    for (int d = 0; d < 3; ++d)
      at_zero |= m.positions[t[0]][d] == 0 && m.positions[t[1]][d] == 0 && m.positions[t[2]][d] == 0;
    if (!at_zero) continue;
    for (size_t g = 0; g < r->mesh.triangles.size(); ++g) {
      const auto& u = r->mesh.triangles[g];
      if (r->mesh.positions[u[0]] == m.positions[t[0]] && r->mesh.positions[u[1]] == m.positions[t[1]] &&
          r->mesh.positions[u[2]] == m.positions[t[2]]) {
        ++kept;
        // Their attributes come with them.
        ASSERT_EQ(r->mesh.triangle_materials.size(), r->mesh.triangles.size());
        EXPECT_EQ(r->mesh.triangle_materials[g], 0);
        ASSERT_EQ(r->mesh.uvs.size(), r->mesh.positions.size());
        for (int k = 0; k < 3; ++k) EXPECT_EQ(r->mesh.uvs[u[size_t(k)]], m.uvs[t[size_t(k)]]);
      }
    }
  }
  EXPECT_EQ(kept, 6u);
}

// Stiff case: boxes overlapping with coplanar faces (y = 0, y = 2, z = 0,
// z = 2 shared over x in [1, 2]): the coplanar pieces coincide after the
// exact remeshing and must cancel or merge; the union is [0,3]x[0,2]x[0,2].
TEST(RepairWatertight, ArrangementMergesCoplanarOverlaps) {
  Mesh m = box_between({0, 0, 0}, {2, 2, 2});
  append(m, box_between({1, 0, 0}, {3, 2, 2}));
  auto r = geom::repair_watertight(m, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->fallback_used, "arrangement");
  EXPECT_TRUE(r->verify.passed());
  EXPECT_NEAR(*r->volume_after, 12.0, 1e-9);
  for (const auto& t : r->mesh.triangles)
    for (const auto v : t) {
      const Vec3d& p = r->mesh.positions[v];
      // Every vertex on the union box's boundary.
      EXPECT_TRUE(p[0] == 0 || p[0] == 3 || p[1] == 0 || p[1] == 2 || p[2] == 0 || p[2] == 2);
    }
}

// Stiff case: a cube rotated by 0.3 rad about z crossing an axis-aligned
// one far from the origin (x + 1e4): the intersection points are not
// representable and are rounded to double. The union must still verify.
// Its volume is 15 exactly: B is centred on A's edge x = y = 2 and
// symmetric under quarter turns about it, so A's quadrant holds a quarter
// of B's cross-section (area 1), over the z overlap [1, 2].
TEST(RepairWatertight, ArrangementOfARotatedCubeFarFromTheOrigin) {
  const double off = 1e4;
  Mesh m = box_between({off, 0, 0}, {off + 2, 2, 2});
  Mesh b = box_between({-1, -1, 1}, {1, 1, 3});
  const double c = std::cos(0.3), s = std::sin(0.3);
  for (Vec3d& p : b.positions) p = {off + 2 + c * p[0] - s * p[1], 2 + s * p[0] + c * p[1], p[2]};
  append(m, b);
  auto r = geom::repair_watertight(m, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->fallback_used, "arrangement");
  EXPECT_TRUE(r->verify.passed()) << [&] {
    std::string f;
    for (const auto& x : r->verify.failures()) f += x + " ";
    return f;
  }();
  EXPECT_NEAR(*r->volume_after, 15.0, 1e-8);
}

TEST(RepairWatertight, ArrangementDropsAnInnerWall) {
  auto o = fast_options();
  o.fill_holes_max_edges = 0;
  o.fallback = geom::RepairFallback::kArrangement;
  auto r = geom::repair_watertight(inner_wall(), o);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_TRUE(r->verify.passed());
  EXPECT_EQ(r->mesh.num_triangles(), 12u);  // the cube alone
  EXPECT_NEAR(*r->volume_after, 1.0, 1e-12);
  // The output is exactly the input cube, so the distance out -> in is 0 (up to the distance query's rounding);
  // the wall's centre is 0.5 from the nearest faces (in -> out).
  EXPECT_LE(*r->hausdorff_out_to_in, 1e-12);
  EXPECT_NEAR(*r->hausdorff_in_to_out, 0.5, 0.02);
}

TEST(RepairWatertight, MaxDeviationFailsAFarOutput) {
  auto o = fast_options();
  o.fill_holes_max_edges = 0;
  o.fallback = geom::RepairFallback::kArrangement;
  o.max_deviation = 0.1;  // the wall is up to 0.5 / sqrt(3) = 0.29 of the diagonal from the cube
  auto r = geom::repair_watertight(inner_wall(), o);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_TRUE(r->verify.passed());
  EXPECT_FALSE(r->within_deviation);
  o.max_deviation = 0.3;
  r = geom::repair_watertight(inner_wall(), o);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->within_deviation);
}

TEST(RepairWatertight, VoteFallbackResolvesInnerWall) {
  auto r = repaired_by(inner_wall(), geom::RepairFallback::kVote, "vote");
  ASSERT_TRUE(r) << r.status().to_string();
  // The vote keeps the whole cube: marching tetrahedra between voxel
  // centres loses at most about one voxel layer per face.
  EXPECT_NEAR(*r->volume_after, 1.0, 6 * (1.0 / 12));
  // Output to input: within a voxel diagonal. Input to output: the wall's
  // centre is 0.5 from the cube's faces, which the output follows.
  const double h = 1.0 / 12;
  EXPECT_LE(*r->hausdorff_out_to_in, h * std::sqrt(3.0));
  EXPECT_GE(*r->hausdorff_in_to_out, 0.5 - h * std::sqrt(3.0));
  EXPECT_LE(*r->hausdorff_in_to_out, 0.5 + 1e-9);
}

TEST(RepairWatertight, WindingFallbackOnAHoledCube) {
  Mesh m = box_between({0, 0, 0}, {1, 1, 1});
  m.triangles.erase(m.triangles.begin(), m.triangles.begin() + 2);  // the z = 0 face is open
  auto r = repaired_by(m, geom::RepairFallback::kWinding, "winding");
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_NEAR(*r->volume_after, 1.0, 6 * (1.0 / 12));
}

TEST(RepairWatertight, ShellsTouchingAtAVertex) {
  Mesh m = box_between({0, 0, 0}, {1, 1, 1});
  append(m, box_between({1, 1, 1}, {2, 2, 2}));
  // Weld b's corner 0 onto a's corner 7 (both at (1,1,1)): a non-manifold vertex.
  for (auto& t : m.triangles)
    for (auto& v : t)
      if (v == 8) v = 7;
  auto r = geom::check_watertight(m);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->diag.non_manifold_vertices, 1u);
  auto rep = geom::repair_watertight(m, fast_options());
  ASSERT_TRUE(rep) << rep.status().to_string();
  const auto d = geom::diagnose(rep->mesh);
  EXPECT_EQ(d.non_manifold_vertices, 0u);
  EXPECT_TRUE(d.closed);
  EXPECT_EQ(rep->mesh.triangles.size(), 24u);
  EXPECT_NEAR(*rep->volume_after, 2.0, 1e-12);
}

}  // namespace
