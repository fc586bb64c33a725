// Exact validity predicates (thesis ch. 5 §3, eq. 5.1-5.2): the sign of
// cos²∠MVS − c² along a viewcell part, decided over the rationals.
//
// For V(λ) = A + λE, p = M − V and q = S − V: ∠MVS ≤ Θ' ⟺ ⟨p,q⟩ ≥ 0 and
// G(λ) = ⟨p,q⟩² − c²|p|²|q|² ≥ 0. G is a quartic in λ; "G ≥ 0 on [lo, hi]"
// is decided by isolating the distinct roots of G's square-free part with
// a Sturm sequence and checking G's sign between them. When G ≥ 0 on the
// whole part and neither M nor S lies on it, ⟨p,q⟩ cannot vanish (it would
// make G = −c²|p|²|q|² < 0), so its sign is read at one point.
#include "internal/validity_exact.h"

#include <CGAL/Gmpq.h>

#include <array>
#include <cmath>
#include <utility>

namespace geom::detail {
namespace {

using Q = CGAL::Gmpq;
using Poly = std::vector<Q>;  // coefficients, low degree first

int sgn(const Q& x) { return static_cast<int>(x.sign()); }

void trim(Poly& p) {
  while (!p.empty() && sgn(p.back()) == 0) p.pop_back();
}
Poly mul(const Poly& a, const Poly& b) {
  if (a.empty() || b.empty()) return {};
  Poly r(a.size() + b.size() - 1, Q(0));
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j) r[i + j] += a[i] * b[j];
  trim(r);
  return r;
}
Poly sub(const Poly& a, const Poly& b) {
  Poly r(std::max(a.size(), b.size()), Q(0));
  for (size_t i = 0; i < a.size(); ++i) r[i] += a[i];
  for (size_t i = 0; i < b.size(); ++i) r[i] -= b[i];
  trim(r);
  return r;
}
Poly scale(const Poly& a, const Q& k) {
  Poly r = a;
  for (Q& x : r) x *= k;
  trim(r);
  return r;
}
Poly derivative(const Poly& a) {
  Poly r;
  for (size_t i = 1; i < a.size(); ++i) r.push_back(a[i] * Q(static_cast<int>(i)));
  trim(r);
  return r;
}
/// Quotient and remainder of a / b (b ≠ 0).
std::pair<Poly, Poly> divmod(Poly a, const Poly& b) {
  trim(a);
  Poly quo;
  if (a.size() >= b.size()) quo.assign(a.size() - b.size() + 1, Q(0));
  while (!a.empty() && a.size() >= b.size()) {
    const size_t shift = a.size() - b.size();
    Q k = a.back() / b.back();
    quo[shift] = k;
    for (size_t i = 0; i < b.size(); ++i) a[i + shift] -= k * b[i];
    a.pop_back();  // the leading term cancels exactly
    trim(a);
  }
  trim(quo);
  return {quo, a};
}
Poly gcd(Poly a, Poly b) {
  trim(a);
  trim(b);
  while (!b.empty()) {
    Poly r = divmod(a, b).second;
    a = std::move(b);
    b = std::move(r);
  }
  if (!a.empty()) a = scale(a, Q(1) / a.back());
  return a;
}
Q eval(const Poly& p, const Q& x) {
  Q r(0);
  for (size_t i = p.size(); i-- > 0;) r = r * x + p[i];
  return r;
}

/// Sturm sequence of a square-free polynomial.
struct Sturm {
  std::vector<Poly> seq;
  explicit Sturm(const Poly& h) {
    seq.push_back(h);
    seq.push_back(derivative(h));
    while (!seq.back().empty()) {
      Poly r = divmod(seq[seq.size() - 2], seq.back()).second;
      if (r.empty()) break;
      seq.push_back(scale(r, Q(-1)));
    }
    if (seq.back().empty()) seq.pop_back();
  }
  /// Sign changes at x (zeros skipped): V(a) − V(b) = #distinct roots in (a, b].
  int changes(const Q& x) const {
    int n = 0, last = 0;
    for (const Poly& p : seq) {
      int s = sgn(eval(p, x));
      if (s == 0) continue;
      if (last != 0 && s != last) ++n;
      last = s;
    }
    return n;
  }
};

/// G ≥ 0 on [lo, hi] (finite rationals, lo < hi)?
bool nonnegative_on(const Poly& g, const Q& lo, const Q& hi) {
  if (g.empty()) return true;
  if (sgn(eval(g, lo)) < 0 || sgn(eval(g, hi)) < 0) return false;
  if (g.size() == 1) return true;
  Poly h = divmod(g, gcd(g, derivative(g))).first;
  if (h.size() <= 1) return sgn(eval(g, (lo + hi) / Q(2))) >= 0;
  Sturm st(h);
  auto is_root = [&](const Q& x) { return sgn(eval(h, x)) == 0; };
  // A split point that is not a root: h has at most deg(h) roots, so one of
  // deg(h) + 1 distinct candidates works.
  auto split = [&](const Q& a, const Q& b) {
    for (int k = 2;; ++k) {
      Q m = a + (b - a) / Q(k);
      if (!is_root(m)) return m;
    }
  };
  const int total = st.changes(lo) - st.changes(hi) - (is_root(hi) ? 1 : 0);  // roots in (lo, hi)
  if (total == 0) return sgn(eval(g, split(lo, hi))) >= 0;
  // Isolate each root in an open interval with non-root ends, then G must be
  // > 0 at both ends (the gaps between roots each contain one of them).
  struct Item {
    Q a, b;
    int k;
  };
  std::vector<Item> stack{{lo, hi, total}};
  while (!stack.empty()) {
    Item it = stack.back();
    stack.pop_back();
    if (it.k == 0) continue;
    if (it.k == 1 && !is_root(it.a) && !is_root(it.b)) {
      if (sgn(eval(g, it.a)) <= 0 || sgn(eval(g, it.b)) <= 0) return false;
      continue;
    }
    Q m = split(it.a, it.b);
    const int left = st.changes(it.a) - st.changes(m);  // roots in (a, m], m not a root
    stack.push_back({it.a, m, left});
    stack.push_back({m, it.b, it.k - left});
  }
  return true;
}

/// Cauchy bound on the roots' magnitude, plus one.
Q root_bound(const Poly& g) {
  Q b(0);
  for (size_t i = 0; i + 1 < g.size(); ++i) {
    Q r = g[i] / g.back();
    if (sgn(r) < 0) r = -r;
    if (r > b) b = r;
  }
  return b + Q(2);
}

template <size_t D>
using QV = std::array<Q, D>;

template <size_t D>
QV<D> qv(const std::array<double, D>& a) {
  QV<D> r;
  for (size_t i = 0; i < D; ++i) r[i] = Q(a[i]);
  return r;
}
template <size_t D>
QV<D> qsub(const QV<D>& a, const QV<D>& b) {
  QV<D> r;
  for (size_t i = 0; i < D; ++i) r[i] = a[i] - b[i];
  return r;
}
template <size_t D>
QV<D> qaxpy(const QV<D>& a, const Q& k, const QV<D>& b) {
  QV<D> r;
  for (size_t i = 0; i < D; ++i) r[i] = a[i] + k * b[i];
  return r;
}
template <size_t D>
Q qdot(const QV<D>& a, const QV<D>& b) {
  Q r(0);
  for (size_t i = 0; i < D; ++i) r += a[i] * b[i];
  return r;
}
QV<3> qcross(const QV<3>& a, const QV<3>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
template <size_t D>
bool qzero(const QV<D>& a) {
  for (const Q& x : a)
    if (sgn(x) != 0) return false;
  return true;
}
template <size_t D>
bool qequal(const QV<D>& a, const QV<D>& b) {
  return qzero(qsub(a, b));
}

/// Is x on the closed segment [a, b]?
template <size_t D>
bool on_segment(const QV<D>& x, const QV<D>& a, const QV<D>& b) {
  QV<D> e = qsub(b, a), w = qsub(x, a);
  if (qzero(e)) return qzero(w);
  // collinear: w ∥ e
  for (size_t i = 0; i < D; ++i)
    for (size_t j = i + 1; j < D; ++j)
      if (w[i] * e[j] != w[j] * e[i]) return false;
  Q l = qdot(w, e);
  return sgn(l) >= 0 && l <= qdot(e, e);
}

/// ∠MVS ≤ Θ' for every V = A + λE, λ ∈ [lo, hi] (possibly infinite), given
/// that M and S are not on that set.
template <size_t D>
bool valid_on_line_part(const QV<D>& m, const QV<D>& s, const QV<D>& a, const QV<D>& e, const Q& c2, const Q* lo,
                        const Q* hi) {
  QV<D> p0 = qsub(m, a), q0 = qsub(s, a);
  const Q pe = qdot(p0, e), qe = qdot(q0, e), ee = qdot(e, e);
  Poly A{qdot(p0, q0), -(pe + qe), ee};
  Poly P{qdot(p0, p0), Q(-2) * pe, ee};
  Poly R{qdot(q0, q0), Q(-2) * qe, ee};
  trim(A);
  trim(P);
  trim(R);
  Poly g = sub(mul(A, A), scale(mul(P, R), c2));
  Q l, h;
  if (lo && hi) {
    l = *lo;
    h = *hi;
  } else {
    Q b = g.empty() ? Q(1) : root_bound(g);
    l = lo ? *lo : -b;
    h = hi ? *hi : b;
    if (lo && l > h) h = l + Q(1);
    if (hi && l > h) l = h - Q(1);
  }
  if (l == h) {
    Q x = l;
    return sgn(eval(A, x)) >= 0 && sgn(eval(g, x)) >= 0;
  }
  if (!nonnegative_on(g, l, h)) return false;
  return sgn(eval(A, l)) > 0;
}

template <size_t D>
QV<D> exact_s(const ExactS2& s);
template <>
QV<2> exact_s<2>(const ExactS2& s) {
  return qaxpy(qv(s.base), Q(s.t), qv(s.dir));
}
QV<3> exact_s3(const ExactS3& s) { return qaxpy(qv(s.base), Q(s.t), qv(s.dir)); }

template <size_t D>
bool valid_viewpoint(const QV<D>& m, const QV<D>& s, const QV<D>& v, const Q& c2) {
  if (qequal(m, s)) return true;
  if (qequal(v, m) || qequal(v, s)) return false;
  QV<D> p = qsub(m, v), q = qsub(s, v);
  Q a = qdot(p, q);
  if (sgn(a) < 0) return false;
  return a * a >= c2 * qdot(p, p) * qdot(q, q);
}

template <size_t D>
bool valid_segment(const QV<D>& m, const QV<D>& s, const QV<D>& a, const QV<D>& b, const Q& c2) {
  if (qequal(m, s)) return true;
  if (on_segment(m, a, b) || on_segment(s, a, b)) return false;
  QV<D> e = qsub(b, a);
  if (qzero(e)) return valid_viewpoint(m, s, a, c2);
  Q lo(0), hi(1);
  return valid_on_line_part(m, s, a, e, c2, &lo, &hi);
}

/// cos²Θ' from the better-conditioned of sin Θ and cos Θ (see the header).
Q cos2(double theta) {
  if (theta < 0.7853981633974483) {
    const Q s(std::sin(theta));
    return Q(1) - s * s;
  }
  const Q c(std::cos(theta));
  return c * c;
}

bool in_polygon2(const QV<2>& p, const std::vector<Vec2d>& poly) {
  // Boundary first, then the crossing number of a rightward ray (half-open rule).
  const size_t n = poly.size();
  bool inside = false;
  for (size_t i = 0; i < n; ++i) {
    QV<2> a = qv(poly[i]), b = qv(poly[(i + 1) % n]);
    if (on_segment(p, a, b)) return true;
    const bool above_a = a[1] > p[1], above_b = b[1] > p[1];
    if (above_a == above_b) continue;
    // x of the edge at y = p.y compared with p.x, without dividing
    Q lhs = (b[0] - a[0]) * (p[1] - a[1]) - (p[0] - a[0]) * (b[1] - a[1]);
    if ((sgn(lhs) > 0) == (b[1] > a[1])) inside = !inside;
  }
  return inside;
}

/// Polygon vertices as rationals, its normal N (not unit) and whether p lies
/// in the closed convex polygon.
struct QPolygon {
  std::vector<QV<3>> v;
  QV<3> n;
  explicit QPolygon(const std::vector<Vec3d>& poly) {
    for (const Vec3d& x : poly) v.push_back(qv(x));
    n = {Q(0), Q(0), Q(0)};
    for (size_t i = 0; i < v.size(); ++i) {  // Newell: robust for convex polygons
      QV<3> c = qcross(v[i], v[(i + 1) % v.size()]);
      for (int k = 0; k < 3; ++k) n[k] += c[k];
    }
  }
  bool degenerate() const { return qzero(n); }
  bool contains(const QV<3>& p) const {
    if (sgn(qdot(qsub(p, v[0]), n)) != 0) return false;
    for (size_t i = 0; i < v.size(); ++i) {
      QV<3> e = qsub(v[(i + 1) % v.size()], v[i]);
      if (sgn(qdot(qcross(e, qsub(p, v[i])), n)) < 0) return false;
    }
    return true;
  }
};

}  // namespace

bool exact_valid_viewpoint2(const Vec2d& m, const ExactS2& s, const Vec2d& v, double theta) {
  return valid_viewpoint(qv(m), exact_s<2>(s), qv(v), cos2(theta));
}

bool exact_valid_segment2(const Vec2d& m, const ExactS2& s, const Vec2d& a, const Vec2d& b, double theta) {
  return valid_segment(qv(m), exact_s<2>(s), qv(a), qv(b), cos2(theta));
}

bool exact_in_polygon2(const Vec2d& p, const std::vector<Vec2d>& poly) { return in_polygon2(qv(p), poly); }

bool exact_valid_polygon2(const Vec2d& m, const ExactS2& s, const std::vector<Vec2d>& poly, double theta) {
  QV<2> qm = qv(m), qs = exact_s<2>(s);
  if (qequal(qm, qs)) return true;
  if (in_polygon2(qm, poly) || in_polygon2(qs, poly)) return false;
  const Q c2 = cos2(theta);
  for (size_t i = 0; i < poly.size(); ++i)
    if (!valid_segment(qm, qs, qv(poly[i]), qv(poly[(i + 1) % poly.size()]), c2)) return false;
  return true;
}

bool exact_valid_viewpoint3(const Vec3d& m, const ExactS3& s, const Vec3d& v, double theta) {
  return valid_viewpoint(qv(m), exact_s3(s), qv(v), cos2(theta));
}

bool exact_valid_segment3(const Vec3d& m, const ExactS3& s, const Vec3d& a, const Vec3d& b, double theta) {
  return valid_segment(qv(m), exact_s3(s), qv(a), qv(b), cos2(theta));
}

bool exact_valid_polygon3(const Vec3d& m, const ExactS3& s, const std::vector<Vec3d>& poly, double theta) {
  QV<3> qm = qv(m), qs = exact_s3(s);
  if (qequal(qm, qs)) return true;
  const Q c2 = cos2(theta);
  QPolygon pg(poly);
  if (pg.degenerate()) {  // a flat polygon: only its edges
    for (size_t i = 0; i < poly.size(); ++i)
      if (!valid_segment(qm, qs, pg.v[i], pg.v[(i + 1) % poly.size()], c2)) return false;
    return true;
  }
  if (pg.contains(qm) || pg.contains(qs)) return false;
  for (size_t i = 0; i < poly.size(); ++i)
    if (!valid_segment(qm, qs, pg.v[i], pg.v[(i + 1) % poly.size()], c2)) return false;
  // The chord of the symmetry plane: L = F + λℓ, F the foot of M on the
  // polygon's plane, ℓ the projection of S − M on it (any in-plane
  // direction when S − M ∥ N: then the angle depends on |V − F| only).
  const QV<3>& n = pg.n;
  const Q nn = qdot(n, n);
  QV<3> f = qaxpy(qm, -qdot(qsub(qm, pg.v[0]), n) / nn, n);
  QV<3> sm = qsub(qs, qm);
  QV<3> l = qaxpy(sm, -qdot(sm, n) / nn, n);
  if (qzero(l)) l = qsub(pg.v[1], pg.v[0]);
  // Clip λ against the edges' inner half-planes.
  bool have_lo = false, have_hi = false;
  Q lo, hi;
  for (size_t i = 0; i < pg.v.size(); ++i) {
    QV<3> e = qsub(pg.v[(i + 1) % pg.v.size()], pg.v[i]);
    QV<3> inward = qcross(n, e);  // ⟨X − v_i, inward⟩ ≥ 0 inside (counter-clockwise about n)
    Q k0 = qdot(qsub(f, pg.v[i]), inward), k1 = qdot(l, inward);
    if (sgn(k1) == 0) {
      if (sgn(k0) < 0) return true;  // the chord misses the polygon
      continue;
    }
    Q r = -k0 / k1;
    if (sgn(k1) > 0) {
      if (!have_lo || r > lo) lo = r;
      have_lo = true;
    } else {
      if (!have_hi || r < hi) hi = r;
      have_hi = true;
    }
  }
  if (!have_lo || !have_hi || lo > hi) return true;
  return valid_on_line_part(qm, qs, f, l, c2, &lo, &hi);
}

bool exact_valid_plane3(const Vec3d& m, const ExactS3& s, const Vec3d& p, const Vec3d& n, bool halfspace,
                        double theta) {
  QV<3> qm = qv(m), qs = exact_s3(s), qp = qv(p), qn = qv(n);
  if (qequal(qm, qs)) return true;
  const int sm = sgn(qdot(qsub(qm, qp), qn)), ss = sgn(qdot(qsub(qs, qp), qn));
  if (halfspace ? (sm >= 0 || ss >= 0) : (sm * ss <= 0)) return false;
  const Q nn = qdot(qn, qn);
  QV<3> f = qaxpy(qm, -qdot(qsub(qm, qp), qn) / nn, qn);
  QV<3> d = qsub(qs, qm);
  QV<3> l = qaxpy(d, -qdot(d, qn) / nn, qn);
  if (qzero(l)) {  // S − M ∥ n: any in-plane direction
    QV<3> ax{Q(1), Q(0), Q(0)};
    l = qcross(qn, ax);
    if (qzero(l)) l = qcross(qn, QV<3>{Q(0), Q(1), Q(0)});
  }
  return valid_on_line_part(qm, qs, f, l, cos2(theta), nullptr, nullptr);
}

bool exact_inside_polyhedron(const Vec3d& p, const std::vector<std::vector<Vec3d>>& polys) {
  QV<3> qp = qv(p);
  std::vector<QPolygon> pg;
  for (const auto& poly : polys) {
    pg.emplace_back(poly);
    if (!pg.back().degenerate() && pg.back().contains(qp)) return true;
  }
  // Ray parity; a ray through an edge, a vertex or in a face's plane is
  // ambiguous: try another direction (finitely many are bad).
  static const double kDirs[][3] = {{0.5773, 0.3141, 0.7536},  {-0.2718, 0.8414, 0.4667},  {0.6931, -0.5772, 0.4321},
                                    {0.1234, 0.2345, -0.9642}, {-0.7071, -0.3333, 0.6234}, {0.9, 0.05, -0.43}};
  for (const auto& dd : kDirs) {
    QV<3> r{Q(dd[0]), Q(dd[1]), Q(dd[2])};
    bool ambiguous = false;
    int crossings = 0;
    for (const QPolygon& g : pg) {
      if (g.degenerate()) continue;
      const Q den = qdot(r, g.n);
      const Q num = qdot(qsub(g.v[0], qp), g.n);
      if (sgn(den) == 0) {
        if (sgn(num) == 0) ambiguous = true;  // ray in the face's plane
        continue;
      }
      Q t = num / den;
      if (sgn(t) <= 0) continue;
      QV<3> x = qaxpy(qp, t, r);
      bool inside = true, on_edge = false;
      for (size_t i = 0; i < g.v.size(); ++i) {
        QV<3> e = qsub(g.v[(i + 1) % g.v.size()], g.v[i]);
        int sg = sgn(qdot(qcross(e, qsub(x, g.v[i])), g.n));
        if (sg < 0) inside = false;
        if (sg == 0) on_edge = true;
      }
      if (!inside) continue;
      if (on_edge) {
        ambiguous = true;
        break;
      }
      ++crossings;
    }
    if (!ambiguous) return crossings % 2 == 1;
  }
  return false;
}

bool exact_all_in_unbounded_cone(const Vec3d& m, const Vec3d& d, const std::vector<Vec3d>& pts, double theta) {
  QV<3> qm = qv(m), qd = qv(d);
  const Q c2 = cos2(theta), s2 = Q(1) - c2;
  for (const Vec3d& v : pts) {
    QV<3> w = qsub(qv(v), qm);
    Q a = qdot(w, qd);
    if (sgn(a) > 0) return false;
    QV<3> x = qcross(w, qd);
    // sθ a + cθ|w×d| ≤ 0 with a ≤ 0  ⟺  c²|w×d|² ≤ s²a²
    if (c2 * qdot(x, x) > s2 * a * a) return false;
  }
  return true;
}

}  // namespace geom::detail
