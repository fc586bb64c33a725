#pragma once
// Method vd with SimplifyFunction::kBound: instead of the simplification function's pieces, each
// current triangle T keeps one number R(T), a bound on |f(p) − p| over the original points p that
// f maps onto T (geom/simplify.h, "The bound function"). A collapse lifts the old star onto the new
// one along the star's projection direction n, so a point moves by its distance along n between the
// two stars, and R of a new triangle is the largest R(T) + that step over the old triangles T whose
// projection meets its own. The angle follows from R and the triangle's distance to the viewcell.
#include <array>
#include <vector>

#include "geom/validity.h"
#include "geom/vec.h"
#include "internal/viewcell_parts.h"

namespace geom::detail {

/// An upper bound of |P(x) − x| over the points x of old triangle `o` whose projection along unit
/// `n` falls in that of new triangle `w`, P lifting along n onto w's plane: +inf when neither
/// triangle's plane is crossed by n at a safe angle. Rounding is bounded above.
double lift_step_bound(const std::array<Vec3d, 3>& o, const std::array<Vec3d, 3>& w, const Vec3d& n);

/// A triangle of a star with what the lifts need: its corners, their projection (2D), its normal m
/// (unnormalised) and n·m, its slope |m|/|n·m| (+inf when too steep to bound), its 2D area and box.
struct LiftTri {
  std::array<Vec3d, 3> p;
  std::array<Vec2d, 3> x;
  Vec3d m;
  double nm, slope, area;
  Vec2d lo, hi;
  Vec3d j0, j1;  // the lift onto the plane: x(y) = p[0] + j0·(y − x[0])₀ + j1·(y − x[0])₁ (area > 0)
};
LiftTri make_lift_tri(const std::array<Vec3d, 3>& p, const std::array<Vec2d, 3>& x, const Vec3d& n);

/// The range [lo, hi] of s over the points x of old triangle o whose projection falls in that of new
/// triangle w (counter-clockwise), P(x) = x + s·n lifting x along unit n onto w's plane. The common
/// part of the projections is clipped with o's edge lines moved out by `margin` (orient2 units), s
/// evaluated at its corners (s is affine there) and widened by `slack` per unit slope; ±
/// lift_step_bound when o is seen edge-on or the two only touch.
void lift_step_range(const LiftTri& o, const LiftTri& w, const Vec3d& n, double margin, double slack, double* lo,
                     double* hi);

/// False only when the boxes lie more than `box_margin` apart or an edge line of one triangle
/// separates the other from it by more than `margin` (orient2 units): true whenever the closed
/// triangles may share a point.
bool may_overlap(const LiftTri& a, const LiftTri& b, double margin, double box_margin);

class DriftCertifier {
 public:
  explicit DriftCertifier(const Viewcell3& cell);
  /// An upper bound, over every viewpoint, of the angle between the directions to q and to p for
  /// every q of triangle t and every p with |p − q| ≤ r: asin(r / (d − r)), d a lower bound of the
  /// distance from t to the viewcell; π when nothing bounds it (r ≥ d − r, t on a half-space's
  /// viewers' side or across a plane, or t inside a closed viewcell).
  double error(const std::array<Vec3d, 3>& t, double r) const;

 private:
  using Plane = ViewcellParts::Plane;
  using Polygon = ViewcellParts::Polygon;
  ViewcellParts cell_;
};

}  // namespace geom::detail
