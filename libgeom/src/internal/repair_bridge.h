#pragma once
// The CGAL side of geom::repair_watertight / check_watertight (watertight.h):
// plain index soups in and out, so that CGAL types stay in the
// repair_*.cpp files. Every function catches CGAL's exceptions and returns a
// Status; none prints.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"

namespace geom::detail {

/// Positions plus triangles; no attributes (watertight_attributes.cpp carries those).
struct Soup {
  std::vector<Vec3d> points;
  std::vector<Tri> tris;
};

// --- repair_soup.cpp (repair_polygon_soup, orient_polygon_soup, stitching,
// non-manifold vertices, orient_to_bound_a_volume) ---

/// CGAL repair_polygon_soup (exact duplicate points merged, degenerate and
/// duplicate polygons and isolated points removed) then orient_polygon_soup
/// (points duplicated where the soup cannot be oriented consistently
/// otherwise: non-manifold edges and vertices). `detail` says what changed.
Status soup_repair_and_orient(Soup& soup, bool* changed, std::string* detail);

/// Converts to a halfedge mesh (the soup must be a polygon mesh: call
/// soup_repair_and_orient first), stitch_borders. Returns the number of
/// halfedge pairs stitched.
Result<size_t> stitch_soup_borders(Soup& soup);

/// duplicate_non_manifold_vertices; returns how many vertices were split.
Result<size_t> split_non_manifold_vertices(Soup& soup);

/// orient_to_bound_a_volume (nested shells alternate orientation, the
/// outermost points outwards). Precondition: closed and not
/// self-intersecting (kCheckFailed otherwise). `changed`: faces flipped.
Status orient_soup_to_bound_volume(Soup& soup, bool* changed);

// --- repair_selfint.cpp ---

/// Pairs of triangles that intersect (CGAL self_intersections on the soup as
/// a triangle set, exact predicates; triangles sharing a vertex or an edge
/// intersect only if they overlap beyond it). At most `max_pairs` returned,
/// `total` gets the full count.
Result<std::vector<std::pair<uint32_t, uint32_t>>> soup_self_intersections(const Soup& soup, size_t max_pairs,
                                                                           size_t* total);

/// While one is alive on this thread, soup_self_intersections remembers its last few soups (by the
/// corner positions of their triangles in order, bit for bit: all its answer depends on) and answers
/// a repeated test from memory with the same pairs and total. repair_watertight holds one: its
/// diagnosis, local steps, fallbacks and verifications test the same surface up to four times.
class SelfIntersectionMemo {
 public:
  SelfIntersectionMemo();
  ~SelfIntersectionMemo();  ///< the outermost one forgets the soups
  SelfIntersectionMemo(const SelfIntersectionMemo&) = delete;
  SelfIntersectionMemo& operator=(const SelfIntersectionMemo&) = delete;
  /// Tests answered from memory on this thread so far.
  static size_t hits();
};

/// The intersecting pairs (f, g), f > g, of which f or g is in `tested`
/// (tested against every triangle of the soup, as soup_self_intersections
/// decides a pair). Each pair once, sorted.
Result<std::vector<std::pair<uint32_t, uint32_t>>> soup_intersections_of(const Soup& soup,
                                                                         const std::vector<uint32_t>& tested);

/// PMP::experimental::remove_self_intersections on the (polygon-mesh) soup,
/// stopped (through its visitor) after `time_limit_s` seconds. `resolved` is
/// true when CGAL reports success and no intersection remains.
Status remove_soup_self_intersections(Soup& soup, double time_limit_s, bool* resolved, std::string* detail);

// --- repair_holes.cpp ---

struct HoleFillStats {
  size_t holes = 0;    ///< border cycles found
  size_t filled = 0;   ///< cycles triangulated
  size_t refused = 0;  ///< cycles longer than max_edges (left open)
  size_t failed = 0;   ///< cycles CGAL could not triangulate
  size_t sheets = 0;   ///< cycles that are the whole border of a sheet without interior vertices (skipped)
  size_t largest_refused = 0;
  size_t new_vertices = 0;
  size_t new_triangles = 0;
  bool faired = false;  ///< fairing available (needs Eigen in this build)
};
/// triangulate_refine_and_fair_hole (or triangulate_and_refine_hole where
/// this build has no Eigen) on every border cycle of at most `max_edges`
/// edges. New triangles are appended after the old ones, whose indices stay.
Result<HoleFillStats> fill_soup_holes(Soup& soup, size_t max_edges);

// --- repair_arrangement.cpp ---

/// Every triangle of `pairs` (soup_self_intersections' output) split along
/// its intersections with the others (exact constructions, constrained
/// Delaunay in its plane), so that no two triangles of the result cross in
/// their interiors up to the rounding of the new points to double. New
/// points are appended per triangle (weld them by position); the input's
/// points keep their indices. `source[i]`: the input triangle of piece i.
/// kResourceLimit once `time_limit_s` seconds have passed.
Result<Soup> remesh_intersections(const Soup& soup, const std::vector<std::pair<uint32_t, uint32_t>>& pairs,
                                  std::vector<uint32_t>* source, double time_limit_s);

// --- repair_wrap.cpp ---

/// CGAL 3D alpha wrapping (alpha_wrap_3) of the triangles as a soup. `alpha`
/// and `offset` are absolute lengths.
Result<Soup> alpha_wrap_soup(const Soup& soup, double alpha, double offset);

/// The distance of each point to the triangles of `target` (CGAL AABB
/// tree, exact per query; degenerate triangles skipped). kInvalidArgument
/// when target has no non-degenerate triangle.
Result<std::vector<double>> point_distances(const Soup& target, const std::vector<Vec3d>& points);

/// One-sided sampled Hausdorff distance from `a` to `b`: the largest
/// distance to b's triangles (CGAL AABB tree, exact distance per query) over
/// every vertex of `a` and `samples` points spread over a's triangles in
/// proportion to area (fixed seed). A lower bound of the true distance; the
/// soups are triangle sets (need not be meshes).
/// `in_b` (optional, one per triangle of a): the triangle is also one of b
/// (the same corner positions): its samples and corners lie on b, at
/// distance 0, and are not queried (they are still drawn, so that the other
/// triangles' samples do not move).
Result<double> hausdorff_one_sided(const Soup& a, const Soup& b, size_t samples,
                                   const std::vector<char>* in_b = nullptr);

}  // namespace geom::detail
