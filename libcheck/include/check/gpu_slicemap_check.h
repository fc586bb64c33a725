#pragma once
/// Validating a GPU slicemap (ours from libvis/gl or anyone's, in the
/// SPEC.md layout) against the CPU rasterizer, the comparison of `viscell
/// validate-gpu --kind slicemap` (the command and tests/gl call these).
///
/// The CPU result with the chosen rules is the reference; every bit where
/// the GPU output differs is classified by looking at the triangles whose
/// projection comes within a pixel of the column's sample point, with exact
/// decisions where they exist:
///  - coverage_tie: a triangle that sets or toggles the bit has the sample
///    point exactly on a projected edge or vertex line — exactly on the input
///    coordinates (vis::orient2d_at = 0; perspective: vis::persp_edge = 0) or on its snapped fixed-point edges
///    (integer edge function = 0 with the gpu or the llvmpipe snapping): the
///    fill convention decides, and drivers choose it differently.
///  - snapping: such a triangle's coverage of the sample differs between the
///    exact rules, the gpu rules (16.8 from double) and the llvmpipe rules
///    (16.8 from binary32): the sub-pixel snapping decides.
///  - depth_tie: a triangle covering the sample has its crossing, in a
///    depth model that differs from the CPU's only in arithmetic (binary32
///    against double), on the other side of the cell boundary the bit
///    depends on (surface: cell s's bounds s and s + 1; solid: its centre
///    s + ½): the interpolation arithmetic decides. The depth models: the
///    double plane through the unsnapped vertices (the exact rules'
///    crossing, rounded), the gpu rules' double plane through the snapped
///    vertices, llvmpipe's binary32 plane.
///  - snapping: a depth model with snapped vertices and one without on two
///    sides of that boundary.
///  - Then two windows, for GPUs whose arithmetic or snapping neither model
///    has: depth_tie for a crossing within the depth tolerance of the
///    boundary or exactly on it (vis::orient3d_at or persp_depth = 0); snapping for one
///    within the depth shift of 1/256-pixel vertex moves.
///  - unexplained: none of these (a real error of the GPU output, or of ours).
/// "Sets or toggles the bit": surface, the triangle's crossing cell is s
/// (within the depth tolerance); solid, its prefix covers s (m > s).
///
/// Depth tolerance (slices): 2^-20 · (1 + |t| + (|∂t/∂u| + |∂t/∂v|) · (W + H)),
/// many binary32 roundings of the values the plane combines; snapped vertex
/// positions move a crossing by up to (|∂t/∂u| + |∂t/∂v|) / 256, counted as
/// snapping.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"
#include "vis/image_io.h"
#include "vis/slicemap.h"

namespace check {

enum class GpuBitClass { kCoverageTie, kSnapping, kDepthTie, kUnexplained };
inline constexpr geom::EnumName<GpuBitClass> kGpuBitClassNames[] = {{GpuBitClass::kCoverageTie, "coverage_tie"},
                                                                    {GpuBitClass::kSnapping, "snapping"},
                                                                    {GpuBitClass::kDepthTie, "depth_tie"},
                                                                    {GpuBitClass::kUnexplained, "unexplained"}};
inline const char* to_string(GpuBitClass c) { return geom::enum_name(kGpuBitClassNames, c); }

/// One differing bit: image column (u, v), cell s, the voxel (i, j, k), the GPU's value.
struct GpuBitDiff {
  int u = 0, v = 0, s = 0;
  std::array<int, 3> voxel{0, 0, 0};
  bool gpu = false;
  GpuBitClass cls = GpuBitClass::kUnexplained;
};

struct GpuSlicemapCounts {
  uint64_t bits = 0;       ///< cells compared (W · H · N)
  uint64_t differing = 0;  ///< cells where the GPU output != the CPU result
  uint64_t coverage_tie = 0, snapping = 0, depth_tie = 0, unexplained = 0;
  /// Set bits of the GPU output beyond the grid's N cells (counted as unexplained too).
  uint64_t beyond_depth = 0;
  /// The first differing bits in (v, u, s) order, at most GpuCheckOptions::max_listed.
  std::vector<GpuBitDiff> first;
  /// Differing bits per column, row-major (v · W + u): the heat map.
  std::vector<uint32_t> per_column;
};

struct GpuCheckOptions {
  size_t max_listed = 20;  ///< GpuSlicemapCounts::first
};

/// Compares `gpu` (width × height columns, any words_per_column; missing
/// words read as 0) with `cpu` (a uniform surface or solid voxelization of
/// `mesh`, computed with `rules`) and classifies each differing bit.
/// Perspective grids: the triangles are the rasterizer's projected pieces
/// (clipped at the eye), the exact decisions those of the forward ray of the
/// pixel centre (vis::persp_edge, persp_depth), depths in slice coordinates.
/// Errors: kInvalidArgument (another mode, local slicing), kBadInput (the
/// GPU image's size differs from the grid's image).
geom::Result<GpuSlicemapCounts> compare_gpu_slicemap(const geom::Mesh& mesh, const vis::Slicemap& cpu,
                                                     const vis::PackedBits& gpu, vis::VoxelMode mode,
                                                     vis::RasterRules rules, const GpuCheckOptions& options = {});

/// Decodes a raw dump (`name` for messages): width · height · channels
/// little-endian uint32, C order (height, width, channels): channel c of
/// pixel (u, v) at (v · width + u) · channels + c, bit b of channel c being
/// cell 32c + b (the EXR layout's channels S0, S1, …). Errors: kBadInput
/// (size differs from the product), kInvalidArgument (a size < 1).
geom::Result<vis::PackedBits> decode_gpu_raw(std::string_view bytes, const std::string& name, int width, int height,
                                             int channels);

}  // namespace check
