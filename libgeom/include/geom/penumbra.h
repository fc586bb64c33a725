#pragma once
/// Penumbra (influence) regions of triangles for area, spherical and
/// ellipsoidal lights on a receiver plane (thesis app. A, ch. 12 §3.2,
/// ch. 13 §3.1).
///
/// The influence region of a triangle T for a light L on a receiver plane R
/// is the set of points X of R from which T hides some point of L: the
/// closed segment [X, S] meets the closed triangle T for some S in L. It is
/// convex (thesis app. A) and equals the convex hull of the projections of L
/// through the vertices of T. The umbra region is the set of X from which T
/// hides the whole of L.
///
/// Conventions.
///  - The light must lie strictly on one side of R. The computation uses the
///    frame of `receiver_frame`, whose normal points towards the light (the
///    caller's normal, or its opposite when the light is on the other side;
///    `PenumbraRegions::normal_flipped` says which). Heights h(P) are
///    distances to R along that normal.
///  - Only the part of T with h >= 0 can hide anything (a point below R is
///    never between X and the light); T is clipped to it first. A triangle
///    whose clipped part is empty, or lies entirely at or above the light's
///    highest point, has an empty region and gets no entry.
///  - When some point of (clipped) T is at or above the light's lowest point
///    (for a sphere: a vertex closer to R than the sphere's bottom, the
///    thesis' d -> 1 and "vertex behind the light" cases), rays from the
///    light graze T and the region is unbounded: the entry says
///    `unbounded = true`, with no polygon and an infinite area.
///  - One-sided triangles (`one_sided`): T blocks only light arriving at its
///    front face (the side its counter-clockwise normal (b-a)x(c-a) points
///    to), so the region is cut by T's supporting plane to the half of R
///    behind it (ch. 12 §3.2).
///
/// Bounds (`PenumbraBound`).
///  - kExact: polygon lights: the convex hull of the projections of the
///    light's vertices through T's vertices, hull decided with exact
///    predicates (CGAL Epick). Spheres and ellipsoids: the convex hull of the
///    projected ellipses, represented as `inner` (the convex polygon through
///    the tangent points, whose edges are the bitangents given by the planes
///    through T's edges tangent to the light) plus elliptic `arcs`; the
///    region is exactly `inner` ∪ every ellipse (`region_contains`).
///    `polygon` is then a conservative outer polygon: at each arc, tangent
///    lines at parameter steps of at most `arc_step` radians.
///  - kHull: the same `polygon` without arcs (for polygon lights, identical
///    to kExact).
///  - kKgon: ch. 13's bound: for each vertex v of T a regular k-gon
///    circumscribed about the light's silhouette circle seen from v,
///    projected through v; the convex hull of all of them by an O(n) merge
///    of the (already angularly ordered) polygons and Andrew's monotone
///    chain with exact orientation predicates. Polygon lights: same as
///    kExact. A k-gon whose corner is not strictly above v gives an
///    unbounded bound even where the exact region is bounded.
///  - kAabb: the axis-aligned rectangle of ch. 12 in the frame's (u, v)
///    axes, containing the exact region (for spheres, from the ellipses'
///    exact extents; with `one_sided`, of the cut outer polygon).
///
/// Robustness. Constructions are in double; every hull decision is exact on
/// the constructed points. The constructed vertices carry relative errors of
/// a few ulps in ordinary configurations (measured against 256-bit MPFR in
/// docs/ACCURACY.md, "Penumbra regions", including the stiff cases); the
/// regions are conservative and tight at the 1e-9 relative level the
/// reference tests check.
///
/// Errors: kInvalidArgument for an invalid light (`validate_light`), a zero
/// or non-finite receiver normal, a light touching or crossing R, kgon
/// sides < 3 or arc_step not in (0, pi/2]; kBadInput for a triangle index
/// out of range.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "geom/enum_names.h"
#include "geom/lights.h"
#include "geom/mesh.h"
#include "geom/progress.h"
#include "geom/status.h"

namespace geom {

/// The receiver: the plane through `point` with normal `normal` (any
/// length > 0).
struct ReceiverPlane {
  Vec3d point{0, 0, 0};
  Vec3d normal{0, 0, 1};
};

/// An orthonormal right-handed frame of the receiver: 2D point (x, y) is
/// origin + x u + y v; `normal` = u x v points towards the light.
/// Counter-clockwise in (x, y) is counter-clockwise seen from `normal`.
struct PlaneFrame {
  Vec3d origin{0, 0, 0};
  Vec3d u{1, 0, 0}, v{0, 1, 0}, normal{0, 0, 1};
  Vec2d to_2d(const Vec3d& p) const;
  Vec3d to_3d(const Vec2d& p) const;
  /// Signed distance of p along `normal` (the height h).
  double height(const Vec3d& p) const;
};

/// The frame used for a receiver: origin = `plane.point`, normal = the unit
/// normal (negated when `flip`), u = the unit projection of the coordinate
/// axis least aligned with it (x before y before z at ties), v = normal x u.
/// For normal +Z: u = +X, v = +Y.
PlaneFrame receiver_frame(const ReceiverPlane& plane, bool flip = false);

enum class PenumbraBound { kExact, kHull, kKgon, kAabb };
inline constexpr EnumName<PenumbraBound> kPenumbraBoundNames[] = {{PenumbraBound::kExact, "exact"},
                                                                  {PenumbraBound::kHull, "hull"},
                                                                  {PenumbraBound::kKgon, "kgon"},
                                                                  {PenumbraBound::kAabb, "aabb"}};
inline const char* to_string(PenumbraBound b) { return enum_name(kPenumbraBoundNames, b); }

/// A bound with its polygon degree: "exact", "hull", "aabb", "kgon" (K = 6)
/// or "kgon:K" (3 <= K <= 999999). `kgon_sides` is 6 for the other bounds.
struct PenumbraBoundSpec {
  PenumbraBound bound = PenumbraBound::kExact;
  int kgon_sides = 6;
};
Result<PenumbraBoundSpec> parse_penumbra_bound(std::string_view text);
/// "kgon:K" for kKgon, else to_string(bound).
std::string to_string(const PenumbraBoundSpec& spec);

struct PenumbraOptions {
  /// Which region or bound to compute. Default kExact.
  PenumbraBound bound = PenumbraBound::kExact;
  /// k for kKgon (>= 3). Default 6 (the thesis' hexagon).
  int kgon_sides = 6;
  /// Cut the region by the triangle's plane (see above). Default false.
  bool one_sided = false;
  /// Also compute the umbra region. Default false.
  bool umbra = false;
  /// Largest parametric angle of an arc piece of the outer polygon
  /// (radians, in (0, pi/2]). Default pi/8 (area excess < 2.1%).
  double arc_step = 0.39269908169872414;
  /// Progress ("penumbra") and cancellation (kCancelled); nullptr = none.
  const Progress* progress = nullptr;
};

/// A filled ellipse in the frame: center + cos(t) axis1 + sin(t) axis2,
/// principal semi-axes (axis1 ⟂ axis2, counter-clockwise: axis1 x axis2 >= 0;
/// a degenerate one may have zero axes).
struct Ellipse2 {
  Vec2d center{0, 0};
  Vec2d axis1{0, 0}, axis2{0, 0};
};

/// A counter-clockwise boundary arc of `ellipses[ellipse]` for t in [t0, t1]
/// (t0 < t1 <= t0 + 2 pi).
struct EllipticArc {
  uint32_t ellipse = 0;
  double t0 = 0, t1 = 0;
};

/// A half-plane of the frame: a x + b y + c <= 0.
struct HalfPlane2 {
  double a = 0, b = 0, c = 0;
};

struct PenumbraRegion {
  uint32_t triangle = 0;
  /// The region is unbounded (see above): no polygon, area = +inf.
  bool unbounded = false;
  /// Convex polygon containing the region, counter-clockwise in the frame
  /// (may have 1 or 2 vertices for a degenerate triangle).
  std::vector<Vec2d> polygon2;
  /// The same in 3D, counter-clockwise seen from the side the *caller's*
  /// receiver normal points to.
  std::vector<Vec3d> polygon;
  /// Area of the region (kExact on spheres / ellipsoids: with its arcs,
  /// exact; when also cut by `one_sided`, from a 1/4096-turn polygonization
  /// of the arcs) or of the bound.
  double area = 0;
  /// kExact for spheres / ellipsoids: see the header comment.
  std::vector<Vec2d> inner;
  std::vector<Ellipse2> ellipses;
  std::vector<EllipticArc> arcs;
  /// The one-sided cut, when applied to this region.
  std::optional<HalfPlane2> cut;
  /// With `umbra`: the umbra region (convex, counter-clockwise in the frame;
  /// empty when there is none) and its area.
  std::vector<Vec2d> umbra2;
  double umbra_area = 0;
};

struct PenumbraRegions {
  PlaneFrame frame;
  bool normal_flipped = false;
  /// One entry per triangle whose region meets the receiver, in triangle
  /// order.
  std::vector<PenumbraRegion> regions;
  size_t empty_triangles = 0;    ///< triangles with an empty region
  size_t unbounded_regions = 0;  ///< entries with `unbounded`
};

/// The regions of every triangle of `mesh`. Runs in parallel (TBB) over
/// triangles; the result does not depend on the thread count. O(T) time.
Result<PenumbraRegions> compute_penumbra(const Mesh& mesh, const Light& light, const ReceiverPlane& receiver,
                                         const PenumbraOptions& options = {});

/// The region of one triangle (a, b, c), in `frame` (from receiver_frame,
/// normal towards the light); nullopt when empty. The light must already be
/// validated and strictly above the frame's plane.
std::optional<PenumbraRegion> penumbra_region(const std::array<Vec3d, 3>& tri, const Light& light,
                                              const PlaneFrame& frame, const PenumbraOptions& options = {});

/// Whether the frame point p lies in the region (closed): for kExact on
/// spheres / ellipsoids, in `inner` or in one of `ellipses`; otherwise in
/// `polygon2`; and in `cut` when set. Always true for unbounded regions.
/// Decided in double with a relative tolerance of 1e-12 of the region's size.
bool region_contains(const PenumbraRegion& region, const Vec2d& p);

/// The same for the umbra (false when there is none).
bool umbra_contains(const PenumbraRegion& region, const Vec2d& p);

}  // namespace geom
