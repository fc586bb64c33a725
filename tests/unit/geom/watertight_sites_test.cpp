// Unit tests of the per-site report of geom::repair_watertight
// (RepairResult::sites, watertight_sites.cpp). References: the generated
// defects' known positions, the triangles of the output that are not in the
// input (found here by their corner positions) and their brute-force
// distance to the input (Ericson's closest point, tests/support), never the
// repair's own distance code.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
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

using test_repair::fast_options;

std::array<Vec3d, 3> corners(const Mesh& m, const Tri& t) {
  std::array<Vec3d, 3> c{m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]};
  std::sort(c.begin(), c.end());
  return c;
}

// The largest brute-force distance to `in` of the vertices and centroids of
// the output triangles that are not input triangles; their count.
double new_triangles_deviation(const Mesh& in, const Mesh& out, size_t* count) {
  std::set<std::array<Vec3d, 3>> inputs;
  for (const Tri& t : in.triangles) inputs.insert(corners(in, t));
  double worst = 0;
  *count = 0;
  for (const Tri& t : out.triangles) {
    if (inputs.count(corners(out, t))) continue;
    ++*count;
    const Vec3d &a = out.positions[t[0]], &b = out.positions[t[1]], &c = out.positions[t[2]];
    for (const Vec3d& p : {a, b, c, geom::scale(geom::add(geom::add(a, b), c), 1.0 / 3)})
      worst = std::max(worst, brute_force::distance_to(in, p));
  }
  return worst;
}

TEST(RepairSites, FilledHoleReportsItsFillAndDeviation) {
  Mesh cube = test_meshes::box_between({0, 0, 0}, {1, 1, 1});
  cube.triangles.erase(cube.triangles.begin() + 1);
  auto r = geom::repair_watertight(cube, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  ASSERT_TRUE(r->verify.passed());
  const geom::SiteRepair* loop = nullptr;
  for (const auto& s : r->sites)
    if (s.site.kind == "boundary_loop") loop = &s;
  ASSERT_NE(loop, nullptr);
  EXPECT_EQ(loop->site.size, 3u);
  EXPECT_EQ(loop->action, "changed by fill_holes");
  EXPECT_EQ(loop->removed_triangles, 0u);
  size_t fresh = 0;
  const double expected = new_triangles_deviation(cube, r->mesh, &fresh);
  EXPECT_EQ(loop->new_triangles, fresh);  // the whole fill is near the hole of a unit cube
  EXPECT_GT(fresh, 0u);
  EXPECT_NEAR(loop->deviation, expected, 1e-12);
  EXPECT_GT(loop->deviation, 0.1);  // a fill is not on the input
  // The loop reaches from its representative vertex to its farthest vertex:
  // a right triangle with unit legs, at most sqrt 2.
  EXPECT_GT(loop->site.radius, 0.99);
  EXPECT_LE(loop->site.radius, std::sqrt(2.0) + 1e-12);
  EXPECT_GE(r->sites_total, r->sites.size());
}

TEST(RepairSites, ShelledSheetDeviationIsTheThickness) {
  Mesh sheet;
  for (int j = 0; j <= 4; ++j)
    for (int i = 0; i <= 4; ++i) sheet.positions.push_back({i / 4.0, j / 4.0, 0.05 * i * j / 16.0});
  for (uint32_t j = 0; j < 4; ++j)
    for (uint32_t i = 0; i < 4; ++i) {
      const uint32_t a = j * 5 + i;
      sheet.triangles.push_back({a, a + 1, a + 6});
      sheet.triangles.push_back({a, a + 6, a + 5});
    }
  auto r = geom::repair_watertight(sheet, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  ASSERT_TRUE(r->verify.passed());
  ASSERT_EQ(r->open_surfaces.chosen, "shell");
  ASSERT_FALSE(r->sites.empty());
  const auto& s = r->sites[0];
  EXPECT_EQ(s.site.kind, "boundary_loop");
  EXPECT_EQ(s.action, "changed by open_surfaces");
  size_t fresh = 0;
  const double expected = new_triangles_deviation(sheet, r->mesh, &fresh);
  EXPECT_EQ(s.new_triangles, fresh);
  EXPECT_NEAR(s.deviation, expected, 1e-12);
  const double t = r->open_surfaces.thickness;
  EXPECT_LE(s.deviation, t * (1 + 1e-9));
  EXPECT_GE(s.deviation, 0.9 * t);
}

TEST(RepairSites, PerfectMeshHasNoneAndTheCapHolds) {
  auto p = geom::repair_watertight(test_meshes::box_between({0, 0, 0}, {1, 1, 1}), fast_options());
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->sites.empty());
  EXPECT_EQ(p->sites_total, 0u);
  // Three holes, cap 2: two listed, all counted.
  Mesh cube = test_meshes::box_between({0, 0, 0}, {1, 1, 1});
  cube.triangles = {cube.triangles[0], cube.triangles[2], cube.triangles[4],  cube.triangles[6], cube.triangles[7],
                    cube.triangles[8], cube.triangles[9], cube.triangles[10], cube.triangles[11]};
  auto o = fast_options();
  o.max_site_reports = 2;
  auto r = geom::repair_watertight(cube, o);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->sites.size(), 2u);
  EXPECT_GE(r->sites_total, r->before.diag.boundary_loops);
  o.max_site_reports = 0;
  auto z = geom::repair_watertight(cube, o);
  ASSERT_TRUE(z);
  EXPECT_TRUE(z->sites.empty());
}

}  // namespace
