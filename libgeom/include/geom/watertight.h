#pragma once
/// Watertightness: diagnosis, repair and verification of triangle meshes, so
/// that they can be solid-voxelized (parity / XOR, thesis ch. 7 §3.4) and
/// tetrahedralized (TetGen PLC, tetrahedralize.h).
///
/// Watertight follows the thesis (after [NT03]): every connected region of
/// space separated by the surface has one in/out classification, i.e. the
/// parity of the crossings of every ray from a point is the same. Cracks
/// (holes), inner walls and intersecting shells break it; a nested shell
/// (a box inside a box) is watertight and bounds a cavity.
///
/// What "verified" means for an output (`VerifyReport::passed`): closed
/// (every edge used by exactly two triangles), 2-manifold (no non-manifold
/// vertex either), no degenerate triangle, consistently oriented and
/// oriented to bound a volume (the signed ray-crossing count, i.e. the
/// winding number, is 0 or 1 at every voxel centre along x, y and z and
/// equals the parity there; total volume > 0), no self-intersection (exact
/// predicates; vertices that coincide exactly count as shared), the three
/// axis-wise parity voxelizations agree, and TetGen tetrahedralizes it as a
/// PLC with the sum of tet volumes equal to the volume the outermost shells
/// enclose (TetGen, given no hole points, fills cavities; relative
/// difference <= 1e-6).
///
/// The parity voxelizer here (`parity_voxelize`) is a simple CPU reference:
/// one ray per column through the voxel centres, the column-triangle test
/// decided by exact 2D orientations with a symbolic perturbation of the
/// voxel centre (the same for every axis, so a column through a shared edge
/// or vertex of a closed surface crosses it exactly once and the three axes
/// agree on it), and the voxel-centre-versus-triangle decision by an exact
/// 3D orientation. It stays, although libvis has the slicemap voxelizer
/// (vis/slicemap.h): libgeom cannot depend on libvis (the layers are apps ->
/// libvis -> libgeom), and an implementation independent of the voxelizer
/// is what makes the three-axis check a check rather than the product
/// checking itself.
///
/// Robustness: every topological and geometric decision is an exact
/// predicate (CGAL Epick); the constructions (hole-filling vertices, alpha
/// wrap, surface extraction) are floating point.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "geom/diagnostics.h"
#include "geom/enum_names.h"
#include "geom/mesh.h"
#include "geom/progress.h"
#include "geom/status.h"

namespace geom {

/// A located defect: a kind ("boundary_loop", "non_manifold_edge",
/// "non_manifold_vertex", "degenerate_zero_area", "needle", "cap",
/// "duplicate_triangle", "inconsistent_edge", "self_intersection",
/// "voxel_disagreement") and a representative point. `element` is the
/// triangle (or vertex, for vertex kinds; first triangle for pairs) index,
/// `other` the second triangle of a pair (-1 otherwise); `size` the number of
/// edges of a boundary loop, of disagreeing voxels in a cluster, else 1.
struct DefectSite {
  std::string kind;
  Vec3d point{};
  int64_t element = -1;
  int64_t other = -1;
  size_t size = 1;
  /// How far the site reaches from `point` (input units): the largest
  /// distance to a vertex of the boundary loop, to a corner of the
  /// triangle(s), or about a cluster's half extent; 0 for a vertex.
  double radius = 0;
};

/// Three parity voxelizations of one grid, one per ray axis.
/// Voxel (i, j, k) has centre origin + ((i, j, k) + 0.5) * h; index
/// i + nx * (j + ny * k).
struct ParityVoxels {
  int nx = 0, ny = 0, nz = 0;
  Vec3d origin{};
  double h = 0;
  /// inside[a][v]: the number of crossings of the ray from v's centre in
  /// direction +axis a is odd.
  std::vector<uint8_t> inside[3];
  /// winding[a][v]: signed crossings along that ray (+1 for a triangle whose
  /// counter-clockwise normal points along +axis): the winding number for a
  /// closed surface, an estimate otherwise.
  std::vector<int16_t> winding[3];
  size_t size() const { return size_t(nx) * ny * nz; }
};

/// Voxelizes `mesh` on a grid with `resolution` voxels along the longest
/// side of the bounding box (padded by one voxel on each side), cubic
/// voxels. Errors: kInvalidArgument for resolution outside [1, 1024] or
/// non-finite coordinates; kBadInput for an empty mesh. O(T + columns
/// covered + voxels) per axis.
/// `shift` moves the grid by that fraction of a voxel along each axis (the
/// padding keeps the mesh inside for |shift| <= 0.5).
/// Every voxel centre x is classified as x + (e, e^2, e^3) for an
/// infinitesimal e (simulation of simplicity), along every axis, so a centre
/// exactly on a closed surface is classified the same way by all three.
Result<ParityVoxels> parity_voxelize(const Mesh& mesh, int resolution, double shift = 0);

/// The generalized winding number of the triangles at `q` (sum of signed
/// solid angles / 4 pi; Jacobson et al. 2013, with Van Oosterom and
/// Strackee's solid-angle formula): 1 inside a closed outward surface, 0
/// outside, a smooth value in between near holes. O(T); floating point.
/// Precondition: indices in range.
double generalized_winding_number(const Mesh& mesh, const Vec3d& q);

struct CheckOptions {
  /// Search self-intersections (CGAL box intersection + exact predicates).
  /// Default true.
  bool self_intersections = true;
  /// Grid of the three-axis voxel agreement check (voxels along the longest
  /// side); 0 skips it. Default 64.
  int voxel_resolution = 64;
  /// A non-zero-area triangle is a needle when longest / shortest edge
  /// exceeds this. Default 1e3.
  double needle_ratio = 1e3;
  /// A non-zero-area triangle is a cap when an angle exceeds this (radians).
  /// Default 179 degrees.
  double cap_angle = 3.12413936106985;
  /// Sites recorded per kind. Default 20.
  size_t max_sites_per_kind = 20;
  /// Reported at the start of each pass (topology, self-intersections,
  /// voxels); cancelling stops before the next one (kCancelled).
  const Progress* progress = nullptr;
};

struct WatertightReport {
  MeshDiagnostics diag;            ///< topology (diagnostics.h)
  size_t duplicate_vertices = 0;   ///< vertices at exactly the position of an earlier one
  size_t zero_area_triangles = 0;  ///< repeated index or exactly collinear corners
  size_t needle_triangles = 0;
  size_t cap_triangles = 0;
  bool inward = false;  ///< closed, oriented, negative volume
  bool self_intersections_checked = false;
  size_t self_intersecting_pairs = 0;
  int voxel_resolution = 0;        ///< 0 when not checked
  size_t voxel_disagreements = 0;  ///< voxels where the three axes do not agree
  size_t winding_violations = 0;   ///< voxels with a winding outside {0,1} or != parity on some axis
  std::vector<DefectSite> sites;
  /// Closed, 2-manifold, consistently oriented outward, no degenerate face,
  /// no self-intersection (when checked), voxels agree (when checked).
  bool watertight() const;
  /// Names of the defects present ("boundary_loops", ...), in report order.
  std::vector<std::string> defects() const;
};

/// Diagnoses `mesh`. Never fails (an empty mesh is reported as not closed);
/// kInternal only if a bridged library throws, kCancelled through
/// options.progress.
Result<WatertightReport> check_watertight(const Mesh& mesh, const CheckOptions& options = {});

struct VerifyOptions {
  bool tetgen = true;              ///< run TetGen (the costliest check). Default true.
  int voxel_resolution = 64;       ///< 0 skips the voxel checks. Default 64.
  double volume_tolerance = 1e-6;  ///< relative tet-volume vs mesh-volume tolerance
};

struct VerifyReport {
  bool closed = false, manifold = false, no_degenerate = false, oriented = false, outward = false;
  bool self_intersection_free = false;
  bool voxels_agree = false;  ///< true also when skipped (voxel_resolution == 0)
  bool tetgen_ok = false;     ///< true also when skipped
  bool tetgen_run = false;
  size_t tets = 0;
  double tet_volume = 0, mesh_volume = 0;
  /// What TetGen should mesh: the volume the outermost shells enclose
  /// (TetGen fills cavities, given no hole points).
  double tetgen_expected_volume = 0;
  std::string tetgen_message;
  size_t voxel_disagreements = 0, winding_violations = 0;
  double ms_self_intersections = 0, ms_voxels = 0, ms_tetgen = 0;  ///< time per check
  /// Checks not run because an earlier one failed (verification stopped early): their flags read
  /// false, and failures() names them apart.
  std::vector<std::string> not_run;
  bool passed() const {
    return closed && manifold && no_degenerate && oriented && outward && self_intersection_free && voxels_agree &&
           tetgen_ok;
  }
  /// Names of the failed checks, then "not run: …" for those after an early stop.
  std::vector<std::string> failures() const;
};

/// Runs every check of "verified" (see the top of this header).
Result<VerifyReport> verify_watertight(const Mesh& mesh, const VerifyOptions& options = {});

enum class RepairFallback {
  kOff,          ///< none: the repaired mesh is returned as it is
  kAuto,         ///< kArrangement, then kAlphaWrap where that fails too
  kArrangement,  ///< intersections remeshed exactly, pieces selected by winding number: keeps the input's
                 ///< triangles
  kAlphaWrap,    ///< CGAL alpha_wrap_3 of the (partly repaired) input
  kVote,         ///< majority vote of the three parity voxelizations, then surface extraction
  kWinding,      ///< winding-number field (signed crossings; exact generalized winding number where the rays disagree)
};
inline constexpr EnumName<RepairFallback> kRepairFallbackNames[] = {{RepairFallback::kOff, "off"},
                                                                    {RepairFallback::kAuto, "auto"},
                                                                    {RepairFallback::kArrangement, "arrangement"},
                                                                    {RepairFallback::kAlphaWrap, "alpha-wrap"},
                                                                    {RepairFallback::kVote, "vote"},
                                                                    {RepairFallback::kWinding, "winding"}};
inline Result<RepairFallback> parse_repair_fallback(std::string_view name) {
  return parse_enum(kRepairFallbackNames, name, "repair fallback");
}
inline const char* to_string(RepairFallback f) { return enum_name(kRepairFallbackNames, f); }

/// What the repair does with an open surface: boundary edges that are left
/// after the vertex merge and stitch_borders (holes, the open border of a
/// range scan or of a single-sided sheet).
enum class OpenSurfaces {
  kAuto,    ///< per open component: kShell where it is a sheet (see RepairOptions::open_surfaces), else kFill
  kShell,   ///< every open component becomes a thin closed shell (the sheet, an offset copy behind it, reversed,
            ///< and quads along the borders); holes left are filled as by kFill
  kFill,    ///< holes are filled (fill_holes_max_edges); what stays open goes to the fallback
  kRefuse,  ///< an open surface is not closed: the repair stops (RepairResult::open_surfaces.refused)
};
inline constexpr EnumName<OpenSurfaces> kOpenSurfacesNames[] = {{OpenSurfaces::kAuto, "auto"},
                                                                {OpenSurfaces::kShell, "shell"},
                                                                {OpenSurfaces::kFill, "fill"},
                                                                {OpenSurfaces::kRefuse, "refuse"}};
inline Result<OpenSurfaces> parse_open_surfaces(std::string_view name) {
  return parse_enum(kOpenSurfacesNames, name, "open-surface policy");
}
inline const char* to_string(OpenSurfaces p) { return enum_name(kOpenSurfacesNames, p); }

struct RepairOptions {
  /// Merge vertices closer than merge_tolerance * bounding-box diagonal
  /// (0 merges exactly equal positions only). Default on, 1e-9.
  bool merge_vertices = true;
  double merge_tolerance = 1e-9;
  /// Remove zero-area (exactly collinear or repeated-index) and duplicate
  /// triangles. Default on.
  bool remove_degenerate = true;
  /// CGAL repair_polygon_soup + orient_polygon_soup. Default on.
  bool soup_repair = true;
  /// CGAL stitch_borders. Default on.
  bool stitch = true;
  /// CGAL duplicate_non_manifold_vertices. Default on.
  bool split_non_manifold = true;
  /// Fill holes of at most this many edges (0: off). Default 1000; larger
  /// holes are refused (reported), never attempted.
  size_t fill_holes_max_edges = 1000;
  /// PMP::experimental::remove_self_intersections, stopped after
  /// self_intersection_time_limit_s; its result is kept only when no
  /// intersection remains, it opened no hole and it changed the surface
  /// area by at most self_intersection_max_area_change (relative). Default
  /// on, 5 s, 0.01.
  /// With a fallback (not kOff), it is not attempted on more than
  /// self_intersection_max_pairs intersecting pairs (0: no limit; default
  /// 64): on the bench meshes it resolved 4 and 13 pairs and none of 85 or
  /// more, where it spent up to its time limit for nothing.
  bool remove_self_intersections = true;
  double self_intersection_time_limit_s = 5;
  double self_intersection_max_area_change = 0.01;
  size_t self_intersection_max_pairs = 64;
  /// PMP::orient_to_bound_a_volume. Default on.
  bool orient = true;
  /// Open surfaces (boundary edges left after stitching). Default kAuto:
  /// a connected component is a sheet, and is shelled, when more than
  /// sheet_fraction of its area bounds nothing: at a probe point beside
  /// such a triangle the winding number of the rest of the surface, |w|, is
  /// below 1/4 (a flat sheet: 0; a closed surface, or one with holes: 1/2).
  /// Other open components keep today's hole filling. Default 1/2.
  OpenSurfaces open_surfaces = OpenSurfaces::kAuto;
  double sheet_fraction = 0.5;
  /// Shell thickness as a fraction of the bounding-box diagonal; 0 (the
  /// default) picks min(diag / 1000, half the median edge length of the
  /// open components): the offset side is that far from the input (the
  /// issue's 1e-3-of-the-diagonal fidelity bound), and an offset of half an
  /// edge folds only where the sheet bends on a radius under half an edge,
  /// finer than its sampling. Where the offset side would intersect the
  /// surface (the thickness exceeds the local feature size), the thickness
  /// is halved at the offending vertices, up to shell_max_halvings times; an
  /// intersection left after that is reported (OpenSurfacesReport) and left
  /// to the later steps and the fallback. Default 10 halvings (1/1024).
  double shell_thickness_relative = 0;
  int shell_max_halvings = 10;
  /// Located defects reported in RepairResult::sites (0: none). Default 100.
  size_t max_site_reports = 100;
  /// What to do when the repaired mesh fails verification. Default kAuto.
  RepairFallback fallback = RepairFallback::kAuto;
  /// Grid of the voxel fallbacks (voxels along the longest side). Default 128.
  int resolution = 128;
  /// Arrangement: the exact remeshing of the intersections stops after
  /// this many seconds (kResourceLimit; auto then goes on to the alpha
  /// wrap), and is not started for more than 2000 intersecting pairs per
  /// second of it (0.5 ms a pair; it took 1.5-6.5 ms on the bench meshes). Default 20.
  double arrangement_time_limit_s = 20;
  /// Alpha wrap: alpha and offset relative to the bounding-box diagonal;
  /// alpha 0 picks it from the input's scale (alpha_wrap_alpha below).
  /// Defaults 0 (auto) and 1/3000.
  double alpha_relative = 0;
  double offset_relative = 1.0 / 3000;
  /// Alpha wrap: at most this many output triangles (0: no cap). A wrap
  /// above it is redone with alpha scaled by sqrt(count / cap) * 1.2, up to
  /// 4 times. Default 200000.
  size_t max_triangles = 200000;
  /// Outputs farther from the input than this fraction of the diagonal
  /// (the larger one-sided sampled Hausdorff distance) fail
  /// (RepairResult::within_deviation); 0: no limit. Default 0: a filled
  /// hole or a removed inner wall is legitimately far from the input (a
  /// filled cube face: 0.29 of the diagonal), so no bound fits every mesh.
  double max_deviation = 0;
  /// Measure the two-sided Hausdorff distance to the input: every vertex
  /// plus `hausdorff_samples` area-weighted points per side (a sampled lower
  /// bound). Default true, 50000.
  bool hausdorff = true;
  size_t hausdorff_samples = 50000;
  VerifyOptions verify;
  const Progress* progress = nullptr;
};

/// One pipeline step as it ran.
struct RepairStep {
  std::string name;
  bool applied = false;  ///< it ran (not skipped: off, or nothing to do)
  bool changed = false;  ///< it modified the mesh
  std::string detail;
  double ms = 0;
  size_t vertices_after = 0, triangles_after = 0;
};

/// What the repair did at one located defect of the input
/// (RepairResult::sites).
struct SiteRepair {
  DefectSite site;
  /// "unchanged here", "rebuilt by <fallback>" or "changed by <steps>" (the
  /// steps that changed the mesh and treat this kind of defect).
  std::string action;
  /// Output triangles that are not input triangles (by their corner
  /// positions) and input triangles that are not in the output, within
  /// site.radius + twice the median input edge of site.point.
  size_t new_triangles = 0, removed_triangles = 0;
  /// The deviation there: the largest distance of those new triangles'
  /// vertices and centroids to the input, and of the removed ones' to the
  /// output (CGAL AABB tree, exact per query; at most 4000 points per site).
  double deviation = 0;
};

/// What the open-surface policy found and did (RepairOptions::open_surfaces).
struct OpenSurfacesReport {
  std::string policy = "auto";  ///< as asked
  /// "none" (nothing open), "fill", "shell", "shell+fill" (auto: some
  /// components each) or "refuse".
  std::string chosen = "none";
  std::string reason;          ///< why, in words
  size_t boundary_edges = 0;   ///< after the merge and stitching
  size_t open_components = 0;  ///< connected components with a boundary edge
  size_t shelled_components = 0;
  size_t shell_triangles = 0;      ///< triangles added (offset copy and border quads)
  double thickness = 0;            ///< asked (absolute, input units); 0 when nothing was shelled
  double min_thickness = 0;        ///< smallest after the local halvings
  size_t thinned_vertices = 0;     ///< offset vertices whose thickness was halved at least once
  size_t shell_intersections = 0;  ///< intersecting pairs with a shell triangle left after the halvings
  bool refused = false;            ///< kRefuse on an open surface: no closing step or fallback ran
};

struct RepairResult {
  Mesh mesh;  ///< the output (attributes carried through where faces survive)
  WatertightReport before;
  std::vector<RepairStep> steps;
  std::string fallback_used = "none";
  VerifyReport verify;
  double verify_ms = 0;
  std::optional<double> hausdorff_in_to_out, hausdorff_out_to_in;  ///< absolute, input units
  /// The larger Hausdorff distance is within max_deviation of the
  /// diagonal (true when not measured or not limited).
  bool within_deviation = true;
  /// Every fallback tried, in order, with why the next one ran.
  std::vector<std::string> fallback_attempts;
  std::optional<double> volume_before, volume_after;
  bool unchanged = false;  ///< no step changed anything: `mesh` is the input
  OpenSurfacesReport open_surfaces;
  /// Per located defect of `before` (its sites, up to
  /// RepairOptions::max_site_reports of them, in the diagnosis' order):
  /// what was done there and the deviation it caused. sites_total counts
  /// every defect by kind (the diagnosis locates at most 20 per kind).
  std::vector<SiteRepair> sites;
  size_t sites_total = 0;
  /// Input area kept: the area of the input triangles whose three corner
  /// positions are, bit for bit, those of an output triangle (orientation
  /// ignored: a reversed triangle is the same surface), over the area of
  /// every input triangle (duplicates and degenerate ones included; a
  /// duplicate counts as kept when its corners are in the output). 1 when
  /// the output is the input; near 0 after a rebuilding fallback.
  double input_area_kept = 1;
  /// Milliseconds of the input's diagnosis, of every verification together
  /// (the local steps' output and each fallback's; verify_ms is the last
  /// one alone), and of the measures of change (Hausdorff, input area kept,
  /// sites).
  double diagnose_ms = 0, verify_total_ms = 0, measure_ms = 0;
};

/// Diagnoses, repairs (the steps of RepairOptions, in that order), falls
/// back if asked, and verifies the result. Every component and nested shell
/// is kept. Attributes: per-vertex normals / uvs / colors follow a vertex
/// that survives (merged vertices take the first one's), per-corner ones
/// and material ids a triangle that survives (up to orientation); new
/// triangles take the material of a neighbour, new vertices the average of
/// their neighbours' attributes. A mesh that needs no step is returned
/// bit for bit. Errors: kBadInput for an empty mesh or non-finite
/// coordinates; kInvalidArgument for options out of range; kCancelled;
/// kInternal when a bridged library throws. A failed verification is not an
/// error: see result.verify.
Result<RepairResult> repair_watertight(const Mesh& mesh, const RepairOptions& options = {});

}  // namespace geom
