// Tests of the billboard textures (geom/billboard_texture.h). Every texel of
// every chart is recomputed here by a different route: the line through the
// texel centre along the billboard's normal is intersected with each of its
// faces (Möller–Trumbore on the original triangles), the hit nearest the
// chart's side wins, and its coverage and colour must be the atlas texel's
// (the hit face's colour by the colour rule itself, which has known answers:
// base colour × vertex colour × shading, bilinear texture texels); distances
// to viewcells are compared with dense brute-force sampling; charts must not overlap; the texel size must obey
// 2·d·tan(A/2); the pages are the same bits on one thread and on several;
// the written files (glTF, GLB, OBJ) carry the mask and the pages.
#include "geom/billboard_texture.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "geom/billboard_cloud.h"
#include "geom/file_util.h"
#include "geom/io.h"
#include "geom/vec.h"
#include "test_files.h"

namespace {

using geom::Vec2d;
using geom::Vec3d;

// A w×w square at height z, split in two triangles, with material `mat`.
void add_square(geom::Mesh& m, double x0, double y0, double w, double z, int32_t mat) {
  const uint32_t o = uint32_t(m.positions.size());
  m.positions.push_back({x0, y0, z});
  m.positions.push_back({x0 + w, y0, z});
  m.positions.push_back({x0 + w, y0 + w, z});
  m.positions.push_back({x0, y0 + w, z});
  m.triangles.push_back({o, o + 1, o + 2});
  m.triangles.push_back({o, o + 2, o + 3});
  m.triangle_materials.push_back(mat);
  m.triangle_materials.push_back(mat);
}

geom::Mesh two_layers() {
  geom::Mesh m;
  geom::Material red, green;
  red.name = "red", red.base_color = {1, 0, 0, 1};
  green.name = "green", green.base_color = {0, 1, 0, 1};
  m.materials = {red, green};
  add_square(m, 0, 0, 1, 0, 0);           // red below
  add_square(m, 0.3, 0.2, 0.5, 0.02, 1);  // green above, smaller
  return m;
}

// Random small triangles near the plane z = 0 with random vertex colours.
geom::Mesh soup(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1), dz(-0.01, 0.01), c(0, 1);
  geom::Mesh m;
  for (int i = 0; i < n; ++i) {
    const Vec3d o{u(rng), u(rng), dz(rng)};
    for (int k = 0; k < 3; ++k) {
      m.positions.push_back({o[0] + 0.2 * u(rng), o[1] + 0.2 * u(rng), o[2] + dz(rng)});
      m.colors.push_back({float(c(rng)), float(c(rng)), float(c(rng)), 1.f});
    }
    m.triangles.push_back({uint32_t(3 * i), uint32_t(3 * i + 1), uint32_t(3 * i + 2)});
  }
  return m;
}

geom::BillboardCloud cloud_of(const geom::Mesh& m, const geom::Viewcell3& cell, double theta_deg, double eps) {
  geom::BillboardOptions o;
  if (theta_deg > 0) {
    o.method = geom::BillboardMethod::kViewDependent;
    o.theta = geom::deg_to_rad(theta_deg);
  } else {
    o.epsilon = eps;
  }
  auto r = geom::billboard_cloud(m, cell, o);
  EXPECT_TRUE(r.is_ok()) << r.status().to_string();
  return r.is_ok() ? *r : geom::BillboardCloud{};
}

// Möller–Trumbore: the line p + t·d against triangle (a, b, c); barycentrics of the hit.
bool line_hit(const Vec3d& p, const Vec3d& d, const Vec3d& a, const Vec3d& b, const Vec3d& c, double& t,
              std::array<double, 3>& bary) {
  const Vec3d e1 = geom::sub(b, a), e2 = geom::sub(c, a), h = geom::cross(d, e2);
  const double det = geom::dot(e1, h);
  if (std::fabs(det) < 1e-14) return false;
  const Vec3d s = geom::sub(p, a);
  const double u = geom::dot(s, h) / det;
  const Vec3d q = geom::cross(s, e1);
  const double v = geom::dot(d, q) / det;
  t = geom::dot(e2, q) / det;
  bary = {1 - u - v, u, v};
  return true;
}

struct TexelCheck {
  size_t checked = 0, covered = 0, ambiguous = 0, wrong_alpha = 0, wrong_colour = 0;
};

// Every texel of every chart against the line casts (see the file comment).
TexelCheck check_texels(const geom::Mesh& m, const geom::BillboardCloud& cloud, const geom::BillboardAtlas& atlas,
                        const geom::BillboardTextureOptions& o) {
  TexelCheck r;
  constexpr double kEdge = 1e-7;  // a line this close to a face's edge is left out (either answer is right)
  for (size_t bi = 0; bi < cloud.billboards.size(); ++bi) {
    const geom::Billboard& b = cloud.billboards[bi];
    const geom::BillboardChart& ch = atlas.charts[bi];
    const geom::RgbaImage& page = atlas.pages[size_t(ch.page)];
    const Vec3d u = geom::normalized(geom::sub(b.quad[1], b.quad[0]));
    const Vec3d v = geom::normalized(geom::sub(b.quad[3], b.quad[0]));
    for (int j = 0; j < ch.height; ++j)
      for (int i = 0; i < ch.width; ++i) {
        const Vec3d s = geom::axpy(geom::axpy(b.quad[0], (i + 0.5) * ch.texel_u, u), (j + 0.5) * ch.texel_v, v);
        double best_t = -1e300;
        int best = -1;
        std::array<double, 3> best_bary{};
        bool ambiguous = false;
        for (uint32_t f : b.faces) {
          const geom::Tri& tr = m.triangles[f];
          double t;
          std::array<double, 3> bary;
          if (!line_hit(s, ch.view_normal, m.positions[tr[0]], m.positions[tr[1]], m.positions[tr[2]], t, bary))
            continue;
          const double lo = std::min({bary[0], bary[1], bary[2]});
          if (std::fabs(lo) < kEdge) {
            ambiguous = true;
            continue;
          }
          if (lo < 0) continue;
          if (o.material_textures.empty() ? false : geom::billboard_face_colour(m, f, bary, o)[3] < 0.5) continue;
          if (std::fabs(t - best_t) < 1e-9) ambiguous = true;
          if (t > best_t) best_t = t, best = int(f), best_bary = bary;
        }
        if (ambiguous) {
          ++r.ambiguous;
          continue;
        }
        ++r.checked;
        const size_t p = 4 * (size_t(ch.y + ch.height - 1 - j) * size_t(page.width) + size_t(ch.x + i));
        const bool covered = page.rgba[p + 3] == 255;
        if (covered != (best >= 0)) {
          ++r.wrong_alpha;
          continue;
        }
        if (best < 0) continue;
        ++r.covered;
        const auto c = geom::billboard_face_colour(m, size_t(best), best_bary, o);
        for (int k = 0; k < 3; ++k)
          if (std::abs(int(page.rgba[p + size_t(k)]) - int(std::lround(std::clamp(c[size_t(k)], 0.0, 1.0) * 255))) >
              1) {
            ++r.wrong_colour;
            break;
          }
      }
  }
  return r;
}

TEST(BillboardTexture, FaceColourKnownAnswers) {
  geom::Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  m.colors = {{1, 0, 0, 1}, {0, 1, 0, 1}, {0, 0, 1, 1}};
  geom::Material mat;
  mat.base_color = {0.5f, 1, 1, 1};
  m.materials = {mat};
  m.triangle_materials = {0};
  geom::BillboardTextureOptions o;
  auto c = geom::billboard_face_colour(m, 0, {0.2, 0.3, 0.5}, o);
  EXPECT_NEAR(c[0], 0.5 * 0.2, 1e-7);
  EXPECT_NEAR(c[1], 0.3, 1e-7);
  EXPECT_NEAR(c[2], 0.5, 1e-7);
  // Lit along the face normal: full; from the side: the ambient term; from behind: two-sided.
  o.light = {0, 0, 2};
  EXPECT_NEAR(geom::billboard_face_colour(m, 0, {0.2, 0.3, 0.5}, o)[2], 0.5, 1e-7);
  o.light = {0, 0, -1};
  EXPECT_NEAR(geom::billboard_face_colour(m, 0, {0.2, 0.3, 0.5}, o)[2], 0.5, 1e-7);
  o.light = {1, 0, 0};
  EXPECT_NEAR(geom::billboard_face_colour(m, 0, {0.2, 0.3, 0.5}, o)[2], 0.5 * o.ambient, 1e-7);
  // A 2×2 texture: uv (0.25, 0.75) is the centre of the top-left texel, (0.75, 0.25) the bottom-right.
  geom::RgbaImage t;
  t.width = t.height = 2;
  t.rgba = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 0};
  m.colors.clear();
  m.uvs = {{0.25, 0.75}, {0.75, 0.25}, {0.75, 0.75}};
  o.light = {0, 0, 0};
  o.material_textures = {&t};
  c = geom::billboard_face_colour(m, 0, {1, 0, 0}, o);
  EXPECT_NEAR(c[0], 0.5, 1e-7);  // red × base 0.5
  EXPECT_NEAR(c[1], 0, 1e-7);
  c = geom::billboard_face_colour(m, 0, {0, 1, 0}, o);
  EXPECT_NEAR(c[3], 0, 1e-7);  // the transparent texel
  c = geom::billboard_face_colour(m, 0, {0, 0, 1}, o);
  EXPECT_NEAR(c[1], 1, 1e-7);  // top-right: green
}

TEST(BillboardTexture, TwoLayersNearestSideWins) {
  const geom::Mesh m = two_layers();
  // No viewcell: seen along the faces' normal (+z): green on top where they overlap.
  const auto cloud = cloud_of(m, {}, 0, 0.1);
  ASSERT_EQ(cloud.billboards.size(), 1u);
  geom::BillboardTextureOptions o;
  o.texel_size = 0.01;
  auto a = geom::billboard_atlas(m, cloud, {}, o);
  ASSERT_TRUE(a.is_ok()) << a.status().to_string();
  const auto r = check_texels(m, cloud, *a, o);
  EXPECT_GT(r.checked, 9000u);
  EXPECT_EQ(r.wrong_alpha, 0u);
  EXPECT_EQ(r.wrong_colour, 0u);
  EXPECT_GT(a->charts[0].view_normal[2], 0);
  // A viewcell below (z ≤ −10): seen from below, red wins everywhere.
  geom::Viewcell3 below;
  below.planes.push_back({{0, 0, -10}, {0, 0, -1}, true});
  const auto vcloud = cloud_of(m, below, 1.0, 0);
  ASSERT_EQ(vcloud.billboards.size(), 1u);
  auto va = geom::billboard_atlas(m, vcloud, below, o);
  ASSERT_TRUE(va.is_ok());
  EXPECT_LT(va->charts[0].view_normal[2], 0);
  const auto vr = check_texels(m, vcloud, *va, o);
  EXPECT_EQ(vr.wrong_alpha, 0u);
  EXPECT_EQ(vr.wrong_colour, 0u);
  const auto& pg = va->pages[0];
  size_t green = 0;
  for (size_t p = 0; p < pg.rgba.size(); p += 4) green += pg.rgba[p + 3] == 255 && pg.rgba[p + 1] > 0;
  EXPECT_EQ(green, 0u);
}

TEST(BillboardTexture, RandomSoupEveryTexelAgreesWithLineCasts) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE(seed);
    const geom::Mesh m = soup(60, seed);
    const auto cloud = cloud_of(m, {}, 0, 0.02);
    geom::BillboardTextureOptions o;
    o.epsilon_abs = 0.02 * 0.75;
    o.light = {0.3, 0.5, 0.8};
    auto a = geom::billboard_atlas(m, cloud, {}, o);
    ASSERT_TRUE(a.is_ok());
    const auto r = check_texels(m, cloud, *a, o);
    EXPECT_GT(r.covered, 100u);
    EXPECT_LT(r.ambiguous, r.checked / 20);
    EXPECT_EQ(r.wrong_alpha, 0u);
    EXPECT_EQ(r.wrong_colour, 0u);
    // The charts' own counts: the texels found covered here, plus at most the ambiguous ones.
    uint64_t covered = 0;
    for (const auto& ch : a->charts) covered += ch.covered;
    EXPECT_GE(covered, r.covered);
    EXPECT_LE(covered, r.covered + r.ambiguous);
  }
}

TEST(BillboardTexture, ChartsAreDisjointAndInsideTheirPages) {
  const geom::Mesh m = soup(200, 7);
  const auto cloud = cloud_of(m, {}, 0, 0.005);
  ASSERT_GT(cloud.billboards.size(), 10u);
  geom::BillboardTextureOptions o;
  o.texel_size = 0.002;
  o.max_page_side = 256;
  auto a = geom::billboard_atlas(m, cloud, {}, o);
  ASSERT_TRUE(a.is_ok());
  EXPECT_GT(a->pages.size(), 1u);  // 256² cannot hold them all
  const int g = o.gutter;
  for (size_t i = 0; i < a->charts.size(); ++i) {
    const auto& c = a->charts[i];
    const auto& pg = a->pages[size_t(c.page)];
    EXPECT_GE(c.x - g, 0);
    EXPECT_GE(c.y - g, 0);
    EXPECT_LE(c.x + c.width + g, pg.width);
    EXPECT_LE(c.y + c.height + g, pg.height);
    for (size_t j = 0; j < i; ++j) {
      const auto& d = a->charts[j];
      if (d.page != c.page) continue;
      const bool apart = c.x + c.width + g <= d.x - g || d.x + d.width + g <= c.x - g ||
                         c.y + c.height + g <= d.y - g || d.y + d.height + g <= c.y - g;
      EXPECT_TRUE(apart) << i << " overlaps " << j;
    }
  }
  const auto r = check_texels(m, cloud, *a, o);
  EXPECT_EQ(r.wrong_alpha, 0u);
  EXPECT_EQ(r.wrong_colour, 0u);
}

// The brute-force distance between sampled points of two polygons (an upper bound, within the spacing).
double sampled_distance(const std::vector<Vec3d>& a, const std::vector<Vec3d>& b, int n) {
  auto samples = [&](const std::vector<Vec3d>& p) {
    std::vector<Vec3d> s;
    for (size_t k = 1; k + 1 < p.size(); ++k)  // a fan of the convex polygon
      for (int i = 0; i <= n; ++i)
        for (int j = 0; i + j <= n; ++j)
          s.push_back(geom::axpy(geom::axpy(p[0], double(i) / n, geom::sub(p[k], p[0])), double(j) / n,
                                 geom::sub(p[k + 1], p[0])));
    return s;
  };
  const auto sa = samples(a), sb = b.size() == 1 ? b : samples(b);
  double best = 1e300;
  for (const Vec3d& x : sa)
    for (const Vec3d& y : sb) best = std::min(best, geom::dist(x, y));
  return best;
}

TEST(BillboardTexture, DistanceToViewcellAgainstSampling) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int it = 0; it < 40; ++it) {
    SCOPED_TRACE(it);
    // A random rectangle and a random triangle (polygon viewcell) and point.
    const Vec3d o{u(rng), u(rng), u(rng)}, e0{u(rng), u(rng), u(rng)};
    const Vec3d e1 = geom::scale(geom::normalized(geom::cross(e0, {u(rng), u(rng), u(rng)})), 0.7);
    const std::vector<Vec3d> quad{o, geom::add(o, e0), geom::add(geom::add(o, e0), e1), geom::add(o, e1)};
    std::vector<Vec3d> tri;
    for (int k = 0; k < 3; ++k) tri.push_back({2 * u(rng), 2 * u(rng), 2 * u(rng)});
    geom::Viewcell3 cell;
    cell.polygons.push_back(tri);
    const double d = geom::distance_to_viewcell(quad, cell);
    const double s = sampled_distance(quad, tri, 60);
    EXPECT_LE(d, s + 1e-9);
    EXPECT_GE(d, s - 0.08);  // the samples' spacing
    geom::Viewcell3 pt;
    pt.points.push_back({u(rng), u(rng), u(rng)});
    EXPECT_LE(geom::distance_to_viewcell(quad, pt), sampled_distance(quad, {pt.points[0]}, 80) + 1e-9);
    EXPECT_GE(geom::distance_to_viewcell(quad, pt), sampled_distance(quad, {pt.points[0]}, 80) - 0.05);
  }
  // Half-spaces: the nearest corner; inside: 0. Planes: 0 when crossed.
  const std::vector<Vec3d> sq{{0, 0, 1}, {1, 0, 1}, {1, 1, 2}, {0, 1, 2}};
  geom::Viewcell3 hs;
  hs.planes.push_back({{0, 0, -1}, {0, 0, -3}, true});
  EXPECT_DOUBLE_EQ(geom::distance_to_viewcell(sq, hs), 2.0);
  hs.planes[0].halfspace = false;
  EXPECT_DOUBLE_EQ(geom::distance_to_viewcell(sq, hs), 2.0);
  hs.planes[0].point = {0, 0, 1.5};
  EXPECT_DOUBLE_EQ(geom::distance_to_viewcell(sq, hs), 0.0);
  hs.planes[0].halfspace = true;
  hs.planes[0].point = {0, 0, 5};  // z ≤ 5 holds the square
  EXPECT_DOUBLE_EQ(geom::distance_to_viewcell(sq, hs), 0.0);
}

TEST(BillboardTexture, TexelSizeFromTheViewcell) {
  const geom::Mesh m = two_layers();
  geom::Viewcell3 below;
  below.planes.push_back({{0, 0, -10}, {0, 0, -1}, true});
  const auto cloud = cloud_of(m, below, 1.0, 0);
  geom::BillboardTextureOptions o;
  o.texel_angle = geom::deg_to_rad(0.05);
  auto a = geom::billboard_atlas(m, cloud, below, o);
  ASSERT_TRUE(a.is_ok());
  for (size_t i = 0; i < cloud.billboards.size(); ++i) {
    const auto& c = a->charts[i];
    const auto& b = cloud.billboards[i];
    double dmin = 1e300;  // the quad's lowest point above z = −10
    for (const Vec3d& q : b.quad) dmin = std::min(dmin, q[2] + 10);
    EXPECT_NEAR(c.view_distance, dmin, 1e-9);
    const double want = 2 * dmin * std::tan(o.texel_angle / 2);
    EXPECT_LE(std::max(c.texel_u, c.texel_v), want * (1 + 1e-9));
    EXPECT_GT(std::min(c.texel_u, c.texel_v), 0.5 * want);  // no finer than the ceil makes it
  }
  // The cap: every texel grows alike, the total stays under it.
  o.max_texels = 1000;
  geom::BillboardTextureStats st;
  a = geom::billboard_atlas(m, cloud, below, o, &st);
  ASSERT_TRUE(a.is_ok());
  EXPECT_GT(st.texel_scale, 1.0);
  EXPECT_LE(st.chart_texels, 1000u);
}

TEST(BillboardTexture, SameBitsOnOneThreadAndMany) {
  const geom::Mesh m = soup(300, 3);
  const auto cloud = cloud_of(m, {}, 0, 0.01);
  geom::BillboardTextureOptions o;
  o.texel_size = 0.002;
  o.light = {1, 2, 3};
  std::vector<geom::RgbaImage> one;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = geom::billboard_atlas(m, cloud, {}, o)->pages;
  }
  const auto many = geom::billboard_atlas(m, cloud, {}, o)->pages;
  ASSERT_EQ(one.size(), many.size());
  for (size_t p = 0; p < one.size(); ++p) EXPECT_EQ(one[p].rgba, many[p].rgba);
}

TEST(BillboardTexture, TexturedMeshUvsAddressTheCharts) {
  const geom::Mesh m = soup(80, 5);
  const auto cloud = cloud_of(m, {}, 0, 0.02);
  geom::BillboardTextureOptions o;
  o.texel_size = 0.003;
  auto a = geom::billboard_atlas(m, cloud, {}, o);
  ASSERT_TRUE(a.is_ok());
  const geom::Mesh t = geom::billboard_textured_mesh(m, cloud, *a, {"page0.png"});
  ASSERT_EQ(t.triangles.size(), 2 * cloud.billboards.size());
  for (size_t i = 0; i < cloud.billboards.size(); ++i) {
    const auto& c = a->charts[i];
    const auto& pg = a->pages[size_t(c.page)];
    EXPECT_EQ(t.triangle_materials[2 * i], c.page);
    // Corner 0 (quad[0]) is the chart's bottom-left texel corner, corner 2 its top-right.
    const Vec2d uv0 = t.uvs[4 * i], uv2 = t.uvs[4 * i + 2];
    EXPECT_NEAR(uv0[0] * pg.width, c.x, 1e-9);
    EXPECT_NEAR((1 - uv0[1]) * pg.height, c.y + c.height, 1e-9);
    EXPECT_NEAR(uv2[0] * pg.width, c.x + c.width, 1e-9);
    EXPECT_NEAR((1 - uv2[1]) * pg.height, c.y, 1e-9);
    EXPECT_EQ(t.positions[4 * i], cloud.billboards[i].quad[0]);
  }
  EXPECT_EQ(t.materials[0].base_color_texture, "page0.png");
}

TEST(BillboardTexture, FilesCarryTheMaskAndThePages) {
  const geom::Mesh m = two_layers();
  const auto cloud = cloud_of(m, {}, 0, 0.1);
  geom::BillboardTextureOptions o;
  o.texel_size = 0.05;
  auto a = geom::billboard_atlas(m, cloud, {}, o);
  ASSERT_TRUE(a.is_ok());
  const geom::Mesh t = geom::billboard_textured_mesh(m, cloud, *a, {"x_atlas0.png"});
  const std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + "not a real image, carried as bytes";
  testing_files::TempDir dir;
  // glTF: the material is masked and two-sided; the page is a file beside it.
  auto g = geom::encode_billboard_files(t, dir.file("x.gltf"), "gltf", {"x_atlas0.png"}, {png}, false);
  ASSERT_TRUE(g.is_ok()) << g.status().to_string();
  ASSERT_EQ(g->size(), 2u);
  const auto doc = nlohmann::json::parse((*g)[0].bytes);
  EXPECT_EQ(doc["materials"][0]["alphaMode"], "MASK");
  EXPECT_EQ(doc["materials"][0]["doubleSided"], true);
  EXPECT_EQ(doc["images"][0]["uri"], "x_atlas0.png");
  EXPECT_EQ((*g)[1].path, dir.file("x_atlas0.png"));
  EXPECT_EQ((*g)[1].bytes, png);
  // GLB: the page inside the buffer, where its bufferView says.
  auto b = geom::encode_billboard_files(t, dir.file("x.glb"), "glb", {"x_atlas0.png"}, {png}, false);
  ASSERT_TRUE(b.is_ok());
  ASSERT_EQ(b->size(), 1u);
  const std::string& glb = (*b)[0].bytes;
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= uint32_t(uint8_t(glb[at + size_t(k)])) << (8 * k);
    return v;
  };
  ASSERT_EQ(u32(8), glb.size());
  const uint32_t jl = u32(12);
  const auto gd = nlohmann::json::parse(glb.substr(20, jl));
  const auto& im = gd["images"][0];
  EXPECT_FALSE(im.contains("uri"));
  EXPECT_EQ(im["mimeType"], "image/png");
  const auto& view = gd["bufferViews"][im["bufferView"].get<size_t>()];
  EXPECT_EQ(glb.substr(28 + jl + view["byteOffset"].get<size_t>(), view["byteLength"].get<size_t>()), png);
  EXPECT_EQ(gd["materials"][0]["alphaMode"], "MASK");
  ASSERT_TRUE(geom::write_file_atomic(dir.file("x.glb"), glb).is_ok());
  auto back = geom::read_mesh(dir.file("x.glb"));
  ASSERT_TRUE(back.is_ok()) << back.status().to_string();
  EXPECT_EQ(back->triangles.size(), t.triangles.size());
  // OBJ: map_Kd and map_d name the page.
  auto obj = geom::encode_billboard_files(t, dir.file("x.obj"), "obj", {"x_atlas0.png"}, {png}, false);
  ASSERT_TRUE(obj.is_ok());
  ASSERT_EQ(obj->size(), 3u);
  EXPECT_EQ((*obj)[1].kind, "mtl");
  EXPECT_NE((*obj)[1].bytes.find("map_Kd x_atlas0.png\nmap_d x_atlas0.png\n"), std::string::npos);
}

// A GLB of an atlas of several pages embeds every page: each image has a bufferView holding its
// PNG's bytes and no uri (a uri and a bufferView together, or a null uri, are invalid glTF).
TEST(BillboardTexture, GlbEmbedsEveryPageOfAManyPageAtlas) {
  const geom::Mesh m = soup(200, 7);
  const auto cloud = cloud_of(m, {}, 0, 0.005);
  geom::BillboardTextureOptions o;
  o.texel_size = 0.002;
  o.max_page_side = 256;
  auto a = geom::billboard_atlas(m, cloud, {}, o);
  ASSERT_TRUE(a.is_ok());
  ASSERT_GT(a->pages.size(), 1u);
  std::vector<std::string> names, pngs;
  for (size_t p = 0; p < a->pages.size(); ++p) {
    names.push_back("x_atlas" + std::to_string(p) + ".png");
    pngs.push_back(std::string("\x89PNG\r\n\x1a\n", 8) + "page " + std::to_string(p));
  }
  const geom::Mesh t = geom::billboard_textured_mesh(m, cloud, *a, names);
  testing_files::TempDir dir;
  auto b = geom::encode_billboard_files(t, dir.file("x.glb"), "glb", names, pngs, false);
  ASSERT_TRUE(b.is_ok()) << b.status().to_string();
  const std::string& glb = (*b)[0].bytes;
  uint32_t jl;
  std::memcpy(&jl, glb.data() + 12, 4);
  const auto gd = nlohmann::json::parse(glb.substr(20, jl));
  ASSERT_EQ(gd["images"].size(), a->pages.size());
  std::set<std::string> seen;
  for (const auto& im : gd["images"]) {
    EXPECT_FALSE(im.contains("uri")) << im.dump();
    ASSERT_TRUE(im.contains("bufferView")) << im.dump();
    const auto& view = gd["bufferViews"][im["bufferView"].get<size_t>()];
    seen.insert(glb.substr(28 + jl + view["byteOffset"].get<size_t>(), view["byteLength"].get<size_t>()));
  }
  EXPECT_EQ(seen, std::set<std::string>(pngs.begin(), pngs.end()));
}

// Every chart keeps a texel, so a cap below the billboard count cannot be met: refused, not looped on.
TEST(BillboardTexture, TexelCapBelowTheBillboardCountIsAResourceError) {
  const geom::Mesh m = soup(400, 11);
  const auto cloud = cloud_of(m, {}, 0, 0.0005);
  ASSERT_GT(cloud.billboards.size(), 256u);
  geom::BillboardTextureOptions o;
  o.max_texels = 256;
  auto a = geom::billboard_atlas(m, cloud, {}, o);
  ASSERT_FALSE(a.is_ok());
  EXPECT_EQ(a.status().error(), geom::Error::kResourceLimit);
}

}  // namespace
