#pragma once
// Internals shared by the bitmask visibility files: the shaft, back-face
// culling, the influence region of a triangle on the receiver, the filtered
// orientation predicate, and the per-row kernels of the two methods.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "geom/mesh.h"
#include "geom/predicates.h"
#include "geom/vec.h"
#include "vis/bitmask.h"

namespace vis::detail {

using geom::cross;
using geom::dot;
using geom::sub;
using geom::Vec3d;
using Words = std::vector<uint64_t>;

struct Plane3 {
  Vec3d n{0, 0, 0};
  double d = 0;  ///< plane: n·x + d = 0; "outside" where n·x + d > 0
};

/// The convex hull of the source's corners and the receiver's corners
/// (lifted to the lowest and highest height of a height field) as facet
/// planes (outward normals), with the margin (world units) a triangle must clear.
struct Shaft {
  std::vector<Plane3> planes;
  double margin = 0;
};
Shaft make_shaft(const Patch& source, const Patch& receiver, const PairPoints& points);
/// True when all three vertices are outside one facet plane by more than the margin.
bool outside_shaft(const Shaft& shaft, const std::array<Vec3d, 3>& tri);

/// True when every source corner lies strictly in front of the triangle
/// (counter-clockwise front face) by more than `margin` (world units).
bool front_facing_for_source(const Patch& source, const std::array<Vec3d, 3>& tri, double margin);

/// Influence region on the receiver, in pixel coordinates (pixel (x, y)'s
/// centre at (x + 0.5, y + 0.5)): the convex hull of the projections of the
/// triangle (clipped to the receiver's side) from the source's corners onto
/// the receiver's plane lifted to the height field's lowest and highest
/// height, expanded by a margin above the rounding (on a height field the
/// texel's point moves along the normal between those two planes, and its
/// projection from a fixed point moves along a segment between the two
/// projections). `unbounded` when the projection is not defined for some
/// corner (the triangle reaches as far from the receiver as the source):
/// then the region is the whole receiver.
struct Region {
  bool empty = false;
  bool unbounded = false;
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;  ///< AABB (pixels), margin included
  std::vector<std::array<double, 2>> hull;        ///< counter-clockwise, pixels
  double margin = 0;                              ///< pixels, to add to the hull
};
/// one_sided: project from the source clipped to the closed back side of the
/// triangle's plane (grown by a margin) instead of the whole source.
Region influence_region(const Patch& source, const Patch& receiver, int width, int height, const PairPoints& points,
                        const std::array<Vec3d, 3>& tri, bool one_sided = false);

/// Texel columns [x0, x1] of row y whose centres may lie in the region
/// (x0 > x1 when none), clipped to [0, width).
void region_row(const Region& r, RegionBound bound, int y, int width, int& x0, int& x1);

/// Extent used for relative margins: the largest |coordinate| of the
/// patches' corners and edge vectors, and of the heights.
double patch_scale(const Patch& source, const Patch& receiver, const PairPoints& points);

// Shewchuk's orient3d bound is (7 + 56ε)ε times the permanent; 12ε covers it.
constexpr double kOrientErr = 12 * std::numeric_limits<double>::epsilon() / 2;

/// The oriented plane through p, q, r for the filtered sign of
/// ((q−p)×(r−p))·(s−p) = CGAL::orientation(p, q, r, s).
struct FilteredPlane {
  Vec3d p, q, r, n;
  std::array<double, 3> perm;  // |a_i b_j| + |a_j b_i| per component of n
  void set(const Vec3d& p_, const Vec3d& q_, const Vec3d& r_) {
    p = p_, q = q_, r = r_;
    const Vec3d a = sub(q, p), b = sub(r, p);
    n = cross(a, b);
    perm = {std::fabs(a[1] * b[2]) + std::fabs(a[2] * b[1]), std::fabs(a[2] * b[0]) + std::fabs(a[0] * b[2]),
            std::fabs(a[0] * b[1]) + std::fabs(a[1] * b[0])};
  }
  /// Error bound for points s with |s_k − p_k| ≤ cmax_k (computed in double).
  double bound(const std::array<double, 3>& cmax) const {
    return kOrientErr * (perm[0] * cmax[0] + perm[1] * cmax[1] + perm[2] * cmax[2]);
  }
  /// The double value whose sign is the orientation when it exceeds the bound.
  double value(const Vec3d& s) const { return n[0] * (s[0] - p[0]) + n[1] * (s[1] - p[1]) + n[2] * (s[2] - p[2]); }
  /// Sign, exact: the filtered value, else CGAL (counted in `fallbacks`).
  int sign(const Vec3d& s, double bnd, uint64_t& fallbacks) const {
    const double d = value(s);
    if (d > bnd) return 1;
    if (d < -bnd) return -1;
    ++fallbacks;
    return exact_sign(s);
  }
  /// CGAL::orientation(p, q, r, s), exactly.
  int exact_sign(const Vec3d& s) const { return geom::orient3d(p, q, r, s); }
};

/// A source cell of the exact method: the samples whose (u, v) fall in one
/// cell of a G × G grid, their exact (u, v) bounds, and their bits as
/// (word, bits) entries.
struct SampleCell {
  double ulo = 1, uhi = 0, vlo = 1, vhi = 0;
  uint32_t first = 0, count = 0;    ///< entries in Context::cell_words / cell_bits
  uint32_t sfirst = 0, scount = 0;  ///< samples in Context::cell_u / cell_v / cell_index
};

/// One triangle after culling.
struct Job {
  std::array<Vec3d, 3> v;
  Region region;
  FilteredPlane plane;
  std::array<double, 3> hv{};  ///< vertex heights above the source plane (receiver side positive, units |ns|)
  double hv_min = 0, hv_max = 0;
  std::array<double, 3> qv{};  ///< (V_k − C)·wv: the source v of the vertices' feet (kHough)
  /// Without decorrelation: the exact side of every sample w.r.t. the
  /// triangle's plane, uniform_side when all agree (0 = mixed, see masks).
  int uniform_side = 0;
  Words pos, neg, zero;
};

/// What every band reads: the problem, the samples and their cells.
struct Context {
  const VisibilityOptions* options = nullptr;
  const PairPoints* points = nullptr;
  Patch source;
  std::span<const SourceSample> samples;
  size_t N = 0;
  int words = 0;
  Words full;                            ///< the mask of all N samples
  std::vector<Vec3d> S;                  ///< sample points without offset
  std::array<double, 3> smin{}, smax{};  ///< bounds of every effective sample point
  Vec3d ns{0, 0, 1};                     ///< U × V of the source
  double nss = 1;                        ///< |ns|²
  double side = 1;                       ///< +1 or −1: the receiver's side of the source plane along ns
  double scale = 1;                      ///< patch_scale
  bool decorrelate = false;
  // kExact: the sample cells.
  int G = 1;
  std::vector<SampleCell> cells;
  std::vector<uint32_t> cell_words;
  std::vector<uint64_t> cell_bits;
  std::vector<double> cell_u, cell_v;  ///< the samples' (u, v), cell by cell (for branch-free loops)
  std::vector<uint32_t> cell_index;
  // kHough: the table, and per v-band of the source the words holding its
  // samples ([wlo, whi], wlo > whi when empty): a fragment touches only the
  // words of the bands its backprojection spans.
  const HoughTable* table = nullptr;
  static constexpr int kBands = 64;
  std::array<int, kBands> band_wlo{}, band_whi{};
  Vec3d wv{0, 0, 0};  ///< v(P) = (P − C)·wv on the source plane

  /// |s_k − p_k| bound for every effective sample point s.
  std::array<double, 3> cmax_from(const Vec3d& p) const {
    return {std::max(std::fabs(smin[0] - p[0]), std::fabs(smax[0] - p[0])),
            std::max(std::fabs(smin[1] - p[1]), std::fabs(smax[1] - p[1])),
            std::max(std::fabs(smin[2] - p[2]), std::fabs(smax[2] - p[2]))};
  }
  /// Height above the source plane, receiver side positive (units |ns|).
  double height(const Vec3d& p) const { return side * dot(ns, sub(p, source.corner)); }
  /// Whether the triangle lies well inside the open slab between the source
  /// plane and the plane through R parallel to it. Then a segment from a
  /// sample to R meets the triangle iff its line does, and the backprojection
  /// is the triangle of the three projected vertices.
  bool in_slab(const Job& j, double hr) const {
    return j.hv_min > std::max(slab_margin, 1e-6 * hr) && j.hv_max < hr * (1 - 1e-6) - slab_margin;
  }
  double slab_margin = 0;  ///< 1e-9·scale·|ns|: far above the rounding of any sample's height
  /// The decorrelation offset of texel (x, y) ((0, 0) when off).
  std::array<double, 2> offset(int x, int y) const {
    return decorrelate ? points->offset(x, y) : std::array<double, 2>{0, 0};
  }
};

/// Per-band counters (summed in band order).
struct BandStats {
  uint64_t region_texels = 0, early_out_fragments = 0, fragments = 0, backprojection_misses = 0, exact_fallbacks = 0;
  uint64_t fast_fragments = 0;
};

/// Whether the mask is full (every sample hidden).
inline bool is_full(const uint64_t* m, const Words& full) {
  uint64_t diff = 0;
  for (size_t w = 0; w < full.size(); ++w) diff |= m[w] ^ full[w];
  return diff == 0;
}

/// Whether texel mask `out` is evaluated: false (counted as an early-out)
/// when every sample is already hidden and early-out is on, else true
/// (counted as a fragment). Both kernels decide per fragment with it.
inline bool take_fragment(const Context& c, const uint64_t* out, BandStats& st) {
  if (c.options->early_out && is_full(out, c.full)) {
    ++st.early_out_fragments;
    return false;
  }
  ++st.fragments;
  return true;
}

/// One edge line of a Hough fragment: the samples p (normalized frame) with
/// nx·p_x + ny·p_y ≤ c, looked up in table texel (theta, r).
struct FragmentLine {
  double nx = 0, ny = 0, c = 0;
  int theta = 0, r = 0;
};
/// A Hough fragment: words [w0, w1] of the AND of its lines' masks are ORed
/// into the texel (nothing when w0 > w1); at most five lines (a triangle
/// clipped to the slab).
struct HoughFragment {
  bool slab = false;  ///< the slab fast path (lines straight from the edge functions)
  int w0 = 0, w1 = -1;
  int lines = 0;
  std::array<FragmentLine, 5> line;
};
/// The fragment of triangle j at texel (x, y) with the edge functions
/// evaluated at the texel (VisibilityOptions::stepped_rows = false): the one
/// definition the unstepped kernel, vis::HoughFragments and the GLSL share.
HoughFragment hough_fragment(const Context& c, const Job& j, int x, int y);
/// ORs the fragment's words into `out` (the texel's mask).
void apply_fragment(const Context& c, const HoughFragment& f, uint64_t* out);

/// Everything compute_hidden_samples sets up before the fragments: the
/// culled triangles with their regions, the context, the Hough table. Keeps
/// pointers to the samples and heights it was given; not movable (the
/// context points into it).
struct Prepared {
  Prepared() = default;
  Prepared(const Prepared&) = delete;
  Prepared& operator=(const Prepared&) = delete;
  VisibilityOptions options;
  std::unique_ptr<PairPoints> points;
  Patch grown;  ///< the source grown by the decorrelation offset (culling, regions)
  Context c;
  std::vector<Job> jobs;
  std::vector<uint32_t> job_triangle;  ///< the mesh triangle of each job
  std::unique_ptr<HoughTable> table;
  VisibilityStats st;  ///< the setup's counts (triangles, culling)
  uint64_t setup_fallbacks = 0;
};
/// Validates the arguments and sets up (errors as compute_hidden_samples).
geom::Status prepare(const geom::Mesh& mesh, const Patch& source, std::span<const SourceSample> samples,
                     const Patch& receiver, int width, int height, const VisibilityOptions& options, Prepared& out);

/// The kExact fragments of row y, texels [xa, xb], of one triangle.
void exact_row(const Context& c, const Job& j, int y, int xa, int xb, HiddenMap& map, BandStats& st);
/// The kHough fragments of row y, texels [xa, xb], of one triangle.
void hough_row(const Context& c, const Job& j, int y, int xa, int xb, HiddenMap& map, BandStats& st);

}  // namespace vis::detail
