#pragma once
/// The slicemap voxelization in GLSL 4.5 (thesis ch. 7 §3), run on the GL
/// driver of a vis::gl::Context: the reference that `viscell gpu voxelize`
/// runs and `viscell validate-gpu` checks against the CPU rasterizer.
///
/// Passes (as in the source document, in a modern core profile):
///  - One draw of the whole mesh into K ≤ 8 GL_RGBA32UI colour attachments
///    of the grid's W × H image (4 × 32 = 128 cells per attachment, bit b of
///    channel c = cell 32c + b: the SPEC.md layout); columns deeper than
///    1024 cells take one more draw per 1024 cells.
///  - surface: each fragment writes the one-bit mask of its cell floor(t)
///    (t = N: cell N − 1; t outside [0, N]: nothing), OR-ed into the targets
///    by glLogicOp(GL_OR).
///  - solid: each fragment writes the prefix mask of the m cells whose
///    centres lie at or before it, m = clamp(floor(t + ½), 0, N) computed
///    exactly as floor(t) + (t − floor(t) ≥ ½), XOR-ed by glLogicOp(GL_XOR):
///    the parity of crossings behind each centre (SPEC.md solid semantics;
///    the thesis' half-voxel shift is replaced by sampling centres). The
///    thesis looks both masks up in a 1D cellmask texture; GLSL 4.5 builds
///    them with integer shifts, which are exact.
///  - Depth clamp is enabled, as in the thesis, but nothing depends on it:
///    the slice coordinate t travels as a noperspective varying (clip z is
///    0), not as gl_FragCoord.z, which passes through the depth-range
///    transform and which llvmpipe does not clamp in the shader. The
///    fragment shader clamps t itself (the cases above).
///  - local slicing (§3.3): the thesis' near and far depth textures in one
///    pass, min(t) and min(−t) per column blended into a GL_RG32F target
///    (glBlendEquation(GL_MIN)); the voxelization pass fetches them and maps t to
///    (t − near) · (N / (far − near)) in binary32 (0 when far = near). The
///    slicemap's near_depth / far_depth are these binary32 values.
///  - Window coordinates equal the grid-space (u, v) rounded to binary32:
///    the viewport is (−P/2, −P/2, P, P) with P the largest power of two
///    within GL_MAX_VIEWPORT_DIMS and the viewport bounds, and the vertex
///    shader scales by 2/P, so every transform is an exact power of two.
///    Vertices must lie within ±P/2 pixels (else llvmpipe would clip x / y
///    and make new vertices): kInvalidArgument otherwise.
///  - Perspective grids (vis/grid.h): the vertices are the CPU rasterizer's
///    projected (px, py, q = 1/depth), triangles crossing the plane at the
///    eye replaced by the same clipped pieces (vis/perspective_camera.h); q
///    is interpolated (affine in screen space) and the shader computes t =
///    (1/q − near) · (N/(far − near)) in binary32.
///
/// Uniform or local slicing, modes surface and solid. On Mesa's
/// llvmpipe the result equals vis::voxelize with RasterRules::kLlvmpipe bit
/// for bit (tests/gl); with another driver, `viscell validate-gpu` tells
/// which bits differ and why (orthographic grids, uniform slicing).

#include <cstdint>

#include "geom/mesh.h"
#include "geom/status.h"
#include "vis/gl/egl_context.h"
#include "vis/grid.h"
#include "vis/slicemap.h"

namespace vis::gl {

struct GlVoxelizeStats {
  int targets = 0;   ///< colour attachments per draw
  int draws = 0;     ///< draws of the mesh (1 per 1024 cells)
  int viewport = 0;  ///< P
  double ms_upload = 0, ms_draw = 0, ms_readback = 0;
};

/// Voxelizes `mesh` in `grid` with the GLSL passes (options.mode surface or
/// solid; options.rules is ignored: the driver decides). Errors:
/// kUnsupported (another mode, an image
/// larger than the driver allows), kInvalidArgument (bad grid, a vertex
/// beyond ±P/2 pixels), kInternal (a GL error, with its code).
geom::Result<Slicemap> voxelize(Context& context, const geom::Mesh& mesh, const GridSpec& grid,
                                const VoxelizeOptions& options, GlVoxelizeStats* stats = nullptr);

}  // namespace vis::gl
