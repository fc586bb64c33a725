#pragma once
/// Edge-collapse simplification whose angular error seen from a viewcell is
/// proven ≤ Θ (thesis ch. 5: "applicable for any edge-collapse algorithm if
/// a simplification function can be defined"), and the plain QEM it builds on.
///
/// Collapse order: Garland–Heckbert quadrics (area-weighted face planes),
/// optimal placement (the quadric's minimiser, else the best of the ends and
/// the midpoint). A collapse must keep the mesh manifold (link condition),
/// must not fold a triangle, and never moves a vertex on a boundary or a
/// non-manifold edge: boundaries are kept exactly. Seams (edges whose two
/// triangles differ in material or in corner attributes: UV, normal, colour)
/// are simplified as polylines through their own vertices: a seam vertex with
/// two seams may only slide along one onto its neighbour (a half-edge
/// collapse), so no triangle crosses a seam, seam vertices never move, and
/// each side keeps its own attributes (interpolated on that side elsewhere).
/// Seam junctions (three or more seams) stay where they are.
///
/// The simplification function (method vd). Every point of the original
/// surface is mapped to a point of the simplified surface, piecewise affinely:
/// the original surface is cut into convex pieces, each with an affine map
/// onto one current triangle (successive mapping, Cohen et al. 1998). A
/// collapse changes only the star of the collapsed edge; the old and new
/// stars share their outline and are both projected one-to-one onto a plane
/// (the area-weighted normal of the star; the collapse is refused when a
/// triangle would fold in that projection), and each piece of the old star is
/// cut along the new triangles there and lifted onto them (only against the
/// new triangles it reaches: bounding boxes, then the sides of their inner
/// edges; the pieces are those of cutting every piece against every triangle).
/// The pieces are stored flat per triangle: ~30 per input triangle at ratio
/// 0.1 (27.7 M, 5.6 GB on the 871k-triangle dragon).
///
/// The decision. A collapse is accepted when every new piece is proven to
/// stay within Θ (for every viewpoint of the viewcell, the angle between the
/// directions to an original point and to its image is ≤ Θ):
///  - planes and half-spaces: exact from the piece's corners. The viewcell is
///    invariant under homotheties centred on its plane, so the validity
///    region of a point at height h is M + h·K with K convex; an affine piece
///    whose corners are valid is therefore valid everywhere (the thesis'
///    "extents vary linearly" for hyperplane viewcells). Each corner is
///    decided by the double closed form with a relative margin, and by the
///    exact predicate (`is_valid_exact`) inside the margin. Before the corners,
///    the distance bound asin(max |image − point| / min height above the
///    plane) decides the pieces it proves well below Θ (the same decision:
///    the corners' errors are below it); their closed-form bound, the one
///    reported, is computed once at the end, for the final pieces only.
///    Without Θ nothing is decided, and every bound is computed at the end.
///  - points and polygons (a closed polyhedron's volume included): a bound.
///    First the distance bound asin(max |image − point| / distance to the
///    viewcell); then a half-space that contains the viewcell and not the
///    piece (e_viewcell ≤ e_halfspace, exact as above); then the corners'
///    errors plus asin(δ/d) terms for the points between them (angles obey
///    the triangle inequality), subdividing the piece up to
///    `max_subdivision` times. A collapse none of these proves is refused as
///    undecided. The polygon corners' errors come from the numerical
///    maximisation of `simplification_error` (~1e-12 rad), taken with a
///    `kPolygonMargin` margin.
///
/// The bound function (method vd, `SimplifyFunction::kBound`). The same
/// collapses and the same star projections define the same simplification
/// function f, but its pieces are not stored: each current triangle T keeps
/// one number R(T) ≥ |f(p) − p| over the original points p mapped onto T
/// (0 at the start, f the identity). A collapse lifts every point x of the old
/// star along the projection direction n onto the new star, which moves it by
/// |s|, s its distance along n between the two stars; over the part of old
/// triangle T whose projection meets new triangle T', s is affine, so |s| is
/// at most its largest value at the corners of T (to the plane of T') or of T'
/// (to the plane of T). R(T') is the largest R(T) + that step over the old
/// triangles T whose projection may meet that of T' (a separating edge
/// decides they do not). Every p mapped onto T' then lies within R(T') of a
/// point of T', hence at least d − R(T') from every viewpoint, d a lower bound
/// of T's distance to the viewcell (planes: the smallest corner height, all
/// corners strictly on one side and, for a half-space, on the side away from
/// its viewers), and the error is at most asin(R / (d − R)). A collapse is
/// accepted when every new triangle's bound is ≤ Θ (else refused as
/// undecided). The bound is looser than the pieces' closed forms (the steps
/// add up where the pieces' drifts may cancel) and the mapping is only
/// returned at the vertices; the cost per collapse is that of its star.

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "geom/enum_names.h"
#include "geom/mesh.h"
#include "geom/progress.h"
#include "geom/status.h"
#include "geom/validity.h"

namespace geom {

enum class SimplifyMethod {
  kVd,        ///< view-dependent: every collapse proven within Θ from the viewcell
  kQem,       ///< the same collapses without the view test
  kOpenMesh,  ///< OpenMesh's decimater (geom::decimate)
  kMeshopt,   ///< meshoptimizer's meshopt_simplify
};

inline constexpr EnumName<SimplifyMethod> kSimplifyMethodNames[] = {{SimplifyMethod::kVd, "vd"},
                                                                    {SimplifyMethod::kQem, "qem"},
                                                                    {SimplifyMethod::kOpenMesh, "openmesh"},
                                                                    {SimplifyMethod::kMeshopt, "meshopt"}};
inline Result<SimplifyMethod> parse_simplify_method(std::string_view name) {
  return parse_enum(kSimplifyMethodNames, name, "simplification method");
}
inline const char* to_string(SimplifyMethod m) { return enum_name(kSimplifyMethodNames, m); }

/// The order of the collapses (methods vd and qem).
enum class CollapseOrder {
  /// Passes over all edges sorted by cost (as meshoptimizer does): each pass collapses, cheapest
  /// first, edges whose ends no collapse of the same pass has touched, up to 1.5× the cost of the
  /// pass's goal-th edge. Cache-friendly; the order differs from strict quadric order only among
  /// edges next to each other.
  kBatched,
  /// Strict quadric order: a priority queue, re-queued after every collapse (slower on large meshes).
  kGreedy,
};
inline constexpr EnumName<CollapseOrder> kCollapseOrderNames[] = {{CollapseOrder::kBatched, "batched"},
                                                                  {CollapseOrder::kGreedy, "greedy"}};
inline Result<CollapseOrder> parse_collapse_order(std::string_view name) {
  return parse_enum(kCollapseOrderNames, name, "collapse order");
}
inline const char* to_string(CollapseOrder o) { return enum_name(kCollapseOrderNames, o); }

/// What method vd keeps of the simplification function (the collapses and the function are the same).
enum class SimplifyFunction {
  kPieces,  ///< every piece with its affine map: closed-form bounds per piece, the mapping returned
  kBound,   ///< a displacement bound per triangle: much faster and smaller, a looser proof
};
inline constexpr EnumName<SimplifyFunction> kSimplifyFunctionNames[] = {{SimplifyFunction::kPieces, "pieces"},
                                                                        {SimplifyFunction::kBound, "bound"}};
inline Result<SimplifyFunction> parse_simplify_function(std::string_view name) {
  return parse_enum(kSimplifyFunctionNames, name, "simplification function");
}
inline const char* to_string(SimplifyFunction f) { return enum_name(kSimplifyFunctionNames, f); }

/// Margin added to the numerically maximised corner errors of polygon viewcells.
inline constexpr double kPolygonMargin = 1e-9;

struct SimplifyOptions {
  SimplifyMethod method = SimplifyMethod::kVd;
  /// Θ in radians, in (0, π/2); 0 = none. vd: the proven bound (required
  /// unless a size target is given, then the error is only reported).
  double theta = 0;
  /// Stop at this many triangles (0 = as far as the other rules allow).
  size_t target_triangles = 0;
  /// vd, points and polygon viewcells: at most this many 4-way subdivisions of
  /// a piece before a collapse is refused as undecided.
  int max_subdivision = 3;
  /// vd with Θ: collapse in passes at Θ/2^(passes−1), ..., Θ/2, Θ, each in
  /// quadric order, so that the error budget spreads over the mesh. Default
  /// 1: on spot at 0.5° three passes gave 574 triangles against 572 in twice the time.
  int passes = 1;
  /// vd and qem: batched passes (default) or strict quadric order.
  CollapseOrder order = CollapseOrder::kBatched;
  /// meshopt: the target error relative to the mesh extent (its own unit).
  double meshopt_error = 1e-2;
  /// vd: the memory the simplification function may take. The pieces grow
  /// with every collapse (see docs/BENCHMARKS.md); when the next collapse
  /// would pass this, simplification stops there (the result is proven and
  /// `SimplifyStats::stopped_by_memory` says so). 0 = no limit.
  size_t max_mapping_bytes = 0;
  /// vd: return the whole simplification function in SimplifyResult::pieces (on the dragon at
  /// ratio 0.1, tens of millions of pieces: a caller that only wants the mesh and the vertex images
  /// says false). SimplifyStats::pieces and proven_error are computed either way.
  bool keep_pieces = true;
  /// vd with Θ: map each new piece by the orthogonal projection of its original points onto its
  /// triangle's plane when they all land inside it and that is proven (else the star projection).
  /// The star projections drift along the surface collapse after collapse; this map does not.
  bool closest_images = false;
  /// vd: the pieces of the simplification function, or only a bound per triangle (see "The bound
  /// function" above; not with closest_images).
  SimplifyFunction function = SimplifyFunction::kPieces;
  /// Progress ("simplify", in collapses) and cancellation; nullptr = none.
  const Progress* progress = nullptr;
};

/// How the collapses were decided (vd) and why the others were refused.
struct SimplifyStats {
  size_t input_triangles = 0, output_triangles = 0;
  size_t collapses = 0;
  size_t evaluated = 0;          ///< collapses tested (accepted + refused)
  size_t refused_topology = 0;   ///< link condition, locked vertices, degenerate result
  size_t refused_fold = 0;       ///< a triangle folds in the star's projection
  size_t refused_error = 0;      ///< proven (or, for planes, decided) to exceed Θ
  size_t refused_undecided = 0;  ///< no bound proved it within Θ
  /// Piece corners or pieces decided by each path (vd).
  size_t corners_double = 0;     ///< plane closed form, outside the margin
  size_t corners_exact = 0;      ///< plane: inside the margin, exact predicate
  size_t pieces_distance = 0;    ///< proven by the distance bound (planes: before their corners)
  size_t pieces_halfspace = 0;   ///< proven by a separating half-space
  size_t pieces_subdivided = 0;  ///< proven by corner errors + asin(δ/d), after subdivision
  size_t pieces_relaxed = 0;     ///< closest_images: new pieces mapped by the orthogonal projection
  size_t triangles_bounded = 0;  ///< function bound: new triangles proven by their displacement bound
  size_t pieces = 0;             ///< pieces of the final mapping
  bool reached_target = false;
  bool stopped_by_memory = false;  ///< vd: stopped at max_mapping_bytes
  size_t mapping_bytes = 0;        ///< vd: memory of the final mapping
  /// vd: the largest error bound over the final pieces (radians), NaN when
  /// nothing is proven (other methods, or no viewcell).
  double proven_error = std::numeric_limits<double>::quiet_NaN();
};

/// One piece of the simplification function: a convex polygon of the
/// original surface and its affine image on simplified triangle `triangle`.
struct MappedPiece {
  uint32_t original_triangle = 0;
  uint32_t triangle = 0;      ///< index into the output mesh's triangles
  std::vector<Vec3d> points;  ///< corners on the original surface
  std::vector<Vec3d> images;  ///< their images, on the output triangle
};

struct SimplifyResult {
  Mesh mesh;
  /// vd: the image of each input vertex (input order), on the output surface;
  /// empty for the other methods.
  std::vector<Vec3d> vertex_images;
  /// vd: the whole simplification function; empty for the other methods and for function bound.
  std::vector<MappedPiece> pieces;
  /// vd with function bound: per output triangle, R ≥ |f(p) − p| over the original points mapped onto it.
  std::vector<double> triangle_drift;
};

/// Simplifies `mesh` with `options.method`. `viewcell` is used by vd only
/// (and must then be non-empty). Errors: kInvalidArgument (no stopping rule,
/// Θ out of range, vd without a viewcell, non-finite coordinates, index out of
/// range, function bound with closest_images), kCancelled, kBadInput (openmesh: an import that
/// loses faces).
Result<SimplifyResult> simplify(const Mesh& mesh, const Viewcell3& viewcell, const SimplifyOptions& options,
                                SimplifyStats* stats = nullptr);

}  // namespace geom
