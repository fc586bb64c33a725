#pragma once
// Brute-force references for the 2D validity tests, written independently of
// libgeom/validity (law of sines and acos instead of its closed forms).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "geom/mesh.h"

namespace validity_bf {

using geom::Vec2d;
constexpr double kInf = std::numeric_limits<double>::infinity();

inline double len(const Vec2d& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1]); }
inline Vec2d lerp(const Vec2d& a, const Vec2d& b, double l) {
  return {a[0] + l * (b[0] - a[0]), a[1] + l * (b[1] - a[1])};
}

/// ∠MVS by acos (a different formula from the library's atan2).
inline double bf_angle(const Vec2d& m, const Vec2d& s, const Vec2d& v) {
  Vec2d p{m[0] - v[0], m[1] - v[1]}, q{s[0] - v[0], s[1] - v[1]};
  double c = (p[0] * q[0] + p[1] * q[1]) / (len(p) * len(q));
  return std::acos(std::clamp(c, -1.0, 1.0));
}

/// Single-viewpoint extent by the law of sines in triangle (V, M, S):
/// |MS| / sin Θ = |VM| / sin(φ − Θ), φ = ∠(M − V, d); 0 when M = V.
inline double bf_tv(const Vec2d& m, const Vec2d& v, const Vec2d& d, double theta) {
  Vec2d w{m[0] - v[0], m[1] - v[1]};
  double r = len(w);
  if (r == 0) return 0;
  double phi = std::acos(std::clamp((w[0] * d[0] + w[1] * d[1]) / r, -1.0, 1.0));
  if (phi <= theta) return kInf;
  return r * std::sin(theta) / std::sin(phi - theta);
}

/// min over λ ∈ [0,1] of f: n+1 samples, then golden-section refinement
/// (`iterations` steps) around every sampled local minimum.
inline double bf_min(const std::function<double(double)>& f, int n = 4000, int iterations = 120,
                     double* arg = nullptr) {
  std::vector<double> y(static_cast<size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) y[size_t(i)] = f(double(i) / n);
  double best = kInf, best_x = 0;
  for (int i = 0; i <= n; ++i) {
    bool local = (i == 0 || y[size_t(i)] <= y[size_t(i - 1)]) && (i == n || y[size_t(i)] <= y[size_t(i + 1)]);
    if (!local || !std::isfinite(y[size_t(i)])) continue;
    double a = std::max(0.0, double(i - 1) / n), b = std::min(1.0, double(i + 1) / n);
    const double g = (std::sqrt(5.0) - 1) / 2;
    double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = f(x1), f2 = f(x2);
    for (int it = 0; it < iterations; ++it) {
      if (f1 < f2) {
        b = x2; x2 = x1; f2 = f1; x1 = b - g * (b - a); f1 = f(x1);
      } else {
        a = x1; x1 = x2; f1 = f2; x2 = a + g * (b - a); f2 = f(x2);
      }
    }
    for (double x : {a, b, x1, x2, double(i) / n})
      if (f(x) < best) best = f(x), best_x = x;
  }
  if (arg) *arg = best_x;
  return best;
}

}  // namespace validity_bf
