// Tests of geom::tetrahedralize (TetGen bridge): volumes against the
// divergence theorem, the preserved boundary against the input triangles,
// the quality and volume switches against their bounds, and refused inputs.
#include "geom/tetrahedralize.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>

#include "geom/io.h"
#include "test_meshes.h"
#include "test_paths.h"

namespace {

using geom::Vec3d;
using test_meshes::box;
using test_meshes::icosphere;

// Signed enclosed volume by the divergence theorem (independent of TetGen).
double surface_volume(const geom::Mesh& m) {
  double v = 0;
  for (const geom::Tri& t : m.triangles)
    v += geom::dot(m.positions[t[0]], geom::cross(m.positions[t[1]], m.positions[t[2]]));
  return v / 6;
}

using Face = std::array<uint32_t, 3>;
Face sorted(Face f) {
  std::sort(f.begin(), f.end());
  return f;
}

// Faces of the tet mesh used by exactly one tet.
std::multiset<Face> boundary_faces(const geom::TetMesh& tm) {
  std::map<Face, int> uses;
  for (const auto& t : tm.tets)
    for (int skip = 0; skip < 4; ++skip) {
      Face f{};
      int k = 0;
      for (int c = 0; c < 4; ++c)
        if (c != skip) f[k++] = t[c];
      ++uses[sorted(f)];
    }
  std::multiset<Face> out;
  for (const auto& [f, n] : uses) {
    EXPECT_LE(n, 2) << "a face shared by more than two tets";
    if (n == 1) out.insert(f);
  }
  return out;
}

std::multiset<Face> input_faces(const geom::Mesh& m) {
  std::multiset<Face> out;
  for (const geom::Tri& t : m.triangles) out.insert(sorted(t));
  return out;
}

// What every tetrahedralization must satisfy.
void expect_valid(const geom::Mesh& surface, const geom::TetMesh& tm) {
  ASSERT_EQ(tm.input_points, surface.positions.size());
  ASSERT_GE(tm.points.size(), surface.positions.size());
  for (size_t i = 0; i < surface.positions.size(); ++i) EXPECT_EQ(tm.points[i], surface.positions[i]) << i;
  for (size_t i = 0; i < tm.tets.size(); ++i) {
    for (uint32_t v : tm.tets[i]) ASSERT_LT(v, tm.points.size());
    EXPECT_GT(geom::tet_signed_volume(tm, i), 0) << "tet " << i;
  }
}

double radius_edge_ratio(const geom::TetMesh& tm, size_t i) {
  const auto& t = tm.tets[i];
  const Vec3d a = tm.points[t[0]];
  const Vec3d b = geom::sub(tm.points[t[1]], a), c = geom::sub(tm.points[t[2]], a), d = geom::sub(tm.points[t[3]], a);
  // Circumcentre relative to a: solves 2 x.(b,c,d) = (|b|^2, |c|^2, |d|^2).
  const double det = 2 * geom::dot(b, geom::cross(c, d));
  Vec3d x = geom::scale(geom::add(geom::add(geom::scale(geom::cross(c, d), geom::dot(b, b)),
                                            geom::scale(geom::cross(d, b), geom::dot(c, c))),
                                  geom::scale(geom::cross(b, c), geom::dot(d, d))),
                        1 / det);
  double shortest =
      std::min({geom::norm(b), geom::norm(c), geom::norm(d), geom::dist(b, c), geom::dist(c, d), geom::dist(d, b)});
  return geom::norm(x) / shortest;
}

TEST(Tetrahedralize, CubeHasUnitVolumeAndKeepsItsFaces) {
  geom::Mesh cube = box({0, 0, 0}, {1, 1, 1});
  auto r = geom::tetrahedralize(cube);
  ASSERT_TRUE(r) << r.status().to_string();
  expect_valid(cube, *r);
  EXPECT_GE(r->tets.size(), 5u);
  EXPECT_NEAR(geom::tet_volume_sum(*r), 1.0, 1e-15);
  EXPECT_EQ(r->points.size(), 8u) << "preserve_surface: no Steiner point on the cube";
  EXPECT_EQ(boundary_faces(*r), input_faces(cube));
}

TEST(Tetrahedralize, ParallelepipedKeepsItsNonDelaunayFaceDiagonals) {
  // Every face is a parallelogram split along its long (non-Delaunay)
  // diagonal: a PLC mode that re-triangulated coplanar facets would flip
  // them, and the boundary would no longer be the input.
  geom::Mesh m;
  for (int i = 0; i < 8; ++i) {
    const double x = i & 1, y = (i >> 1) & 1, z = i >> 2;
    m.positions.push_back({x + 0.8 * y + 0.5 * z, y, z});
  }
  m.triangles = {{0, 3, 1}, {0, 2, 3}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                 {2, 7, 3}, {2, 6, 7}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  const double volume = surface_volume(m);
  ASSERT_NEAR(volume, 1.0, 1e-15);  // |det(a, b, c)| of the edge vectors
  auto r = geom::tetrahedralize(m);
  ASSERT_TRUE(r) << r.status().to_string();
  expect_valid(m, *r);
  EXPECT_NEAR(geom::tet_volume_sum(*r), 1.0, 1e-15);
  EXPECT_EQ(boundary_faces(*r), input_faces(m));
}

TEST(Tetrahedralize, IcosphereVolumeMatchesDivergenceTheorem) {
  geom::Mesh sphere = icosphere(3);  // 1280 triangles
  const double volume = surface_volume(sphere);
  ASSERT_GT(volume, 4.0);  // a bit under 4/3 pi
  auto r = geom::tetrahedralize(sphere);
  ASSERT_TRUE(r) << r.status().to_string();
  expect_valid(sphere, *r);
  EXPECT_NEAR(geom::tet_volume_sum(*r), volume, 1e-9 * volume);
  EXPECT_EQ(boundary_faces(*r), input_faces(sphere));
  // The orientation of the input does not matter.
  geom::Mesh flipped = sphere;
  for (geom::Tri& t : flipped.triangles) std::swap(t[1], t[2]);
  auto rf = geom::tetrahedralize(flipped);
  ASSERT_TRUE(rf) << rf.status().to_string();
  EXPECT_NEAR(geom::tet_volume_sum(*rf), volume, 1e-9 * volume);
}

TEST(Tetrahedralize, QualityBoundIsMet) {
  geom::Mesh sphere = icosphere(2);
  const double volume = surface_volume(sphere);
  auto plain = geom::tetrahedralize(sphere);
  ASSERT_TRUE(plain);
  for (bool preserve : {true, false}) {
    SCOPED_TRACE(preserve ? "preserve_surface" : "boundary may be split");
    geom::TetOptions o;
    o.preserve_surface = preserve;
    o.quality = true;
    o.max_radius_edge_ratio = 1.6;
    auto r = geom::tetrahedralize(sphere, o);
    ASSERT_TRUE(r) << r.status().to_string();
    expect_valid(sphere, *r);
    EXPECT_GT(r->points.size(), sphere.positions.size()) << "no Steiner point: the switch had no effect";
    EXPECT_NEAR(geom::tet_volume_sum(*r), volume, 1e-9 * volume);
    double worst = 0, worst_plain = 0;
    for (size_t i = 0; i < r->tets.size(); ++i) worst = std::max(worst, radius_edge_ratio(*r, i));
    for (size_t i = 0; i < plain->tets.size(); ++i) worst_plain = std::max(worst_plain, radius_edge_ratio(*plain, i));
    EXPECT_LE(worst, o.max_radius_edge_ratio * (1 + 1e-6));
    EXPECT_GT(worst_plain, o.max_radius_edge_ratio) << "the plain mesh already meets the bound: a weak test";
    if (preserve) {
      EXPECT_EQ(boundary_faces(*r), input_faces(sphere));
    }
  }
}

TEST(Tetrahedralize, VolumeBoundIsMet) {
  geom::Mesh sphere = icosphere(2);
  const double volume = surface_volume(sphere);
  for (bool preserve : {true, false}) {
    SCOPED_TRACE(preserve ? "preserve_surface" : "boundary may be split");
    geom::TetOptions o;
    o.preserve_surface = preserve;
    o.max_volume = volume / 400;
    auto r = geom::tetrahedralize(sphere, o);
    ASSERT_TRUE(r) << r.status().to_string();
    expect_valid(sphere, *r);
    EXPECT_GE(r->tets.size(), 400u);
    // Steiner points on the boundary lie on the input's planar facets: the
    // volume is unchanged either way.
    EXPECT_NEAR(geom::tet_volume_sum(*r), volume, 1e-9 * volume);
    double largest = 0;
    for (size_t i = 0; i < r->tets.size(); ++i) largest = std::max(largest, geom::tet_signed_volume(*r, i));
    EXPECT_LE(largest, o.max_volume * (1 + 1e-9));
    if (preserve) {
      EXPECT_EQ(boundary_faces(*r), input_faces(sphere));
    }
  }
}

TEST(Tetrahedralize, RealClosedMesh) {
  auto mesh = geom::read_mesh(testing_paths::shared("scans/bunny-closed.off"));
  ASSERT_TRUE(mesh) << mesh.status().to_string();
  const double volume = std::fabs(surface_volume(*mesh));
  auto r = geom::tetrahedralize(*mesh);
  ASSERT_TRUE(r) << r.status().to_string();
  expect_valid(*mesh, *r);
  EXPECT_NEAR(geom::tet_volume_sum(*r), volume, 1e-9 * volume);
  EXPECT_EQ(boundary_faces(*r), input_faces(*mesh));
}

// Edges whose two (consistently oriented) triangles fold back onto each
// other: opposite unit normals, so they overlap in one plane.
size_t folded_edges(const geom::Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, std::vector<size_t>> faces;
  for (size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) faces[std::minmax(m.triangles[t][k], m.triangles[t][(k + 1) % 3])].push_back(t);
  size_t folded = 0;
  auto normal = [&](size_t t) {
    const geom::Tri& f = m.triangles[t];
    return geom::cross(geom::sub(m.positions[f[1]], m.positions[f[0]]),
                       geom::sub(m.positions[f[2]], m.positions[f[0]]));
  };
  for (const auto& [e, fs] : faces) {
    if (fs.size() != 2) continue;
    Vec3d a = normal(fs[0]), b = normal(fs[1]);
    if (geom::dot(a, b) < -(1 - 1e-9) * geom::norm(a) * geom::norm(b)) ++folded;
  }
  return folded;
}

TEST(Tetrahedralize, RealMeshWithAFoldIsRefused) {
  // gears.stl is closed but two adjacent coplanar triangles fold over each
  // other (a sliver): TetGen must call it a self-intersection.
  auto mesh = geom::read_mesh(testing_paths::shared("cad/gears.stl"));
  ASSERT_TRUE(mesh) << mesh.status().to_string();
  ASSERT_GT(folded_edges(*mesh), 0u) << "the independent check finds no fold: the test premise is wrong";
  auto r = geom::tetrahedralize(*mesh);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kBadInput);
  EXPECT_NE(r.status().message().find("self-intersection"), std::string::npos) << r.status().message();
  // TetGen's own report of the facets is kept in the message.
  EXPECT_NE(r.status().message().find("(TetGen: "), std::string::npos) << r.status().message();
}

TEST(Tetrahedralize, SelfIntersectingSurfaceIsAnErrorNotACrash) {
  geom::Mesh a = box({0, 0, 0}, {1, 1, 1}), b = box({0.5, 0.3, 0.2}, {1, 1, 1});
  geom::Mesh soup = a;
  for (geom::Tri t : b.triangles) soup.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});
  soup.positions.insert(soup.positions.end(), b.positions.begin(), b.positions.end());
  auto r = geom::tetrahedralize(soup);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kBadInput);
  EXPECT_NE(r.status().message().find("self-intersection"), std::string::npos) << r.status().message();
  // TetGen is still usable after an error.
  auto ok = geom::tetrahedralize(a);
  ASSERT_TRUE(ok) << ok.status().to_string();
  EXPECT_NEAR(geom::tet_volume_sum(*ok), 1.0, 1e-15);
  // Two disjoint cubes are fine: the volumes add.
  geom::Mesh apart = a;
  geom::Mesh c = box({3, 0, 0}, {2, 1, 1});
  for (geom::Tri t : c.triangles) apart.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});
  apart.positions.insert(apart.positions.end(), c.positions.begin(), c.positions.end());
  auto two = geom::tetrahedralize(apart);
  ASSERT_TRUE(two) << two.status().to_string();
  EXPECT_NEAR(geom::tet_volume_sum(*two), 3.0, 1e-14);
}

TEST(Tetrahedralize, RefusesWhatIsNotAClosedSurface) {
  geom::Mesh open = box({0, 0, 0}, {1, 1, 1});
  open.triangles.pop_back();
  auto r = geom::tetrahedralize(open);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kBadInput);
  EXPECT_NE(r.status().message().find("3 boundary"), std::string::npos) << r.status().message();

  geom::Mesh bad = box({0, 0, 0}, {1, 1, 1});
  bad.triangles[0][0] = 99;
  r = geom::tetrahedralize(bad);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kInvalidArgument);

  geom::Mesh degenerate = box({0, 0, 0}, {1, 1, 1});
  degenerate.triangles[0] = {0, 0, 1};
  r = geom::tetrahedralize(degenerate);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kBadInput);

  geom::TetOptions o;
  o.quality = true;
  o.max_radius_edge_ratio = 0.9;
  r = geom::tetrahedralize(box({0, 0, 0}, {1, 1, 1}), o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kInvalidArgument);
}

}  // namespace
