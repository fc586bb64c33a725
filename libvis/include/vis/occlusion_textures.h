#pragma once
/// Plausible soft shadows from occlusion textures (thesis ch. 11), seen from
/// the camera of vis::compute_view_samples. EXPERIMENTAL: issue 21.
///
/// Lights. A rect light (ShadowLight kRect), or a distant square light, the
/// sun (OcclusionSun: the light travels along a direction, its directions
/// fill a square of angular width α about it; the limit of a rect light of
/// side 2·tan(α/2)·L at distance L → ∞). Not the thesis' Gaussian disc sun.
///
/// Frame. Rect light (corner o, edges U, V, centre c): n = unit(U × V),
/// turned towards the mesh's vertex centroid; a world point x has
/// coordinates (a, b, d) with x − c = a·U + b·V + d·n (d, the depth, is the
/// distance to the light plane; (a, b) are affine coordinates along U and V,
/// so the light is the square [−½, ½]² even when U, V are not orthogonal).
/// Sun: n = unit(direction), e1 = unit(geom::any_perpendicular(n)),
/// e2 = n × e1, (a, b, d) = (e1·x, e2·x, n·x) (world units).
///
/// Slices (§1.4). The depth range [z0, z1] of the mesh (rect: z0 clamped to
/// ≥ 0) is cut into K equal slabs [z_k, z_{k+1}) of thickness h; each
/// triangle is clipped to each slab it meets (in (a, b, d), double) and the
/// clipped polygon is projected onto the slab's far plane z_{k+1}:
///  - orthographic: along n; texture coordinates (u, v) = (a, b);
///  - perspective (rect lights only): from a centre of projection (COP) at
///    distance D behind the light's centre, on −n, the near plane fitted to
///    the light (the light is the window [−½, ½]² of the frustum); texture
///    coordinates (u, v) = (a, b)·D/(D + d), the point where the line from
///    the COP through x meets the light plane (the same for every slab). D is
///    the largest distance at which the frustum through the light still holds
///    every vertex: D = min over vertices with m = max(|a|, |b|) > ½ of
///    d/(2m − 1), clamped to [1e-3, 1e3]·max(z1, |U|, |V|) (the upper end
///    when no vertex lies outside the light's prism: nearly orthographic;
///    stats.cop_distance). Continuous surfaces tilted towards the light then break along
///    lines through the COP, not along n (fig. 11.5; the tilted plate of the
///    reference tests leaks as much either way: --project-successor closes
///    it), and every kernel lies inside the frustum (fig. 11.6).
/// The texture of every slab is a square domain of R × R square texels over
/// the bounding box of the projected clipped pieces (padded by 1e-9 of its
/// size). A texel is covered iff its centre lies in (or on the boundary of)
/// a projected polygon (a centre-sample fill written here, not vis/raster.h).
/// With `successor_projection` (§1.4 "Light leaks", fig. 11.7) each slab's
/// coverage is also ORed into the next slab's texture (farther from the
/// light), which closes the gaps of thin tilted geometry and overestimates
/// umbrae a little.
///
/// Filters (§1.2) give the mean occlusion o over a square kernel of side w
/// texels centred at c (texels outside the texture: unoccluded):
///  - kSat: summed-area tables (uint32, (R+1)²), S bilinear inside a texel,
///    so four bilinear lookups give the EXACT mean of the piecewise-constant
///    texture over any square (a point lookup below 1e-6 texel of side).
///  - kNBuffers (Décoret 2005, with the mean instead of the max): level l
///    holds the exact mean over [i, i+2^l) × [j, j+2^l) at every integer
///    corner (i, j) ∈ [−2^l, R]² (built by the dyadic four-lookup recurrence,
///    float, exact); one bilinear lookup of level l at the kernel's
///    continuous corner gives the exact mean of a square of side exactly 2^l
///    anywhere. Other sides: λ = log2(w), l = ⌊λ⌋, f = λ − l, o =
///    (1 − f)·mean_{2^l} + f·mean_{2^(l+1)}, both centred at c (w < 1: the
///    side-1 mean; above the top level L: the side-2^L mean). Bound, for any
///    texture: |o − exact| ≤ (1 − f)·(1 − r_l²) + f·(1 − r_{l+1}²), r_j =
///    min(w, 2^j)/max(w, 2^j) (nbuffers_error_bound: 0 at w = 2^l, at most
///    0.5 between; the area between nested squares bounds each term).
///  - kMipmap: the GPU's trilinear approximation: a power-of-two pyramid
///    (P = next power of two ≥ R, zero padded; level l texel = mean of its 2^l
///    × 2^l block), the same λ, l, f; o = (1 − f)·bilinear_l(c) +
///    f·bilinear_{l+1}(c), texel centres at (i + ½)·2^l, zero border. Exact
///    for w = 2^l centred on a level-l texel centre and wherever the texture
///    is constant over the square of side 3·2^(l+1) about c; otherwise its
///    weights sit on aligned blocks up to 1.5 level texels off the kernel, so
///    no bound below 1 holds for every texture (the blocky artefacts of
///    fig. 11.3); the measured error is in docs/ACCURACY.md.
/// Levels are built only up to the largest kernel the light can give (rect:
/// the light's side in texels; sun: (z1 − z0)·2·tan(α/2) in texels).
///
/// Kernel (eq. 11.4). For a view sample P = (aP, bP, dP) and a slab whose far
/// plane z = z_{k+1} lies strictly between the light and P (z < dP − ε): the
/// rays from P to the light cross that plane in the square of side
/// σ = (dP − z)/dP (rect, in (a, b) units: eq. 11.4 with size(S) = 1) centred
/// at (z/dP)·(aP, bP), or σ = (dP − z)·2·tan(α/2) centred at (aP, bP) (sun);
/// perspective scales both by D/(D + z). o_k = the filter's mean over it.
/// Self-shadowing (§1.4): the slab holding P is never used, and the one just
/// above it (the nearest used) is faded in linearly with the distance of P
/// from that slab's far plane: o ← clamp((dP − z)/h, 0, 1)·o, so V does not
/// jump where a surface crosses a slab plane.
///
/// Fusion (§1.3, fig. 11.4), V from the o_k of the slabs used:
///  - kProbabilistic (eq. 11.5, default): V = Π_k (1 − o_k);
///  - kSum: V = max(0, 1 − Σ_k o_k) (additive, too dark);
///  - kMax: V = 1 − max_k o_k (one occluder only, too bright).
/// Receiver plane (`receiver_plane`, default on): V is then multiplied by
/// the fraction of the light on the eye's side of the plane of P's hit
/// triangle (rect: of its area; sun: of its square of directions; exact, by
/// clipping the light's parameter square), as rule (a) of
/// vis::compute_shadows and SPEC.md count light behind that plane as hidden
/// (the thesis combines V with the diffuse shading instead, §1.5). Off: occlusion
/// by the slices only. NaN where the pixel's ray hits nothing.
///
/// Exact (up to the texels, with kSat) for a light, planar occluders and
/// receivers that are all parallel and occluders lying on slab far planes;
/// otherwise plausible: an occluder inside slab k is moved to z_{k+1}
/// (kernel sizes off by up to one slab thickness, the error falls as 1/K),
/// surfaces parallel to n project to nothing (light leaks; orthographic
/// worst), overlapping occluders of different slabs are fused as if
/// independent, occluders in the slab of P are missed. Measured errors
/// against Embree-equal references: docs/ACCURACY.md "Occlusion textures".
///
/// Threads (TBB): slabs, then rows of pixels (the shading slab by slab, each
/// pixel's fusion in slab order); identical for any thread count.

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "geom/enum_names.h"
#include "geom/mesh.h"
#include "geom/progress.h"
#include "geom/status.h"
#include "vis/soft_shadows.h"

namespace vis {

enum class OcclusionFilter { kMipmap, kNBuffers, kSat };
inline constexpr geom::EnumName<OcclusionFilter> kOcclusionFilterNames[] = {
    {OcclusionFilter::kMipmap, "mipmap"}, {OcclusionFilter::kNBuffers, "nbuffers"}, {OcclusionFilter::kSat, "sat"}};
inline geom::Result<OcclusionFilter> parse_occlusion_filter(std::string_view name) {
  return geom::parse_enum(kOcclusionFilterNames, name, "occlusion filter");
}
inline const char* to_string(OcclusionFilter f) { return geom::enum_name(kOcclusionFilterNames, f); }

enum class OcclusionFusion { kProbabilistic, kSum, kMax };
inline constexpr geom::EnumName<OcclusionFusion> kOcclusionFusionNames[] = {
    {OcclusionFusion::kProbabilistic, "probabilistic"}, {OcclusionFusion::kSum, "sum"}, {OcclusionFusion::kMax, "max"}};
inline geom::Result<OcclusionFusion> parse_occlusion_fusion(std::string_view name) {
  return geom::parse_enum(kOcclusionFusionNames, name, "occlusion fusion");
}
inline const char* to_string(OcclusionFusion f) { return geom::enum_name(kOcclusionFusionNames, f); }

enum class OcclusionProjection { kOrthographic, kPerspective };
inline constexpr geom::EnumName<OcclusionProjection> kOcclusionProjectionNames[] = {
    {OcclusionProjection::kOrthographic, "orthographic"}, {OcclusionProjection::kPerspective, "perspective"}};
inline geom::Result<OcclusionProjection> parse_occlusion_projection(std::string_view name) {
  return geom::parse_enum(kOcclusionProjectionNames, name, "occlusion projection");
}
inline const char* to_string(OcclusionProjection p) { return geom::enum_name(kOcclusionProjectionNames, p); }

/// A distant square light: `direction` the light travels (non-zero),
/// `angle_rad` the full angular width of the square, in (0, π/2).
struct OcclusionSun {
  geom::Vec3d direction{0, 0, -1};
  double angle_rad = 0.01;
};

struct OcclusionTextureOptions {
  int slices = 16;                                                      ///< K in [1, 64]
  int tex_res = 256;                                                    ///< R in [16, 4096]
  OcclusionFilter filter = OcclusionFilter::kSat;                       ///< §1.2
  OcclusionFusion fusion = OcclusionFusion::kProbabilistic;             ///< §1.3
  OcclusionProjection projection = OcclusionProjection::kOrthographic;  ///< §1.4 (perspective: rect lights)
  bool successor_projection = false;  ///< §1.4 light leaks: slab k also into slab k+1
  bool receiver_plane = true;         ///< V × the light's fraction in front of the receiver's plane (see Fusion)
  const geom::Progress* progress = nullptr;  ///< stage "occlusion_textures", kCancelled
};

struct OcclusionTextureStats {
  int slices = 0, tex_res = 0;
  int levels = 0;                       ///< pyramid levels built (mipmap, nbuffers; 0 for sat)
  double depth_min = 0, depth_max = 0;  ///< z0, z1
  double texel = 0;                     ///< texel side in (u, v) units (rect: light = 1; sun: world)
  double cop_distance = 0;              ///< perspective: D (0: orthographic)
  uint64_t clipped_polygons = 0;        ///< (triangle, slab) pieces filled
  uint64_t covered_texels = 0;          ///< over all slabs (after the successor projection)
  uint64_t lookups = 0;                 ///< (view sample, slab) pairs used
  uint64_t empty_lookups = 0;           ///< of those, kernels away from the slab's covered texels: o = 0, no lookup
  uint64_t bytes = 0;                   ///< textures and filter tables
  double ms_slices = 0, ms_filter = 0, ms_shade = 0;
};

/// Bytes of the K textures and their filter tables at resolution R, for
/// kernels up to `max_kernel_texels` wide (the pyramid's levels).
uint64_t estimate_occlusion_texture_bytes(int slices, int tex_res, OcclusionFilter filter = OcclusionFilter::kSat,
                                          double max_kernel_texels = 1e300);

/// V per pixel (row-major, like vis::visible_fraction) for a rect light.
/// kInvalidArgument for a light that is not a validated rect, K or R out of
/// range, views not from this mesh; kCancelled.
geom::Result<std::vector<float>> occlusion_texture_visibility(const geom::Mesh& mesh, const ViewSamples& views,
                                                              const ShadowLight& light,
                                                              const OcclusionTextureOptions& options = {},
                                                              OcclusionTextureStats* stats = nullptr);

/// The same for a distant square light (orthographic slicing only:
/// kInvalidArgument for kPerspective, a zero or non-finite direction, an
/// angle outside (0, π/2)).
geom::Result<std::vector<float>> occlusion_texture_visibility(const geom::Mesh& mesh, const ViewSamples& views,
                                                              const OcclusionSun& sun,
                                                              const OcclusionTextureOptions& options = {},
                                                              OcclusionTextureStats* stats = nullptr);

/// One occlusion texture prefiltered for square box kernels (the filters
/// above), for the shading loop and for tests.
struct BoxFilterTexture {
  OcclusionFilter filter = OcclusionFilter::kSat;
  int res = 0;                       ///< R
  int levels = 0;                    ///< top level L (mipmap, nbuffers)
  int pyramid = 0;                   ///< mipmap: P, the padded power of two
  std::vector<uint32_t> sat;         ///< kSat: (R+1)², S[j·(R+1) + i] = texels in [0, i) × [0, j)
  std::vector<float> data;           ///< kMipmap, kNBuffers: the levels, one after another
  std::vector<size_t> level_offset;  ///< start of level l in data
  std::vector<int> level_size;       ///< side of level l (nbuffers: R + 2^l + 1 corners from −2^l)
  uint64_t bytes() const { return uint64_t(sat.size()) * 4 + uint64_t(data.size()) * 4; }
};

/// Levels a pyramid needs for kernels up to `max_kernel_texels` wide at
/// resolution R: min(⌈log2 R⌉, ⌈log2 max⌉), at least 0.
int box_filter_levels(int res, double max_kernel_texels);

/// Builds the filter of an R × R binary texture (row-major, 0 or 1; R in
/// [1, 4096]) with `levels` pyramid levels above the base (clamped to
/// ⌈log2 R⌉). kInvalidArgument for a wrong size or R.
geom::Result<BoxFilterTexture> build_box_filter(OcclusionFilter filter, int res, std::span<const uint8_t> texels,
                                                int levels);

/// The filter's mean occlusion over the square of side w ≥ 0 texels centred
/// at (cx, cy) (texel coordinates: texel (i, j) covers [i, i+1) × [j, j+1)),
/// clamped to [0, 1]. `base` is the binary texture (kSat's point lookup).
double box_filter_mean(const BoxFilterTexture& f, const uint8_t* base, double cx, double cy, double w);

/// The bound on |kNBuffers − exact mean| for a kernel of side w with top
/// level L (see the header comment); 0 at the dyadic sides.
double nbuffers_error_bound(double w, int levels);

/// V from the occlusions o_k ∈ [0, 1] of the slabs used, by the rule.
double fuse_occlusion(OcclusionFusion fusion, std::span<const double> occlusions);

}  // namespace vis
