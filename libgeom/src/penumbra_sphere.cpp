// Penumbra regions for spherical and ellipsoidal lights. Based on: thesis
// app. A (projected ellipses through the vertices, their axes and extents,
// tangent points through the edge planes, the cases of fig. A.5) and ch. 13
// §3.1 (bounding k-gons of the silhouette circle, O(n) hull merge, virtual
// scaling of ellipsoids to a sphere).
//
// The ellipse of a vertex M is the intersection of the receiver with the
// circular cone of the rays from the sphere through M (axis M - C,
// half-angle asin(r / |M - C|)); it is symmetric about the plane through the
// axis and the receiver normal, so its vertices on that line are the images
// of the two generators in that plane, and its other semi-axis is the
// cone's chord through their midpoint. The hull of the ellipses is found
// from its support function, the maximum of the ellipses' support
// functions: it changes ellipse only at a common tangent, and those are the
// traces of the planes through an edge tangent to the sphere (app. A), which
// give the breakpoints in closed form; each angular interval is then
// checked by sampling, and any transition the closed forms missed is found
// by bisection, so a missing tangent cannot make the region too small.
#include <algorithm>
#include <cmath>
#include <limits>

#include "internal/penumbra_exact.h"
#include "internal/penumbra_impl.h"

namespace geom::detail {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

struct Affine2 {
  double m00 = 1, m01 = 0, m10 = 0, m11 = 1;
  Vec2d b{0, 0};
  Vec2d vec(const Vec2d& v) const { return {m00 * v[0] + m01 * v[1], m10 * v[0] + m11 * v[1]}; }
  Vec2d point(const Vec2d& p) const { return add(vec(p), b); }
  double det() const { return m00 * m11 - m01 * m10; }
};

Vec2d perp(const Vec2d& a) { return {-a[1], a[0]}; }

// The principal, counter-clockwise form of the ellipse c + cos t f1 + sin t f2.
Ellipse2 principal(const Vec2d& c, const Vec2d& f1, const Vec2d& f2) {
  const double q11 = f1[0] * f1[0] + f2[0] * f2[0];
  const double q12 = f1[0] * f1[1] + f2[0] * f2[1];
  const double q22 = f1[1] * f1[1] + f2[1] * f2[1];
  const double half = 0.5 * (q11 + q22);
  const double disc = std::hypot(0.5 * (q11 - q22), q12);
  const double l1 = half + disc;
  const double dt = cross(f1, f2);
  const double l2 = l1 > 0 ? dt * dt / l1 : 0;  // det(Q) = det(E)^2, no cancellation
  const double phi = 0.5 * std::atan2(2 * q12, q11 - q22);
  const Vec2d e1{std::cos(phi), std::sin(phi)};
  Ellipse2 e;
  e.center = c;
  e.axis1 = scale(e1, std::sqrt(l1));
  e.axis2 = scale(perp(e1), std::sqrt(l2));
  return e;
}

double support(const Ellipse2& e, double th) {
  const Vec2d u{std::cos(th), std::sin(th)};
  return dot(e.center, u) + std::hypot(dot(e.axis1, u), dot(e.axis2, u));
}

double param_at(const Ellipse2& e, double th) {
  const Vec2d u{std::cos(th), std::sin(th)};
  const double x = dot(e.axis1, u), y = dot(e.axis2, u);
  return x == 0 && y == 0 ? 0.0 : std::atan2(y, x);
}

Vec2d point_at(const Ellipse2& e, double t) {
  return add(e.center, add(scale(e.axis1, std::cos(t)), scale(e.axis2, std::sin(t))));
}

uint32_t dominant(const std::vector<Ellipse2>& es, double th, double* value = nullptr) {
  uint32_t best = 0;
  double bv = -std::numeric_limits<double>::infinity();
  for (uint32_t i = 0; i < es.size(); ++i) {
    const double v = support(es[i], th);
    if (v > bv) {
      bv = v;
      best = i;
    }
  }
  if (value) *value = bv;
  return best;
}

// a - b = hi + lo exactly (TwoSum per component).
void two_diff(const Vec3d& a, const Vec3d& b, Vec3d& hi, Vec3d& lo) {
  for (int k = 0; k < 3; ++k) {
    const double s = a[k] - b[k];
    const double bv = s - a[k];
    lo[k] = (a[k] - (s - bv)) + (-b[k] - bv);
    hi[k] = s;
  }
}

// |v|^2 - r^2 with error-free products (fma) and a compensated sum: the
// quantity that decides cos(beta) when a vertex almost touches the sphere
// (d -> 1+), where the plain formula loses all its digits.
// The vector is hi + lo (lo: the rounding error of a difference, from
// two_diff), so that a difference of large coordinates (a light of radius
// 1e9) loses nothing either.
double norm2_minus_sq(const Vec3d& v, const Vec3d& lo, double r) {
  double t[11];
  for (int k = 0; k < 3; ++k) {
    t[k] = v[k] * v[k];
    t[4 + k] = std::fma(v[k], v[k], -t[k]);
    t[8 + k] = 2 * v[k] * lo[k];
  }
  t[3] = -(r * r);
  t[7] = -std::fma(r, r, -(r * r));
  double sum = t[0], comp = 0;
  for (int k = 1; k < 11; ++k) {  // Neumaier
    const double u = sum + t[k];
    comp += std::abs(sum) >= std::abs(t[k]) ? (sum - u) + t[k] : (t[k] - u) + sum;
    sum = u;
  }
  return sum + comp;
}

// The two unit normals nu of the planes through the line (a, a + e) tangent
// to the sphere (c, r), oriented so that the sphere is on the +nu side at
// distance r, and the tangent points relative to a (sa = S - a, computed
// without the cancellation of c - r nu - a for large spheres). False when
// the line meets the ball.
bool edge_tangent_planes(const Vec3d& a, const Vec3d& b, const Vec3d& c, double r, Vec3d nu[2], Vec3d* sa = nullptr) {
  const Vec3d ab = sub(b, a);
  const double l = norm(ab);
  if (!(l > 0)) return false;
  const Vec3d e = scale(ab, 1 / l);
  Vec3d ca, ca_lo;
  two_diff(c, a, ca, ca_lo);
  // The part of c - a across the line, by cross products (no cancellation
  // when the line points almost at the sphere).
  const Vec3d w = cross(e, cross(ca, e));
  const double rho = norm(w);
  if (!(rho > r)) return false;
  const double q = norm2_minus_sq(w, cross(e, cross(ca_lo, e)), r);
  if (!(q > 0)) return false;
  const Vec3d wh = scale(w, 1 / rho);
  const Vec3d ph = cross(e, wh);
  const double cphi = r / rho;
  const double sphi = std::sqrt(q) / rho;
  nu[0] = add(scale(wh, cphi), scale(ph, sphi));
  nu[1] = sub(scale(wh, cphi), scale(ph, sphi));
  if (sa) {
    // In the plane across the line: S = w - r nu = (q / rho) wh -+ (r sqrt(q) / rho) ph.
    const Vec3d along = scale(e, dot(ca, e));
    const Vec3d t0 = scale(wh, q / rho), t1 = scale(ph, r * std::sqrt(q) / rho);
    sa[0] = add(along, sub(t0, t1));
    sa[1] = add(along, add(t0, t1));
  }
  return true;
}

// Projection of point p (height hp >= 0) from light point s (height hs > hp).
Vec2d project_from(const PlaneFrame& f, const Vec3d& p, double hp, const Vec3d& s, double hs) {
  const Vec2d p2 = f.to_2d(p), s2 = f.to_2d(s);
  const double t = hp / (hs - hp);
  return {p2[0] + (p2[0] - s2[0]) * t, p2[1] + (p2[1] - s2[1]) * t};
}

// The sphere part in a working frame (the receiver's, or the virtually
// scaled one for an ellipsoid). Ellipses here are (center, f1, f2) with
// f1 ⟂ f2 in this frame.
SphereResult sphere_work(const std::vector<Vec3d>& occ_in, const Vec3d& c_in, double r, const PlaneFrame& f_in,
                         const PenumbraOptions& opt) {
  // Work relative to the frame's origin: constructed points (tangent points
  // on the sphere, k-gon corners) then carry errors relative to the scene's
  // size, not to its distance from the origin.
  PlaneFrame f = f_in;
  f.origin = {0, 0, 0};
  std::vector<Vec3d> occ;
  for (const Vec3d& p : occ_in) occ.push_back(sub(p, f_in.origin));
  const Vec3d c = sub(c_in, f_in.origin);
  SphereResult out;
  const size_t n = occ.size();
  const double hc = f.height(c);
  std::vector<double> h(n);
  for (size_t i = 0; i < n; ++i) {
    h[i] = f.height(occ[i]);
    // d -> 1 and the vertices on or behind the light's side: some ray from
    // the light through the occluder grazes the receiver.
    if (h[i] >= hc - r) {
      out.unbounded = true;
      return out;
    }
  }
  const Vec3d& nn = f.normal;
  for (size_t i = 0; i < n; ++i) {
    const Vec3d& m = occ[i];
    const Vec2d m2 = f.to_2d(m);
    Vec3d dv, dv_lo;  // m - c exactly, from the caller's coordinates
    two_diff(occ_in[i], c_in, dv, dv_lo);
    const double d = norm(dv);
    const Vec3d a = scale(dv, 1 / d);
    const double sinb = r / d;
    const double cosb = std::sqrt(std::max(0.0, norm2_minus_sq(dv, dv_lo, r))) / d;
    // The upward direction across the axis, (a x n) x a: accurate even when
    // the axis is almost along the normal (n - (n.a) a cancels there).
    Vec3d eb = cross(cross(a, nn), a);
    const double ebl = norm(eb);
    eb = ebl > 1e-300 ? scale(eb, 1 / ebl) : any_perpendicular(a);
    Ellipse2 e;
    e.center = m2;
    if (h[i] > 0) {
      const Vec3d wp = add(scale(a, cosb), scale(eb, sinb));
      const Vec3d wm = sub(scale(a, cosb), scale(eb, sinb));
      const double tp = h[i] / -dot(wp, nn), tm = h[i] / -dot(wm, nn);
      const Vec2d xp{m2[0] + dot(wp, f.u) * tp, m2[1] + dot(wp, f.v) * tp};
      const Vec2d xm{m2[0] + dot(wm, f.u) * tm, m2[1] + dot(wm, f.v) * tm};
      e.center = scale(add(xp, xm), 0.5);
      e.axis1 = scale(sub(xp, xm), 0.5);
      // The other semi-axis, across the symmetry plane. In the principal
      // frame of the section the cone's quadric restricted to the plane is
      // (c_a^2 - cos^2 b) xi^2 - cos^2 b eta^2 = const, with c_a the cosine
      // between the cone's axis and the symmetry line, so
      // |axis2| = |axis1| sqrt(1 - c_a^2 / cos^2 b) (no cancellation when the
      // cone is wide, unlike the chord through the center).
      const double l1 = norm(e.axis1);
      if (l1 > 0) {
        const Vec3d el = scale(add(scale(f.u, e.axis1[0]), scale(f.v, e.axis1[1])), 1 / l1);
        const double ca = dot(el, a) / cosb;
        const double s = l1 * std::sqrt(std::max(0.0, (1 - ca) * (1 + ca)));
        e.axis2 = scale(perp(e.axis1), s / l1);
      }
    }
    out.ellipses.push_back(e);

    if (opt.bound == PenumbraBound::kKgon) {
      // Ch. 13: a regular k-gon circumscribed about the silhouette circle
      // seen from m, corners at (2j+1) pi / k from the upward direction so
      // that for even k its lowest points are as high as the circle's.
      const int k = opt.kgon_sides;
      // The silhouette circle's center relative to m: -(m - c) (d^2 - r^2) / d^2.
      const Vec3d cs_m = scale(dv, -cosb * cosb);
      const double rho = r * cosb;
      const double rk = rho / std::cos(kPi / k);
      const Vec3d e2 = cross(a, eb);
      std::vector<Vec2d> poly;
      for (int j = 0; j < k; ++j) {
        const double phi = (2 * j + 1) * kPi / k;
        const Vec3d wm = add(cs_m, add(scale(eb, rk * std::cos(phi)), scale(e2, rk * std::sin(phi))));  // w_j - m
        const double dh = dot(wm, nn);
        if (!(dh > 0)) out.kgon_unbounded = true;
        const double t = h[i] / dh;
        poly.push_back(out.kgon_unbounded ? m2 : Vec2d{m2[0] - dot(wm, f.u) * t, m2[1] - dot(wm, f.v) * t});
      }
      out.kgons.push_back(std::move(poly));
    }
  }

  // Bitangent points: the planes through each edge tangent to the sphere.
  const size_t ne = n == 2 ? 1 : (n >= 3 ? n : 0);
  for (size_t i = 0; i < ne; ++i) {
    const size_t j = (i + 1) % n;
    Vec3d nu[2], sa[2];
    if (!edge_tangent_planes(occ_in[i], occ_in[j], c_in, r, nu, sa)) continue;
    const Vec3d ba = sub(occ[j], occ[i]);
    for (const Vec3d& si : sa) {
      // Through occ[i]: X = m + (m - S) h_m / (h_S - h_m), with S - m given.
      auto through = [&](const Vec3d& m, double hm, const Vec3d& sm) {
        const Vec2d m2 = f.to_2d(m);
        const double t = hm / dot(sm, f.normal);
        return Vec2d{m2[0] - dot(sm, f.u) * t, m2[1] - dot(sm, f.v) * t};
      };
      out.bitangent_points.push_back({through(occ[i], h[i], si), through(occ[j], h[j], sub(si, ba))});
      out.bitangent_vertices.push_back({uint32_t(i), uint32_t(j)});
    }
  }

  if (opt.umbra && n >= 3) {
    Vec3d g{0, 0, 0}, tn{0, 0, 0};
    for (size_t i = 0; i < n; ++i) {
      g = add(g, scale(occ[i], 1.0 / n));
      tn = add(tn, cross(occ[i], occ[(i + 1) % n]));
    }
    const double tl = norm(tn);
    bool ok = tl > 0 && std::abs(dot(sub(c, occ[0]), scale(tn, 1 / tl))) > r;
    std::vector<Vec2d> u;
    if (ok) {
      for (size_t i = 0; i < n; ++i) u.push_back(project_from(f, occ[i], h[i], c, hc));
      if (polygon_area(u) < 0) std::reverse(u.begin(), u.end());
    }
    for (size_t i = 0; i < n && ok && !u.empty(); ++i) {
      const size_t j = (i + 1) % n;
      Vec3d nu[2];
      if (!edge_tangent_planes(occ_in[i], occ_in[j], c_in, r, nu)) {
        ok = false;
        break;
      }
      // The umbra keeps the side of the plane that holds the sphere and the
      // rest of the occluder: nu . (X - a) >= 0.
      int found = -1, count = 0;
      for (int s = 0; s < 2; ++s)
        if (dot(nu[s], sub(g, occ[i])) > 0) {
          found = s;
          ++count;
        }
      if (count != 1) {
        ok = false;
        break;
      }
      const Vec3d& v = nu[found];
      u = clip_halfplane(u, HalfPlane2{-dot(v, f.u), -dot(v, f.v), -dot(v, sub(f.origin, occ[i]))});
    }
    if (ok && u.size() >= 3) out.umbra = u;
  }
  return out;
}

struct Envelope {
  std::vector<Vec2d> inner, outer, dense;
  std::vector<EllipticArc> arcs;
  double area = 0;
};

Envelope hull_of_ellipses(const std::vector<Ellipse2>& es, const std::vector<std::array<Vec2d, 2>>& bt,
                          const std::vector<std::array<uint32_t, 2>>& btv, double arc_step, bool want_dense) {
  double scl = 0;
  for (const Ellipse2& e : es) scl = std::max(scl, norm(e.center) + norm(e.axis1) + norm(e.axis2));
  const double tol = 1e-13 * std::max(scl, 1e-300);
  std::vector<double> ang;
  for (size_t q = 0; q < bt.size(); ++q) {
    const Vec2d d = sub(bt[q][1], bt[q][0]);
    if (!(norm(d) > 1e-15 * scl)) continue;
    Vec2d nu{d[1], -d[0]};
    if (dot(nu, sub(es[btv[q][0]].center, bt[q][0])) > 0) nu = scale(nu, -1);
    double th = std::atan2(nu[1], nu[0]);
    if (th < 0) th += kTwoPi;
    ang.push_back(th);
  }
  std::sort(ang.begin(), ang.end());
  ang.erase(std::unique(ang.begin(), ang.end(), [](double a, double b) { return b - a < 1e-15; }), ang.end());
  if (ang.empty()) ang.push_back(0);

  // Check every interval by sampling; insert the transitions found.
  for (int round = 0; round < 8; ++round) {
    std::vector<double> extra;
    for (size_t i = 0; i < ang.size(); ++i) {
      const double a0 = ang[i], a1 = i + 1 < ang.size() ? ang[i + 1] : ang[0] + kTwoPi;
      const double mid = 0.5 * (a0 + a1);
      const uint32_t k = dominant(es, mid);
      constexpr int kSamples = 8;
      for (int s = 0; s <= kSamples; ++s) {
        const double th = a0 + (a1 - a0) * s / kSamples;
        double best = 0;
        const uint32_t j = dominant(es, th, &best);
        if (j == k || best - support(es[k], th) <= tol) continue;
        // h_j > h_k at th, h_k >= h_j at mid: bisect the crossing.
        double lo = th, hi = mid;
        for (int it = 0; it < 100 && lo != hi; ++it) {
          const double m = 0.5 * (lo + hi);
          if (m == lo || m == hi) break;
          (support(es[j], m) - support(es[k], m) > 0 ? lo : hi) = m;
        }
        double t = 0.5 * (lo + hi);
        t = std::fmod(t, kTwoPi);
        if (t < 0) t += kTwoPi;
        extra.push_back(t);
      }
    }
    if (extra.empty()) break;
    ang.insert(ang.end(), extra.begin(), extra.end());
    std::sort(ang.begin(), ang.end());
    ang.erase(std::unique(ang.begin(), ang.end(), [](double a, double b) { return b - a < 1e-15; }), ang.end());
  }

  // Maximal pieces with one dominant ellipse.
  struct Piece {
    uint32_t k;
    double a0, a1;
  };
  std::vector<Piece> pieces;
  for (size_t i = 0; i < ang.size(); ++i) {
    const double a0 = ang[i], a1 = i + 1 < ang.size() ? ang[i + 1] : ang[0] + kTwoPi;
    const uint32_t k = dominant(es, 0.5 * (a0 + a1));
    if (!pieces.empty() && pieces.back().k == k) pieces.back().a1 = a1;
    else pieces.push_back({k, a0, a1});
  }
  if (pieces.size() > 1 && pieces.front().k == pieces.back().k) {
    pieces.front().a0 = pieces.back().a0 - kTwoPi;
    pieces.pop_back();
  }

  Envelope env;
  auto push = [](std::vector<Vec2d>& v, const Vec2d& p) {
    if (v.empty() || v.back() != p) v.push_back(p);
  };
  for (const Piece& p : pieces) {
    const Ellipse2& e = es[p.k];
    const bool full = pieces.size() == 1;
    double t0 = param_at(e, p.a0), t1 = full ? t0 + kTwoPi : param_at(e, p.a1);
    if (!full) {
      while (t1 < t0) t1 += kTwoPi;
      if (t1 - t0 > kTwoPi) t1 -= kTwoPi;
    }
    const Vec2d p0 = point_at(e, t0), p1 = point_at(e, t1);
    push(env.inner, p0);
    push(env.outer, p0);
    push(env.dense, p0);
    const double dt = t1 - t0;
    const bool degenerate = norm(e.axis1) == 0 && norm(e.axis2) == 0;
    if (dt > 0 && !degenerate) {
      env.arcs.push_back({p.k, t0, t1});
      env.area += 0.5 * norm(e.axis1) * norm(e.axis2) * (dt - std::sin(dt));
      const int m = std::max(1, static_cast<int>(std::ceil(dt / arc_step - 1e-12)));
      const double step = dt / m;
      const double sc = 1 / std::cos(0.5 * step);
      for (int s = 0; s < m; ++s) {
        const double tm = t0 + (s + 0.5) * step;
        push(env.outer, add(e.center, scale(add(scale(e.axis1, std::cos(tm)), scale(e.axis2, std::sin(tm))), sc)));
      }
      if (want_dense) {
        const int md = std::max(1, static_cast<int>(std::ceil(dt / (kTwoPi / 4096))));
        for (int s = 1; s < md; ++s) push(env.dense, point_at(e, t0 + dt * s / md));
      }
    }
    if (!full) {
      push(env.inner, p1);
      push(env.outer, p1);
      push(env.dense, p1);
    }
  }
  while (env.inner.size() > 1 && env.inner.front() == env.inner.back()) env.inner.pop_back();
  env.area += polygon_area(env.inner);
  env.outer = convex_hull_exact(env.outer);
  return env;
}

}  // namespace

void sphere_region(const std::vector<Vec3d>& occ, const std::array<Vec3d, 3>& tri, const Light& light,
                   const PlaneFrame& frame, const PenumbraOptions& opt, PenumbraRegion& r) {
  SphereResult w;
  Affine2 map;  // working frame -> receiver frame
  if (const auto* s = std::get_if<SphereLight>(&light)) {
    w = sphere_work(occ, s->center, s->radius, frame, opt);
  } else {
    // Virtual scaling (ch. 13): x -> A^-1 (x - c) maps the ellipsoid to the
    // unit ball and preserves segments, planes and sides, so the region is
    // the image of the unit sphere's region in the mapped configuration.
    const auto& el = std::get<EllipsoidLight>(light);
    const Vec3d& a0 = el.axes[0];
    const Vec3d& a1 = el.axes[1];
    const Vec3d& a2 = el.axes[2];
    const double det = dot(a0, cross(a1, a2));
    // Rows of A^-1 are the cross products of the columns over det.
    const Vec3d r0 = scale(cross(a1, a2), 1 / det), r1 = scale(cross(a2, a0), 1 / det),
                r2 = scale(cross(a0, a1), 1 / det);
    auto to_unit = [&](const Vec3d& x) {
      const Vec3d d = sub(x, el.center);
      return Vec3d{dot(r0, d), dot(r1, d), dot(r2, d)};
    };
    auto from_unit_vec = [&](const Vec3d& y) { return add(add(scale(a0, y[0]), scale(a1, y[1])), scale(a2, y[2])); };
    std::vector<Vec3d> occw;
    for (const Vec3d& p : occ) occw.push_back(to_unit(p));
    // Normal transforms by A^T.
    const Vec3d nw{dot(a0, frame.normal), dot(a1, frame.normal), dot(a2, frame.normal)};
    const PlaneFrame fw = receiver_frame(ReceiverPlane{to_unit(frame.origin), nw});
    w = sphere_work(occw, Vec3d{0, 0, 0}, 1.0, fw, opt);
    const Vec3d mu = from_unit_vec(fw.u), mv = from_unit_vec(fw.v);
    map.m00 = dot(mu, frame.u);
    map.m10 = dot(mu, frame.v);
    map.m01 = dot(mv, frame.u);
    map.m11 = dot(mv, frame.v);
    map.b = frame.to_2d(add(el.center, from_unit_vec(fw.origin)));
    for (Ellipse2& e : w.ellipses) {
      const Ellipse2 m = principal(map.point(e.center), map.vec(e.axis1), map.vec(e.axis2));
      e = m;
    }
    for (auto& b : w.bitangent_points) b = {map.point(b[0]), map.point(b[1])};
    for (auto& k : w.kgons)
      for (Vec2d& p : k) p = map.point(p);
    for (Vec2d& p : w.umbra) p = map.point(p);
    if (map.det() < 0) std::reverse(w.umbra.begin(), w.umbra.end());
  }
  if (w.unbounded) {
    r.unbounded = true;
    return;
  }
  if (opt.umbra) {
    r.umbra2 = r.cut && !w.umbra.empty() ? clip_halfplane(w.umbra, *r.cut) : w.umbra;
    if (r.umbra2.size() < 3) r.umbra2.clear();
    r.umbra_area = polygon_area(r.umbra2);
  }
  if (opt.bound == PenumbraBound::kKgon) {
    if (w.kgon_unbounded) {
      r.unbounded = true;
      return;
    }
    std::vector<Vec2d> hull = merge_convex_hulls(w.kgons);
    if (r.cut) hull = clip_halfplane(hull, *r.cut);
    r.polygon2 = hull;
    r.area = polygon_area(hull);
    return;
  }
  if (opt.bound == PenumbraBound::kAabb && !r.cut) {
    // The exact extents of the ellipses.
    std::vector<Vec2d> pts;
    for (const Ellipse2& e : w.ellipses) {
      const double hx = std::hypot(e.axis1[0], e.axis2[0]), hy = std::hypot(e.axis1[1], e.axis2[1]);
      pts.push_back({e.center[0] - hx, e.center[1] - hy});
      pts.push_back({e.center[0] + hx, e.center[1] + hy});
    }
    r.polygon2 = bbox_polygon(pts);
    r.area = polygon_area(r.polygon2);
    return;
  }
  const Envelope env =
      hull_of_ellipses(w.ellipses, w.bitangent_points, w.bitangent_vertices, opt.arc_step, r.cut.has_value());
  std::vector<Vec2d> outer = env.outer;
  if (r.cut) outer = clip_halfplane(outer, *r.cut);
  if (opt.bound == PenumbraBound::kAabb) {
    r.polygon2 = outer.empty() ? outer : bbox_polygon(outer);
    r.area = polygon_area(r.polygon2);
    return;
  }
  r.polygon2 = outer;
  if (opt.bound == PenumbraBound::kHull) {
    r.area = polygon_area(outer);
    return;
  }
  r.inner = env.inner;
  r.ellipses = w.ellipses;
  r.arcs = env.arcs;
  r.area = r.cut ? polygon_area(clip_halfplane(env.dense, *r.cut)) : env.area;
  (void)tri;
}

}  // namespace geom::detail
