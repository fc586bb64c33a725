// Reference tests of geom/penumbra.h: conservativeness against Embree (points
// just outside each region see every one of thousands of light samples past
// the triangle; every Embree hit is re-decided with exact MPFR orientation
// predicates) and tightness of the exact bound (points just inside hide a
// light point found by an exact tangent / backprojection construction and
// verified with exact predicates). Triangles from a real mesh (cad/spot.obj)
// and random ones; rectangle, disc, sphere and ellipsoid lights; tilted and
// grazing receivers; far-from-origin scenes.
#include <gtest/gtest.h>
#include <mpfr.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "check/embree_reference.h"
#include "geom/io.h"
#include "geom/penumbra.h"
#include "geom/vec.h"
#include "test_paths.h"

namespace {

using geom::Vec2d;
using geom::Vec3d;
using LD = long double;

// Exact sign of det[b - a, c - a, d - a] for double inputs: 2200-bit MPFR
// holds every difference, product and sum of them exactly.
int orient3d_exact(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  mpfr_t m[9], t, u, s;
  for (auto& x : m) mpfr_init2(x, 2200);
  mpfr_inits2(2200 * 3, t, u, s, (mpfr_ptr)0);
  const Vec3d* q[3] = {&b, &c, &d};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      mpfr_set_d(m[3 * i + k], (*q[i])[k], MPFR_RNDN);
      mpfr_sub_d(m[3 * i + k], m[3 * i + k], a[k], MPFR_RNDN);
    }
  // s = m0 (m4 m8 - m5 m7) - m1 (m3 m8 - m5 m6) + m2 (m3 m7 - m4 m6)
  mpfr_set_zero(s, 1);
  const int idx[3][5] = {{0, 4, 8, 5, 7}, {1, 3, 8, 5, 6}, {2, 3, 7, 4, 6}};
  for (int r = 0; r < 3; ++r) {
    mpfr_mul(t, m[idx[r][1]], m[idx[r][2]], MPFR_RNDN);
    mpfr_mul(u, m[idx[r][3]], m[idx[r][4]], MPFR_RNDN);
    mpfr_sub(t, t, u, MPFR_RNDN);
    mpfr_mul(t, t, m[idx[r][0]], MPFR_RNDN);
    if (r == 1) mpfr_sub(s, s, t, MPFR_RNDN);
    else mpfr_add(s, s, t, MPFR_RNDN);
  }
  const int sg = mpfr_sgn(s);
  for (auto& x : m) mpfr_clear(x);
  mpfr_clears(t, u, s, (mpfr_ptr)0);
  return sg > 0 ? 1 : sg < 0 ? -1 : 0;
}

// Closed segment [x, s] meets closed triangle t, decided exactly (a
// segment in the triangle's plane counts as a miss: never needed here).
bool segment_meets_triangle_exact(const Vec3d& x, const Vec3d& s, const std::array<Vec3d, 3>& t) {
  const int ox = orient3d_exact(t[0], t[1], t[2], x), os = orient3d_exact(t[0], t[1], t[2], s);
  if (ox == os && ox != 0) return false;
  if (ox == 0 && os == 0) return false;
  const int a = orient3d_exact(x, s, t[0], t[1]), b = orient3d_exact(x, s, t[1], t[2]),
            c = orient3d_exact(x, s, t[2], t[0]);
  return (a >= 0 && b >= 0 && c >= 0) || (a <= 0 && b <= 0 && c <= 0);
}

// A sphere or ellipsoid light: its centre and semi-axes (a sphere's along x, y, z).
struct Ellipsoid {
  Vec3d c;
  std::array<Vec3d, 3> ax;
  /// c + u₀·ax₀ + u₁·ax₁ + u₂·ax₂: the point of unit-ball coordinates u.
  Vec3d at(const Vec3d& u) const {
    return geom::add(
        c, geom::add(geom::scale(ax[0], u[0]), geom::add(geom::scale(ax[1], u[1]), geom::scale(ax[2], u[2]))));
  }
};
Ellipsoid ellipsoid_of(const geom::Light& light) {
  if (const auto* s = std::get_if<geom::SphereLight>(&light))
    return {s->center, {Vec3d{s->radius, 0, 0}, Vec3d{0, s->radius, 0}, Vec3d{0, 0, s->radius}}};
  const auto& e = std::get<geom::EllipsoidLight>(light);
  return {e.center, e.axes};
}

// Light samples: a grid over a polygon light's fan (with its vertices and
// edges), Fibonacci points on a sphere's / ellipsoid's surface (a hidden
// interior point implies a hidden surface point further along the ray).
std::vector<Vec3d> light_samples(const geom::Light& light, int n) {
  std::vector<Vec3d> out;
  if (const auto* p = std::get_if<geom::PolygonLight>(&light)) {
    const auto& v = p->vertices;
    const int per = std::max(1, n / int(v.size() - 2));
    const int g = std::max(2, int(std::sqrt(2.0 * per)));
    for (size_t k = 1; k + 1 < v.size(); ++k)
      for (int i = 0; i <= g; ++i)
        for (int j = 0; i + j <= g; ++j) {
          const double a = double(i) / g, b = double(j) / g;
          out.push_back(geom::add(
              v[0], geom::add(geom::scale(geom::sub(v[k], v[0]), a), geom::scale(geom::sub(v[k + 1], v[0]), b))));
        }
    return out;
  }
  const Ellipsoid e = ellipsoid_of(light);
  const double ga = geom::kPi * (3 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z), phi = ga * i;
    const double x = r * std::cos(phi), y = r * std::sin(phi);
    out.push_back(e.at({x, y, z}));
  }
  return out;
}

// Points on the region's boundary: along polygon edges, or along the exact
// boundary (inner segments and arcs).
std::vector<Vec2d> boundary_points(const geom::PenumbraRegion& r, int per_piece) {
  std::vector<Vec2d> out;
  auto along = [&](const std::vector<Vec2d>& p) {
    for (size_t i = 0; i < (p.size() == 2 ? 1 : p.size()); ++i)
      for (int k = 0; k < per_piece; ++k) {
        const double t = (k + 0.5) / per_piece;
        const Vec2d& a = p[i];
        const Vec2d& b = p[(i + 1) % p.size()];
        out.push_back(geom::lerp(a, b, t));
      }
  };
  if (r.arcs.empty()) {
    along(r.polygon2);
    for (const Vec2d& p : r.polygon2) out.push_back(p);
    return out;
  }
  // The straight boundary pieces are the inner polygon's edges that are
  // not the chord of an arc.
  auto arc_point = [&](const geom::EllipticArc& a, double t) {
    const geom::Ellipse2& e = r.ellipses[a.ellipse];
    return Vec2d{e.center[0] + std::cos(t) * e.axis1[0] + std::sin(t) * e.axis2[0],
                 e.center[1] + std::cos(t) * e.axis1[1] + std::sin(t) * e.axis2[1]};
  };
  for (size_t i = 0; i < r.inner.size() && r.inner.size() >= 2; ++i) {
    const Vec2d& a = r.inner[i];
    const Vec2d& b = r.inner[(i + 1) % r.inner.size()];
    bool chord = false;
    for (const geom::EllipticArc& arc : r.arcs) {
      const Vec2d p = arc_point(arc, arc.t0), q = arc_point(arc, arc.t1);
      chord |= std::hypot(p[0] - a[0], p[1] - a[1]) + std::hypot(q[0] - b[0], q[1] - b[1]) <
               1e-12 * (1 + std::hypot(a[0], a[1]));
    }
    if (!chord) along({a, b});
  }
  for (const geom::EllipticArc& a : r.arcs) {
    const geom::Ellipse2& e = r.ellipses[a.ellipse];
    const int m = std::max(2, int(per_piece * (a.t1 - a.t0)));
    for (int k = 0; k <= m; ++k) {
      const double t = a.t0 + (a.t1 - a.t0) * k / m;
      out.push_back({e.center[0] + std::cos(t) * e.axis1[0] + std::sin(t) * e.axis2[0],
                     e.center[1] + std::cos(t) * e.axis1[1] + std::sin(t) * e.axis2[1]});
    }
  }
  return out;
}

struct Offsets {
  std::vector<Vec2d> out, in;
};

// Boundary points moved away from / towards the region's centroid by 1e-9
// relative (of the larger of the region's diameter and its distance to the
// origin). The region is convex, so these are strictly outside / inside.
Offsets offset_points(const geom::PenumbraRegion& r, const geom::PlaneFrame& f, int per_piece) {
  const std::vector<Vec2d> b = boundary_points(r, per_piece);
  Vec2d g{0, 0};
  double diam = 0, far = 0;
  for (const Vec2d& p : r.polygon2) {
    g[0] += p[0] / r.polygon2.size();
    g[1] += p[1] / r.polygon2.size();
    for (const Vec2d& q : r.polygon2) diam = std::max(diam, std::hypot(p[0] - q[0], p[1] - q[1]));
    far = std::max(far, geom::norm(f.to_3d(p)));
  }
  const double delta = 1e-9 * std::max(diam, far);
  Offsets o;
  for (const Vec2d& p : b) {
    const double dx = p[0] - g[0], dy = p[1] - g[1], l = std::hypot(dx, dy);
    if (!(l > 0)) continue;
    o.out.push_back({p[0] + delta * dx / l, p[1] + delta * dy / l});
    if (l > 4 * delta) o.in.push_back({p[0] - delta * dx / l, p[1] - delta * dy / l});
  }
  return o;
}

// Tightness witness for a polygon light: backproject the triangle from x
// onto the light's plane, clip the light by it, take the centroid.
std::optional<Vec3d> witness_polygon(const Vec3d& x, const std::array<Vec3d, 3>& t, const geom::PolygonLight& l) {
  const auto& v = l.vertices;
  const Vec3d n = geom::normalized(geom::cross(geom::sub(v[1], v[0]), geom::sub(v[2], v[0])));
  const Vec3d e1 = geom::normalized(geom::sub(v[1], v[0])), e2 = geom::cross(n, e1);
  auto to2 = [&](const Vec3d& p) {
    return std::array<LD, 2>{LD(geom::dot(geom::sub(p, v[0]), e1)), LD(geom::dot(geom::sub(p, v[0]), e2))};
  };
  std::vector<std::array<LD, 2>> tri2, poly;
  for (const Vec3d& p : t) {
    const double den = geom::dot(geom::sub(p, x), n);
    if (!(std::abs(den) > 0)) return std::nullopt;
    const double lam = geom::dot(geom::sub(v[0], x), n) / den;
    if (!(lam > 1)) return std::nullopt;
    tri2.push_back(to2(geom::add(x, geom::scale(geom::sub(p, x), lam))));
  }
  for (const Vec3d& p : v) poly.push_back(to2(p));
  auto signed_area = [](const std::vector<std::array<LD, 2>>& q) {
    LD a = 0;
    for (size_t i = 0; i < q.size(); ++i) a += q[i][0] * q[(i + 1) % q.size()][1] - q[(i + 1) % q.size()][0] * q[i][1];
    return a / 2;
  };
  if (signed_area(tri2) < 0) std::reverse(tri2.begin(), tri2.end());
  if (signed_area(poly) < 0) std::reverse(poly.begin(), poly.end());
  for (size_t i = 0; i < 3 && !poly.empty(); ++i) {
    const auto& a = tri2[i];
    const auto& b = tri2[(i + 1) % 3];
    std::vector<std::array<LD, 2>> next;
    auto side = [&](const std::array<LD, 2>& p) {
      return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
    };
    for (size_t k = 0; k < poly.size(); ++k) {
      const auto& p = poly[k];
      const auto& q = poly[(k + 1) % poly.size()];
      const LD sp = side(p), sq = side(q);
      if (sp >= 0) next.push_back(p);
      if ((sp > 0 && sq < 0) || (sp < 0 && sq > 0)) {
        const LD tt = sp / (sp - sq);
        next.push_back({p[0] + tt * (q[0] - p[0]), p[1] + tt * (q[1] - p[1])});
      }
    }
    poly = next;
  }
  if (poly.size() < 3) return std::nullopt;
  LD cx = 0, cy = 0;
  for (const auto& p : poly) cx += p[0] / poly.size(), cy += p[1] / poly.size();
  return geom::add(v[0], geom::add(geom::scale(e1, double(cx)), geom::scale(e2, double(cy))));
}

// Tightness witness for a unit ball at the origin (an ellipsoid is mapped to
// it first): the direction of the cone from x over the triangle closest to
// the ball's center (projection onto the polyhedral cone), pushed slightly
// into the cone, and the point of that ray nearest the center.
std::optional<Vec3d> witness_ball(const Vec3d& x, const std::array<Vec3d, 3>& t) {
  const Vec3d c = geom::normalized(geom::scale(x, -1));
  const double dist = geom::norm(x);
  const double beta = std::asin(1 / dist);
  Vec3d g[3];
  for (int i = 0; i < 3; ++i) g[i] = geom::normalized(geom::sub(t[i], x));
  Vec3d best = g[0];
  double bc = -2;
  auto consider = [&](const Vec3d& w) {
    const double cw = geom::dot(geom::normalized(w), c);
    if (cw > bc) bc = cw, best = geom::normalized(w);
  };
  // Interior: c = sum mu_i g_i with mu >= 0.
  const double det = geom::dot(g[0], geom::cross(g[1], g[2]));
  if (std::abs(det) > 0) {
    const double m0 = geom::dot(c, geom::cross(g[1], g[2])) / det, m1 = geom::dot(g[0], geom::cross(c, g[2])) / det,
                 m2 = geom::dot(g[0], geom::cross(g[1], c)) / det;
    if (m0 >= 0 && m1 >= 0 && m2 >= 0) consider(c);
  }
  for (int i = 0; i < 3; ++i) {
    const Vec3d& a = g[i];
    const Vec3d& b = g[(i + 1) % 3];
    const double aa = geom::dot(a, a), ab = geom::dot(a, b), bb = geom::dot(b, b), ac = geom::dot(a, c),
                 bc2 = geom::dot(b, c);
    const double dd = aa * bb - ab * ab;
    if (dd > 0) {
      const double ma = (ac * bb - bc2 * ab) / dd, mb = (bc2 * aa - ac * ab) / dd;
      if (ma >= 0 && mb >= 0) consider(geom::add(geom::scale(a, ma), geom::scale(b, mb)));
    }
    consider(a);
  }
  const double ang = std::acos(std::min(1.0, bc));
  const double margin = beta - ang;
  if (!(margin > 0)) return std::nullopt;
  const Vec3d gc = geom::normalized(geom::add(g[0], geom::add(g[1], g[2])));
  const double span = geom::norm(geom::sub(gc, best));
  const double tau = span > 0 ? std::min(0.5, 0.25 * margin / span) : 0;
  const Vec3d w = geom::normalized(geom::add(best, geom::scale(geom::sub(gc, best), tau)));
  return geom::add(x, geom::scale(w, geom::dot(geom::scale(x, -1), w)));
}

struct Stats {
  long segments = 0, embree_hits = 0, violations = 0;
  long inside_points = 0, witnesses = 0, tight_failures = 0;
};

// `shrink` > 0 (negative control): the region's polygon is shrunk towards
// its centroid by that fraction first, and violations are counted, not
// reported.
void check_region(const std::array<Vec3d, 3>& tri, const geom::Light& light, const geom::ReceiverPlane& rp,
                  const geom::PenumbraOptions& opt, bool check_tight, const std::vector<Vec3d>& samples, Stats& st,
                  double shrink = 0) {
  geom::Mesh m;
  m.positions = {tri[0], tri[1], tri[2]};
  m.triangles = {{0, 1, 2}};
  auto res = geom::compute_penumbra(m, light, rp, opt);
  ASSERT_TRUE(res.is_ok()) << res.status().to_string();
  if (res->regions.empty()) return;
  geom::PenumbraRegion r = res->regions[0];
  if (r.unbounded) return;
  if (shrink > 0) {
    Vec2d g{0, 0};
    for (const Vec2d& p : r.polygon2) g[0] += p[0] / r.polygon2.size(), g[1] += p[1] / r.polygon2.size();
    for (Vec2d& p : r.polygon2) p = {g[0] + (1 - shrink) * (p[0] - g[0]), g[1] + (1 - shrink) * (p[1] - g[1])};
  }
  const geom::PlaneFrame& f = res->frame;
  const Offsets o = offset_points(r, f, 6);
  auto ref = check::EmbreeReference::build_recentered(m);
  ASSERT_TRUE(ref.is_ok());
  std::vector<check::Segment> segs;
  segs.reserve(o.out.size() * samples.size());
  for (const Vec2d& p : o.out) {
    const Vec3d x = f.to_3d(p);
    for (const Vec3d& s : samples) segs.push_back({x, s});
  }
  auto hits = ref->occluded_segments(segs);
  ASSERT_TRUE(hits.is_ok());
  st.segments += long(segs.size());
  for (size_t i = 0; i < segs.size(); ++i) {
    if (!(*hits)[i]) continue;
    ++st.embree_hits;
    if (segment_meets_triangle_exact(segs[i].a, segs[i].b, tri)) {
      ++st.violations;
      if (shrink == 0)
        ADD_FAILURE() << "outside point hides a light sample: x = " << segs[i].a[0] << " " << segs[i].a[1] << " "
                      << segs[i].a[2];
    }
  }
  if (!check_tight) return;
  for (const Vec2d& p : o.in) {
    const Vec3d x = f.to_3d(p);
    ++st.inside_points;
    std::optional<Vec3d> s;
    bool in_light = true;
    if (const auto* pl = std::get_if<geom::PolygonLight>(&light)) {
      s = witness_polygon(x, tri, *pl);
    } else {
      const Ellipsoid e = ellipsoid_of(light);
      const Vec3d& c = e.c;
      const std::array<Vec3d, 3>& ax = e.ax;
      const double det = geom::dot(ax[0], geom::cross(ax[1], ax[2]));
      const Vec3d r0 = geom::scale(geom::cross(ax[1], ax[2]), 1 / det),
                  r1 = geom::scale(geom::cross(ax[2], ax[0]), 1 / det),
                  r2 = geom::scale(geom::cross(ax[0], ax[1]), 1 / det);
      auto to_unit = [&](const Vec3d& q) {
        const Vec3d d = geom::sub(q, c);
        return Vec3d{geom::dot(r0, d), geom::dot(r1, d), geom::dot(r2, d)};
      };
      const std::array<Vec3d, 3> tu{to_unit(tri[0]), to_unit(tri[1]), to_unit(tri[2])};
      const auto su = witness_ball(to_unit(x), tu);
      if (su) {
        s = e.at(*su);
        const Vec3d back = to_unit(*s);
        in_light = geom::dot(back, back) < 1;
      }
    }
    if (s && in_light && segment_meets_triangle_exact(x, *s, tri)) {
      ++st.witnesses;
    } else {
      ++st.tight_failures;
      ADD_FAILURE() << "no hidden light point found from an inside point " << x[0] << " " << x[1] << " " << x[2];
    }
  }
}

// Triangles: a handful from a real mesh scaled into the box [-2,2]^2 x
// [2,5], plus random ones of all sizes.
std::vector<std::array<Vec3d, 3>> test_triangles(int n_real, int n_random, uint64_t seed, const Vec3d& offset) {
  std::vector<std::array<Vec3d, 3>> out;
  auto mesh = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  if (mesh.is_ok() && !mesh->triangles.empty()) {
    const geom::Box3 b = geom::bounding_box(*mesh);
    const double ext = std::max({b.max[0] - b.min[0], b.max[1] - b.min[1], b.max[2] - b.min[2]});
    auto map = [&](const Vec3d& p) {
      return geom::add(offset, Vec3d{-2 + 4 * (p[0] - b.min[0]) / ext, -2 + 4 * (p[1] - b.min[1]) / ext,
                                     2 + 3 * (p[2] - b.min[2]) / ext});
    };
    for (int i = 0; i < n_real; ++i) {
      const geom::Tri& t = mesh->triangles[size_t(i) * mesh->triangles.size() / n_real];
      out.push_back({map(mesh->positions[t[0]]), map(mesh->positions[t[1]]), map(mesh->positions[t[2]])});
    }
  } else {
    ADD_FAILURE() << "cad/spot.obj missing: " << mesh.status().to_string();
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int i = 0; i < n_random; ++i) {
    const double s = i % 2 ? 0.2 : 1.5;
    const Vec3d c{U(rng) * 1.5, U(rng) * 1.5, 3.5 + U(rng)};
    std::array<Vec3d, 3> t;
    for (auto& p : t) p = geom::add(offset, geom::add(c, Vec3d{s * U(rng), s * U(rng), 0.8 * s * U(rng)}));
    out.push_back(t);
  }
  return out;
}

// `tight`: also check tightness of the exact bound (off for the stiff
// cases, where the double-precision witness construction of this test
// cannot resolve a 1e-9 offset: see docs/ACCURACY.md).
void run_tris(const geom::Light& light, const geom::ReceiverPlane& rp, const std::vector<std::array<Vec3d, 3>>& tris,
              const std::vector<std::string>& bounds, int samples = 2048, bool tight = true) {
  const auto ls = light_samples(light, samples);
  for (const std::string& b : bounds) {
    SCOPED_TRACE(b);
    auto pb = geom::parse_penumbra_bound(b);
    ASSERT_TRUE(pb.is_ok());
    geom::PenumbraOptions opt;
    opt.bound = pb->bound;
    opt.kgon_sides = pb->kgon_sides;
    Stats st;
    for (size_t i = 0; i < tris.size(); ++i) {
      SCOPED_TRACE(i);
      check_region(tris[i], light, rp, opt, tight && b == "exact", ls, st);
    }
    EXPECT_EQ(st.violations, 0);
    EXPECT_EQ(st.tight_failures, 0);
    EXPECT_GT(st.segments, 0);
    if (tight && b == "exact") {
      EXPECT_GT(st.witnesses, 0);
    }
    std::printf(
        "[penumbra-ref] %s %s: %ld segments, %ld embree hits, %ld violations; %ld inside points, %ld "
        "witnesses\n",
        geom::light_kind(light), b.c_str(), st.segments, st.embree_hits, st.violations, st.inside_points, st.witnesses);
  }
}

void run_case(const geom::Light& light, const geom::ReceiverPlane& rp, const Vec3d& offset, uint64_t seed, int n_real,
              int n_random, const std::vector<std::string>& bounds, int samples = 2048) {
  run_tris(light, rp, test_triangles(n_real, n_random, seed, offset), bounds, samples);
}

// The check can fail: regions shrunk by 1e-6 of their size are caught.
TEST(PenumbraReference, NegativeControlShrunkRegion) {
  const geom::Light l = geom::rect_light({-1, -0.7, 9}, {2, 0, 0.4}, {0, 1.4, 0});
  const auto tris = test_triangles(2, 4, 11, {0, 0, 0});
  const auto ls = light_samples(l, 2048);
  Stats st;
  for (const auto& t : tris) check_region(t, l, {{0, 0, 0}, {0.2, -0.1, 1}}, {}, false, ls, st, 1e-6);
  EXPECT_GT(st.violations, 100);
}

// Stiff cases: a vertex 1e-6 r below the sphere (d -> 1+), a tiny and a
// huge light, a grazing receiver, degenerate triangles, the triangle's plane
// through the light's center.
TEST(PenumbraReference, StiffCases) {
  const std::vector<std::array<Vec3d, 3>> tris = {
      {Vec3d{0, 0, 8 - 1e-6}, Vec3d{1, 0.2, 6}, Vec3d{-0.5, 1, 5}},  // near the sphere
      {Vec3d{-1, 0, 4}, Vec3d{1, 0, 5}, Vec3d{3, 0, 4.5}},           // plane y = 0 through C
      {Vec3d{-1, -1, 4}, Vec3d{1, 1, 4.5}, Vec3d{0, 0, 4.25}},       // a segment
      {Vec3d{0.5, 0.5, 4}, Vec3d{0.5, 0.5, 4}, Vec3d{0.5, 0.5, 4}},  // a point
  };
  run_tris(geom::SphereLight{{0, 0, 9}, 1}, {{0, 0, 0}, {0, 0, 1}}, {tris[1]}, {"exact", "kgon:6"});
  // Conservative only: near-tangency is beyond the test's witness
  // construction, and a zero-area triangle is met by no segment exactly
  // in general position.
  run_tris(geom::SphereLight{{0, 0, 9}, 1}, {{0, 0, 0}, {0, 0, 1}}, {tris[0], tris[2], tris[3]}, {"exact", "kgon:6"},
           2048, false);
  run_tris(geom::SphereLight{{0, 0, 9}, 1e-9}, {{0, 0, 0}, {0.1, 0, 1}}, {tris[1], tris[2]}, {"exact"}, 512, false);
  run_tris(geom::SphereLight{{0, 0, 1e9 + 10}, 1e9}, {{0, 0, 0}, {0, 0, 1}}, {tris[1], tris[3]}, {"exact"}, 2048,
           false);
  // Receiver at 89 degrees: light straight above, geometry squeezed along
  // the normal so the regions stay bounded (stretched 57 times).
  const double a = 89 * geom::kPi / 180, ca = std::cos(a);
  const std::array<Vec3d, 3> g{Vec3d{-1, -0.5 * ca, 4}, Vec3d{1, 0.3 * ca, 4.5}, Vec3d{0.2, 0.8 * ca, 3.5}};
  run_tris(geom::SphereLight{{0, 0, 9}, 0.5 * ca}, {{0, 0, 0}, {0, std::sin(a), ca}}, {g}, {"exact"}, 2048);
  run_tris(geom::rect_light({-0.2, -0.2 * ca, 9}, {0.4, 0, 0}, {0, 0.4 * ca, 0}), {{0, 0, 0}, {0, std::sin(a), ca}},
           {g}, {"exact", "aabb"}, 2048);
}

TEST(PenumbraReference, RectLightTiltedReceiver) {
  const geom::Light l = geom::rect_light({-1, -0.7, 9}, {2, 0, 0.4}, {0, 1.4, 0});
  run_case(l, {{0, 0, 0}, {0.2, -0.1, 1}}, {0, 0, 0}, 1, 6, 8, {"exact", "aabb"});
}

TEST(PenumbraReference, DiscLightGrazingReceiver) {
  // A receiver tilted 80 degrees away from the light direction: long, thin regions.
  const geom::Light l = geom::disc_light({0, 0, 9}, {0, 0, 1}, 0.8, 16);
  const double a = 80 * geom::kPi / 180;
  run_case(l, {{0, 0, 0}, {std::sin(a), 0, std::cos(a)}}, {0, 0, 0}, 2, 4, 6, {"exact"}, 1024);
}

TEST(PenumbraReference, SphereLight) {
  const geom::Light l = geom::SphereLight{{0.3, -0.2, 9}, 1.2};
  run_case(l, {{0, 0, 0}, {-0.1, 0.15, 1}}, {0, 0, 0}, 3, 6, 8, {"exact", "kgon:6", "aabb"});
}

TEST(PenumbraReference, SphereLightHullAndKgonVariants) {
  const geom::Light l = geom::SphereLight{{0, 0, 8}, 2.5};
  run_case(l, {{0, 0, 0}, {0, 0, 1}}, {0, 0, 0}, 4, 3, 5, {"hull", "kgon:4", "kgon:32"}, 1024);
}

TEST(PenumbraReference, EllipsoidLight) {
  const double c = std::cos(0.5), s = std::sin(0.5);
  const geom::Light l =
      geom::EllipsoidLight{{0, 0.2, 9}, {Vec3d{2 * c, 2 * s, 0}, Vec3d{-0.6 * s, 0.6 * c, 0}, Vec3d{0, 0, 0.4}}};
  run_case(l, {{0, 0, 0}, {0.1, 0.1, 1}}, {0, 0, 0}, 5, 4, 8, {"exact", "kgon:8"});
}

TEST(PenumbraReference, FarFromOrigin) {
  const Vec3d off{1e7, -1e7, 1e7};
  const geom::Light ls = geom::SphereLight{geom::add(off, {0, 0, 9}), 1.0};
  run_case(ls, {off, {0, 0, 1}}, off, 6, 3, 4, {"exact"}, 1024);
  const geom::Light lr = geom::rect_light(geom::add(off, {-1, -1, 9}), {2, 0, 0}, {0, 2, 0});
  run_case(lr, {off, {0, 0, 1}}, off, 7, 3, 4, {"exact"}, 1024);
}

}  // namespace
