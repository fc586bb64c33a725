#pragma once
/// Validating a GPU hidden-samples map (ours from libvis/gl or anyone's, in
/// the SPEC.md layout of `--out-hidden .exr`) against the CPU, the comparison
/// of `viscell validate-gpu --kind hidden` (the command and tests/gl call it).
///
/// The reference is the Hough method with a fragment shader's arithmetic
/// (vis::HoughFragments::compute: the GLSL reference's result, bit for bit
/// on an IEEE binary64 driver). Each differing bit (texel, sample) is
/// classified by what the triangles whose influence box comes within a pixel
/// of the texel do there:
///  - bin_tie: with one edge line's table texel replaced by its neighbour,
///    where the line lies within `tie_tolerance` of that bin's boundary (in
///    θ, radians, or in r, normalized source units), the triangles give the
///    GPU's bit: the arithmetic of the backprojection decides the bin.
///  - all_words: the triangles give the GPU's bit when each slab fragment
///    writes every word, not only those of the source rows its
///    backprojection spans (the thesis' lookup without that restriction).
///  - region_edge: the texel centre lies within `region_tolerance` pixels of
///    the influence box of a triangle whose fragment decides the bit: the
///    region's coverage (its arithmetic or fill convention) decides.
///  - exact_agrees: the GPU's bit is the exact answer (eq. 12.1, decided
///    with exact predicates): the GPU is right where the lookup is not.
///  - unexplained: none of these (a real error of the GPU output, or of ours).
/// Bits beyond the last sample count as unexplained (`beyond_samples`).

#include <cstdint>
#include <string>
#include <vector>

#include "geom/enum_names.h"
#include "geom/status.h"
#include "vis/bitmask.h"
#include "vis/hough_fragments.h"
#include "vis/image_io.h"

namespace check {

enum class HiddenBitClass { kBinTie, kAllWords, kRegionEdge, kExactAgrees, kUnexplained };
inline constexpr geom::EnumName<HiddenBitClass> kHiddenBitClassNames[] = {
    {HiddenBitClass::kBinTie, "bin_tie"},
    {HiddenBitClass::kAllWords, "all_words"},
    {HiddenBitClass::kRegionEdge, "region_edge"},
    {HiddenBitClass::kExactAgrees, "exact_agrees"},
    {HiddenBitClass::kUnexplained, "unexplained"}};
inline const char* to_string(HiddenBitClass c) { return geom::enum_name(kHiddenBitClassNames, c); }

struct HiddenBitDiff {
  int x = 0, y = 0, sample = 0;
  bool gpu = false;
  HiddenBitClass cls = HiddenBitClass::kUnexplained;
};

struct GpuHiddenCounts {
  uint64_t bits = 0;       ///< pairs compared (W · H · N)
  uint64_t differing = 0;  ///< pairs where the GPU map != the CPU map
  uint64_t bin_tie = 0, all_words = 0, region_edge = 0, exact_agrees = 0, unexplained = 0;
  uint64_t beyond_samples = 0;       ///< set bits of the GPU map beyond sample N − 1 (also unexplained)
  std::vector<HiddenBitDiff> first;  ///< the first differing bits in (y, x, sample) order
  std::vector<uint32_t> per_texel;   ///< differing bits per texel, row-major: the heat map
};

struct GpuHiddenOptions {
  size_t max_listed = 20;
  double tie_tolerance = 1.0 / 65536;  ///< θ (radians) and r (normalized source units)
  double region_tolerance = 1.0 / 64;  ///< pixels
};

/// Compares `gpu` with `cpu` (= model.compute()), classifying each differing
/// bit; `exact` is the exact map of the same problem (compute_hidden_samples
/// with kExact) for exact_agrees. Errors: kBadInput (the GPU map's size
/// differs from the receiver map's).
geom::Result<GpuHiddenCounts> compare_gpu_hidden(const vis::HoughFragments& model, const vis::HiddenMap& cpu,
                                                 const vis::HiddenMap& exact, const vis::PackedBits& gpu,
                                                 const GpuHiddenOptions& options = {});

}  // namespace check
