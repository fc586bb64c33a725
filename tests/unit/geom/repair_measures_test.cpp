// Unit tests of the repair's measures and shortcuts (watertight.h,
// internal/watertight_steps.h, internal/repair_bridge.h): the input area
// kept, the Hausdorff distance that skips the triangles both sides have,
// the verification that stops at its first failure, and the
// self-intersection removal not attempted on many pairs. References: a
// brute-force search of every output triangle for each input triangle's
// corners, analytic areas and distances, the full verification, and the
// repair run with the removal switched off.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "geom/vec.h"
#include "geom/watertight.h"
#include "internal/repair_bridge.h"
#include "internal/watertight_steps.h"
#include "repair_options.h"
#include "test_meshes.h"

namespace {

using geom::Mesh;
using geom::Tri;
using geom::Vec3d;
using test_meshes::append;
using test_meshes::box_between;

using test_repair::fast_options;

// Two cubes [0,2]^3 and [1,3]^3 in one mesh: they intersect.
Mesh overlapping_cubes() {
  Mesh m = box_between({0, 0, 0}, {2, 2, 2});
  append(m, box_between({1, 1, 1}, {3, 3, 3}));
  return m;
}

double area(const Mesh& m, const Tri& t) {
  const Vec3d &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
  return 0.5 * geom::norm(geom::cross(geom::sub(b, a), geom::sub(c, a)));
}

// Brute force: each input triangle against every output triangle, by its
// three corner positions in any order (each corner matched once).
double area_kept_brute_force(const Mesh& in, const Mesh& out) {
  double kept = 0, total = 0;
  for (const Tri& t : in.triangles) {
    total += area(in, t);
    bool found = false;
    for (const Tri& u : out.triangles) {
      std::array<bool, 3> used{};
      int matched = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          if (!used[size_t(j)] && in.positions[t[size_t(i)]] == out.positions[u[size_t(j)]]) {
            used[size_t(j)] = true;
            ++matched;
            break;
          }
      found |= matched == 3;
    }
    if (found) kept += area(in, t);
  }
  return kept / total;
}

// The arrangement keeps the faces no intersection touches: x, y, z = 0 of
// the first cube and x, y, z = 3 of the second, half of the input's area.
TEST(RepairMeasures, AreaKeptByTheArrangementIsTheUntouchedFaces) {
  const Mesh m = overlapping_cubes();
  auto r = geom::repair_watertight(m, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  ASSERT_EQ(r->fallback_used, "arrangement");
  EXPECT_NEAR(r->input_area_kept, area_kept_brute_force(m, r->mesh), 1e-12);
  EXPECT_NEAR(r->input_area_kept, 0.5, 1e-12);
}

// Orientation is ignored (an inward cube comes back reversed: all kept); a
// filled hole keeps every input triangle; the alpha wrap keeps none.
TEST(RepairMeasures, AreaKeptAgainstBruteForce) {
  const Mesh inward = test_meshes::flipped(box_between({0, 0, 0}, {1, 1, 1}));
  auto r = geom::repair_watertight(inward, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  ASSERT_FALSE(r->unchanged);
  EXPECT_EQ(r->input_area_kept, 1.0);
  EXPECT_EQ(area_kept_brute_force(inward, r->mesh), 1.0);

  Mesh holed = box_between({0, 0, 0}, {1, 1, 1});
  holed.triangles.erase(holed.triangles.begin() + 3);
  r = geom::repair_watertight(holed, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->input_area_kept, 1.0);

  // Unequal triangles, a part of them kept: the measure is by area, not by count.
  Mesh out = box_between({0, 0, 0}, {1, 1, 1});
  out.triangles.erase(out.triangles.begin() + 1);
  Mesh in = out;
  in.positions.push_back({0.5, 0.5, 0.5});
  in.triangles.push_back({0, 1, uint32_t(in.positions.size() - 1)});  // not in `out`
  const double expected = area_kept_brute_force(in, out);
  EXPECT_GT(expected, 0.9);
  EXPECT_LT(expected, 1.0);
  EXPECT_NEAR(geom::detail::input_area_kept(in, out), expected, 1e-15);

  auto o = fast_options();
  o.fallback = geom::RepairFallback::kAlphaWrap;
  r = geom::repair_watertight(overlapping_cubes(), o);
  ASSERT_TRUE(r) << r.status().to_string();
  ASSERT_EQ(r->fallback_used, "alpha-wrap");
  EXPECT_EQ(r->input_area_kept, area_kept_brute_force(overlapping_cubes(), r->mesh));
  EXPECT_LT(r->input_area_kept, 0.01);
}

// a: a unit right triangle t0 (also in b) and t1, t0 moved by h along its
// normal; every point of t1 is exactly h from t0 (its foot is inside t0),
// every point of t0 is on b. With the mask the samples of t0 are skipped;
// the result is h either way.
TEST(RepairMeasures, HausdorffSkipsTheSharedTriangles) {
  const double h = 0.125;
  geom::detail::Soup a{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, h}, {1, 0, h}, {0, 1, h}}, {{0, 1, 2}, {3, 4, 5}}};
  geom::detail::Soup b{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}};
  const std::vector<char> mask{1, 0};
  auto masked = geom::detail::hausdorff_one_sided(a, b, 1000, &mask);
  auto full = geom::detail::hausdorff_one_sided(a, b, 1000);
  ASSERT_TRUE(masked && full);
  EXPECT_NEAR(*masked, h, 1e-15);
  EXPECT_NEAR(*full, h, 1e-15);
  // The mask is what decides: marking the lifted triangle as shared (it is not) skips it, and the
  // distance drops to that of the triangle both have.
  const std::vector<char> wrong{0, 1};
  auto skipped = geom::detail::hausdorff_one_sided(a, b, 1000, &wrong);
  ASSERT_TRUE(skipped);
  EXPECT_EQ(*skipped, 0.0);
  // Every triangle of a shared: nothing is queried, the distance is 0.
  geom::detail::Soup only_t0{a.points, {{0, 1, 2}}};
  const std::vector<char> all{1};
  auto none = geom::detail::hausdorff_one_sided(only_t0, b, 1000, &all);
  ASSERT_TRUE(none);
  EXPECT_EQ(*none, 0.0);
  // The repair: a filled hole keeps the input, so in -> out is exactly 0.
  Mesh holed = box_between({0, 0, 0}, {1, 1, 1});
  holed.triangles.erase(holed.triangles.begin() + 3);
  auto r = geom::repair_watertight(holed, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(*r->hausdorff_in_to_out, 0.0);
}

// The verification that stops at its first failure agrees with the full one
// on what it ran; on a passing mesh it is the full one.
TEST(RepairMeasures, VerificationUntilFailure) {
  const Mesh cubes = overlapping_cubes();  // closed, manifold, but self-intersecting
  geom::VerifyOptions vo;
  vo.voxel_resolution = 16;
  auto full = geom::verify_watertight(cubes, vo);
  auto quick = geom::detail::verify_watertight(cubes, vo, /*until_failure=*/true);
  ASSERT_TRUE(full && quick);
  EXPECT_FALSE(full->self_intersection_free);
  EXPECT_TRUE(full->tetgen_run);  // the public verification runs every check
  EXPECT_FALSE(quick->passed());
  EXPECT_FALSE(quick->self_intersection_free);
  EXPECT_FALSE(quick->tetgen_run);
  EXPECT_EQ(quick->closed, full->closed);
  EXPECT_EQ(quick->manifold, full->manifold);
  // The checks it skipped are named apart, not reported as failed.
  EXPECT_EQ(quick->not_run, (std::vector<std::string>{"voxels_agree", "tetgen"}));
  EXPECT_EQ(quick->failures(), (std::vector<std::string>{"self_intersection_free", "not run: voxels_agree tetgen"}));
  EXPECT_TRUE(full->not_run.empty());
  const std::vector<std::string> all = full->failures();
  EXPECT_EQ(std::count(all.begin(), all.end(), "self_intersection_free"), 1);
  EXPECT_EQ(std::count_if(all.begin(), all.end(), [](const std::string& f) { return f.rfind("not run", 0) == 0; }), 0);

  const Mesh cube = box_between({0, 0, 0}, {1, 1, 1});
  full = geom::verify_watertight(cube, vo);
  quick = geom::detail::verify_watertight(cube, vo, true);
  ASSERT_TRUE(full && quick);
  EXPECT_TRUE(quick->passed());
  EXPECT_TRUE(quick->tetgen_run);
  EXPECT_EQ(quick->tets, full->tets);
  EXPECT_EQ(quick->tet_volume, full->tet_volume);

  // The repair's final report is complete even though the local output's
  // check stopped early (the arrangement's output is verified in full).
  auto r = geom::repair_watertight(cubes, fast_options());
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_TRUE(r->verify.passed());
  EXPECT_TRUE(r->verify.tetgen_run);
}

// Above self_intersection_max_pairs, with a fallback to follow, CGAL's
// removal is not attempted: the result is that of the repair without it.
TEST(RepairMeasures, SelfIntersectionRemovalNotAttemptedOnManyPairs) {
  const Mesh cubes = overlapping_cubes();
  auto o = fast_options();
  o.self_intersection_max_pairs = 1;
  auto r = geom::repair_watertight(cubes, o);
  ASSERT_TRUE(r) << r.status().to_string();
  const geom::RepairStep* step = nullptr;
  for (const auto& s : r->steps)
    if (s.name == "remove_self_intersections") step = &s;
  ASSERT_NE(step, nullptr);
  EXPECT_FALSE(step->applied);
  EXPECT_NE(step->detail.find("not attempted"), std::string::npos) << step->detail;

  auto off = fast_options();
  off.remove_self_intersections = false;
  auto ref = geom::repair_watertight(cubes, off);
  ASSERT_TRUE(ref) << ref.status().to_string();
  EXPECT_EQ(r->mesh.positions, ref->mesh.positions);
  EXPECT_EQ(r->mesh.triangles, ref->mesh.triangles);

  // Without a fallback it is still tried (nothing else would resolve them).
  o.fallback = geom::RepairFallback::kOff;
  r = geom::repair_watertight(cubes, o);
  ASSERT_TRUE(r) << r.status().to_string();
  step = nullptr;
  for (const auto& s : r->steps)
    if (s.name == "remove_self_intersections") step = &s;
  ASSERT_NE(step, nullptr);
  EXPECT_TRUE(step->applied) << step->detail;
}

}  // namespace
