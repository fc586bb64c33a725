#pragma once
/// Plausible soft shadows from occlusion textures (thesis ch. 11), seen from
/// the camera of vis::compute_view_samples. EXPERIMENTAL: issue 21, first
/// slice — orthographic slicing, rectangular lights, summed-area tables (the
/// exact box filter) and the probabilistic fusion only; no perspective
/// slicing, no projection of a slice on its successor, no mipmaps or
/// NBuffers, no sum / max fusion, no directional light yet.
///
/// Frame. The rect light (corner o, edges U, V, centre c) spans the plane
/// {c + a·U + b·V}; n = unit(U × V), turned towards the mesh's vertex
/// centroid. A world point x has coordinates (a, b, d): x − c = a·U + b·V + d·n
/// (d, the depth, is the distance to the light plane; (a, b) are affine
/// coordinates along U and V, so the light is the square [−½, ½]² even when
/// U, V are not orthogonal).
///
/// Slices. The depth range [z0, z1] of the mesh's vertices (z0 clamped to
/// ≥ 0) is cut into K equal slabs [z_k, z_{k+1}); each triangle is clipped to
/// each slab it meets (in (a, b, d), double) and the clipped polygon is
/// projected along n onto the slab's far plane z_{k+1} (orthographic). The
/// occlusion texture of slab k is the R × R binary coverage of those
/// projections over the bounding box of the vertices' (a, b): a texel is
/// covered iff its centre lies in (or on the boundary of) a projected
/// polygon (a centre-sample fill written here, not vis/raster.h).
///
/// Filter (§1.2). Per slab a summed-area table S (uint32, (R+1)²); S is
/// bilinear inside each texel, so bilinear interpolation of S at the four
/// corners of a kernel gives the exact mean of the piecewise-constant texture
/// over any axis-aligned rectangle (texels outside the texture: unoccluded).
///
/// Kernel (eq. 11.4). For a view sample P = (aP, bP, dP) and a slab whose far
/// plane z = z_{k+1} lies strictly between the light and P (z < dP − ε, so
/// the slab holding P is never used: no self-shadowing, no nearby occluders
/// either), the rays from P to the light cross that plane in the square of
/// side s = (dP − z)/dP (in (a, b) units: eq. 11.4, size(S) = 1) centred at
/// (z/dP)·(aP, bP). o_k = the SAT mean over that square (a point lookup when
/// the square is below 1e-12 texel²).
///
/// Fusion (eq. 11.5). V(P) = Π_k (1 − o_k). NaN where the pixel's ray hits
/// nothing. V is occlusion only: no receiver-plane term (unlike rule (a) of
/// vis::compute_shadows) — a point whose plane hides part of the light keeps
/// that part.
///
/// Exact (up to the texels) for a light, planar occluders and receivers that
/// are all parallel and occluders lying on slab far planes; otherwise
/// plausible: an occluder inside slab k is moved to z_{k+1} (kernel sizes off
/// by up to one slab thickness), surfaces parallel to n project to nothing
/// (light leaks), overlapping occluders of different slabs are fused as if
/// independent. Measured errors: docs/ACCURACY.md.
///
/// Threads (TBB): slabs, then rows of pixels; identical for any thread count.

#include <cstdint>
#include <vector>

#include "geom/mesh.h"
#include "geom/progress.h"
#include "geom/status.h"
#include "vis/soft_shadows.h"

namespace vis {

struct OcclusionTextureOptions {
  int slices = 16;                           ///< K in [1, 64]
  int tex_res = 256;                         ///< R in [16, 4096]
  const geom::Progress* progress = nullptr;  ///< stage "occlusion_textures", kCancelled
};

struct OcclusionTextureStats {
  int slices = 0, tex_res = 0;
  double depth_min = 0, depth_max = 0;  ///< z0, z1
  double texel_a = 0, texel_b = 0;      ///< texel size in (a, b) units (light = 1)
  uint64_t clipped_polygons = 0;        ///< (triangle, slab) pieces filled
  uint64_t covered_texels = 0;          ///< over all slabs
  uint64_t lookups = 0;                 ///< (view sample, slab) box filters
  uint64_t bytes = 0;                   ///< textures and tables
  double ms_slices = 0, ms_sat = 0, ms_shade = 0;
};

/// Bytes of the K textures and tables at resolution R.
uint64_t estimate_occlusion_texture_bytes(int slices, int tex_res);

/// V per pixel (row-major, like vis::visible_fraction). kInvalidArgument for
/// a light that is not a validated rect, K or R out of range, views not from
/// this mesh; kCancelled.
geom::Result<std::vector<float>> occlusion_texture_visibility(const geom::Mesh& mesh, const ViewSamples& views,
                                                              const ShadowLight& light,
                                                              const OcclusionTextureOptions& options = {},
                                                              OcclusionTextureStats* stats = nullptr);

}  // namespace vis
