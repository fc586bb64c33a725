#pragma once
/// View-dependent validity regions of points and faces, and the exact angular
/// error of a simplification (thesis ch. 5 §2-4, [ED07a]).
///
/// Definitions. For a viewcell 𝒱 (a set of viewpoints), a mesh point M and
/// its simplification S, the error is e_𝒱(M,S) = sup_{V∈𝒱} ∠MVS (eq. 5.1).
/// S is valid for the bound Θ iff e_𝒱(M,S) ≤ Θ. The validity region of M is
/// the (convex) set of valid S; its *extent* along a direction d is the
/// distance from M to the region's boundary along the ray M + t·d/|d|, and
/// the *max viewpoint* is the viewpoint of 𝒱 whose view cone fixes it.
///
/// Conventions.
///  - Angles are radians; Θ must lie in (0, π/2).
///  - Viewpoints that coincide with M or S see no angle. A simplification
///    S ≠ M that lies on or in the viewcell, or whose M does, is never valid
///    (e = π is reported); S = M is always valid (e = 0). An M on the
///    viewcell has extent 0 in every direction.
///  - Filled polygons (2D) and closed polyhedra (3D) are volumetric: for M
///    outside them only their boundary matters (eq. 5.3 and the bialy
///    tangency argument), for M inside every extent is 0.
///  - Units are the input's.
///
/// Robustness. The closed forms are evaluated in double precision in a
/// reformulated stable form (single viewpoint: t = |VM|²·sinΘ /
/// (sinΘ⟨V−M,d⟩ + cosΘ|(V−M)×d|), the bialy inequality; line viewcells: the
/// denominator 1 − ⟨d,e⟩ of eq. 5.6 written as |d − e|²/2). Each evaluation
/// estimates its own relative error; above `ValidityOptions::max_rel_error`
/// the same closed form is re-evaluated with 256-bit MPFR arithmetic
/// (`Extent2::precision_bits` says which path answered). See
/// docs/ACCURACY.md for the measured errors on stiff cases.
///
/// Exactness. `is_valid_exact` decides "is S valid for M under Θ" with
/// rational arithmetic (CGAL::Gmpq), comparing cosines squared with signs and
/// never calling a trigonometric function in the decision: it is exact for
/// an angle Θ' that is Θ up to one rounding — cos²Θ' is formed exactly as
/// 1 − s² from s = fl(sin Θ) when Θ < π/4 (fl(cos Θ) is 1 below ~1e-8 rad)
/// and as c² from c = fl(cos Θ) otherwise, so |Θ' − Θ| ≲ 1.2e-16·Θ. The
/// answer for Θ itself can differ only when the angle is that close to Θ.

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "geom/mesh.h"
#include "geom/progress.h"
#include "geom/status.h"

namespace geom {

// ---------------------------------------------------------------- viewcells

/// A 2D viewcell: the union of isolated viewpoints, segments and filled
/// simple polygons (eq. 5.3: the region is the intersection of the parts').
struct Viewcell2 {
  std::vector<Vec2d> points;
  std::vector<std::array<Vec2d, 2>> segments;
  /// Closed simple polygons (either orientation), filled. At least 3 vertices.
  std::vector<std::vector<Vec2d>> polygons;

  static Viewcell2 point(const Vec2d& v) {
    Viewcell2 c;
    c.points.push_back(v);
    return c;
  }
  static Viewcell2 segment(const Vec2d& a, const Vec2d& b) {
    Viewcell2 c;
    c.segments.push_back({a, b});
    return c;
  }
  static Viewcell2 polygon(std::vector<Vec2d> p) {
    Viewcell2 c;
    c.polygons.push_back(std::move(p));
    return c;
  }
  bool empty() const { return points.empty() && segments.empty() && polygons.empty(); }
};

/// A 3D viewcell: planes, half-spaces, planar convex polygons and points.
/// When `closed` is true the polygons bound a volume (a closed polyhedron)
/// that is part of the viewcell too.
struct Viewcell3 {
  struct Plane {
    Vec3d point;
    Vec3d normal;            ///< need not be unit
    bool halfspace = false;  ///< true: the side the normal points to, plane included
  };
  std::vector<Vec3d> points;
  std::vector<Plane> planes;
  std::vector<std::vector<Vec3d>> polygons;  ///< planar, convex, ≥ 3 vertices
  bool closed = false;
  bool empty() const { return points.empty() && planes.empty() && polygons.empty(); }
};

/// Parses a 2D polygon viewcell from text already read: one "x y" per line
/// ('#' comments and blank lines ignored), closed implicitly. Errors name
/// the file (`path`) and the line.
Result<Viewcell2> parse_viewcell2(const std::string& text, const std::string& path);

/// A simplification given as pairs: original points M and their images S,
/// with the file line of each pair.
template <class V>
struct PointPairs {
  std::vector<V> m, s;
  std::vector<int64_t> lines;
};
/// Parses a mapping file: one pair per line, "mx my sx sy" (2D) or "mx my mz
/// sx sy sz" (3D), '#' comments and blank lines ignored. Errors
/// (kBadInput) name the file and the line.
Result<PointPairs<Vec2d>> parse_point_pairs2(const std::string& text, const std::string& path);
Result<PointPairs<Vec3d>> parse_point_pairs3(const std::string& text, const std::string& path);
/// Turns a triangle mesh into a 3D viewcell (one polygon per triangle);
/// `closed` is set when every edge has exactly two triangles.
Result<Viewcell3> viewcell_from_mesh(const Mesh& mesh);

// ---------------------------------------------------------------- options

struct ValidityOptions {
  /// Estimated relative error of a double evaluation above which it is redone
  /// in 256-bit MPFR. 0 forces MPFR everywhere; infinity never uses it.
  double max_rel_error = 1e-12;
  /// 3D polygonal viewcells: relative width of the certified bracket.
  double rel_tolerance = 1e-12;
  /// 3D polygonal viewcells: certify the bracket with the exact predicate.
  bool certify = true;
  /// Progress ("validity") and cancellation (kCancelled) of the many-extent
  /// calls (sample_region, region_mesh); nullptr = none.
  const Progress* progress = nullptr;
};

// ---------------------------------------------------------------- 2D

/// A validity extent with its max viewpoint.
struct Extent2 {
  bool bounded = false;                                ///< false: the region is unbounded along d
  double t = std::numeric_limits<double>::infinity();  ///< distance M → boundary
  Vec2d max_viewpoint{0, 0};                           ///< meaningful when bounded
  int precision_bits = 53;                             ///< 53 (double) or 256 (MPFR fallback)
};

/// Extent of the validity region of `m` along `dir` (any length > 0).
/// Point viewcells: eq. 5.4; segments: the two circles of the bicircle
/// tangent to the line (eq. 5.5-5.6) when the tangent point falls inside the
/// segment, else its extremities; polygons: the minimum over their edges.
/// Errors: kInvalidArgument for an empty viewcell, Θ ∉ (0, π/2), a zero or
/// non-finite direction or point. O(size of the viewcell).
Result<Extent2> validity_extent(const Viewcell2& cell, const Vec2d& m, const Vec2d& dir, double theta,
                                const ValidityOptions& options = {});

/// e_𝒱(M, S) with the viewpoint that attains it.
struct Error2 {
  double angle = 0;  ///< radians, in [0, π]
  Vec2d max_viewpoint{0, 0};
};
/// Closed form: per segment the circles through M and S tangent to its line
/// (candidates when their tangent point is inside) and its extremities.
Result<Error2> simplification_error(const Viewcell2& cell, const Vec2d& m, const Vec2d& s);

/// Exact: is `s` valid for `m` under Θ? (see "Exactness" above). Segments:
/// the sign of a quartic in the segment parameter decided with Sturm
/// sequences over the rationals. Errors as validity_extent.
Result<bool> is_valid_exact(const Viewcell2& cell, const Vec2d& m, const Vec2d& s, double theta);

/// The two max viewpoints of a line viewcell (the "V_max classification"
/// sidebox): one per circle of the bicircle tangent to the line.
struct LineMaxViewpoint {
  enum class Kind {
    kContour,   ///< the tangent point is on the bicircle's contour: sees [M,S] under Θ
    kInterior,  ///< a false detection: the point is inside the other disc (sees π − Θ)
    kNone,      ///< this circle never touches the line: unbounded on this side
  };
  Kind kind = Kind::kNone;
  double t = std::numeric_limits<double>::infinity();
  Vec2d viewpoint{0, 0};
};
/// For the line through `a` and `b` (a ≠ b) and `m` not on it.
Result<std::array<LineMaxViewpoint, 2>> line_max_viewpoints(const Vec2d& a, const Vec2d& b, const Vec2d& m,
                                                            const Vec2d& dir, double theta);

/// The validity region's boundary sampled in `n` directions 2πk/n.
struct RegionSample2 {
  double angle = 0;  ///< direction angle (radians)
  Extent2 extent;
};
Result<std::vector<RegionSample2>> sample_region(const Viewcell2& cell, const Vec2d& m, double theta, int n,
                                                 const ValidityOptions& options = {});

/// Face validity (thesis §4): for the face [a, b] projected along the unit
/// normal n onto the simplification line {X : ⟨X, n⟩ = o}, the interval of
/// offsets o for which every point of the face stays inside its validity
/// region. Decomposition: the part of the face whose line max viewpoints
/// fall inside the segment viewcell is linear (its ends suffice); the rest
/// depends on one extremity, whose extremal offsets are the tangents with
/// normal n of the rational curve (line / parabola / hyperbola cases).
struct FaceOffsets2 {
  double lower = -std::numeric_limits<double>::infinity();  ///< -inf: unbounded
  double upper = std::numeric_limits<double>::infinity();   ///< +inf: unbounded
  bool empty() const { return lower > upper; }
  double upper_alpha = 0, lower_alpha = 0;  ///< face parameters that fix upper / lower
  Vec2d upper_viewpoint{0, 0}, lower_viewpoint{0, 0};
};
Result<FaceOffsets2> face_validity(const Viewcell2& cell, const Vec2d& a, const Vec2d& b, const Vec2d& normal,
                                   double theta, const ValidityOptions& options = {});

// ---------------------------------------------------------------- 3D

struct Extent3 {
  bool bounded = false;
  double t = std::numeric_limits<double>::infinity();  ///< best estimate
  /// A bracket that contains the true extent (for Θ', see "Exactness"),
  /// each end decided by the exact predicate when `certified`.
  double t_lower = 0, t_upper = std::numeric_limits<double>::infinity();
  bool certified = false;
  Vec3d max_viewpoint{0, 0, 0};
  int precision_bits = 53;
};

/// Planes and half-spaces: the rotation of the 2D solution around the
/// normal (exact closed form). Convex polygons: the plane's max viewpoint
/// when inside, else a search along the edges (cone of unbounded viewpoints
/// and distance cut-off prune, then refinement of each sampled local
/// minimum: at most three extrema per line), certified by the exact
/// predicate (falls back to an exact bisection if a certificate fails).
/// Closed polyhedra: per-face intersection (eq. 5.3), 0 when M is inside.
Result<Extent3> validity_extent(const Viewcell3& cell, const Vec3d& m, const Vec3d& dir, double theta,
                                const ValidityOptions& options = {});

struct Error3 {
  double angle = 0;
  Vec3d max_viewpoint{0, 0, 0};
};
/// Planes: closed form. Polygons: numeric maximization over the edges and
/// the symmetry line (where interior maxima lie); accurate to ~1e-12 rad,
/// not certified (use is_valid_exact for decisions).
Result<Error3> simplification_error(const Viewcell3& cell, const Vec3d& m, const Vec3d& s);

/// Exact membership, as the 2D one; for a polygon, its edges and the chord
/// of the plane of symmetry of the bialy (where any interior maximum of the
/// angle lies) are checked.
Result<bool> is_valid_exact(const Viewcell3& cell, const Vec3d& m, const Vec3d& s, double theta);

/// The region's boundary as a closed triangle mesh: extents in
/// n_lat × 2·n_lat directions; unbounded directions (and longer extents)
/// are clipped at `clip_radius`.
Result<Mesh> region_mesh(const Viewcell3& cell, const Vec3d& m, double theta, int n_lat, double clip_radius,
                         const ValidityOptions& options = {});

}  // namespace geom
