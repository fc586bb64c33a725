#pragma once
/// The Embree ground truth of the verification layer: ray queries against a
/// geom::Mesh through Embree 3.13, used by `viscell check`, the tests and the
/// benchmarks to cross-check the slicemap voxelization and the bitmask
/// visibility sampling (check/voxelize_check.h, check/visibility_check.h).
///
/// Precision. Embree works in float32. `build` converts every position to
/// float after subtracting `EmbreeOptions::translation` in double, and every
/// query converts its origin the same way (origin - translation, then float)
/// and its direction to float. Hit distances `t` are Embree's float values,
/// in units of the direction's length (`origin + t * dir`), and are invariant
/// under the translation. For a mesh far from the origin (coordinates of
/// 1e5 and more) set `recenter = true` (or a translation of your own) so the
/// float grid is fine where the geometry is: then the absolute error of a
/// hit is about 2^-24 times the mesh's extent instead of its distance from
/// the origin.
///
/// Watertightness. Embree's triangle test is not watertight even with
/// RTC_SCENE_FLAG_ROBUST (which this class always sets): a ray through a
/// shared edge may be reported by both triangles (a double hit), by neither
/// (a miss), and a ray through a vertex may miss every triangle around it;
/// see Embree issues 174, 181, 188 and 387. This reference reports the raw
/// hits Embree finds and never tries to repair them: a caller that compares
/// its own exact result with this one must classify every disagreement
/// exactly (for instance with an exact orientation predicate on the input
/// coordinates, telling apart "the ray passes within rounding of an edge or
/// vertex" from a real mismatch) and count each kind.
///
/// Both faces of every triangle are hit (the build refuses an Embree compiled
/// with backface culling). Degenerate triangles (zero area) are passed to
/// Embree as they are; Embree reported no hit on them in our tests
/// (collinear and repeated-index triangles), and a caller should treat a
/// hit on one as a disagreement to classify.
///
/// Errors. Every Embree error (reported through rtcSetDeviceErrorFunction)
/// is turned into a geom::Status: `build` returns it; the query functions
/// that return a Result report the errors raised during the call; the
/// single-ray queries record them and `status()` returns the first one.
/// Nothing throws.
///
/// Threads. Queries are const and may be called from several threads at
/// once. The batched queries run with TBB (honouring tbb::global_control /
/// the current task arena) and their output does not depend on the number
/// of threads: work is split into fixed packets of 16 rays. (The hits also
/// came out identical for scenes built with 1 and 2 TBB threads in our
/// tests; the robust traversal makes them independent of the BVH's shape,
/// except which of two tied triangles first_hit reports.)

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"

namespace check {

/// Embree's BVH build quality (RTC_BUILD_QUALITY_*). kHigh uses spatial
/// splits: slower builds, faster traversal; the hits are the same.
enum class EmbreeBuildQuality { kLow, kMedium, kHigh };

struct EmbreeOptions {
  /// BVH build quality. Default kHigh (the reference is built once and
  /// queried many times).
  EmbreeBuildQuality quality = EmbreeBuildQuality::kHigh;
  /// true: `translation` is replaced by the centre of the mesh's bounding
  /// box (of its positions). Default false.
  bool recenter = false;
  /// Subtracted (in double) from every position and query origin before the
  /// float conversion; see the precision note above. Default (0, 0, 0).
  geom::Vec3d translation{0, 0, 0};
};

/// One ray-triangle hit. The hit point is origin + t * dir; (u, v) are
/// Embree's barycentric coordinates: point = (1-u-v) p0 + u p1 + v p2 of the
/// triangle's vertices in their index order; `ng` is Embree's unnormalized
/// geometric normal (p1-p0) x (p2-p0) as Embree computes it in float (its
/// sign tells which side the ray came from).
struct RayHit {
  double t = 0;
  uint32_t triangle = 0;  ///< index into Mesh::triangles
  float u = 0, v = 0;
  geom::Vec3d ng{0, 0, 0};
};

/// A ray query: points origin + t * dir for t in [tnear, tfar].
struct RayQuery {
  geom::Vec3d origin{0, 0, 0};
  geom::Vec3d dir{0, 0, 1};
  double tnear = 0;
  double tfar = std::numeric_limits<double>::infinity();
};

/// A segment from `a` to `b`.
struct Segment {
  geom::Vec3d a{0, 0, 0};
  geom::Vec3d b{0, 0, 0};
};

class EmbreeReference {
 public:
  /// Builds the Embree scene of `mesh` (positions and triangles; the other
  /// attributes are ignored). Errors: kInvalidArgument for an index out of
  /// range, a non-finite coordinate, or a coordinate (after the translation)
  /// that does not fit a float; kUnsupported when the Embree library was
  /// built without filter functions or with backface culling; kInternal for
  /// an Embree error (device creation, out of memory, ...). An empty mesh is
  /// accepted (every query then misses). O(T log T) time, O(T) memory.
  static geom::Result<EmbreeReference> build(const geom::Mesh& mesh, const EmbreeOptions& options = {});
  /// build() recentred on the mesh's box (EmbreeOptions::recenter): the
  /// reference every check builds, precise far from the origin.
  static geom::Result<EmbreeReference> build_recentered(const geom::Mesh& mesh);

  EmbreeReference(EmbreeReference&&) noexcept;
  EmbreeReference& operator=(EmbreeReference&&) noexcept;
  ~EmbreeReference();

  /// The translation actually applied (after `recenter`).
  geom::Vec3d translation() const;
  size_t num_triangles() const;

  /// The nearest hit with t in [tnear, tfar], or nullopt. Preconditions:
  /// finite origin, dir != 0, 0 <= tnear <= tfar. At an exact tie (a ray
  /// through a shared edge) which triangle is reported is unspecified.
  std::optional<RayHit> first_hit(const geom::Vec3d& origin, const geom::Vec3d& dir, double tnear = 0,
                                  double tfar = std::numeric_limits<double>::infinity()) const;

  /// Whether any triangle is hit with t in [tnear, tfar] (rtcOccluded1).
  bool occluded(const geom::Vec3d& origin, const geom::Vec3d& dir, double tnear = 0,
                double tfar = std::numeric_limits<double>::infinity()) const;

  /// Every hit along the ray with t in [tnear, tfar], sorted by (t,
  /// triangle), each triangle at most once (Embree may offer the same
  /// triangle several times when the BVH references it from several
  /// leaves; those repeats are merged). A ray through a shared edge may
  /// list both triangles at the same t or neither (see above). Collected
  /// with an intersection filter that records each candidate and rejects it
  /// so traversal goes on. Intended for parity (inside/outside) checks: one
  /// ray per voxel column. O(hits log hits) beyond the traversal.
  std::vector<RayHit> all_hits(const geom::Vec3d& origin, const geom::Vec3d& dir,
                               double tfar = std::numeric_limits<double>::infinity(), double tnear = 0) const;

  /// The distance t of every hit along the ray with t in [tnear, tfar],
  /// appended to `out` in traversal order: no sorting and no merging, for
  /// throughput measurements (bench/voxelize's parity reference). With
  /// EmbreeBuildQuality::kHigh (spatial splits) a triangle may be reported
  /// more than once; kMedium and kLow reference each triangle from one leaf.
  void hit_distances(const geom::Vec3d& origin, const geom::Vec3d& dir, std::vector<float>& out,
                     double tfar = std::numeric_limits<double>::infinity(), double tnear = 0) const;

  /// Batched occlusion: out[i] = 1 iff rays[i] hits a triangle (rtcOccluded16
  /// over packets of 16, run in parallel with TBB; the result is the same
  /// for any thread count). Errors: kInternal for an Embree error raised
  /// during the batch.
  geom::Result<std::vector<uint8_t>> occluded_rays(std::span<const RayQuery> rays) const;

  /// Batched segment occlusion: out[i] = 1 iff the points a + s (b - a),
  /// s in [s_begin, s_end], of segments[i] meet a triangle. The defaults
  /// (0, 1) include both endpoints; a visibility test between two points
  /// lying on scene surfaces trims them, e.g. (1e-4, 1 - 1e-4). A segment
  /// with a == b is never occluded. Errors as occluded_rays, and
  /// kInvalidArgument unless 0 <= s_begin <= s_end.
  geom::Result<std::vector<uint8_t>> occluded_segments(std::span<const Segment> segments, double s_begin = 0.0,
                                                       double s_end = 1.0) const;

  /// Batched segment occlusion where a candidate hit counts only when
  /// `keep(i, triangle)` is true for segment i (an intersection filter:
  /// a rejected candidate lets the traversal go on). `keep` is called from
  /// several threads at once. Otherwise as occluded_segments.
  geom::Result<std::vector<uint8_t>> occluded_segments_if(std::span<const Segment> segments,
                                                          const std::function<bool(size_t, uint32_t)>& keep,
                                                          double s_begin = 0.0, double s_end = 1.0) const;

  /// The first Embree error raised by a single-ray query (first_hit,
  /// occluded, all_hits) since the build, or ok.
  geom::Status status() const;

 private:
  struct Impl;
  explicit EmbreeReference(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace check
