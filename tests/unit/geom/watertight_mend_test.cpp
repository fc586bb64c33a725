// The arrangement fallback's mending of its selection (detail::mend_selection,
// issue 14): a hole closed with a dropped piece, a fin dropped, a hole with no
// closing piece left as it is. References independent of the code: edge uses
// counted here, and the generalized winding number by brute force (the
// solid-angle sum of Van Oosterom and Strackee, not geom::WindingTree).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "geom/watertight.h"
#include "internal/watertight_steps.h"
#include "repair_options.h"
#include "test_meshes.h"

namespace {

using geom::Tri;
using geom::Vec3d;

struct Pieces {
  std::vector<Vec3d> points;
  std::vector<Tri> tris;
  std::vector<int> emit;  // 1 selected as stored, -1 selected reversed, 0 dropped
};

// The unit cube's 12 outward triangles, all selected.
Pieces cube() {
  const geom::Mesh m = test_meshes::box_between({0, 0, 0}, {1, 1, 1});
  return {m.positions, m.triangles, std::vector<int>(m.triangles.size(), 1)};
}

uint32_t add_point(Pieces& p, const Vec3d& v) {
  p.points.push_back(v);
  return uint32_t(p.points.size() - 1);
}

std::vector<Tri> selected(const Pieces& p) {
  std::vector<Tri> out;
  for (size_t f = 0; f < p.tris.size(); ++f) {
    if (p.emit[f] == 0) continue;
    Tri t = p.tris[f];
    if (p.emit[f] < 0) std::swap(t[1], t[2]);
    out.push_back(t);
  }
  return out;
}

// Every edge used exactly once in each direction.
bool closed_and_consistent(const std::vector<Tri>& tris) {
  std::map<std::pair<uint32_t, uint32_t>, int> uses;
  for (const Tri& t : tris)
    for (int k = 0; k < 3; ++k) ++uses[{t[size_t(k)], t[size_t((k + 1) % 3)]}];
  for (const auto& [e, n] : uses) {
    if (n != 1) return false;
    auto rev = uses.find({e.second, e.first});
    if (rev == uses.end() || rev->second != 1) return false;
  }
  return true;
}

double brute_winding(const std::vector<Vec3d>& pts, const std::vector<Tri>& tris, const Vec3d& q) {
  double sum = 0;
  for (const Tri& t : tris) {
    Vec3d a, b, c;
    for (int d = 0; d < 3; ++d) a[d] = pts[t[0]][d] - q[d], b[d] = pts[t[1]][d] - q[d], c[d] = pts[t[2]][d] - q[d];
    auto len = [](const Vec3d& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); };
    auto dot = [](const Vec3d& u, const Vec3d& v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; };
    const double det =
        a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    const double la = len(a), lb = len(b), lc = len(c);
    sum += 2 * std::atan2(det, la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb);
  }
  return sum / (4 * std::numbers::pi);
}

void mend(Pieces& p, size_t* taken, size_t* fins) {
  std::vector<double> area(p.tris.size(), 1.0);
  geom::detail::mend_selection(p.tris, area, p.emit, taken, fins);
}

// The cube's triangle f as a new piece of its own, reversed (so that only the reversed orientation closes the hole).
void add_reversed_copy(Pieces& p, size_t f) {
  Tri t = p.tris[f];
  std::swap(t[1], t[2]);
  p.tris.push_back(t);
  p.emit.push_back(0);
}

}  // namespace

// One cube triangle dropped (a probe error): the piece with its corners,
// stored reversed, is taken back the right way round; a piece from the
// hole's edge to a point outside (it would open two edges to close one) is
// not. The result bounds the cube: winding 1 inside, 0 outside, by brute force.
TEST(MendSelection, TakesBackTheDroppedPieceThatClosesAHole) {
  Pieces p = cube();
  const size_t hole = 3;
  p.emit[hole] = 0;
  const Tri h = p.tris[hole];
  add_reversed_copy(p, hole);
  const uint32_t out = add_point(p, {0.5, 0.5, 3});
  p.tris.push_back({h[1], h[0], out});
  p.emit.push_back(0);
  // The dropped triangle itself is no candidate here (no area): its reversed copy has to be turned round.
  std::vector<double> area(p.tris.size(), 1.0);
  area[hole] = 0;
  size_t taken = 0, fins = 0;
  geom::detail::mend_selection(p.tris, area, p.emit, &taken, &fins);
  EXPECT_EQ(taken, 1u);
  EXPECT_EQ(fins, 0u);
  EXPECT_EQ(p.emit[12], -1);  // the reversed copy, flipped back
  EXPECT_EQ(p.emit[13], 0);
  const std::vector<Tri> s = selected(p);
  EXPECT_EQ(s.size(), 12u);
  EXPECT_TRUE(closed_and_consistent(s));
  EXPECT_NEAR(brute_winding(p.points, s, {0.5, 0.5, 0.5}), 1.0, 1e-12);
  EXPECT_NEAR(brute_winding(p.points, s, {0.3, 0.6, 0.2}), 1.0, 1e-12);
  EXPECT_NEAR(brute_winding(p.points, s, {2, 0.5, 0.5}), 0.0, 1e-12);
  EXPECT_NEAR(brute_winding(p.points, s, {0.5, -1, 0.5}), 0.0, 1e-12);
}

// A fin on a cube edge (three pieces on that edge, its other two edges
// free) is dropped; the two cube triangles on that edge, whose removal would
// open two closed edges to mend one, stay.
TEST(MendSelection, DropsAFinButNotTheSurfaceUnderIt) {
  Pieces p = cube();
  const Tri t0 = p.tris[0];
  const uint32_t tip = add_point(p, {-1, -1, -1});
  p.tris.push_back({t0[0], t0[1], tip});
  p.emit.push_back(1);
  size_t taken = 0, fins = 0;
  mend(p, &taken, &fins);
  EXPECT_EQ(fins, 1u);
  EXPECT_EQ(taken, 0u);
  EXPECT_EQ(p.emit[12], 0);
  for (size_t f = 0; f < 12; ++f) EXPECT_EQ(p.emit[f], 1) << f;
  const std::vector<Tri> s = selected(p);
  EXPECT_TRUE(closed_and_consistent(s));
  EXPECT_NEAR(brute_winding(p.points, s, {0.5, 0.5, 0.5}), 1.0, 1e-12);
  EXPECT_NEAR(brute_winding(p.points, s, {-0.5, -0.5, -0.4}), 0.0, 1e-12);
}

// A hole that no piece closes stays as it is: nothing around it is dropped
// (the hole does not grow, though triangle 8 has two of its edges on it) and
// the piece to the outside point is not taken.
TEST(MendSelection, LeavesAHoleNoPieceClosesAsItIs) {
  Pieces p = cube();
  p.emit[0] = p.emit[4] = p.emit[5] = 0;  // face y = 0 and half of z = 0 open
  std::vector<double> area(p.tris.size(), 1.0);
  area[0] = area[4] = area[5] = 0;  // not candidates
  const Tri h = p.tris[5];
  const uint32_t out = add_point(p, {0.5, 0.5, 3});
  p.tris.push_back({h[1], h[0], out});
  p.emit.push_back(0);
  area.push_back(1.0);
  const std::vector<int> before = p.emit;
  size_t taken = 0, fins = 0;
  geom::detail::mend_selection(p.tris, area, p.emit, &taken, &fins);
  EXPECT_EQ(taken, 0u);
  EXPECT_EQ(fins, 0u);
  EXPECT_EQ(p.emit, before);
}

// A cube of inward orientation crossing an outward one: winding -1 inside
// it (brute force), so the winding rule drops it whole and the arrangement
// would return the outward cube alone. It declines (more than 5 % of the area
// beside negative winding) and the alpha wrap closes the mesh instead.
TEST(MendSelection, ArrangementDeclinesPartsOfInwardOrientation) {
  geom::Mesh m = test_meshes::box_between({0, 0, 0}, {2, 2, 2});
  test_meshes::append(m, test_meshes::flipped(test_meshes::box_between({1, 1, 1}, {3, 3, 3})));
  ASSERT_NEAR(brute_winding(m.positions, m.triangles, {2.5, 2.5, 2.5}), -1.0, 1e-12);
  ASSERT_NEAR(brute_winding(m.positions, m.triangles, {0.5, 0.5, 0.5}), 1.0, 1e-12);
  geom::RepairOptions o = test_repair::fast_options();
  o.remove_self_intersections = false;  // the arrangement's case, not CGAL's local removal
  auto r = geom::repair_watertight(m, o);
  ASSERT_TRUE(r) << r.status().to_string();
  ASSERT_FALSE(r->fallback_attempts.empty());
  EXPECT_NE(r->fallback_attempts[0].find("negative winding"), std::string::npos) << r->fallback_attempts[0];
  EXPECT_EQ(r->fallback_used, "alpha-wrap");
  EXPECT_TRUE(r->verify.passed());
}

// A crack of 1e-10 of the diagonal: vertex 7 of the cube has a copy that
// far away, used by one triangle. TetGen would take the two for one point;
// the selection snaps them (within 1e-8 of the diagonal) and comes out
// closed (edge uses counted here) and bounding the cube (brute force).
TEST(MendSelection, ArrangementSnapsPointsWithinTetgensTolerance) {
  Pieces p = cube();
  const uint32_t copy = add_point(p, {1 + 1e-10, 1, 1});
  size_t users = 0;
  for (Tri& t : p.tris)
    if (t == Tri{3, 7, 5}) t = {3, copy, 5}, ++users;
  ASSERT_EQ(users, 1u);
  ASSERT_FALSE(closed_and_consistent(p.tris));
  const geom::detail::Soup refined{p.points, p.tris};
  std::vector<uint32_t> source(p.tris.size());
  for (uint32_t f = 0; f < source.size(); ++f) source[f] = f;
  geom::detail::ArrangementStats stats;
  geom::detail::Soup out;
  std::vector<uint32_t> out_source;
  ASSERT_TRUE(geom::detail::arrangement_select(refined, source, &stats, &out, &out_source));
  EXPECT_EQ(stats.snapped, 1u);
  EXPECT_EQ(out.tris.size(), 12u);
  EXPECT_TRUE(closed_and_consistent(out.tris));
  EXPECT_NEAR(brute_winding(out.points, out.tris, {0.5, 0.5, 0.5}), 1.0, 1e-9);
  EXPECT_NEAR(brute_winding(out.points, out.tris, {1.5, 0.5, 0.5}), 0.0, 1e-9);
}
