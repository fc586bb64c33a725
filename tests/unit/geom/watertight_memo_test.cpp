// The self-intersection memo of repair_watertight (detail::SelfIntersectionMemo): a repeated test
// of the same soup is answered from memory with the pairs and total the test itself gives, a soup
// that differs in one coordinate is tested afresh. References: soups whose intersecting pairs are
// known by construction (separate crossing pairs far apart), and the unmemoized test (outside any
// memo) for the capped requests, whose pairs are the first ones found.
#include <gtest/gtest.h>

#include <cstdint>
#include <utility>
#include <vector>

#include "geom/watertight.h"
#include "internal/repair_bridge.h"
#include "internal/watertight_steps.h"
#include "repair_options.h"
#include "test_meshes.h"

namespace {

using geom::Vec3d;
using geom::detail::SelfIntersectionMemo;
using geom::detail::Soup;
using Pairs = std::vector<std::pair<uint32_t, uint32_t>>;

// k pairs 10 apart along x: triangle 2i in the plane z = 0, triangle 2i + 1 in the plane x = 0.5
// crossing its interior along (0.5, 0.2..1.0, 0). Only the pairs (2i, 2i + 1) intersect.
Soup crossing_pairs(int k) {
  Soup s;
  for (int i = 0; i < k; ++i) {
    const double x = 10.0 * i;
    const uint32_t b = uint32_t(s.points.size());
    s.points.push_back({x + 0, 0, 0});
    s.points.push_back({x + 2, 0, 0});
    s.points.push_back({x + 0, 2, 0});
    s.points.push_back({x + 0.5, 0.2, -1});
    s.points.push_back({x + 0.5, 0.2, 1});
    s.points.push_back({x + 0.5, 1.0, 0});
    s.tris.push_back({b, b + 1, b + 2});
    s.tris.push_back({b + 3, b + 4, b + 5});
  }
  return s;
}

Pairs known_pairs(int k, int skip = -1) {
  Pairs p;
  for (int i = 0; i < k; ++i)
    if (i != skip) p.emplace_back(uint32_t(2 * i), uint32_t(2 * i + 1));
  return p;
}

Pairs test_soup(const Soup& s, size_t max_pairs, size_t* total) {
  auto r = geom::detail::soup_self_intersections(s, max_pairs, total);
  EXPECT_TRUE(r) << r.status().to_string();
  return r ? *r : Pairs{};
}

TEST(SelfIntersectionMemo, RepeatsAnsweredWithTheTestsOwnPairs) {
  const int k = 7;
  const Soup s = crossing_pairs(k);
  // The unmemoized answers, for the capped requests (the first pairs found, sorted).
  std::vector<size_t> caps = {0, 1, 3, size_t(k), SIZE_MAX};
  std::vector<Pairs> plain;
  for (size_t cap : caps) {
    size_t total = 0;
    plain.push_back(test_soup(s, cap, &total));
    EXPECT_EQ(total, size_t(k));
  }
  EXPECT_EQ(plain.back(), known_pairs(k));
  const SelfIntersectionMemo memo;
  const size_t hits0 = SelfIntersectionMemo::hits();
  size_t total = 0;
  EXPECT_EQ(test_soup(s, SIZE_MAX, &total), known_pairs(k));  // tested: nothing to remember yet
  EXPECT_EQ(total, size_t(k));
  EXPECT_EQ(SelfIntersectionMemo::hits(), hits0);
  for (size_t i = 0; i < caps.size(); ++i) {
    total = 0;
    EXPECT_EQ(test_soup(s, caps[i], &total), plain[i]) << "cap " << caps[i];
    EXPECT_EQ(total, size_t(k));
  }
  EXPECT_EQ(SelfIntersectionMemo::hits(), hits0 + caps.size());
}

TEST(SelfIntersectionMemo, ASoupChangedInOneCoordinateIsTestedAfresh) {
  const int k = 5;
  const Soup s = crossing_pairs(k);
  Soup moved = s;
  moved.points[3 * 2 * 2 + 3][2] = 0.5;  // pair 2's crossing triangle lifted off its partner's plane (z 0.5..1)
  moved.points[3 * 2 * 2 + 5][2] = 0.5;
  const SelfIntersectionMemo memo;
  size_t total = 0;
  EXPECT_EQ(test_soup(s, SIZE_MAX, &total), known_pairs(k));
  const size_t hits0 = SelfIntersectionMemo::hits();
  EXPECT_EQ(test_soup(moved, SIZE_MAX, &total), known_pairs(k, 2));
  EXPECT_EQ(total, size_t(k - 1));
  EXPECT_EQ(SelfIntersectionMemo::hits(), hits0);
  // The same triangles in another order are another soup (the pairs are numbered by triangle).
  Soup swapped = s;
  std::swap(swapped.tris[0], swapped.tris[1]);
  EXPECT_EQ(test_soup(swapped, SIZE_MAX, &total), known_pairs(k));
  EXPECT_EQ(SelfIntersectionMemo::hits(), hits0);
  // Both still remembered.
  EXPECT_EQ(test_soup(moved, 0, &total), Pairs{});
  EXPECT_EQ(total, size_t(k - 1));
  EXPECT_EQ(test_soup(s, 0, &total), Pairs{});
  EXPECT_EQ(total, size_t(k));
  EXPECT_EQ(SelfIntersectionMemo::hits(), hits0 + 2);
}

TEST(SelfIntersectionMemo, ForgottenWhenTheOutermostScopeEnds) {
  const Soup s = crossing_pairs(3);
  size_t total = 0;
  {
    const SelfIntersectionMemo outer;
    test_soup(s, 0, &total);
    {
      const SelfIntersectionMemo inner;  // a nested repair: the outer memory stays
      const size_t h = SelfIntersectionMemo::hits();
      test_soup(s, 0, &total);
      EXPECT_EQ(SelfIntersectionMemo::hits(), h + 1);
    }
    const size_t h = SelfIntersectionMemo::hits();
    test_soup(s, 0, &total);
    EXPECT_EQ(SelfIntersectionMemo::hits(), h + 1);
  }
  const SelfIntersectionMemo again;
  const size_t h = SelfIntersectionMemo::hits();
  test_soup(s, 0, &total);
  EXPECT_EQ(SelfIntersectionMemo::hits(), h);
  EXPECT_EQ(total, 3u);
}

// The repair (which holds a memo: the arrangement's second pass verifies its output, then the
// caller verifies it again) reports the verification a fresh verify_watertight gives its output.
TEST(SelfIntersectionMemo, RepairReportsAFreshVerification) {
  geom::Mesh m = test_meshes::box_between({0, 0, 0}, {2, 2, 2});
  test_meshes::append(m, test_meshes::box_between({1, 1, 1}, {3, 3, 3}));
  const size_t hits0 = SelfIntersectionMemo::hits();
  auto r = geom::repair_watertight(m, test_repair::fast_options(16, 5000));
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->fallback_used, "arrangement");
  EXPECT_GT(SelfIntersectionMemo::hits(), hits0);
  auto fresh = geom::verify_watertight(r->mesh, test_repair::fast_options(16, 5000).verify);
  ASSERT_TRUE(fresh);
  EXPECT_EQ(fresh->passed(), r->verify.passed());
  EXPECT_EQ(fresh->self_intersection_free, r->verify.self_intersection_free);
  EXPECT_TRUE(r->verify.passed());
  // The input intersects itself: the diagnosis (tested before anything is remembered) says so.
  EXPECT_GT(r->before.self_intersecting_pairs, 0u);
}

}  // namespace
