#pragma once
/// Shaped and coloured planar light sources for the bitmask visibility
/// sampling (thesis ch. 12 §4): "place the samples where there is light"
/// (a mask image over the source) and colour-textured sources ("an array of
/// color values, and an array of bitmasks indicating which samples are
/// associated to each color"), with the coloured shadow counted per group.
///
/// Pictures over the source. A mask or a texture is an image over the
/// source's (u, v) square: pixel column px covers u ∈ [px/w, (px+1)/w) and
/// pixel row py covers v ∈ [py/h, (py+1)/h), u = 1 (v = 1) falling in the
/// last column (row). Row 0 is v = 0: the layout of every map `viscell
/// visibility` writes (texel (x, y) is image row y) and of image_io (row 0
/// first), so a picture and a map over the same patch line up pixel for
/// pixel. A sample takes the pixel that contains it (nearest, no filtering).

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "geom/status.h"
#include "vis/bitmask.h"

namespace vis {

/// An image over the source: `channels` floats per pixel, pixel (px, py)
/// at pixels[(py · width + px) · channels + c].
struct SourcePicture {
  std::string name;  ///< the file, for messages
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;
  /// The first channel of the pixel containing sample (u, v) (see above).
  const float* at(const SourceSample& s) const;
};

/// Reads a source mask as one channel (the value tested > 0):
///  - PNG (any type): the largest of the pixel's channels, alpha included,
///    so a pixel is kept iff any channel is > 0;
///  - EXR: the channel named Y, else V, else A, else the only channel (FLOAT,
///    HALF or UINT); several channels without one of these names is kBadInput.
/// Errors (naming the file): kInvalidArgument for an extension other than
/// .png / .exr; kBadInput for an undecodable file or a non-finite value
/// (with its pixel); kIo.
geom::Result<SourcePicture> read_source_mask(const std::string& path);

/// Reads a source texture as three channels R, G, B (linear, no gamma):
///  - PNG: grey → (g, g, g); grey + alpha → (g, g, g); RGB; RGBA → RGB
///    (alpha ignored); 8-bit value s → s/255, 16-bit → s/65535;
///  - EXR: channels R, G and B (FLOAT or HALF), else a grey channel Y, V or
///    the only channel → (g, g, g).
/// Errors (naming the file): kInvalidArgument for an extension other than
/// .png / .exr; kBadInput for an undecodable file, a UINT channel, no usable
/// channel, a value that is not finite or is negative (with its pixel); kIo.
geom::Result<SourcePicture> read_source_texture(const std::string& path);

/// The samples whose mask pixel is > 0, in their original order (the
/// effective samples). kBadInput naming the mask when none remains.
geom::Result<std::vector<SourceSample>> samples_inside_mask(std::span<const SourceSample> samples,
                                                            const SourcePicture& mask);

/// One colour of a textured source and the samples that carry it.
struct ColorGroup {
  std::array<float, 3> color{0, 0, 0};
  uint64_t count = 0;             ///< samples in the group
  std::vector<uint64_t> members;  ///< `words` words, bit i set iff sample i has this colour
};

/// Samples grouped by colour: every sample is in exactly one group.
struct ColorGroups {
  int num_samples = 0, words = 0;  ///< words = ceil(num_samples / 64), as in HiddenMap
  std::vector<ColorGroup> groups;  ///< in the order of each colour's first sample
};

/// Groups the samples by the exact (float) colour of their texture pixel.
/// Precondition: 1 ≤ samples.size() ≤ 2^20, texture has 3 channels. Time
/// O(N log G) for G colours.
ColorGroups group_samples_by_color(std::span<const SourceSample> samples, const SourcePicture& texture);

/// The coloured shadow, RGB interleaved, H × W × 3 row-major: per texel
/// Σ_c colour_c · popcount(members_c & ~hidden) / N, summed in double over
/// the groups in order, then rounded to float. With one white group it is
/// shadow_from_hidden. Precondition: groups.num_samples == map.num_samples.
std::vector<float> colored_shadow(const HiddenMap& map, const ColorGroups& groups);

}  // namespace vis
