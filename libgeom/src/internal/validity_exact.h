#pragma once
// Exact validity predicates (rational arithmetic, CGAL::Gmpq): "does every
// viewpoint of this part see [M, S] under an angle ≤ Θ'?", where Θ' is Θ
// up to one rounding: cos²Θ' is formed exactly from the double sin Θ as
// 1 − fl(sin Θ)² when Θ < π/4 (cos Θ itself rounds to 1 below ~1e-8 rad) and
// as fl(cos Θ)² otherwise, so |Θ' − Θ| ≲ 1e-16·Θ. No trigonometry in the
// decision itself. The simplification point is S = base + t·dir, formed
// exactly, so a certificate S(t) = M + t·d needs no rounding.
//
// Conventions of geom/validity.h: S = M is valid; otherwise a part that
// contains M or S makes S invalid.

#include <vector>

#include "geom/mesh.h"

namespace geom::detail {

/// S = base + t·dir (exactly). For a plain point, base = S, t = 0.
struct ExactS2 {
  Vec2d base{0, 0}, dir{0, 0};
  double t = 0;
};
struct ExactS3 {
  Vec3d base{0, 0, 0}, dir{0, 0, 0};
  double t = 0;
};

bool exact_valid_viewpoint2(const Vec2d& m, const ExactS2& s, const Vec2d& v, double theta);
bool exact_valid_segment2(const Vec2d& m, const ExactS2& s, const Vec2d& a, const Vec2d& b, double theta);
/// Filled simple polygon: M and S outside (closed) and every edge valid.
bool exact_valid_polygon2(const Vec2d& m, const ExactS2& s, const std::vector<Vec2d>& poly, double theta);
/// Closed point-in-polygon (boundary counts as inside), exact.
bool exact_in_polygon2(const Vec2d& p, const std::vector<Vec2d>& poly);

bool exact_valid_viewpoint3(const Vec3d& m, const ExactS3& s, const Vec3d& v, double theta);
bool exact_valid_segment3(const Vec3d& m, const ExactS3& s, const Vec3d& a, const Vec3d& b, double theta);
/// Planar convex polygon: its edges and the chord cut by the bialy's plane
/// of symmetry (through M, S and the normal), where interior maxima lie.
bool exact_valid_polygon3(const Vec3d& m, const ExactS3& s, const std::vector<Vec3d>& poly, double theta);
/// Plane (two-sided) or closed half-space on the side `n` points to.
bool exact_valid_plane3(const Vec3d& m, const ExactS3& s, const Vec3d& p, const Vec3d& n, bool halfspace, double theta);
/// Is p inside or on the closed polyhedron bounded by `polys`? (exact ray parity)
bool exact_inside_polyhedron(const Vec3d& p, const std::vector<std::vector<Vec3d>>& polys);

/// Every vertex of `poly` in the closed cone of viewpoints V with
/// sθ⟨V−M,d⟩ + cθ|(V−M)×d| ≤ 0 (those that leave the extent along d
/// unbounded), decided exactly with sθ² = 1 − c².
bool exact_all_in_unbounded_cone(const Vec3d& m, const Vec3d& d, const std::vector<Vec3d>& pts, double theta);

}  // namespace geom::detail
