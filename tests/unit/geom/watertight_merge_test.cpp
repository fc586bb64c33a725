// detail::merge_close (the vertex merge of the repair and the arrangement's snapping within
// TetGen's tolerance) against the brute-force clusters: every pair within the tolerance joined,
// each cluster represented by its smallest index.
#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "geom/vec.h"
#include "internal/watertight_steps.h"

namespace {

using geom::Vec3d;

std::vector<int64_t> brute_force_clusters(const std::vector<Vec3d>& p, double tol) {
  std::vector<int64_t> rep(p.size());
  std::iota(rep.begin(), rep.end(), 0);
  auto find = [&](int64_t x) {
    while (rep[size_t(x)] != x) x = rep[size_t(x)];
    return x;
  };
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (geom::dist(p[i], p[j]) <= tol) {
        const int64_t a = find(int64_t(i)), b = find(int64_t(j));
        if (a != b) rep[size_t(std::max(a, b))] = std::min(a, b);
      }
  for (size_t i = 0; i < p.size(); ++i) rep[i] = find(int64_t(i));
  return rep;
}

TEST(MergeClose, MatchesBruteForceClusters) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> u(-1, 1), jitter(-0.004, 0.004);
  for (double tol : {0.0, 0.003, 0.01, 0.05}) {
    // Points in tight groups (chains across cell borders included) and stragglers, negative
    // coordinates too (cells below zero).
    std::vector<Vec3d> p;
    for (int g = 0; g < 150; ++g) {
      const Vec3d c{u(rng), u(rng), u(rng)};
      const int n = 1 + int(rng() % 5);
      for (int k = 0; k < n; ++k) p.push_back({c[0] + jitter(rng), c[1] + jitter(rng), c[2] + jitter(rng)});
      if (g % 7 == 0) p.push_back(c), p.push_back(c);  // exact duplicates
    }
    const std::vector<int64_t> got = geom::detail::merge_close(p, tol);
    const std::vector<int64_t> want = brute_force_clusters(p, tol);
    EXPECT_EQ(got, want) << "tolerance " << tol;
    size_t merged = 0;
    for (size_t i = 0; i < got.size(); ++i) merged += got[i] != int64_t(i);
    EXPECT_GT(merged, 0u) << "tolerance " << tol;  // the case is not trivial
  }
}

}  // namespace
