// Tests of geom::billboard_cloud_2d: every face on exactly one line; every
// face's ends and interior points, projected on their line, decided valid by
// the exact predicate geom::is_valid_exact (independent of the face validity
// the builder uses) and measured from dense viewpoints of the segment; far
// trees share lines, and a face next to the viewcell keeps its own line.
#include "geom/billboard_2d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "geom/vec.h"

namespace {

using geom::Vec2d;

std::vector<std::array<Vec2d, 2>> forest(int trees, double r0, double r1, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::array<Vec2d, 2>> f;
  for (int t = 0; t < trees; ++t) {
    const double r = r0 + (r1 - r0) * u(rng), a = 2 * geom::kPi * u(rng), q = geom::kPi * u(rng);
    const Vec2d c{r * std::cos(a), r * std::sin(a)};
    f.push_back({Vec2d{c[0] - std::cos(q), c[1] - std::sin(q)}, Vec2d{c[0] + std::cos(q), c[1] + std::sin(q)}});
  }
  return f;
}

TEST(Billboard2d, EveryFaceOnceAndEveryProjectionExactlyValid) {
  const auto faces = forest(300, 30, 200, 3);
  const geom::Viewcell2 cell = geom::Viewcell2::segment({-5, 0}, {5, 0});
  geom::Billboard2Options o;
  o.theta = geom::deg_to_rad(0.5);
  o.directions = 90;
  geom::Billboard2Stats st;
  auto r = geom::billboard_cloud_2d(faces, cell, o, &st);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  std::vector<int> seen(faces.size(), 0);
  size_t invalid = 0, measured_over = 0;
  for (const auto& line : *r) {
    EXPECT_NEAR(geom::norm(line.normal), 1, 1e-12);
    for (uint32_t f : line.faces) {
      ++seen[f];
      for (double l : {0.0, 0.1, 0.37, 0.5, 0.81, 1.0}) {
        const Vec2d m = geom::lerp(faces[f][0], faces[f][1], l), s = geom::project_on_line(line, m);
        EXPECT_NEAR(geom::dot(s, line.normal), line.offset, 1e-9 * (1 + std::fabs(line.offset)));
        auto ok = geom::is_valid_exact(cell, m, s, o.theta);
        ASSERT_TRUE(ok.is_ok());
        invalid += !*ok;
        for (int k = 0; k <= 200; ++k) {
          const Vec2d v{-5 + 10.0 * k / 200, 0}, a = geom::sub(m, v), b = geom::sub(s, v);
          measured_over += std::atan2(std::fabs(geom::cross(a, b)), geom::dot(a, b)) > o.theta * (1 + 1e-9);
        }
      }
    }
  }
  for (size_t f = 0; f < faces.size(); ++f) EXPECT_EQ(seen[f], 1) << f;
  EXPECT_EQ(invalid, 0u);
  EXPECT_EQ(measured_over, 0u);
  EXPECT_EQ(st.lines, r->size());
  EXPECT_LT(st.lines, faces.size() / 4);  // far trees share lines
}

TEST(Billboard2d, AFaceOnTheViewcellLineKeepsItsOwn) {
  // A face crossing the viewcell's line right next to it cannot move; a far one far away joins no one.
  std::vector<std::array<Vec2d, 2>> faces{{Vec2d{6, -1}, Vec2d{6.5, 1}}, {Vec2d{-400, 300}, Vec2d{-399, 301}}};
  const geom::Viewcell2 cell = geom::Viewcell2::segment({-5, 0}, {5, 0});
  geom::Billboard2Options o;
  o.theta = geom::deg_to_rad(0.1);
  o.directions = 16;
  auto r = geom::billboard_cloud_2d(faces, cell, o);
  ASSERT_TRUE(r.is_ok());
  size_t total = 0;
  for (const auto& line : *r) {
    total += line.faces.size();
    for (uint32_t f : line.faces)
      for (const Vec2d& p : faces[f]) {
        auto ok = geom::is_valid_exact(cell, p, geom::project_on_line(line, p), o.theta);
        ASSERT_TRUE(ok.is_ok());
        EXPECT_TRUE(*ok);
      }
  }
  EXPECT_EQ(total, 2u);
  EXPECT_EQ(r->size(), 2u);
}

TEST(Billboard2d, RejectsBadOptions) {
  const geom::Viewcell2 cell = geom::Viewcell2::segment({-5, 0}, {5, 0});
  std::vector<std::array<Vec2d, 2>> faces{{Vec2d{6, -1}, Vec2d{6.5, 1}}};
  geom::Billboard2Options o;
  EXPECT_FALSE(geom::billboard_cloud_2d(faces, cell, o).is_ok());  // Θ = 0
  o.theta = 0.01;
  EXPECT_FALSE(geom::billboard_cloud_2d(faces, geom::Viewcell2{}, o).is_ok());
  EXPECT_FALSE(geom::billboard_cloud_2d({}, cell, o).is_ok());
  o.directions = 1;
  EXPECT_FALSE(geom::billboard_cloud_2d(faces, cell, o).is_ok());
}

}  // namespace
