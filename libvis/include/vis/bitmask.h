#pragma once
/// Bitmask visibility sampling between two planar patches (thesis ch. 12).
///
/// A source parallelogram S carries N samples S_i; a receiver parallelogram
/// R is sampled at the texel centres R_j of a W × H map; occluding triangles
/// T_k lie anywhere. For every texel the hidden-samples mask
///   B_j = { i : the closed segment [S_i, R_j] meets some closed triangle T_k }
/// (eq. 12.1) is computed triangle at a time (§3.1): per triangle its
/// influence region on the receiver (eq. 12.3), per texel of the region the
/// samples inside the triangle's backprojection onto the source (§3.3-3.4),
/// OR-accumulated (§3.5). Triangles whose three vertices are collinear (zero
/// area) are ignored: they hide nothing of positive measure, and Embree
/// reports no hit on them either.
///
/// Points. Sample i with source parameters (u, v) ∈ [0, 1]² is the double
/// point S_i = (corner + u·U) + v·V (each operation one IEEE double
/// operation, componentwise); texel (x, y) is R_j = (corner + ((x+0.5)/W)·U)
/// + ((y+0.5)/H)·V (SPEC.md). The answers are about these double points.
///
/// Methods.
///  - kExact: decided exactly for the double inputs. "Segment [S, R] meets
///    triangle ABC" is decided with the orientation predicates
///    orient(A,B,C,S), orient(A,B,C,R) (which sides of the triangle's plane)
///    and orient(S,R,A,B), orient(S,R,B,C), orient(S,R,C,A) (which side of
///    the backprojected edges: the plane through R and an edge meets the
///    source plane in the edge's backprojection), each evaluated in double
///    with a static error bound and, when the bound cannot decide the sign,
///    by CGAL's exact Epick orientation; a segment lying in the triangle's
///    plane is decided by CGAL::do_intersect (Epick, exact predicates). The
///    influence regions and culling rules only discard pairs provably far
///    (by a margin above the rounding of the sample points) from every
///    segment, so the result equals the brute-force exact answer.
///  - kHough: the thesis' lookup: the triangle (clipped to the slab between
///    the source plane and R's parallel plane) is backprojected from R onto
///    the source in doubles, oriented counter-clockwise, each edge's
///    supporting line mapped to Hough coordinates (θ, r) in the normalized
///    source frame (u − ½, v − ½), and the masks of the table texels nearest
///    to (θ, r) (repeat in θ, clamp in r) are ANDed. Approximate by design;
///    `check` reports its disagreement rate.
///
/// Threads: the receiver is processed in bands of rows in parallel (TBB);
/// the result and every count are identical for any thread count.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "geom/enum_names.h"
#include "geom/mesh.h"
#include "geom/progress.h"
#include "geom/status.h"

namespace vis {

/// A parallelogram: the points corner + s·u + t·v, (s, t) ∈ [0, 1]².
struct Patch {
  geom::Vec3d corner{0, 0, 0};
  geom::Vec3d u{1, 0, 0};
  geom::Vec3d v{0, 1, 0};
  /// The double point (corner + s·u) + t·v.
  geom::Vec3d at(double s, double t) const {
    return {(corner[0] + s * u[0]) + t * v[0], (corner[1] + s * u[1]) + t * v[1], (corner[2] + s * u[2]) + t * v[2]};
  }
};

/// A source sample in the source's (u, v) parameters.
using SourceSample = std::array<double, 2>;

enum class SamplePattern { kGrid, kJitter, kPoisson };
inline constexpr geom::EnumName<SamplePattern> kSamplePatternNames[] = {
    {SamplePattern::kGrid, "grid"}, {SamplePattern::kJitter, "jitter"}, {SamplePattern::kPoisson, "poisson"}};
inline geom::Result<SamplePattern> parse_sample_pattern(std::string_view name) {
  return geom::parse_enum(kSamplePatternNames, name, "sample pattern");
}
inline const char* to_string(SamplePattern p) { return geom::enum_name(kSamplePatternNames, p); }

/// Source samples in (u, v) ∈ [0, 1]².
///  - kGrid: N = n² (else kInvalidArgument); sample (a, b) at ((a+0.5)/n,
///    (b+0.5)/n) with index b·n + a (SPEC.md).
///  - kJitter: N = n²; sample b·n + a uniformly random in cell (a, b).
///  - kPoisson: N samples by dart throwing with a minimum distance that
///    shrinks by 1% after every 30·N rejected darts (always terminates).
/// Deterministic for a given seed (std::mt19937_64). N in [1, 2^20].
geom::Result<std::vector<SourceSample>> make_source_samples(SamplePattern pattern, int n, uint64_t seed);

/// Reads samples from a text file: one "u v" per line, '#' comments and
/// blank lines ignored; each value in [0, 1]. Errors name the file and line.
geom::Result<std::vector<SourceSample>> read_source_samples(const std::string& path);

/// Hidden-samples map: words per texel = ceil(N / 64); layout (H, W, words)
/// row-major, bit i % 64 of word i / 64 set iff sample i is hidden.
struct HiddenMap {
  int width = 0, height = 0, words = 0, num_samples = 0;
  std::vector<uint64_t> bits;
  const uint64_t* texel(int x, int y) const { return bits.data() + (size_t(y) * width + x) * words; }
  uint64_t* texel(int x, int y) { return bits.data() + (size_t(y) * width + x) * words; }
  bool hidden(int x, int y, int i) const { return (texel(x, y)[i >> 6] >> (i & 63)) & 1; }
};

/// The fraction of visible samples per texel (row-major H × W), by popcount.
std::vector<float> shadow_from_hidden(const HiddenMap& map);

enum class BitmaskMethod { kExact, kHough };
inline constexpr geom::EnumName<BitmaskMethod> kBitmaskMethodNames[] = {{BitmaskMethod::kExact, "exact"},
                                                                        {BitmaskMethod::kHough, "hough"}};
inline geom::Result<BitmaskMethod> parse_bitmask_method(std::string_view name) {
  return geom::parse_enum(kBitmaskMethodNames, name, "visibility method");
}
inline const char* to_string(BitmaskMethod m) { return geom::enum_name(kBitmaskMethodNames, m); }

/// Which bound of the influence region is rasterized.
enum class RegionBound {
  kAabb,  ///< axis-aligned rectangle of the projections from the source's corners (the thesis)
  /// Their convex hull. Only texel centres matter, so each row takes the
  /// centres inside the hull grown by a margin above the rounding (a
  /// conservative square-coverage rasterization would add a border of texels).
  kHull,
  /// The hull of the projections from the part of the source behind the
  /// triangle's plane only (the one-sided region of §3.2, Fig. 12.2). Valid
  /// only with backface_culling (closed, outward casters): a blocked segment
  /// from a source point crosses the volume's surface leaving it, through a
  /// triangle that point sees from behind; compute_hidden_samples refuses it
  /// otherwise.
  kHullOneSided,
};
inline constexpr geom::EnumName<RegionBound> kRegionBoundNames[] = {
    {RegionBound::kAabb, "aabb"}, {RegionBound::kHull, "hull"}, {RegionBound::kHullOneSided, "hull-one-sided"}};
inline geom::Result<RegionBound> parse_region_bound(std::string_view name) {
  return geom::parse_enum(kRegionBoundNames, name, "influence-region bound");
}
inline const char* to_string(RegionBound b) { return geom::enum_name(kRegionBoundNames, b); }

struct VisibilityOptions {
  BitmaskMethod method = BitmaskMethod::kExact;
  RegionBound bound = RegionBound::kAabb;
  /// kHough: table resolution in θ and r. Default 512 × 512.
  int hough_theta = 512, hough_r = 512;
  /// Skip triangles outside the shaft (convex hull of both patches). Default on.
  bool shaft_culling = true;
  /// Skip triangles front-facing for the whole source (§3.7). Valid only
  /// when the casters are closed, consistently oriented (outward normals,
  /// counter-clockwise front faces) and the patches lie outside them. Default off.
  bool backface_culling = false;
  /// Skip a texel whose mask is already full. Default on.
  bool early_out = true;
  /// Rows per parallel band (results do not depend on it). Default 8.
  int band_rows = 8;
  /// kHough on a planar receiver: each row's edge functions are stepped from
  /// its first two texels (one multiply-add per coefficient). false: they
  /// are evaluated at every texel, as a fragment shader does — the
  /// arithmetic of the GLSL reference (vis::HoughFragments, libvis/gl), a
  /// few table bins apart from the stepped one. Default true.
  bool stepped_rows = true;
  /// Per-receiver decorrelation (§3.6.2): texel (x, y) sees the whole sample
  /// pattern translated by PairPoints::offset(x, y). Default off.
  bool decorrelate = false;
  uint64_t decorrelation_seed = 0;
  /// Half-width h of the offsets; 0 = 0.5/√N (half a grid cell). A masked
  /// pattern should pass the density of its unmasked pattern.
  double decorrelation_range = 0;
  /// Height-field receiver (§4): empty, or width·height finite heights,
  /// texel (x, y) at index y·width + x, along the receiver's unit normal
  /// unit(U × V) (see PairPoints::texel). Not owned: must outlive the call.
  std::span<const double> receiver_heights;
  /// Progress ("visibility", by rows) and cancellation (kCancelled); nullptr = none.
  const geom::Progress* progress = nullptr;
};

/// The two ends of every (sample, texel) pair — the one definition shared by
/// compute_hidden_samples, `viscell check visibility`, the unblocked-ray
/// output and the tests. Arguments as for compute_hidden_samples (already
/// validated there; here they are taken as given).
class PairPoints {
 public:
  PairPoints(const Patch& source, std::span<const SourceSample> samples, const Patch& receiver, int width, int height,
             const VisibilityOptions& options);
  /// R_j = receiver.at((x + 0.5)/W, (y + 0.5)/H); on a height field then
  /// R_j + h_j·n̂, componentwise one IEEE multiply and one add.
  geom::Vec3d texel(int x, int y) const;
  /// The translation (du, dv) of the sample pattern seen from texel (x, y):
  /// (0, 0) unless decorrelating; else each component uniform in [−h, h],
  /// h = max_offset(), from a splitmix64 hash of (seed, x, y). A grid
  /// pattern stays on the source; other patterns may leave it by up to h.
  std::array<double, 2> offset(int x, int y) const;
  /// S_i seen from texel (x, y): source.at(u_i + du, v_i + dv).
  geom::Vec3d sample(size_t i, int x, int y) const;
  /// h when decorrelating (options.decorrelation_range, else 0.5/√N), else 0.
  double max_offset() const { return h_; }
  /// unit(U × V) of the receiver (computed in double).
  const geom::Vec3d& receiver_normal() const { return n_; }
  /// The range of the heights ([0, 0] on a planar receiver).
  double min_height() const { return hmin_; }
  double max_height() const { return hmax_; }
  /// The patch carrying the samples and the one carrying the texels, as given.
  const Patch& source() const { return source_; }
  const Patch& receiver() const { return receiver_; }
  size_t num_samples() const { return samples_.size(); }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  Patch source_, receiver_;
  std::span<const SourceSample> samples_;
  std::span<const double> heights_;
  int width_ = 0, height_ = 0;
  bool decorrelate_ = false;
  uint64_t seed_ = 0;
  double h_ = 0, hmin_ = 0, hmax_ = 0;
  geom::Vec3d n_{0, 0, 1};
};

struct VisibilityStats {
  uint64_t triangles = 0;              ///< in the mesh
  uint64_t culled_degenerate = 0;      ///< zero-area triangles ignored
  uint64_t culled_shaft = 0;           ///< outside the shaft
  uint64_t culled_backface = 0;        ///< front-facing for the whole source
  uint64_t unbounded_regions = 0;      ///< triangles near the source plane: region = whole receiver
  uint64_t processed_triangles = 0;    ///< triangles rasterized
  uint64_t region_texels = 0;          ///< texels of the rasterized regions (before early-out)
  uint64_t early_out_fragments = 0;    ///< fragments skipped on a full mask
  uint64_t fragments = 0;              ///< fragments evaluated
  uint64_t backprojection_misses = 0;  ///< kExact fragments whose backprojection misses the source
  /// Fragments of triangles well inside the slab between the source plane and
  /// the texel's point parallel to it (the fast path: no clipping; kExact
  /// classifies whole sample cells by the three backprojected edges).
  uint64_t slab_fragments = 0;
  uint64_t exact_fallbacks = 0;  ///< orientation signs the double filter left to CGAL
  uint64_t hidden_bits = 0;      ///< set bits of the result
};

/// Bytes compute_hidden_samples allocates for this problem (the map and its
/// per-band copies, the samples' cells, the Hough table for kHough), to be
/// checked against a memory limit before calling it.
uint64_t estimate_visibility_bytes(int width, int height, size_t samples, const VisibilityOptions& options);

/// Computes the hidden-samples map. Preconditions checked (kInvalidArgument):
/// 1 ≤ samples.size() ≤ 2^20, every (u, v) in [0, 1]², width, height in
/// [1, 2^15], patches with finite coordinates and non-parallel edge vectors,
/// hough resolutions in [4, 8192], triangle indices in range, finite
/// positions, receiver_heights empty or width·height finite values. With
/// decorrelation or a height field, B_j is about PairPoints' points. Time O(T + fragments · N / 64) for kHough, O(T +
/// fragments · N) for kExact; memory O(W · H · N / 64).
geom::Result<HiddenMap> compute_hidden_samples(const geom::Mesh& mesh, const Patch& source,
                                               std::span<const SourceSample> samples, const Patch& receiver, int width,
                                               int height, const VisibilityOptions& options = {},
                                               VisibilityStats* stats = nullptr);

/// The texture of bitmasks (§3.4): texel (i, k) holds the samples p (in the
/// normalized frame p = (u − ½, v − ½)) with p·(cos θ_i, sin θ_i) ≤ r_k,
/// θ_i = −π + (i + ½)·2π/T, r_k = −√2/2 + (k + ½)·√2/R.
class HoughTable {
 public:
  HoughTable(std::span<const SourceSample> samples, int theta_res, int r_res);
  int words() const { return words_; }
  int theta_res() const { return t_; }
  int r_res() const { return r_; }
  /// The mask of the texel containing (θ, r): θ repeats with period 2π, r is clamped.
  std::vector<uint64_t> lookup(double theta, double r) const;
  /// ANDs into mask[w0..w1] the mask for the samples p with nx·p_x + ny·p_y ≤ c
  /// ((nx, ny) ≠ 0, any length): that of texel (theta_bin(nx, ny), r_bin(nx, ny, c)).
  void and_line(double nx, double ny, double c, uint64_t* mask, int w0, int w1) const;
  /// The θ texel i of the direction (nx, ny) ≠ 0: the one whose boundary
  /// directions B_i = (cos φ_i, sin φ_i), φ_i = −π + i·2π/T, satisfy
  /// B_i × n ≥ 0 > B_i+1 × n (decided in double). `hint`: a texel to start
  /// the search from (the previous fragment's), or −1.
  /// Inline: it runs three times per fragment.
  int theta_bin(double nx, double ny, int hint = -1) const {
    int i = hint < 0 ? theta_guess(nx, ny) : hint;
    // Walk to the texel whose boundaries bracket n (no step at all, mostly).
    for (int steps = 0; steps <= t_; ++steps) {
      if (bx_[size_t(i)] * ny - by_[size_t(i)] * nx < 0) {
        i = i == 0 ? t_ - 1 : i - 1;
      } else if (bx_[size_t(i) + 1] * ny - by_[size_t(i) + 1] * nx >= 0) {
        i = i == t_ - 1 ? 0 : i + 1;
      } else {
        return i;
      }
    }
    return i;  // unreachable for a nonzero direction; a zero one stays where it is
  }
  /// The r texel k of the line n·p = c: that of c/|n| (clamped to [0, R − 1]).
  int r_bin(double nx, double ny, double c) const {
    const double f = (c / std::sqrt(nx * nx + ny * ny) + std::numbers::sqrt2 / 2) * (r_ / std::numbers::sqrt2);
    return int(std::min(std::max(f, 0.0), double(r_ - 1)));  // clamp
  }
  /// Word w of texel (i, k)'s mask. The table is stored word by word ([w][θ][r]):
  /// a fragment touches only the words of the sample rows its backprojection
  /// spans, and neighbouring texels of one word share cache lines.
  uint64_t word(int i, int k, int w) const { return masks_[(size_t(w) * t_ + size_t(i)) * r_ + size_t(k)]; }
  const uint64_t* word_plane(int w) const { return masks_.data() + size_t(w) * t_ * r_; }
  /// atan2(y, x) by a fixed least-squares polynomial in IEEE double
  /// arithmetic (the same bits on every machine, unlike libm), within 1e-9
  /// rad of atan2. Only a starting guess for theta_bin.
  static double angle(double y, double x);
  /// The boundary direction B_i, i in [0, T] (B_T = B_0).
  double boundary_x(int i) const { return bx_[size_t(i)]; }
  double boundary_y(int i) const { return by_[size_t(i)]; }

 private:
  /// The θ texel of angle(ny, nx): where theta_bin's walk starts without a hint.
  int theta_guess(double nx, double ny) const;
  int t_ = 0, r_ = 0, words_ = 0;
  std::vector<uint64_t> masks_;
  std::vector<double> bx_, by_;  ///< boundary directions, T + 1 (B_T = B_0)
};

}  // namespace vis
