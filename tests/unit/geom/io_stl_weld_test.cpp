// The binary STL reader welds corners on threads in hash buckets: a soup large
// enough for many buckets and blocks, with -0 and +0 and many repeats, against
// first-seen numbering by an ordered map; and the first non-finite corner of
// several is the one named.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "geom/io.h"

namespace {

std::string binary_stl(const std::vector<std::array<float, 3>>& corners) {
  const uint32_t n = uint32_t(corners.size() / 3);
  std::string b(80, ' ');
  b.append(reinterpret_cast<const char*>(&n), 4);
  for (uint32_t t = 0; t < n; ++t) {
    float rec[12] = {0, 0, 1};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) rec[3 + 3 * k + a] = corners[3 * t + size_t(k)][size_t(a)];
    b.append(reinterpret_cast<const char*>(rec), 48);
    b.append(2, '\0');
  }
  return b;
}

TEST(StlWeld, ManyBucketsGiveFirstSeenIdsAndMinusZeroEqualsZero) {
  std::mt19937 rng(5);
  // 200k facets over a 40^3 lattice around 0, where every zero coordinate is -0 half of the time.
  std::vector<std::array<float, 3>> corners(600000);
  for (auto& c : corners)
    for (float& x : c) {
      x = float(int(rng() % 40) - 20) * 0.25f;
      if (x == 0 && rng() % 2) x = -0.f;
    }
  const std::string b = binary_stl(corners);
  auto r = geom::parse_mesh(b, "soup.stl", geom::ReadOptions{});
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  std::map<std::array<float, 3>, uint32_t> id;  // keys with -0 made +0
  std::vector<std::array<float, 3>> first_seen;
  for (size_t c = 0; c < corners.size(); ++c) {
    std::array<float, 3> k = corners[c];
    for (float& x : k) x = x == 0 ? 0.f : x;
    auto [it, fresh] = id.try_emplace(k, uint32_t(first_seen.size()));
    if (fresh) first_seen.push_back(corners[c]);  // the first corner's own value is kept (-0 or +0)
    ASSERT_EQ(r->triangles[c / 3][c % 3], it->second) << "corner " << c;
  }
  ASSERT_EQ(r->positions.size(), first_seen.size());
  for (size_t v = 0; v < first_seen.size(); ++v)
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(r->positions[v][size_t(a)], double(first_seen[v][size_t(a)]));
      EXPECT_EQ(std::signbit(r->positions[v][size_t(a)]), std::signbit(first_seen[v][size_t(a)]));
    }
}

TEST(StlWeld, TheFirstNonFiniteCornerIsNamed) {
  std::mt19937 rng(9);
  std::vector<std::array<float, 3>> corners(300000);
  for (auto& c : corners)
    for (float& x : c) x = float(rng() % 1000);
  corners[250001][2] = std::nanf("");  // later, in another block
  corners[123457][1] = INFINITY;       // the first
  corners[123457][2] = std::nanf("");
  auto r = geom::parse_mesh(binary_stl(corners), "bad.stl", geom::ReadOptions{});
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("triangle 41152 vertex 1 has a non-finite coordinate"), std::string::npos)
      << r.status().message();
  ASSERT_TRUE(r.status().loc().has_value());
  EXPECT_EQ(r.status().loc()->byte, int64_t(84 + 50 * 41152 + 12 + 12 * 1 + 4 * 1));
}

}  // namespace
