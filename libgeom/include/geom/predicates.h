#pragma once
/// Exact geometric predicates on double inputs, CGAL-free in this header.
///
/// Every answer is the sign of the exact real expression on the given
/// doubles, whatever their magnitude (no tolerance, no epsilon): the double
/// evaluation decides when it is farther from zero than its proven rounding
/// error (Shewchuk's static filter bounds), and the rest — ties and near
/// ties — go to CGAL's Epick kernel (interval filter, then exact
/// arithmetic), all inside libgeom/src/predicates.cpp. Overflow or underflow
/// in the double path (huge or tiny coordinates) fails the filter and falls
/// back, so the guarantee holds for every finite input.
///
/// Signs: +1, 0, −1. Orientation conventions are CGAL's.

#include "geom/mesh.h"

namespace geom {

/// Sign of (b − a) × (c − a): +1 when a, b, c turn left (counter-clockwise),
/// −1 right, 0 collinear (or coincident).
int orient2d(const Vec2d& a, const Vec2d& b, const Vec2d& c);

/// Sign of ((b − a) × (c − a)) · (d − a) = CGAL::orientation(a, b, c, d):
/// +1 when d lies on the side the normal (b − a) × (c − a) points to, 0
/// when the four points are coplanar.
int orient3d(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d);

/// True iff a, b, c lie on one line (or two or three of them coincide).
bool collinear(const Vec2d& a, const Vec2d& b, const Vec2d& c);
bool collinear(const Vec3d& a, const Vec3d& b, const Vec3d& c);

/// True iff the four points lie in one plane.
bool coplanar(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d);

/// True iff the closed segment [s, r] and the closed triangle (a, b, c) share
/// a point. Degenerate inputs are answered as the point sets they are: a
/// triangle with collinear vertices is the segment (or point) they span, and
/// s == r is a point.
bool segment_meets_triangle(const Vec3d& s, const Vec3d& r, const Vec3d& a, const Vec3d& b, const Vec3d& c);

}  // namespace geom
