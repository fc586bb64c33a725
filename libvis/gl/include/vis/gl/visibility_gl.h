#pragma once
/// The bitmask visibility sampling in GLSL 4.5 (thesis ch. 12 §3, the Hough
/// method), run on the GL driver of a vis::gl::Context: the reference that
/// `viscell gpu visibility` runs and `viscell validate-gpu --kind hidden`
/// checks against the CPU.
///
/// Passes (as in the source document, in a modern core profile):
///  - The triangles rasterized by the CPU set-up (vis::HoughFragments: the
///    same degenerate, shaft and back-face culling) are drawn once per 1024
///    samples into up to 8 GL_RGBA32UI colour attachments of the W × H
///    receiver map (4 × 32 = 128 samples per attachment, bit b of channel c
///    = sample 32c + b: the SPEC.md layout of `--out-hidden .exr`), OR-ed by
///    glLogicOp(GL_OR).
///  - Geometry shader: the influence region of eq. 12.3, the box of the
///    projections of the triangle (clipped to the receiver's side) from the
///    four source corners onto the receiver plane, with the CPU's margin; it
///    emits a quad one pixel larger, and passes the box and the triangle's
///    heights over the source plane to the fragments as flat varyings.
///  - Fragment shader: the CPU's row test of the box (so the fragments are
///    exactly the CPU's, whatever the coverage rules), the texel's point,
///    the triangle backprojected onto the source (the slab fast path, or the
///    triangle clipped to the slab), each edge's line mapped to its (θ, r)
///    table texel, the masks fetched from the texture of bitmasks (a
///    GL_RGBA32UI 2D array: x = r, y = θ, layer = pair of 64-bit words),
///    AND-ed, written for the words the backprojection may touch.
///  - All arithmetic is binary64 (`precise`, so no contraction), in the
///    CPU's order: on a driver with IEEE binary64 (llvmpipe) the result equals
///    vis::HoughFragments::compute (compute_hidden_samples with
///    stepped_rows = false) bit for bit (tests/gl).
///
/// The hough method only, bound aabb (the thesis' region); no decorrelation
/// and no height field (kUnsupported).

#include "geom/status.h"
#include "vis/bitmask.h"
#include "vis/gl/egl_context.h"
#include "vis/hough_fragments.h"

namespace vis::gl {

struct GlVisibilityStats {
  int targets = 0;  ///< colour attachments per draw
  int draws = 0;    ///< draws of the triangles (1 per 1024 samples)
  uint64_t triangles = 0;
  double ms_upload = 0, ms_draw = 0, ms_readback = 0;
};

/// The hidden-samples map of `model` computed by the GLSL passes. Errors:
/// kUnsupported (another bound, decorrelation, a height field, a map or
/// table larger than the driver allows), kInternal (a GL error, with its code).
geom::Result<HiddenMap> compute_hidden_samples(Context& context, const HoughFragments& model,
                                               GlVisibilityStats* stats = nullptr);

}  // namespace vis::gl
