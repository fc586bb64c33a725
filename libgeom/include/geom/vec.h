#pragma once
/// Small vector operations on geom::Vec2d / Vec3d (std::array<double, N>),
/// header-only and CGAL-free, shared by every component.
///
/// Each function evaluates exactly the expression written, in that order
/// (the project compiles with -ffp-contract=off, so no fused multiply-add is
/// introduced): code that switches to these keeps its bits. Nothing here is
/// robust: decisions go through geom/predicates.h.
///
/// The functions live in namespace geom and take std::arrays, which argument-
/// dependent lookup does not associate with geom: call them qualified
/// (geom::dot) or bring them in with using-declarations.

#include <cmath>
#include <numbers>

#include "geom/mesh.h"

namespace geom {

/// π, once: std::numbers::pi under the name the code base uses.
inline constexpr double kPi = std::numbers::pi;
/// deg · π / 180 and rad · 180 / π, evaluated in that order.
inline constexpr double deg_to_rad(double deg) { return deg * kPi / 180; }
inline constexpr double rad_to_deg(double rad) { return rad * 180 / kPi; }

// ---- 3D --------------------------------------------------------------------

inline Vec3d add(const Vec3d& a, const Vec3d& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3d scale(const Vec3d& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
/// a + k·b.
inline Vec3d axpy(const Vec3d& a, double k, const Vec3d& b) {
  return {a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2]};
}
inline double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double squared_norm(const Vec3d& a) { return dot(a, a); }
/// sqrt(a·a) (not hypot: the same bits as the code it replaced).
inline double norm(const Vec3d& a) { return std::sqrt(dot(a, a)); }
inline double dist(const Vec3d& a, const Vec3d& b) { return norm(sub(a, b)); }
/// a / |a|; a zero vector gives NaNs.
inline Vec3d normalized(const Vec3d& a) { return scale(a, 1 / norm(a)); }
/// a + l·(b − a).
inline Vec3d lerp(const Vec3d& a, const Vec3d& b, double l) { return axpy(a, l, sub(b, a)); }
inline Vec3d midpoint(const Vec3d& a, const Vec3d& b) {
  return {(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
}
inline bool is_finite(const Vec3d& a) { return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]); }

/// A unit vector perpendicular to the unit vector n, chosen deterministically
/// (from the axis along which n is smallest).
inline Vec3d any_perpendicular(const Vec3d& n) {
  const int k = std::abs(n[0]) <= std::abs(n[1]) ? (std::abs(n[0]) <= std::abs(n[2]) ? 0 : 2)
                                                 : (std::abs(n[1]) <= std::abs(n[2]) ? 1 : 2);
  Vec3d e{0, 0, 0};
  e[k] = 1;
  return normalized(sub(e, scale(n, dot(e, n))));
}

// ---- 2D --------------------------------------------------------------------

inline Vec2d add(const Vec2d& a, const Vec2d& b) { return {a[0] + b[0], a[1] + b[1]}; }
inline Vec2d sub(const Vec2d& a, const Vec2d& b) { return {a[0] - b[0], a[1] - b[1]}; }
inline Vec2d scale(const Vec2d& a, double s) { return {a[0] * s, a[1] * s}; }
inline double dot(const Vec2d& a, const Vec2d& b) { return a[0] * b[0] + a[1] * b[1]; }
/// The z component of the 3D cross product: a_x b_y − a_y b_x.
inline double cross(const Vec2d& a, const Vec2d& b) { return a[0] * b[1] - a[1] * b[0]; }
/// hypot(a_x, a_y): no overflow for huge coordinates.
inline double norm(const Vec2d& a) { return std::hypot(a[0], a[1]); }
inline Vec2d lerp(const Vec2d& a, const Vec2d& b, double l) {
  return {a[0] + l * (b[0] - a[0]), a[1] + l * (b[1] - a[1])};
}

}  // namespace geom
