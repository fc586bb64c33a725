#pragma once
// The validity closed forms (thesis ch. 5 §3-4), written once as templates
// over the number type: `double` for the fast path, detail::Mp (256-bit
// MPFR) for the fallback and the reference of the stability study. Every
// direction `d` passed here is unit; sθ = sin Θ, cθ = cos Θ.

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

namespace geom::detail {

template <class T, size_t D>
using Vt = std::array<T, D>;

template <class T, size_t D>
Vt<T, D> vsub(const Vt<T, D>& a, const Vt<T, D>& b) {
  Vt<T, D> r;
  for (size_t i = 0; i < D; ++i) r[i] = a[i] - b[i];
  return r;
}
template <class T, size_t D>
Vt<T, D> vadd_scaled(const Vt<T, D>& a, const T& k, const Vt<T, D>& b) {
  Vt<T, D> r;
  for (size_t i = 0; i < D; ++i) r[i] = a[i] + k * b[i];
  return r;
}
template <class T, size_t D>
T vdot(const Vt<T, D>& a, const Vt<T, D>& b) {
  T r = a[0] * b[0];
  for (size_t i = 1; i < D; ++i) r += a[i] * b[i];
  return r;
}
template <class T>
T vcross2(const Vt<T, 2>& a, const Vt<T, 2>& b) {
  return a[0] * b[1] - a[1] * b[0];
}
template <class T>
Vt<T, 3> vcross3(const Vt<T, 3>& a, const Vt<T, 3>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
/// |a × b| (2D: the absolute value of the scalar cross product).
template <class T, size_t D>
T vcross_norm(const Vt<T, D>& a, const Vt<T, D>& b) {
  using std::abs;
  using std::sqrt;
  if constexpr (D == 2) {
    return abs(vcross2(a, b));
  } else {
    Vt<T, 3> c = vcross3(a, b);
    return sqrt(vdot(c, c));
  }
}
template <class T, size_t D>
Vt<T, D> vnormalized(const Vt<T, D>& a) {
  using std::sqrt;
  T n = sqrt(vdot(a, a));
  Vt<T, D> r;
  for (size_t i = 0; i < D; ++i) r[i] = a[i] / n;
  return r;
}

template <class T, size_t D>
struct FormExtent {
  bool bounded = false;
  T t{};
  Vt<T, D> viewpoint{};
};

/// Single viewpoint (eq. 5.4 in its stable form). With w = V − M:
/// S = M + t·d sees [M,S] under more than Θ from V iff
/// |w|² sθ < t·(sθ⟨w,d⟩ + cθ|w×d|) (the bialy inequality), hence
/// t_V = |w|² sθ / (sθ⟨w,d⟩ + cθ|w×d|), unbounded when the denominator
/// is ≤ 0 (V in the cone of half-angle Θ around −d behind M). Equals the
/// law of sines t = |w| sin Θ / sin(φ − Θ), φ = ∠(M − V, d).
template <class T, size_t D>
FormExtent<T, D> viewpoint_extent(const Vt<T, D>& m, const Vt<T, D>& v, const Vt<T, D>& d, const T& s, const T& c) {
  FormExtent<T, D> r;
  r.viewpoint = v;
  Vt<T, D> w = vsub(v, m);
  T ww = vdot(w, w);
  if (ww == T(0)) {
    r.bounded = true;
    r.t = T(0);
    return r;
  }
  T den = s * vdot(w, d) + c * vcross_norm(w, d);
  if (!(den > T(0))) return r;
  r.bounded = true;
  r.t = ww * s / den;
  return r;
}

/// The thesis' literal eq. 5.4: the smaller positive root of the quadratic
/// t²(a² − cθ²) + 2|w|·t·a·sθ² + |w|²sθ² = 0, a = ⟨(M−V)/|M−V|, d⟩, by the
/// textbook formula |w| sθ(−a sθ ∓ cθ√(1−a²))/(a² − cθ²). Kept for the
/// stability study only. Returns a negative number when unbounded.
template <class T>
T viewpoint_extent_thesis(const Vt<T, 2>& m, const Vt<T, 2>& v, const Vt<T, 2>& d, const T& s, const T& c) {
  using std::sqrt;
  Vt<T, 2> vm = vsub(m, v);
  T r = sqrt(vdot(vm, vm));
  T a = vdot(vm, d) / r;
  T q = T(1) - a * a;
  if (q < T(0)) q = T(0);
  T root = c * sqrt(q);
  T den = a * a - c * c;
  T best = T(-1);
  for (int k = -1; k <= 1; k += 2) {
    T t = r * s * (-a * s + T(k) * root) / den;
    if (t > T(0) && (best < T(0) || t < best)) best = t;
  }
  return best;
}

/// One circle (k = ±1) of the bicircle of a line viewcell, in the line's
/// frame: the line is the x-axis, M = (m1, m2) with m2 ≥ 0, d = (d1, d2).
/// Eq. 5.5-5.6 with the denominator 1 − ⟨d, e_k⟩, e_k = (k cθ, sθ),
/// written as |d − e_k|²/2 (no cancellation as d → e_k).
template <class T>
struct LineCircle {
  bool touches = false;  ///< false: this circle never reaches the line
  T t{};                 ///< S(t) at which the circle becomes tangent
  T x{};                 ///< tangent point (x, 0): the max viewpoint
  T den{};               ///< 1 − ⟨d, e_k⟩
};
template <class T>
LineCircle<T> line_circle(const T& m1, const T& m2, const T& d1, const T& d2, const T& s, const T& c, int k) {
  LineCircle<T> r;
  T ex = d1 - T(k) * c, ey = d2 - s;
  r.den = (ex * ex + ey * ey) / T(2);
  if (!(r.den > T(0))) return r;
  r.touches = true;
  r.t = T(2) * s * m2 / r.den;
  r.x = m1 + m2 * (s * d1 - T(k) * c * d2) / r.den;
  return r;
}
/// Eq. 5.6 literally (1 − sθ d2 ∓ cθ d1), for the stability study.
template <class T>
T line_circle_t_thesis(const T& m2, const T& d1, const T& d2, const T& s, const T& c, int k) {
  return T(2) * s * m2 / (T(1) - s * d2 - T(k) * c * d1);
}

/// The frame of a segment viewcell [a, b] for the point m: unit u along the
/// segment, coordinates (m1, m2) of m with m2 ≥ 0 (`flip` = −1 when m was
/// on the right of a→b), and of the direction.
template <class T>
struct SegmentFrame {
  Vt<T, 2> u{};
  T len{}, m1{}, m2{}, d1{}, d2{}, flip{};
};
template <class T>
SegmentFrame<T> segment_frame(const Vt<T, 2>& m, const Vt<T, 2>& a, const Vt<T, 2>& b, const Vt<T, 2>& d) {
  using std::sqrt;
  SegmentFrame<T> f;
  Vt<T, 2> e = vsub(b, a);
  f.len = sqrt(vdot(e, e));
  f.u = {e[0] / f.len, e[1] / f.len};
  Vt<T, 2> q = vsub(m, a);
  f.m1 = vdot(q, f.u);
  f.m2 = vcross2(f.u, q);
  f.flip = T(1);
  if (f.m2 < T(0)) {
    f.m2 = -f.m2;
    f.flip = T(-1);
  }
  f.d1 = vdot(d, f.u);
  f.d2 = f.flip * vcross2(f.u, d);
  return f;
}

/// Segment viewcell [a, b]: the line max viewpoint of each circle when its
/// tangent point falls inside the segment, else the extremities (thesis:
/// "if V_l ∉ 𝒱_S then V_s is an extremity").
template <class T>
FormExtent<T, 2> segment_extent(const Vt<T, 2>& m, const Vt<T, 2>& a, const Vt<T, 2>& b, const Vt<T, 2>& d, const T& s,
                                const T& c) {
  FormExtent<T, 2> best = viewpoint_extent<T, 2>(m, a, d, s, c);
  FormExtent<T, 2> eb = viewpoint_extent<T, 2>(m, b, d, s, c);
  if (eb.bounded && (!best.bounded || eb.t < best.t)) best = eb;
  if (a == b) return best;
  SegmentFrame<T> f = segment_frame(m, a, b, d);
  for (int k = -1; k <= 1; k += 2) {
    LineCircle<T> lc = line_circle(f.m1, f.m2, f.d1, f.d2, s, c, k);
    if (!lc.touches || lc.x < T(0) || lc.x > f.len) continue;
    if (!best.bounded || lc.t < best.t) {
      best.bounded = true;
      best.t = lc.t;
      best.viewpoint = vadd_scaled(a, lc.x, f.u);
    }
  }
  return best;
}

template <class T>
bool abs_less(const T& a, const T& b) {
  return a < b && -a < b;
}

/// Plane viewcell through p with normal n (any length): the 2D solution in
/// the plane spanned by n and d through M, rotated around n. Only the deeper
/// circle (k = −1 with d1 = |d_p| ≥ 0) matters; the extent is always bounded.
template <class T>
FormExtent<T, 3> plane_extent(const Vt<T, 3>& m, const Vt<T, 3>& p, const Vt<T, 3>& n, const Vt<T, 3>& d, const T& s,
                              const T& c) {
  FormExtent<T, 3> r;
  Vt<T, 3> nu = vnormalized(n);
  T h = vdot(vsub(m, p), nu);
  if (h < T(0)) {
    h = -h;
    for (auto& x : nu) x = -x;
  }
  T dn = vdot(d, nu);
  Vt<T, 3> dp = vadd_scaled(d, -dn, nu);
  T dpn = vcross_norm(d, nu);
  Vt<T, 3> u;
  if (dpn > T(0)) {
    u = {dp[0] / dpn, dp[1] / dpn, dp[2] / dpn};
  } else {  // d ∥ n: a circle of max viewpoints; any perpendicular will do
    Vt<T, 3> ax = {T(1), T(0), T(0)};
    if (abs_less(nu[0], T(0.9)) == false) ax = {T(0), T(1), T(0)};
    u = vnormalized(vcross3(nu, ax));
  }
  LineCircle<T> lc = line_circle(T(0), h, dpn, dn, s, c, -1);
  r.bounded = true;
  r.t = lc.t;
  Vt<T, 3> foot = vadd_scaled(m, -h, nu);
  r.viewpoint = vadd_scaled(foot, lc.x, u);
  return r;
}

/// Single-viewpoint face curve (thesis §4, "dealing with the non-linear
/// part"): for the face P(α) = a + α(b − a), α ∈ [0,1], the viewpoint e and
/// the unit projection normal n, g(α) = ⟨P(α), n⟩ + t_e(P(α)) is the offset
/// of the highest valid simplification line for that point. On each branch
/// σ of |w × n| (w = e − P) g is quadratic/linear + linear, so g' = 0 is at
/// most quadratic: Q2 α² + 2 Q1 α + Q0 = 0 (a parabola when the denominator
/// is constant, a line when it cancels: the sidebox cases). Writes the
/// candidate parameters (ends, the branch switch w ∥ n where g has a kink,
/// the roots) to `out` and returns their count (≤ 9); they are evaluated
/// with the stable viewpoint_extent, so a misplaced root only raises g.
template <class T>
int face_single_viewpoint_candidates(const Vt<T, 2>& a, const Vt<T, 2>& b, const Vt<T, 2>& e, const Vt<T, 2>& n,
                                     const T& s, const T& c, T* out) {
  using std::sqrt;
  Vt<T, 2> f = vsub(b, a);
  Vt<T, 2> w0 = vsub(e, a);
  int nc = 0;
  out[nc++] = T(0);
  out[nc++] = T(1);
  T cfn = vcross2(f, n);
  if (cfn != T(0)) out[nc++] = vcross2(w0, n) / cfn;
  T a2 = vdot(f, f) * s, a1 = T(-2) * vdot(w0, f) * s, a0 = vdot(w0, w0) * s;
  T l1 = vdot(f, n);
  for (int sg = -1; sg <= 1; sg += 2) {
    T b0 = s * vdot(w0, n) + T(sg) * c * vcross2(w0, n);
    T b1 = -(s * vdot(f, n) + T(sg) * c * cfn);
    T q2 = a2 * b1 + l1 * b1 * b1;
    T q1 = a2 * b0 + l1 * b1 * b0;
    T q0 = a1 * b0 - a0 * b1 + l1 * b0 * b0;
    if (q2 != T(0)) {
      T disc = q1 * q1 - q2 * q0;
      if (disc >= T(0)) {
        T sq = sqrt(disc);
        T qq = q1 < T(0) ? -q1 + sq : -q1 - sq;  // no cancellation
        if (qq != T(0)) {
          out[nc++] = qq / q2;
          out[nc++] = q0 / qq;
        }
      }
    } else if (q1 != T(0)) {
      out[nc++] = -q0 / (T(2) * q1);
    }
  }
  return nc;
}

/// min over α ∈ [0,1] of g(α) for one viewpoint; false when unbounded.
template <class T>
bool face_single_viewpoint_min(const Vt<T, 2>& a, const Vt<T, 2>& b, const Vt<T, 2>& e, const Vt<T, 2>& n, const T& s,
                               const T& c, T* value, T* alpha) {
  T cands[9];
  const int nc = face_single_viewpoint_candidates(a, b, e, n, s, c, cands);
  Vt<T, 2> f = vsub(b, a);
  bool found = false;
  for (int i = 0; i < nc; ++i) {
    T al = cands[i];
    if (!(al >= T(0) && al <= T(1))) continue;
    Vt<T, 2> p = vadd_scaled(a, al, f);
    FormExtent<T, 2> ext = viewpoint_extent<T, 2>(p, e, n, s, c);
    if (!ext.bounded) continue;
    T g = vdot(p, n) + ext.t;
    if (!found || g < *value) {
      found = true;
      *value = g;
      *alpha = al;
    }
  }
  return found;
}

}  // namespace geom::detail
