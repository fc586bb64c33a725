// Tests of check::EmbreeReference against a brute-force double-precision
// Moller-Trumbore over every triangle: first hits, all hits, column parity
// through a closed real mesh, batched segment occlusion and thread-count
// independence.
#include "check/embree_reference.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>

#include "geom/io.h"
#include "test_meshes.h"
#include "test_paths.h"

namespace {

using geom::Vec3d;
using test_meshes::icosphere;
using test_meshes::unit_cube;

// ---------------------------------------------------------------- meshes

// An irregular tetrahedron whose coordinates are exact in float.
geom::Mesh tetrahedron(Vec3d offset = {0, 0, 0}) {
  geom::Mesh m;
  m.positions = {{0.125, 0.25, 0.375}, {1.25, 0.125, -0.25}, {0.375, 1.125, 0.25}, {0.5, 0.25, 1.375}};
  for (Vec3d& p : m.positions) p = geom::add(p, offset);
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

// The positions Embree actually stores (float), back in double, so the
// brute force and Embree see the same triangles.
geom::Mesh rounded_to_float(geom::Mesh m) {
  for (Vec3d& p : m.positions)
    for (double& c : p) c = double(float(c));
  return m;
}

// A closed real mesh: spot (OBJ), else the closed bunny (OFF), else an icosphere.
struct ClosedMesh {
  geom::Mesh mesh;
  std::string name;
};
ClosedMesh closed_real_mesh() {
  for (const char* rel : {"cad/spot.obj", "scans/bunny-closed.off"}) {
    geom::Result<geom::Mesh> r = geom::read_mesh(testing_paths::shared(rel));
    if (r) return {std::move(*r), rel};
  }
  return {icosphere(4), "generated icosphere (no reader for spot.obj / bunny-closed.off yet)"};
}

// ---------------------------------------------------------------- brute force

struct BruteHit {
  double t;
  uint32_t tri;
};

// All hits of origin + t dir, t in [tnear, tfar], by double-precision
// Moller-Trumbore over every triangle. `ambiguous` is set when the ray
// passes within rounding distance of a triangle's boundary (an edge or a
// vertex), grazes a triangle's plane, or has a hit within rounding of tnear
// or tfar: there Embree may legitimately differ. Near an edge means a
// barycentric coordinate within 1e-6 of 0, or a distance to the edge line
// (in the triangle's plane) below `abs_tol`.
std::vector<BruteHit> brute_hits(const geom::Mesh& m, const Vec3d& o, const Vec3d& d, double tnear, double tfar,
                                 double abs_tol, bool& ambiguous) {
  std::vector<BruteHit> hits;
  const double dn = geom::norm(d);
  for (uint32_t f = 0; f < m.triangles.size(); ++f) {
    const Vec3d& p0 = m.positions[m.triangles[f][0]];
    const Vec3d& p1 = m.positions[m.triangles[f][1]];
    const Vec3d& p2 = m.positions[m.triangles[f][2]];
    const Vec3d e1 = geom::sub(p1, p0), e2 = geom::sub(p2, p0);
    const Vec3d n = geom::cross(e1, e2);
    const double area2 = geom::norm(n);
    if (area2 == 0) continue;
    const Vec3d pv = geom::cross(d, e2);
    const double det = geom::dot(e1, pv);
    const Vec3d tv = geom::sub(o, p0);
    if (std::fabs(det) < 1e-7 * area2 * dn) {
      // Nearly parallel: ambiguous if the ray runs close to the plane.
      if (std::fabs(geom::dot(tv, n)) / area2 < 1e3 * abs_tol) ambiguous = true;
      continue;
    }
    const double inv = 1 / det;
    const double u = geom::dot(tv, pv) * inv;
    const Vec3d qv = geom::cross(tv, e1);
    const double v = geom::dot(d, qv) * inv;
    const double t = geom::dot(e2, qv) * inv;
    const double w = 1 - u - v;
    // Distances from the plane hit to the three edge lines: b_i * height_i.
    const double h0 = area2 / geom::dist(p2, p1), h1 = area2 / geom::norm(e2), h2 = area2 / geom::norm(e1);
    const double dist = std::min({w * h0, u * h1, v * h2});
    const double bmin = std::min({u, v, w});
    const bool inside = bmin >= 0;
    const bool near_edge = (bmin > -1e-6 && bmin < 1e-6) || (dist > -abs_tol && dist < abs_tol);
    const double t_tol = 1e-5 * (1 + std::fabs(t)) + abs_tol / dn;
    const bool in_range = t >= tnear && t <= tfar;
    const bool near_range = std::fabs(t - tnear) < t_tol || std::fabs(t - tfar) < t_tol;
    if (near_edge && t > tnear - t_tol && t < tfar + t_tol) ambiguous = true;
    if (inside && near_range) ambiguous = true;
    if (inside && in_range) hits.push_back({t, f});
  }
  std::sort(hits.begin(), hits.end(), [](const BruteHit& a, const BruteHit& b) { return a.t < b.t; });
  return hits;
}

double bbox_diagonal(const geom::Mesh& m) {
  geom::Box3 b = geom::bounding_box(m);
  return geom::dist(b.max, b.min);
}

Vec3d uniform_in(std::mt19937_64& rng, const Vec3d& lo, const Vec3d& hi) {
  std::uniform_real_distribution<double> u(0, 1);
  return {lo[0] + u(rng) * (hi[0] - lo[0]), lo[1] + u(rng) * (hi[1] - lo[1]), lo[2] + u(rng) * (hi[2] - lo[2])};
}

// Random rays aimed at the mesh's box from a bigger box around it, with
// random direction lengths and, for half of them, a random [tnear, tfar].
// Compares first_hit, occluded and all_hits with the brute force; returns
// the number of rays compared (not skipped as ambiguous).
int compare_random_rays(const geom::Mesh& mesh, const geom::Mesh& brute_mesh, const check::EmbreeReference& ref,
                        uint64_t seed, int rays) {
  geom::Box3 box = geom::bounding_box(mesh);
  const double diag = geom::dist(box.max, box.min);
  const Vec3d margin{diag, diag, diag};
  const double abs_tol = 1e-6 * diag;
  int compared = 0;
  for (int i = 0; i < rays; ++i) {
    std::mt19937_64 rng(seed + i);
    SCOPED_TRACE("seed " + std::to_string(seed + i));
    const Vec3d o = uniform_in(rng, geom::sub(box.min, margin), geom::add(box.max, margin));
    const Vec3d target = uniform_in(rng, box.min, box.max);
    std::uniform_real_distribution<double> u(0, 1);
    const Vec3d d = geom::scale(geom::sub(target, o), 0.5 + 1.5 * u(rng));
    double tnear = 0, tfar = std::numeric_limits<double>::infinity();
    if (i % 2) {
      tnear = 2 * u(rng);
      tfar = tnear + 2 * u(rng);
    }
    bool ambiguous = false;
    std::vector<BruteHit> bf = brute_hits(brute_mesh, o, d, tnear, tfar, abs_tol, ambiguous);
    if (ambiguous) continue;
    ++compared;
    std::optional<check::RayHit> h = ref.first_hit(o, d, tnear, tfar);
    EXPECT_EQ(h.has_value(), !bf.empty());
    if (h && !bf.empty()) {
      EXPECT_NEAR(h->t, bf[0].t, 1e-5 * (1 + bf[0].t));
      EXPECT_EQ(h->triangle, bf[0].tri);
      // Embree's barycentrics give the same point as the brute force.
      const geom::Tri& f = brute_mesh.triangles[h->triangle];
      Vec3d p = geom::add(geom::add(geom::scale(brute_mesh.positions[f[0]], 1.0 - h->u - h->v),
                                    geom::scale(brute_mesh.positions[f[1]], h->u)),
                          geom::scale(brute_mesh.positions[f[2]], h->v));
      EXPECT_LT(geom::dist(p, geom::axpy(o, bf[0].t, d)), 1e-5 * diag);
      // The geometric normal is (p1-p0) x (p2-p0).
      Vec3d n = geom::cross(geom::sub(brute_mesh.positions[f[1]], brute_mesh.positions[f[0]]),
                            geom::sub(brute_mesh.positions[f[2]], brute_mesh.positions[f[0]]));
      EXPECT_GT(geom::dot(n, h->ng), 0.999 * geom::norm(n) * geom::norm(h->ng));
    }
    EXPECT_EQ(ref.occluded(o, d, tnear, tfar), !bf.empty());
    std::vector<check::RayHit> all = ref.all_hits(o, d, tfar, tnear);
    EXPECT_EQ(all.size(), bf.size());
    if (all.size() == bf.size())
      for (size_t k = 0; k < all.size(); ++k) {
        EXPECT_NEAR(all[k].t, bf[k].t, 1e-5 * (1 + bf[k].t)) << "hit " << k;
        EXPECT_EQ(all[k].triangle, bf[k].tri) << "hit " << k;
      }
  }
  EXPECT_TRUE(ref.status().is_ok()) << ref.status().to_string();
  return compared;
}

// ---------------------------------------------------------------- tests

TEST(EmbreeReference, CubeMatchesBruteForce) {
  geom::Mesh cube = unit_cube();
  auto ref = check::EmbreeReference::build(cube);
  ASSERT_TRUE(ref) << ref.status().to_string();
  EXPECT_EQ(ref->num_triangles(), 12u);
  int compared = compare_random_rays(cube, cube, *ref, 1000, 4000);
  EXPECT_GT(compared, 3800);  // rays near an edge are rare
}

TEST(EmbreeReference, TetrahedronMatchesBruteForce) {
  geom::Mesh tet = tetrahedron();
  for (auto q :
       {check::EmbreeBuildQuality::kLow, check::EmbreeBuildQuality::kMedium, check::EmbreeBuildQuality::kHigh}) {
    check::EmbreeOptions o;
    o.quality = q;
    auto ref = check::EmbreeReference::build(tet, o);
    ASSERT_TRUE(ref) << ref.status().to_string();
    int compared = compare_random_rays(tet, tet, *ref, 20000 + 10000 * int(q), 3000);
    EXPECT_GT(compared, 2850);
  }
}

TEST(EmbreeReference, HandComputedHits) {
  auto ref = check::EmbreeReference::build(unit_cube());
  ASSERT_TRUE(ref);
  // Through the cube's interior along +x at (y, z) = (0.3, 0.6): enters at
  // x = 0 (t = 2) and leaves at x = 1 (t = 3); dir length 1.
  std::vector<check::RayHit> all = ref->all_hits({-2, 0.3, 0.6}, {1, 0, 0});
  ASSERT_EQ(all.size(), 2u);
  EXPECT_FLOAT_EQ(float(all[0].t), 2.f);
  EXPECT_FLOAT_EQ(float(all[1].t), 3.f);
  EXPECT_LT(all[0].ng[0], 0);  // x = 0 face points to -x
  EXPECT_GT(all[1].ng[0], 0);
  // t is in units of the direction's length.
  auto h = ref->first_hit({-2, 0.3, 0.6}, {4, 0, 0});
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(float(h->t), 0.5f);
  // tnear / tfar clip the ray.
  EXPECT_FALSE(ref->first_hit({-2, 0.3, 0.6}, {1, 0, 0}, 0, 1.9));
  h = ref->first_hit({-2, 0.3, 0.6}, {1, 0, 0}, 2.5);
  ASSERT_TRUE(h);
  EXPECT_FLOAT_EQ(float(h->t), 3.f);
  EXPECT_TRUE(ref->occluded({-2, 0.3, 0.6}, {1, 0, 0}, 0, 2.1));
  EXPECT_FALSE(ref->occluded({-2, 0.3, 0.6}, {1, 0, 0}, 0, 1.9));
  EXPECT_EQ(ref->all_hits({-2, 0.3, 0.6}, {1, 0, 0}, 2.5).size(), 1u);
  EXPECT_TRUE(ref->status().is_ok());
}

TEST(EmbreeReference, FarFromOriginWithRecentering) {
  // At 1e7 a float's spacing is 1: without the translation the tetrahedron
  // would collapse onto the float grid. With recenter, Embree sees exact
  // small coordinates and agrees with the brute force on the original
  // double coordinates.
  const Vec3d far{1e7, -3e7, 2e7};
  geom::Mesh tet = tetrahedron(far);
  check::EmbreeOptions o;
  o.recenter = true;
  auto ref = check::EmbreeReference::build(tet, o);
  ASSERT_TRUE(ref) << ref.status().to_string();
  geom::Box3 b = geom::bounding_box(tet);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(ref->translation()[a], 0.5 * (b.min[a] + b.max[a]));
  int compared = compare_random_rays(tet, tet, *ref, 50000, 2000);
  EXPECT_GT(compared, 1900);
  // The same far mesh without recentering loses its shape in float.
  auto raw = check::EmbreeReference::build(tet);
  ASSERT_TRUE(raw);
  int mismatches = 0;
  for (int i = 0; i < 500; ++i) {
    std::mt19937_64 rng(60000 + i);
    const Vec3d orig = uniform_in(rng, geom::sub(b.min, {2, 2, 2}), geom::add(b.max, {2, 2, 2}));
    const Vec3d d = geom::sub(uniform_in(rng, b.min, b.max), orig);
    bool amb = false;
    auto bf = brute_hits(tet, orig, d, 0, std::numeric_limits<double>::infinity(), 1e-6, amb);
    if (amb) continue;
    auto h = raw->first_hit(orig, d);
    if (h.has_value() != !bf.empty() || (h && std::fabs(h->t - bf[0].t) > 1e-3)) ++mismatches;
  }
  EXPECT_GT(mismatches, 0) << "the recentering test would not notice a missing translation";
}

TEST(EmbreeReference, ColumnParityThroughClosedRealMesh) {
  ClosedMesh cm = closed_real_mesh();
  SCOPED_TRACE(cm.name);
  if (cm.name.rfind("generated", 0) == 0) std::fprintf(stderr, "note: using a %s\n", cm.name.c_str());
  const geom::Mesh& mesh = cm.mesh;
  const geom::Mesh brute = rounded_to_float(mesh);
  auto ref = check::EmbreeReference::build(mesh);
  ASSERT_TRUE(ref) << ref.status().to_string();
  geom::Box3 box = geom::bounding_box(mesh);
  const double diag = bbox_diagonal(mesh), abs_tol = 1e-6 * diag;
  const double z0 = box.min[2] - 0.1 * diag;
  int columns = 0, centres = 0, odd = 0;
  for (int i = 0; i < 1500; ++i) {
    std::mt19937_64 rng(70000 + i);
    SCOPED_TRACE("seed " + std::to_string(70000 + i));
    Vec3d p = uniform_in(rng, box.min, box.max);
    const Vec3d o{p[0], p[1], z0}, d{0, 0, 1};
    bool ambiguous = false;
    std::vector<BruteHit> bf = brute_hits(brute, o, d, 0, std::numeric_limits<double>::infinity(), abs_tol, ambiguous);
    if (ambiguous) continue;
    ++columns;
    std::vector<check::RayHit> all = ref->all_hits(o, d);
    ASSERT_EQ(all.size(), bf.size());
    EXPECT_EQ(bf.size() % 2, 0u) << "a column through a closed mesh crosses it an even number of times";
    for (size_t k = 0; k < all.size(); ++k) EXPECT_NEAR(all[k].t, bf[k].t, 1e-5 * diag);
    // Voxel centres along the column: solid iff an odd number of crossings
    // lies at depth >= the centre (SPEC.md, solid semantics).
    std::uniform_real_distribution<double> uz(box.min[2], box.max[2]);
    for (int c = 0; c < 16; ++c) {
      const double zc = uz(rng);
      bool near = false;
      int n_bf = 0, n_e = 0;
      for (const BruteHit& h : bf) {
        if (std::fabs(z0 + h.t - zc) < 1e-5 * diag) near = true;
        n_bf += z0 + h.t >= zc;
      }
      if (near) continue;
      for (const check::RayHit& h : all) n_e += z0 + h.t >= zc;
      EXPECT_EQ(n_e % 2, n_bf % 2) << "centre z " << zc;
      ++centres;
      odd += n_bf % 2;
    }
  }
  EXPECT_GT(columns, 1000);
  EXPECT_GT(odd, centres / 20) << "too few centres inside the mesh for a meaningful test";
  EXPECT_TRUE(ref->status().is_ok());
}

std::vector<check::Segment> random_segments(const geom::Mesh& mesh, uint64_t seed, int n) {
  geom::Box3 box = geom::bounding_box(mesh);
  const double diag = bbox_diagonal(mesh);
  const Vec3d margin{0.2 * diag, 0.2 * diag, 0.2 * diag};
  std::vector<check::Segment> segs;
  for (int i = 0; i < n; ++i) {
    std::mt19937_64 rng(seed + i);
    check::Segment s;
    s.a = uniform_in(rng, geom::sub(box.min, margin), geom::add(box.max, margin));
    // Short and long segments, so that both outcomes are common.
    std::uniform_real_distribution<double> u(0, 1);
    Vec3d to = uniform_in(rng, geom::sub(box.min, margin), geom::add(box.max, margin));
    s.b = geom::lerp(s.a, to, u(rng));
    segs.push_back(s);
  }
  return segs;
}

TEST(EmbreeReference, OccludedSegmentsMatchBruteForce) {
  ClosedMesh cm = closed_real_mesh();
  SCOPED_TRACE(cm.name);
  const geom::Mesh brute = rounded_to_float(cm.mesh);
  auto ref = check::EmbreeReference::build(cm.mesh);
  ASSERT_TRUE(ref);
  const int n = 3001;  // not a multiple of 16: the last packet is partial
  std::vector<check::Segment> segs = random_segments(cm.mesh, 80000, n);
  auto occ = ref->occluded_segments(segs);
  ASSERT_TRUE(occ) << occ.status().to_string();
  ASSERT_EQ(occ->size(), size_t(n));
  const double abs_tol = 1e-6 * bbox_diagonal(cm.mesh);
  int compared = 0, hidden = 0;
  for (int i = 0; i < n; ++i) {
    SCOPED_TRACE("seed " + std::to_string(80000 + i));
    bool ambiguous = false;
    auto bf = brute_hits(brute, segs[i].a, geom::sub(segs[i].b, segs[i].a), 0, 1, abs_tol, ambiguous);
    if (ambiguous) continue;
    ++compared;
    hidden += !bf.empty();
    EXPECT_EQ((*occ)[i], bf.empty() ? 0 : 1);
    EXPECT_EQ(ref->occluded(segs[i].a, geom::sub(segs[i].b, segs[i].a), 0, 1), !bf.empty());
  }
  EXPECT_GT(compared, n * 9 / 10);
  EXPECT_GT(hidden, compared / 10);
  EXPECT_LT(hidden, compared * 9 / 10);
  // Trimmed segments: the endpoints of a segment between two surface points.
  std::vector<check::Segment> on_surface;
  for (int i = 0; i < 200; ++i) {
    const geom::Tri& f = cm.mesh.triangles[(i * 7919) % cm.mesh.triangles.size()];
    const geom::Tri& g = cm.mesh.triangles[(i * 104729 + 13) % cm.mesh.triangles.size()];
    auto centroid = [&](const geom::Tri& t) {
      return geom::scale(
          geom::add(geom::add(cm.mesh.positions[t[0]], cm.mesh.positions[t[1]]), cm.mesh.positions[t[2]]), 1.0 / 3);
    };
    on_surface.push_back({centroid(f), centroid(g)});
  }
  auto full = ref->occluded_segments(on_surface);
  auto trimmed = ref->occluded_segments(on_surface, 1e-3, 1 - 1e-3);
  ASSERT_TRUE(full && trimmed);
  for (int i = 0; i < 200; ++i) {
    bool ambiguous = false;
    auto bf = brute_hits(brute, on_surface[i].a, geom::sub(on_surface[i].b, on_surface[i].a), 1e-3, 1 - 1e-3, abs_tol,
                         ambiguous);
    if (!ambiguous) {
      EXPECT_EQ((*trimmed)[i], bf.empty() ? 0 : 1) << "segment " << i;
    }
    // A hit inside the trimmed range is inside the full one too. (The full
    // range is not reliably hit at its endpoints: in float, a ray starting
    // on a triangle may see it at t slightly below 0.)
    if ((*trimmed)[i]) {
      EXPECT_EQ((*full)[i], 1) << "segment " << i;
    }
  }
  // Degenerate segments are never occluded; a bad range is refused.
  std::vector<check::Segment> point{{cm.mesh.positions[0], cm.mesh.positions[0]}};
  auto p = ref->occluded_segments(point);
  ASSERT_TRUE(p);
  EXPECT_EQ((*p)[0], 0);
  auto bad = ref->occluded_segments(segs, 0.5, 0.25);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.status().error(), geom::Error::kInvalidArgument);
}

TEST(EmbreeReference, BatchedResultsDoNotDependOnThreads) {
  ClosedMesh cm = closed_real_mesh();
  auto ref = check::EmbreeReference::build(cm.mesh);
  ASSERT_TRUE(ref);
  std::vector<check::Segment> segs = random_segments(cm.mesh, 90000, 20000);
  std::vector<uint8_t> one, two;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    auto r = ref->occluded_segments(segs);
    ASSERT_TRUE(r);
    one = *r;
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    auto r = ref->occluded_segments(segs);
    ASSERT_TRUE(r);
    two = *r;
  }
  EXPECT_EQ(one, two);
  // The packet path agrees with single rays on every segment of this set
  // (it is not guaranteed at edges, but should be overwhelmingly).
  int differ = 0;
  for (size_t i = 0; i < segs.size(); ++i)
    differ += one[i] != ref->occluded(segs[i].a, geom::sub(segs[i].b, segs[i].a), 0, 1);
  EXPECT_LE(differ, 2);
}

TEST(EmbreeReference, BuildsWithOneOrTwoThreadsGiveTheSameHits) {
  ClosedMesh cm = closed_real_mesh();
  std::optional<check::EmbreeReference> one, two;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    auto r = check::EmbreeReference::build(cm.mesh);
    ASSERT_TRUE(r);
    one.emplace(std::move(*r));
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    auto r = check::EmbreeReference::build(cm.mesh);
    ASSERT_TRUE(r);
    two.emplace(std::move(*r));
  }
  std::vector<check::Segment> segs = random_segments(cm.mesh, 95000, 5000);
  auto a = one->occluded_segments(segs), b = two->occluded_segments(segs);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, *b);
  geom::Box3 box = geom::bounding_box(cm.mesh);
  for (int i = 0; i < 500; ++i) {
    std::mt19937_64 rng(96000 + i);
    Vec3d p = uniform_in(rng, box.min, box.max);
    auto ha = one->all_hits({p[0], p[1], box.min[2] - 1}, {0, 0, 1});
    auto hb = two->all_hits({p[0], p[1], box.min[2] - 1}, {0, 0, 1});
    ASSERT_EQ(ha.size(), hb.size()) << "column " << i;
    for (size_t k = 0; k < ha.size(); ++k) {
      EXPECT_EQ(ha[k].t, hb[k].t);
      EXPECT_EQ(ha[k].triangle, hb[k].triangle);
    }
  }
}

TEST(EmbreeReference, EmptyAndInvalidMeshes) {
  auto empty = check::EmbreeReference::build(geom::Mesh{});
  ASSERT_TRUE(empty) << empty.status().to_string();
  EXPECT_FALSE(empty->first_hit({0, 0, 0}, {0, 0, 1}));
  EXPECT_FALSE(empty->occluded({0, 0, 0}, {0, 0, 1}));
  EXPECT_TRUE(empty->all_hits({0, 0, 0}, {0, 0, 1}).empty());

  geom::Mesh bad_index = unit_cube();
  bad_index.triangles[3][1] = 8;
  auto r = check::EmbreeReference::build(bad_index);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kInvalidArgument);

  geom::Mesh nan = unit_cube();
  nan.positions[2][1] = std::nan("");
  r = check::EmbreeReference::build(nan);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kInvalidArgument);

  geom::Mesh huge = unit_cube();
  huge.positions[0][0] = 1e300;
  r = check::EmbreeReference::build(huge);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().error(), geom::Error::kInvalidArgument);

  // Degenerate triangles are accepted and never hit.
  geom::Mesh deg;
  deg.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 0, 0}};
  deg.triangles = {{0, 1, 2}, {0, 3, 1}};
  r = check::EmbreeReference::build(deg);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->all_hits({0.5, 0, -1}, {0, 0, 1}).empty());
}

}  // namespace
