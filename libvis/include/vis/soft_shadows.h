#pragma once
/// Sample-based hard and soft shadows seen from a camera, on arbitrary
/// receivers (thesis ch. 13: alias-free shadow-map lists, influence regions,
/// volumetric lights). EXPERIMENTAL: issue 20 (the exact method, the
/// lookup table `lut`, the silhouette-edge restriction, bent normals, the
/// app. B edge filter, per-pixel copies of the sample pattern).
///
/// Pipeline.
///  1. View samples (`compute_view_samples`): pixel (x, y) of a W × H camera
///     (SPEC.md "Shadows seen from a camera") is shaded at the first surface
///     hit of its centre ray. The ray runs from the eye through e1 = eye + D,
///     D = frame.to_world_dir(Q), Q the pixel's camera-space direction
///     (vis::PerspectiveCamera::ray: the SPEC.md formula), in double. Which
///     triangles the ray's line crosses is decided exactly for the double
///     points eye and e1 (orient3d of the line against each edge, closed
///     triangles: a ray through a shared edge covers both); the hit distance
///     t = n·(a − eye) / n·D and the depth order are double; a depth tie goes
///     to the smaller triangle index. The view sample is p = eye + t·D, its
///     hit triangle recorded. Degenerate (zero-area) triangles and triangles
///     seen edge-on (eye in their plane) are never hit.
///  2. Lists (§2.1): every view sample with work left is projected into a
///     light-space grid; per texel a count (counting pass) and an offset
///     (prefix sum), one global index array in pixel order. The grid is the
///     far plane seen from the light's centre c: axis a = unit(Σ unit(p − c)),
///     far plane at the largest depth a·(p − c) (×(1 + 1e-6)), a view sample
///     maps to the point of the far plane on the line from c through it, and
///     the grid is fitted to the bounding box of those points (§3.3.1).
///     View samples no deeper than the light itself ("near" samples) cannot
///     be projected; they form one extra list that only triangles reaching
///     the light's depth range can shadow.
///  3. Per triangle its influence region on the far plane (§3.1): for a
///     point light the projection of the triangle from it; for area lights
///     geom::penumbra_region (exact for polygons, `bound` for spheres and
///     ellipsoids; its conservative `polygon2`). A point p can be shadowed by
///     a triangle T only if its projection lies in that region (p lies on the
///     segment between the projection of a point of T from c, which is in
///     the region, and a point of the region on the far plane; the region is
///     convex). Triangles reaching the light's depth range are unbounded:
///     every list, and the near list. Regions are rasterized conservatively
///     (each texel row takes the polygon's x-range over the row's slab, both
///     grown by a margin of 1e-9 of the grid's scale above the rounding).
///  4. Per covered non-empty list, each view sample p is tested against T:
///     light sample s is hidden by T iff the closed segment [s, p] meets the
///     closed triangle T — decided exactly: the sides of T's plane
///     (orient3d(a, b, c, ·)) and the three planes through p and T's edges,
///     each evaluated in double with a static error bound (12× Shewchuk's
///     orient3d bound) and by geom::orient3d when the bound cannot decide; a
///     view sample in T's plane goes to geom::segment_meets_triangle. The
///     masks are ORed over triangles; a view sample whose mask is full is
///     skipped (early-out). Before the samples, the ball holding every light
///     sample is compared with the three edge planes (double, with an error
///     bound far above the rounding): a cone that holds the ball hides every
///     candidate at once (umbra), one that misses it none (§3.3.2).
///     With ShadowMethod::kLut the remaining candidates are not tested one by
///     one: the three edge planes' masks are looked up in a ShadowLut and
///     ANDed with the (exact) caster-plane side mask — approximate, see
///     ShadowMethod. The caster-plane side masks (and the culling test) skip
///     the per-sample tests when the plane misses the ball of the light
///     samples (both methods; exact).
///  5. Restricted computations (§3.3.2, ShadowOptions::silhouette_marks):
///     a view sample that sees the light wholly lit or wholly hidden needs
///     one test. The silhouette edges — boundary, non-manifold and
///     inconsistently oriented edges (vertices welded by equal coordinates),
///     and the manifold edges that some point of the ball B of the light
///     samples sees as a contour (an adjacent plane meets B, or B lies on
///     different sides of the two) — have their influence regions (that of
///     the degenerate triangle (a, b, b), same bound) rasterized into the
///     grid. A listed view sample p is a "penumbra" sample, tested per light
///     sample as in 4., when it lies in such a region and B meets the edge's
///     wedge seen from p (the points s whose segment [s, p] meets the edge
///     away from p; a conservative double test), when its own plane meets B
///     or B meets the wedge of an edge of its own triangle, or (culling) when it lies in the
///     plane of a triangle whose plane meets B. Every other ("uniform")
///     listed sample gets one exact test from the light's centre c (each
///     triangle projected from c into their lists, the kernel of 4. with the
///     one sample c), and that bit is every sample's: the hidden set of p is
///     constant over the hull of the samples and c unless the segment to p
///     crosses a silhouette edge, an edge of p's own triangle, the own plane
///     or a triangle (soft_shadows_restrict.cpp gives the argument). Not
///     used for point lights or when a triangle comes within B (+ margin).
///     The same per cluster of light samples (kExact, N >= 128: 32 spatial
///     clusters, each with a ball): for a penumbra sample, a cluster whose
///     ball none of those wedges, planes and edges meets is decided by its
///     first sample, tested as in 4., and that bit is the cluster's.
///     Bits equal to the per-sample test; with kLut the uniform samples get
///     the exact bits.
///
/// The result (the bit of light sample i at pixel j): hidden iff
///  (a) s_i lies strictly behind the plane of p_j's hit triangle, on the side
///      away from the eye (SPEC.md), or
///  (b) the closed segment [s_i, p_j] meets a closed non-degenerate triangle
///      T other than the hit triangle — with `backface_culling`, only a T
///      that s_i sees strictly from behind (orient3d(T, s_i) < 0) counts: for
///      closed, consistently outward casters with the light and eye outside,
///      a blocked segment leaves a solid through such a triangle (§2.3; this
///      is what removes self-shadowing without a depth bias, and it can
///      differ from the unculled answer only where p lies within rounding of
///      the surface, at a shared edge).
/// Every step except the view samples' depth is decided exactly on the double
/// points; the regions, lists, culling, early-out and restriction never change a bit of
/// kExact (with kLut the set of fragments decides which approximate bits can
/// appear: a coarser region bound can add a few).
/// Pixels whose ray hits nothing have an all-zero mask and V = NaN.
///
/// Threads (TBB): view samples in bands of rows, regions per triangle, the
/// shadow pass in bands of grid rows; results and counters are identical for
/// any thread count.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "geom/lights.h"
#include "geom/mesh.h"
#include "geom/penumbra.h"
#include "geom/progress.h"
#include "geom/status.h"
#include "vis/bitmask.h"

namespace vis {

/// A perspective camera (SPEC.md "Cameras"): vertical field of view, square
/// pixels; `up` zero = +Z, or +Y when the view is along Z (vis::GridSpec's rule).
struct ShadowCamera {
  geom::Vec3d eye{0, 0, 0}, target{0, 0, 1}, up{0, 0, 0};
  double fov_deg = 60;
  int width = 0, height = 0;
};

/// No hit (ViewSamples::triangle).
inline constexpr uint32_t kNoHit = UINT32_MAX;

/// The first surface hit per pixel, row-major (index y·width + x).
struct ViewSamples {
  int width = 0, height = 0;
  geom::Vec3d eye{0, 0, 0};
  std::vector<uint32_t> triangle;  ///< hit triangle, or kNoHit
  std::vector<geom::Vec3d> point;  ///< p = eye + t·D (undefined where no hit)
  size_t hits() const;
};

struct ViewSampleStats {
  uint64_t triangles = 0;           ///< in the mesh
  uint64_t culled_degenerate = 0;   ///< zero-area or seen edge-on
  uint64_t culled_outside = 0;      ///< behind the eye or outside the image
  uint64_t crossing_eye_plane = 0;  ///< tested against the whole image
  uint64_t pixel_tests = 0;         ///< exact ray–triangle coverage tests
  uint64_t hits = 0;                ///< pixels with a hit
};

/// Checks the camera: finite eye ≠ target, fov in (0, 180), up not parallel
/// to the view, width and height in [1, 2^15]. kInvalidArgument naming the field.
geom::Status validate_camera(const ShadowCamera& camera);

/// The view samples (step 1 above). Errors: the camera's, kInvalidArgument
/// for an index out of range or a non-finite position, kCancelled.
/// Time O(T + Σ bounding-box pixels).
geom::Result<ViewSamples> compute_view_samples(const geom::Mesh& mesh, const ShadowCamera& camera,
                                               const geom::Progress* progress = nullptr,
                                               ViewSampleStats* stats = nullptr);

/// A light of SPEC.md "Cameras, lights, viewcells".
enum class ShadowLightKind { kPoint, kRect, kDisc, kSphere, kEllipsoid };

struct ShadowLight {
  ShadowLightKind kind = ShadowLightKind::kPoint;
  /// kPoint: the position; kRect: the corner; the others: the centre.
  geom::Vec3d origin{0, 0, 0};
  /// kRect: edges U, V (axes[0], axes[1]); kDisc: the normal (axes[0]);
  /// kEllipsoid: the three semi-axis vectors.
  std::array<geom::Vec3d, 3> axes{};
  double radius = 0;  ///< kDisc, kSphere
  /// kDisc: sides of the circumscribed polygon its influence regions are computed for.
  int disc_segments = 32;
};

/// "point", "rect", "disc", "sphere", "ellipsoid".
const char* to_string(ShadowLightKind kind);

/// kInvalidArgument for a non-finite value, a zero edge / normal, parallel
/// rect edges, a radius not > 0, dependent ellipsoid axes, disc_segments < 3.
geom::Status validate_shadow_light(const ShadowLight& light);

/// The light's centre c (the projection centre of the light grid): the
/// position, the parallelogram's centre corner + U/2 + V/2, or the centre.
geom::Vec3d light_center(const ShadowLight& light);

/// The light samples in world coordinates from a (u, v) pattern in [0, 1]²
/// (vis::make_source_samples / read_source_samples), each one double
/// expression of (u, v):
///  - kPoint: the position (one sample whatever the pattern);
///  - kRect: Patch{corner, U, V}.at(u, v);
///  - kDisc: centre + R·(x·e1 + y·e2), (x, y) = Shirley–Chiu's concentric map
///    of (u, v) (area preserving), e1 = unit(any_perpendicular(n)), e2 = unit(n) × e1;
///  - kSphere: on the surface, centre + R·(√(1−z²) cos φ, √(1−z²) sin φ, z),
///    z = 1 − 2u, φ = 2πv (uniform in area);
///  - kEllipsoid: centre + Σ_k w_k·axes[k], w the same unit-sphere point.
/// Precondition: a validated light.
std::vector<geom::Vec3d> light_sample_points(const ShadowLight& light, std::span<const SourceSample> uv);

/// The geom::Light whose influence regions contain those of the light:
/// rect → its parallelogram, disc → geom::disc_light (circumscribed polygon),
/// sphere, ellipsoid → themselves; nullopt for a point light.
std::optional<geom::Light> light_region_shape(const ShadowLight& light);

/// kExact: each light sample tested exactly against the three edge planes
/// (the result defined above). kLut: the thesis' lookup table (§3.2, see
/// ShadowLut below): per edge plane one looked-up bitmask of the samples in
/// front of it, the three ANDed — APPROXIMATE: a light sample within
/// ShadowLut::cell_error() (light-normalized units) of one of the three edge
/// planes of a fragment can get the wrong bit; every other bit equals
/// kExact's (rule (a), the plane of the caster, the culling, lists and
/// regions stay exact). A point light (one sample) always runs kExact.
enum class ShadowMethod { kExact, kLut };
inline constexpr geom::EnumName<ShadowMethod> kShadowMethodNames[] = {{ShadowMethod::kExact, "exact"},
                                                                      {ShadowMethod::kLut, "lut"}};
inline geom::Result<ShadowMethod> parse_shadow_method(std::string_view name) {
  return geom::parse_enum(kShadowMethodNames, name, "shadow method");
}
inline const char* to_string(ShadowMethod m) { return geom::enum_name(kShadowMethodNames, m); }

/// The lookup table of planes against the light samples (thesis ch. 13 §3.2:
/// "LU takes a 3D plane as input and returns a bit pattern corresponding to
/// the light samples behind the plane"; "a 3D texture, the plane described by
/// two angles and a distance"; volumetric lights by "a virtual scaling").
///
/// Virtual scaling. The samples are mapped to s' = A·(s − c) with c the
/// light's centre and A = M⁻¹, M's columns the light's semi-axes: sphere R·I;
/// ellipsoid its three axis vectors; disc R·e1, R·e2, R·n̂; rect U/√2, V/√2
/// and unit(U × V)·min(|U|, |V|)/√2 (a flat light: the third column only
/// keeps M invertible). The samples then lie in the ball of radius
/// ρ = max |s'_i| (1 for samples on the light, ≤ 1 on a rect). A world plane
/// {x : n·(x − p) ≥ 0} becomes {s' : n̂'·s' ≥ δ} with n' = Mᵀn, n̂' = n'/|n'|,
/// δ = n·(p − c)/|n'|.
///
/// Table. res = R (even, in [16, 512]): θ = the polar angle of n̂' in
/// [0, π/2] (the upper hemisphere; a normal with n̂'z < 0 is looked up as
/// (−n̂', −δ) and the mask complemented) in R/2 cells of π/R, φ = atan2(y, x)
/// in R cells of 2π/R, δ in [−ρ, ρ] in R cells of 2ρ/R: R³/2 entries of
/// ceil(N/64) words. Entry (iθ, iφ, iδ) holds {i : n̂c·s'_i ≥ δc}, n̂c, δc the
/// cell's centre; a lookup takes the cell holding (θ, φ, δ) (nearest centre),
/// δ > ρ: no sample, δ ≤ −ρ: every sample. Built per direction by sorting
/// the projections (O(R²·N log N + R³·N/64)), in parallel, deterministic.
///
/// Error. |n̂' − n̂c| ≤ π/(2R) + π/R (θ then φ along the latitude), so a
/// sample whose normalized distance |n̂'·s'_i − δ| exceeds
/// cell_error() = ρ·(3π/2 + 1)/R (plus 1e-9·ρ for the rounding) gets the
/// exact bit of that plane.
struct ShadowLut {
  int res = 0, words = 0;
  size_t num_samples = 0;
  geom::Vec3d center{0, 0, 0};
  std::array<double, 9> to_unit{};  ///< A, row-major
  std::array<double, 9> normal{};   ///< Mᵀ, row-major
  double rho = 0;                   ///< max |s'_i|
  std::vector<uint64_t> bits;       ///< ((iθ·R + iφ)·R + iδ)·words
  double cell_error() const;
  uint64_t bytes() const { return uint64_t(bits.size()) * 8; }
};

/// Bytes of the table for N samples at resolution R.
uint64_t estimate_lut_bytes(size_t samples, int res);

/// Builds the table (kInvalidArgument for a point light, R odd or outside
/// [16, 512], no samples). The samples need not lie on the light: ρ adapts.
geom::Result<ShadowLut> build_shadow_lut(const ShadowLight& light, std::span<const geom::Vec3d> samples, int res);

/// The looked-up mask of the samples with n·(s − p) ≥ 0 (ceil(N/64) words
/// into out; bits ≥ N zero). False (out untouched) when n is zero or not
/// finite after the scaling.
bool lut_plane_mask(const ShadowLut& lut, const geom::Vec3d& n, const geom::Vec3d& p, uint64_t* out);

/// The normalized signed distance n̂'·s' − δ of a world point s to the plane
/// n·(x − p) = 0 (what cell_error() bounds), double.
double lut_plane_distance(const ShadowLut& lut, const geom::Vec3d& n, const geom::Vec3d& p, const geom::Vec3d& s);

namespace detail {
/// Forces (true) or forbids (false) the AVX2 fragment kernel of the lut
/// method; false when AVX2 is asked for and missing. For tests and benches.
bool use_avx2_shadow_lut(bool on);
}  // namespace detail

struct ShadowOptions {
  ShadowMethod method = ShadowMethod::kExact;
  /// Table resolution R of kLut (ShadowLut), even, in [16, 512]. Default 64:
  /// the knee of the measured error-against-time curve (docs/ACCURACY.md:
  /// mean |ΔV| about 1e-3 against Embree, half that at 128 for 2–4× the
  /// table's build time at 1024 samples).
  int lut_res = 64;
  /// Light grid texels along its longer side; 0 = auto: about one texel per
  /// projected view sample. In [0, 16384].
  int light_grid = 0;
  /// Region bound for spheres and ellipsoids (polygon lights: always the
  /// exact hull). Default exact (its conservative outer polygon).
  geom::PenumbraBoundSpec bound{};
  /// Rule (b) with culling (see above). Valid for closed, consistently
  /// outward casters with the light and the eye outside them. Default off.
  bool backface_culling = false;
  /// Skip view samples whose mask is full. Default on (never changes a bit).
  bool early_out = true;
  /// Restricted computations (§3.3.2, step 5 above): only view samples in a
  /// silhouette edge's influence region get the per-light-sample test; the
  /// others are decided by one exact test from the light's centre. Default
  /// on (never changes a bit). Off for point lights (one sample) and when a
  /// triangle comes near the ball of the light samples.
  bool silhouette_marks = true;
  /// Progress ("shadows") and cancellation (kCancelled); nullptr = none.
  const geom::Progress* progress = nullptr;
};

/// Counters; the names are the JSON keys of `viscell shadows`.
struct ShadowStats {
  uint64_t triangles = 0;
  uint64_t culled_degenerate = 0;         ///< zero-area triangles
  uint64_t culled_backface = 0;           ///< with culling: no light sample sees it from behind
  uint64_t culled_empty_region = 0;       ///< region empty or beyond the far plane
  uint64_t culled_no_list = 0;            ///< region covers no non-empty list
  uint64_t box_dropped_regions = 0;       ///< of those, found by the box bound before the region (spheres, ellipsoids)
  uint64_t unbounded_regions = 0;         ///< triangles reaching the light's depth range
  uint64_t processed_triangles = 0;       ///< triangles tested against some list
  uint64_t view_samples = 0;              ///< pixels with a hit
  uint64_t light_backfacing_samples = 0;  ///< view samples fully hidden by their own plane: no list
  uint64_t listed_samples = 0;            ///< in the grid's lists
  uint64_t near_samples = 0;              ///< in the near list
  int grid_width = 0, grid_height = 0;
  uint64_t nonempty_lists = 0;
  uint64_t max_list = 0;
  uint64_t region_texels = 0;        ///< texels of the rasterized regions
  uint64_t empty_lists_skipped = 0;  ///< of those, with an empty list
  uint64_t fragments = 0;            ///< (view sample, triangle) pairs tested
  uint64_t early_outs = 0;           ///< pairs skipped on a full mask
  uint64_t umbra_fragments = 0;      ///< pairs whose cone holds the ball of the light samples: every candidate hidden
  uint64_t lit_fragments = 0;        ///< pairs whose cone misses that ball: nothing to test
  uint64_t sample_tests = 0;         ///< (light sample, view sample, triangle) tests
  uint64_t exact_fallbacks = 0;      ///< signs the double filter left to geom::orient3d
  uint64_t hidden_bits = 0;          ///< set bits of the result
  uint64_t side_ball_masks = 0;      ///< caster planes that miss the light samples' ball: side masks without tests
  /// Restricted computations (ShadowOptions::silhouette_marks): "silhouettes" when used, else why not.
  const char* restriction = "off";
  uint64_t silhouette_edges = 0;          ///< edges that can bound a penumbra (of edges_total)
  uint64_t edges_total = 0;               ///< edges of the welded non-degenerate triangles
  uint64_t silhouette_region_texels = 0;  ///< texels of their rasterized influence regions
  uint64_t penumbra_samples = 0;          ///< listed view samples given the per-light-sample test
  uint64_t uniform_samples = 0;           ///< listed view samples decided by one test from the light's centre
  uint64_t uniform_hidden = 0;            ///< of those, hidden (every bit set)
  uint64_t hard_fragments = 0;            ///< (uniform view sample, triangle) pairs tested from the centre
  uint64_t cluster_broadcasts = 0;        ///< (penumbra sample, cluster of light samples) pairs decided by one sample
  int lut_res = 0;                        ///< kLut: the table's R (0: not used)
  uint64_t lut_bytes = 0;                 ///< kLut: the table's size
  uint64_t lut_lookups = 0;               ///< kLut: edge-plane masks looked up
  double ms_regions = 0, ms_lists = 0, ms_shadows = 0, ms_lut = 0, ms_silhouettes = 0, ms_uniform = 0;
};

/// Bytes compute_shadows allocates (masks, lists, per-triangle side masks).
/// With `lut_res` > 0, the lut method's table too.
uint64_t estimate_shadow_bytes(const ViewSamples& views, size_t light_samples, size_t triangles, int lut_res = 0);

/// The hidden-samples masks per pixel (HiddenMap layout (H, W, ceil(N/64));
/// see the header comment for the bits). Preconditions checked
/// (kInvalidArgument): 1 ≤ N ≤ 2^20 finite samples, a validated light with
/// the samples on it, views from this mesh. `light` gives the region shape
/// and the grid's centre; the bits are about `samples`.
geom::Result<HiddenMap> compute_shadows(const geom::Mesh& mesh, const ViewSamples& views, const ShadowLight& light,
                                        std::span<const geom::Vec3d> samples, const ShadowOptions& options = {},
                                        ShadowStats* stats = nullptr);

/// Per-pixel decorrelation (thesis ch. 13 §3.2): P translated copies of the
/// (u, v) pattern; pixel (x, y) uses copy splitmix64(seed ^ splitmix64(y·2^32
/// + x)) mod P (all 0 when P <= 1).
std::vector<uint32_t> decorrelation_pattern_of_pixels(int width, int height, int patterns, uint64_t seed);
/// The translations: copy 0 (0, 0), copy k each component uniform in [−h, h]
/// from a hash of (seed, k), h = 0.5/√N (a grid pattern stays in its cells).
std::vector<std::array<double, 2>> decorrelation_offsets(int patterns, size_t num_samples, uint64_t seed);
/// (u + du, v + dv), each wrapped into [0, 1).
std::vector<SourceSample> translated_pattern(std::span<const SourceSample> uv, const std::array<double, 2>& d);
/// The views with every pixel not of copy k set to no hit.
ViewSamples views_of_pattern(const ViewSamples& views, std::span<const uint32_t> pattern_of_pixel, uint32_t k);
/// compute_shadows per copy on its pixels (the bits of pixel i are about
/// patterns[pattern_of_pixel[i]]); counters summed over the copies.
geom::Result<HiddenMap> compute_shadows_decorrelated(const geom::Mesh& mesh, const ViewSamples& views,
                                                     const ShadowLight& light,
                                                     std::span<const std::vector<geom::Vec3d>> patterns,
                                                     std::span<const uint32_t> pattern_of_pixel,
                                                     const ShadowOptions& options = {}, ShadowStats* stats = nullptr);

/// V per pixel: visible samples / N, NaN where the ray hits nothing.
std::vector<float> visible_fraction(const HiddenMap& map, const ViewSamples& views);

/// Shading of the image (thesis ch. 13 §3.3.3, app. B). kVisibility: V as
/// computed (SPEC.md's output). kLambert: V · max(0, n·l), n the normalized
/// barycentric interpolation of the vertex normals (shading_vertex_normals)
/// at the view sample, l = unit(c − p), c the light's centre. kBent: V ·
/// max(0, α·l_f + (1 − α)·l_b), l_f the Lambert term, l_b the barycentric
/// interpolation of bent_light_terms, α = min(1, max(bend_c·l_b, 0)): the
/// thesis' bent normals, black on every light-back-facing face and
/// continuous across the light's terminator.
enum class ShadowShading { kVisibility, kLambert, kBent };
inline constexpr geom::EnumName<ShadowShading> kShadowShadingNames[] = {
    {ShadowShading::kVisibility, "visibility"}, {ShadowShading::kLambert, "lambert"}, {ShadowShading::kBent, "bent"}};
inline geom::Result<ShadowShading> parse_shadow_shading(std::string_view name) {
  return geom::parse_enum(kShadowShadingNames, name, "shading");
}
inline const char* to_string(ShadowShading m) { return geom::enum_name(kShadowShadingNames, m); }

struct ShadingOptions {
  ShadowShading mode = ShadowShading::kVisibility;
  double bend_c = 3;  ///< the thesis' c ("c := 3 works well")
  /// App. B: the (1/4, 1/2, 1/4) ⊗ (1/4, 1/2, 1/4) filter at discontinuities (edge_filter). Default off.
  bool edge_filter = false;
  double edge_threshold = 0.25;
};

/// Per corner (3 per triangle): the mesh's corner normals, else its vertex
/// normals, else area-weighted face normals summed per vertex (welded by
/// equal coordinates); normalized (zero where the sum is zero).
std::vector<geom::Vec3d> shading_vertex_normals(const geom::Mesh& mesh);

/// Per vertex v: l_bend(v) = min over the non-degenerate faces F around v
/// (welded by equal coordinates) of dot(unit(light − v), n_F); 0 for a
/// vertex of no such face.
std::vector<double> bent_light_terms(const geom::Mesh& mesh, const geom::Vec3d& light);

/// The shaded image (NaN stays NaN), then the edge filter when asked.
std::vector<float> shade_visible_fraction(const geom::Mesh& mesh, const ViewSamples& views, std::span<const float> v,
                                          const geom::Vec3d& light, const ShadingOptions& options);

/// App. B: a pixel with a hit whose value differs by more than `threshold`
/// from some 8-neighbour's gets (1/4, 1/2, 1/4) ⊗ (1/4, 1/2, 1/4) of its
/// 3 × 3 neighbourhood, the weights of NaN or outside pixels left out and the
/// rest renormalized; other pixels keep their value (one pass, from the input).
std::vector<float> edge_filter(std::span<const float> img, int width, int height, double threshold);

/// Rule (a) for one pair: whether s lies strictly behind the plane of the
/// triangle (a, b, c) on the side away from the eye (exact).
bool behind_receiver_plane(const geom::Vec3d& a, const geom::Vec3d& b, const geom::Vec3d& c, const geom::Vec3d& eye,
                           const geom::Vec3d& s);

}  // namespace vis
