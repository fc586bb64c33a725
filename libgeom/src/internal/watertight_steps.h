#pragma once
// Internals shared by the watertight*.cpp files: input validation, the
// helpers of the checks that the repair steps reuse, the mesh under repair
// with its provenance (for the attribute carry-over), and one function per
// repair step over the state that repair_watertight carries between them.

#include <algorithm>
#include <array>
#include <cstdint>
#include <map>
#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"
#include "geom/watertight.h"
#include "internal/repair_bridge.h"

namespace geom::detail {

// --- watertight_check.cpp ---

/// kBadInput for a non-finite coordinate or an index out of range.
Status check_input(const Mesh& m);
/// Repeated index or exactly collinear corners.
bool zero_area(const Mesh& m, const Tri& t);
/// geom::verify_watertight; with until_failure, the checks after the first
/// stage that fails (topology, self-intersections, voxels, TetGen) are not
/// run and count as failed (TetGen's message says so).
Result<VerifyReport> verify_watertight(const Mesh& mesh, const VerifyOptions& o, bool until_failure);

inline uint64_t edge_key(uint32_t a, uint32_t b) { return (uint64_t(std::min(a, b)) << 32) | std::max(a, b); }
inline Soup to_soup(const Mesh& m) { return Soup{m.positions, m.triangles}; }

// --- watertight_merge.cpp ---

/// Merges vertices within `tol` (absolute) of each other, transitively
/// (grid hashing with cell size tol). Returns rep: vertex -> representative
/// (the smallest index of its cluster).
std::vector<int64_t> merge_close(const std::vector<Vec3d>& p, double tol);

// --- watertight_attributes.cpp ---

/// The mesh being repaired, with where each vertex and triangle came from in
/// the input (-1: created by a step).
struct Work {
  std::vector<Vec3d> pts;
  std::vector<Tri> tris;
  std::vector<int64_t> vsrc, tsrc;
};

/// Sorted representative triple -> input triangle.
using TriOf = std::map<std::array<int64_t, 3>, int64_t>;

/// The input as a Work: every vertex and triangle its own source.
Work start_work(const Mesh& in);
/// The input triangles by their (merged) vertices, `rep` as merge_close's.
TriOf index_triangles(const Mesh& in, const std::vector<int64_t>& rep);
/// Replaces `w` by the result `s` of a CGAL step: vertices are traced back by
/// exact position, triangles by their set of traced vertices.
void adopt(Work& w, Soup&& s, const TriOf& tri_of);
Mesh work_mesh(const Work& w);
/// Drops unreferenced vertices.
void compact(Work& w);
/// The output mesh: w's geometry with the input's attributes carried over.
Mesh build_output(const Mesh& in, const Work& w, const std::vector<int64_t>& rep);

// --- watertight_steps.cpp, watertight_fallback.cpp ---

/// What repair_watertight carries from one step to the next.
struct RepairState {
  RepairState(const Mesh& in, const RepairOptions& options, bool needed);

  const Mesh& input;
  const RepairOptions& o;
  const double diag;  ///< bounding-box diagonal of the input
  const bool needed;  ///< the input failed a check: the steps may run
  Work w;
  std::vector<int64_t> rep;  ///< input vertex -> the representative it was merged into
  TriOf tri_of;
  /// A polygon mesh for CGAL (set after repair_and_orient_soup): the
  /// halfedge steps need it.
  bool is_mesh = false;
  /// Self-intersecting pairs found before remove_self_intersections;
  /// si_left is the count on the current mesh when si_known.
  size_t si = 0, si_left = 0;
  bool si_known = false;
  bool any_change = false;
  /// The open-surface policy's findings (watertight_shell.cpp).
  OpenSurfacesReport os;

  bool cancelled() const { return o.progress && o.progress->cancelled(); }
  MeshDiagnostics diagnose_work() const { return diagnose(work_mesh(w)); }
};

using StepFn = Status (*)(RepairState&, RepairStep&);

// Each step fills s.applied, s.changed and s.detail; the runner the rest.
Status merge_vertices(RepairState& st, RepairStep& s);
Status remove_degenerate(RepairState& st, RepairStep& s);
Status repair_and_orient_soup(RepairState& st, RepairStep& s);
/// A polygon mesh for CGAL: each directed edge at most once (so each
/// undirected edge at most twice); manifold vertices are not required.
bool is_polygon_mesh(const std::vector<Tri>& tris);
Status stitch_borders(RepairState& st, RepairStep& s);
Status split_non_manifold(RepairState& st, RepairStep& s);
/// The open-surface policy (RepairOptions::open_surfaces) on the boundary
/// edges left after stitching: classifies the open components, shells the
/// chosen ones (watertight_shell.cpp) or marks the repair refused.
/// Precondition for shelling: st.is_mesh and no non-manifold vertex (else
/// it says so and leaves the components to hole filling).
Status open_surfaces(RepairState& st, RepairStep& s);
Status fill_holes(RepairState& st, RepairStep& s);
/// Sets st.si (and si_known, si_left) when the self-intersection step is on.
Status count_self_intersections(RepairState& st);
Status remove_self_intersections(RepairState& st, RepairStep& s);
Status orient_outward(RepairState& st, RepairStep& s);
/// The fallback `method` (not kOff or kAuto) applied to `base` (the output
/// of the local steps, st.w); the surface goes to `out`.
Status run_fallback(const RepairState& st, RepairFallback method, const Mesh& base, RepairStep& s, Mesh* out);

// --- watertight_sites.cpp ---

/// Fills res.sites and res.sites_total from res.before, res.mesh and
/// res.steps (call last).
Status report_sites(const Mesh& input, const RepairOptions& o, RepairResult& res);
/// Per triangle of `a`: whether its three corner positions (bit for bit, in
/// any order) are those of a triangle of `b`.
std::vector<char> triangles_found_in(const Mesh& a, const Mesh& b);
/// RepairResult::input_area_kept of `output` against `input` (1 for an
/// input of zero area).
double input_area_kept(const Mesh& input, const Mesh& output);

// --- watertight_arrangement.cpp ---

struct ArrangementStats {
  size_t pieces = 0;   ///< triangles after the exact remeshing
  size_t snapped = 0;  ///< points snapped to another within TetGen's tolerance (1e-8 of the box)
  size_t kept = 0, flipped = 0;
  size_t dropped_inside = 0, dropped_outside = 0, dropped_coincident = 0, dropped_degenerate = 0;
  size_t probed = 0;          ///< pieces whose winding numbers were probed (the rest took their patch's vote)
  size_t overruled = 0;       ///< probed pieces decided by their patch's vote against their own probes
  size_t dropped_debris = 0;  ///< pieces of open components under 1e-3 of the area
  size_t dropped_sheet = 0;   ///< pieces that bound nothing (both sides near 1/2: open sheets)
  double sheet_area = 0;      ///< their area over the pieces' total area
  /// The area dropped as outside beside winding <= -1/2 (parts of inward orientation: an inverted or
  /// double-sided part that the selection would lose), over the pieces' total area.
  double negative_area = 0;
  size_t hole_pieces = 0;   ///< dropped pieces taken back to close the selection's holes
  size_t dropped_fins = 0;  ///< selected pieces dropped again: fins on edges that three pieces use
};
/// Mends a selection of arrangement pieces where probe errors near nearly coincident intersection curves left it
/// open or non-manifold, with the pieces themselves (exact, so nothing new crosses, unlike a hole filling's new
/// triangles around a sliver hole). `tri`: every piece; `area`: 0 for a degenerate one (never taken); `emit`: 1 / -1
/// for a selected piece (as in `tri` / reversed), 0 for a dropped one, updated in place:
/// - a selected fin (on an edge that three or five selected pieces use) is dropped when that mends more of its
///   edges (to one use each way, or none) than it opens; a piece without such an edge stays, so a hole never grows;
/// - a dropped piece across a boundary edge, oriented against it, is taken back when its edges close more boundary
///   edges than they open (never an edge used three times or twice the same way); a piece with the corners of a
///   selected one is never taken, and a piece changes at most twice (taken back, then dropped as a fin).
/// Repeated until nothing changes. `taken_back`, `fins`: how many of each.
void mend_selection(const std::vector<Tri>& tri, const std::vector<double>& area, std::vector<int>& emit,
                    size_t* taken_back, size_t* fins);
/// Of the remeshed pieces (`source`: their input triangles), those with a
/// winding number >= 3/4 on one side and <= 1/4 on the other (one vote per
/// patch between intersection curves: its 16 largest pieces, all of them where those disagree), oriented with the
/// higher winding behind them; coincident pieces cancel in pairs of opposite orientation; then mended with the
/// arrangement's own pieces (fins on odd edges dropped, dropped pieces that close boundary edges taken back);
/// small open debris goes. Points welded by exact position, then those within 1e-8 of the bounding box's diagonal
/// (TetGen's tolerance).
Status arrangement_select(const Soup& refined, const std::vector<uint32_t>& source, ArrangementStats* stats, Soup* out,
                          std::vector<uint32_t>* out_source);

}  // namespace geom::detail
