#pragma once
/// Billboard clouds: a mesh replaced by a few planes, each face projected on
/// one of them (Décoret, Durand, Sillion, Dorsey 2003), and the
/// view-dependent variant of thesis ch. 5 §5.1, where a face may go on a
/// plane only if its projection is proven within Θ from every viewpoint of a
/// viewcell (the validity regions of geom/validity.h).
///
/// Plane space. A plane is (θ, φ, ρ): unit normal n = (cos φ cos θ,
/// cos φ sin θ, sin φ) with θ ∈ [0, 2π), φ ∈ [−π/2, π/2], and ρ ∈ [0, R] its
/// distance from the centre O of the bounding sphere (radius R, the centre
/// and half diagonal of the bounding box): {X : ⟨X − O, n⟩ = ρ}. Every plane
/// within the sphere has one such (n, ρ) (two when ρ = 0). The space is cut
/// into `bins` uniform bins.
///
/// The mapping. A face assigned to a plane is moved by the orthogonal
/// projection onto it: X ↦ X − (⟨X − O, n⟩ − ρ)·n. It is affine, so the
/// image of the face is the triangle of the projected vertices.
///
/// Validity of a plane for a face.
///  - kOriginal: every vertex within ε of the plane (ε = epsilon·R).
///  - kViewDependent: every point of the face has its projection inside its
///    validity region for the viewcell and Θ. Decided by the same proof as
///    `simplify --method vd` (simplify.h "The decision"): for plane and
///    half-space viewcells the viewcell is invariant under the homotheties
///    centred on its plane, so the region of a point at height h is M + h·K
///    with K convex and an affine piece whose corners are valid is valid
///    everywhere: the three vertex moves are decided (closed form outside a
///    1e-7 relative margin of Θ, `is_valid_exact` inside it). Points and
///    polygons: a certified bound — distance bound asin(|MS|/d), then a
///    separating half-space decided as above, then the vertices' errors plus
///    asin(δ/d) terms over up to 3 levels of 4-way subdivision; a face none
///    of them proves is refused (counted as undecided). `BillboardStats` says
///    which path decided each assigned face.
///
/// Density (the greedy criterion). For a face F and a bin, the valid ρ range
/// is computed per direction d of the bin (its four corners, its centre, and
/// ±n_F when they fall inside): ρ ∈ [max_v(⟨OM_v, d⟩ − t⁻_v(d)),
/// min_v(⟨OM_v, d⟩ + t⁺_v(d))] (max of the vertices' minima, min of their
/// maxima) with t± = ε for the original and, for the view-dependent method,
/// the validity extents of the vertex along ±d. The bin's range is the hull
/// of its directions' non-empty ranges. F adds area·|⟨n_F, n_bin⟩| to each ρ
/// bin its range meets, times the covered fraction of the bin, and a penalty
/// of `penalty_weight` times the same for the ρ bins in [ρmin − ε, ρmin)
/// (the planes that just miss it). Extents for the density: planes and
/// half-spaces h·k(⟨d, n⟩) from a table of the canonical extent function k
/// (the homothety above); points |VM|·k_point(angle); polygons and closed
/// polyhedra: the half-space that contains the viewcell and is farthest from
/// the vertex along (vertex − viewcell centroid), an inner approximation.
/// Densities are summed in 64-bit fixed point, so removing a face's
/// contribution is exact and the result does not depend on threads.
///
/// Greedy selection. The densest bin; then `refine_levels` times: its 3×3×3
/// neighbourhood split in two along each axis (6×6×6 sub-bins) is filled
/// with the remaining faces that met it at the level before (level 0: whose
/// range met one of the 3×3 (θ, φ) bins around it in the first density and
/// whose ranges at those bins' corner and centre directions meet its ρ span),
/// and the densest sub-bin taken,
/// until the plane at the centre of the current bin is valid for every face
/// counted in it. The centre plane and the least-squares plane of those faces
/// (area-weighted vertices) are then both tested against the remaining faces
/// whose first density met the 3×3 (θ, φ) bins around the plane's direction
/// (a face's own normal always has a valid plane, so a face valid for a
/// direction farther than a bin from it has a wide validity cone that the
/// bins' samples see; one the bins miss is only assigned later), and the one
/// whose valid faces have the larger area wins (the least-squares plane on
/// ties); those faces are assigned to it and their density removed. If neither plane is valid
/// for any face, the largest remaining face gets its own plane (identity
/// move, error 0). Repeats until every face is assigned or `max_planes` is
/// reached; faces left then are kept as triangles.
///
/// Billboard. The minimal-area rectangle containing the projections of its
/// faces' vertices (CGAL convex_hull_2 + min_rectangle_2, rotating calipers).

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "geom/enum_names.h"
#include "geom/mesh.h"
#include "geom/progress.h"
#include "geom/status.h"
#include "geom/validity.h"

namespace geom {

enum class BillboardMethod {
  kOriginal,       ///< Décoret et al. 2003: every vertex within ε of its plane
  kViewDependent,  ///< thesis ch. 5 §5.1: every projection proven within Θ from the viewcell
};
inline constexpr EnumName<BillboardMethod> kBillboardMethodNames[] = {{BillboardMethod::kOriginal, "original"},
                                                                      {BillboardMethod::kViewDependent, "vd"}};
inline const char* to_string(BillboardMethod m) { return enum_name(kBillboardMethodNames, m); }

struct BillboardOptions {
  BillboardMethod method = BillboardMethod::kOriginal;
  /// kOriginal: ε relative to the bounding-sphere radius R, > 0.
  double epsilon = 0.01;
  /// kViewDependent: Θ in radians, in (0, π/2).
  double theta = 0;
  /// Bins along θ (over 2π), φ (over π) and ρ (over R), each ≥ 2.
  std::array<int, 3> bins{32, 16, 32};
  /// Stop after this many planes (0: until every face is assigned); the
  /// faces left are kept as triangles.
  size_t max_planes = 0;
  /// Weight of the penalty of planes that just miss a face. Negative: the
  /// method's default, 10 for kOriginal (Décoret et al.) and 0 for
  /// kViewDependent (the thesis: "of no use for our purposes"); its ρ band
  /// is ε wide (kViewDependent: the bin's ρ width).
  double penalty_weight = -1;
  /// Refinement levels of the densest bin, each halving it, in [0, 20]. On
  /// the generated 4200-triangle city at 0.1° (half-space 10 units away):
  /// 580, 466, 415, 393, 389 planes at 3, 7, 10, 14, 17 levels, at about the
  /// same time (fewer planes to find).
  int refine_levels = 14;
  /// kViewDependent, points and polygons: 4-way subdivisions of a face
  /// before it is refused as undecided, in [0, 8].
  int max_subdivision = 3;
  /// Progress ("bbc", in assigned faces) and cancellation; nullptr = none.
  const Progress* progress = nullptr;
};

/// How a face came to be assigned (the path that proved it, vd).
enum class BillboardDecision : uint8_t {
  kEpsilon,      ///< kOriginal: every vertex within ε
  kIdentity,     ///< the face's own plane: not moved (error 0)
  kPlaneDouble,  ///< plane / half-space: the vertices decided by the closed form
  kPlaneExact,   ///< plane / half-space: a vertex inside the margin, decided by the exact predicate
  kDistance,     ///< points / polygons: the distance bound
  kHalfspace,    ///< points / polygons: a separating half-space
  kSubdivided,   ///< points / polygons: vertex errors + asin(δ/d), after subdivision
};

struct Billboard {
  Vec3d normal{0, 0, 1};                 ///< unit; oriented along the faces' area-weighted normal
  double offset = 0;                     ///< the plane {X : ⟨X, normal⟩ = offset} (world coordinates)
  std::vector<uint32_t> faces;           ///< input triangles projected on it
  std::array<Vec3d, 4> quad{};           ///< the minimal rectangle, counter-clockwise about `normal`
  double quad_area = 0, faces_area = 0;  ///< the rectangle's, and the sum of the faces' own areas
  enum class Origin : uint8_t { kCentre, kFit, kFace } origin = Origin::kCentre;  ///< which candidate plane it is
};

struct BillboardStats {
  size_t input_triangles = 0;
  size_t assigned = 0, kept = 0;  ///< faces on billboards / left as triangles (max_planes)
  size_t planes = 0;
  size_t from_centre = 0, from_fit = 0, from_face = 0;  ///< planes by Billboard::Origin
  Vec3d centre{0, 0, 0};
  double radius = 0;       ///< R, the bounding-sphere radius
  double epsilon_abs = 0;  ///< kOriginal: ε·R
  /// The largest distance of an assigned face's vertex to its plane (the ε
  /// achieved, in the input's units).
  double max_distance = 0;
  /// Assigned faces by decision path (index: BillboardDecision).
  std::array<size_t, 7> decisions{};
  /// kViewDependent: face-plane tests run, refused as invalid, refused as
  /// undecided (no bound proved them, though they may be valid).
  size_t tests = 0, refused_invalid = 0, refused_undecided = 0;
  double density_ms = 0, select_ms = 0, quad_ms = 0;  ///< the stages' times
};

struct BillboardCloud {
  std::vector<Billboard> billboards;
  /// Per input triangle: its billboard, or −1 when kept as a triangle.
  std::vector<int32_t> face_billboard;
  /// Per input triangle: how it was decided (meaningful when assigned).
  std::vector<BillboardDecision> face_decision;
};

/// Builds the billboard cloud of `mesh`. `viewcell` is used by
/// kViewDependent only (and must then be non-empty). Errors:
/// kInvalidArgument (options out of range, vd without a viewcell,
/// non-finite coordinates, index out of range, no triangle), kCancelled.
Result<BillboardCloud> billboard_cloud(const Mesh& mesh, const Viewcell3& viewcell, const BillboardOptions& options,
                                       BillboardStats* stats = nullptr);

/// The image of `p` under the projection onto `b`'s plane.
Vec3d project_on_billboard(const Billboard& b, const Vec3d& p);

/// The output mesh: per billboard its quad as two triangles (uvs (0,0),
/// (1,0), (1,1), (0,1), normals the plane's) with one material of a flat
/// colour: the area-weighted mean of its faces' material base colours times
/// their vertex colours when the input has any, else a distinct hue per
/// billboard. Kept faces follow as they are, with their own materials.
Mesh billboard_mesh(const Mesh& mesh, const BillboardCloud& cloud);

/// The minimal-area rectangle containing `points` (counter-clockwise; a
/// degenerate one for fewer than three affinely independent points).
std::array<Vec2d, 4> min_area_rectangle(const std::vector<Vec2d>& points);

}  // namespace geom
