#pragma once
// Small vector helpers for the penumbra code (header-only, no CGAL).

#include <array>
#include <cmath>

#include "geom/mesh.h"

namespace geom::detail::pv {

inline Vec3d add(const Vec3d& a, const Vec3d& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3d scale(const Vec3d& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec3d& a) { return std::sqrt(dot(a, a)); }
inline Vec3d normalized(const Vec3d& a) { return scale(a, 1 / norm(a)); }
/// A unit vector perpendicular to unit n (deterministic).
inline Vec3d any_perpendicular(const Vec3d& n) {
  const int k = std::abs(n[0]) <= std::abs(n[1]) ? (std::abs(n[0]) <= std::abs(n[2]) ? 0 : 2)
                                                 : (std::abs(n[1]) <= std::abs(n[2]) ? 1 : 2);
  Vec3d e{0, 0, 0};
  e[k] = 1;
  return normalized(sub(e, scale(n, dot(e, n))));
}

inline Vec2d add(const Vec2d& a, const Vec2d& b) { return {a[0] + b[0], a[1] + b[1]}; }
inline Vec2d sub(const Vec2d& a, const Vec2d& b) { return {a[0] - b[0], a[1] - b[1]}; }
inline Vec2d scale(const Vec2d& a, double s) { return {a[0] * s, a[1] * s}; }
inline double dot(const Vec2d& a, const Vec2d& b) { return a[0] * b[0] + a[1] * b[1]; }
inline double cross(const Vec2d& a, const Vec2d& b) { return a[0] * b[1] - a[1] * b[0]; }
inline double norm(const Vec2d& a) { return std::hypot(a[0], a[1]); }

}  // namespace geom::detail::pv
