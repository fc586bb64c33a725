#pragma once
// Brute-force references for the validity tests, written independently of
// libgeom/validity (law of sines and acos instead of its closed forms).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "geom/mesh.h"
#include "geom/validity.h"
#include "geom/vec.h"

namespace validity_bf {

using geom::Vec2d;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// sqrt(a·a), in 2D as in 3D (geom::norm is hypot in 2D).
template <class V>
double len(const V& a) {
  return std::sqrt(geom::dot(a, a));
}

/// ∠MVS by acos (a different formula from the library's atan2).
template <class V>
double bf_angle(const V& m, const V& s, const V& v) {
  const V p = geom::sub(m, v), q = geom::sub(s, v);
  return std::acos(std::clamp(geom::dot(p, q) / (len(p) * len(q)), -1.0, 1.0));
}

/// Single-viewpoint extent by the law of sines in triangle (V, M, S):
/// |MS| / sin Θ = |VM| / sin(φ − Θ), φ = ∠(M − V, d); 0 when M = V.
template <class V>
double bf_tv(const V& m, const V& v, const V& d, double theta) {
  const V w = geom::sub(m, v);
  const double r = len(w);
  if (r == 0) return 0;
  const double phi = std::acos(std::clamp(geom::dot(w, d) / r, -1.0, 1.0));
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
        b = x2;
        x2 = x1;
        f2 = f1;
        x1 = b - g * (b - a);
        f1 = f(x1);
      } else {
        a = x1;
        x1 = x2;
        f1 = f2;
        x2 = a + g * (b - a);
        f2 = f(x2);
      }
    }
    for (double x : {a, b, x1, x2, double(i) / n})
      if (f(x) < best) best = f(x), best_x = x;
  }
  if (arg) *arg = best_x;
  return best;
}

/// f(a, b) for every segment of a 2D viewcell's boundary: its segments and
/// its polygons' edges.
template <class F>
void for_each_edge(const geom::Viewcell2& cell, F f) {
  for (const auto& s : cell.segments) f(s[0], s[1]);
  for (const auto& p : cell.polygons)
    for (size_t i = 0; i < p.size(); ++i) f(p[i], p[(i + 1) % p.size()]);
}

/// Point extent of M along d: the least single-viewpoint extent over the
/// viewcell's points and edges, each edge sampled by bf_min(n, iterations).
/// (M inside a filled polygon, where the extent is 0, is not covered.)
inline double bf_extent(const geom::Viewcell2& cell, const Vec2d& m, const Vec2d& d, double theta, int n = 4000,
                        int iterations = 120) {
  double best = kInf;
  for (const Vec2d& v : cell.points) best = std::min(best, bf_tv(m, v, d, theta));
  for_each_edge(cell, [&](const Vec2d& a, const Vec2d& b) {
    best = std::min(best, bf_min([&](double l) { return bf_tv(m, geom::lerp(a, b, l), d, theta); }, n, iterations));
  });
  return best;
}

/// Simplification error of moving M to S: the largest ∠MVS over the
/// viewcell's points and edges.
inline double bf_error(const geom::Viewcell2& cell, const Vec2d& m, const Vec2d& s) {
  double best = 0;
  for (const Vec2d& v : cell.points) best = std::max(best, bf_angle(m, s, v));
  for_each_edge(cell, [&](const Vec2d& a, const Vec2d& b) {
    best = std::max(best, -bf_min([&](double l) { return -bf_angle(m, s, geom::lerp(a, b, l)); }));
  });
  return best;
}

}  // namespace validity_bf
