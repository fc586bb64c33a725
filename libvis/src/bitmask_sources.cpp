// Shaped and coloured planar sources for the bitmask visibility sampling:
// the mask and texture pictures over the source, the effective samples, the
// colour groups and the coloured shadow.
// Based on: thesis ch. 12 §4 (any planar light source, colour-textured sources).
#include "vis/bitmask_sources.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <map>

#include "geom/file_util.h"
#include "vis/image_io.h"

namespace vis {
namespace {

using geom::Error;
using geom::Status;

// The pixel index along one axis of a picture of `n` pixels: floor(t · n),
// t = 1 in the last pixel (t ∈ [0, 1] is a precondition of the samples).
int pixel_index(double t, int n) { return std::clamp(int(std::floor(t * n)), 0, n - 1); }

Status bad(const std::string& path, const std::string& what) {
  return Status(Error::kBadInput, what, geom::FileLoc{path});
}

std::string pixel_name(const SourcePicture& p, size_t k) {
  const size_t px = k / size_t(p.channels);
  return "pixel (" + std::to_string(px % size_t(p.width)) + ", " + std::to_string(px / size_t(p.width)) + ")";
}

// Which reader a path needs, by extension.
enum class PictureFormat { kPng, kExr };
geom::Result<PictureFormat> picture_format(const std::string& path, const char* what) {
  const std::string ext = geom::lower_extension(path);
  if (ext == "png") return PictureFormat::kPng;
  if (ext == "exr") return PictureFormat::kExr;
  return Status(Error::kInvalidArgument, std::string(what) + " must be a .png or .exr file", geom::FileLoc{path});
}

// The channel of `img` called one of `names` (first match in that order),
// else its only channel, else nullptr.
const ImageChannel* named_or_only(const Image& img, std::initializer_list<const char*> names) {
  for (const char* n : names)
    if (const ImageChannel* c = img.find(n)) return c;
  return img.channels.size() == 1 ? &img.channels[0] : nullptr;
}

std::string channel_list(const Image& img) {
  std::string s;
  for (const ImageChannel& c : img.channels) s += (s.empty() ? "" : ", ") + c.name;
  return s;
}

}  // namespace

const float* SourcePicture::at(const SourceSample& s) const {
  const int px = pixel_index(s[0], width), py = pixel_index(s[1], height);
  return pixels.data() + (size_t(py) * size_t(width) + size_t(px)) * size_t(channels);
}

geom::Result<SourcePicture> read_source_mask(const std::string& path) {
  auto format = picture_format(path, "a source mask");
  if (!format) return format.status();
  SourcePicture out;
  out.name = path;
  out.channels = 1;
  if (*format == PictureFormat::kPng) {
    auto png = read_png(path);
    if (!png) return png.status();
    out.width = png->width, out.height = png->height;
    out.pixels.resize(size_t(out.width) * size_t(out.height));
    for (size_t p = 0; p < out.pixels.size(); ++p) {
      const float* c = png->pixels.data() + p * size_t(png->channels);
      out.pixels[p] = *std::max_element(c, c + png->channels);  // > 0 iff any channel is
    }
  } else {
    auto exr = read_exr(path);
    if (!exr) return exr.status();
    const ImageChannel* ch = named_or_only(*exr, {"Y", "V", "A"});
    if (!ch)
      return bad(path,
                 "a source mask needs a channel Y, V or A, or a single channel (it has " + channel_list(*exr) + ")");
    out.width = exr->width, out.height = exr->height;
    if (ch->type == PixelType::kUint) out.pixels.assign(ch->u.begin(), ch->u.end());  // u > 0 iff float(u) > 0
    else out.pixels = ch->f;
  }
  for (size_t k = 0; k < out.pixels.size(); ++k)
    if (!std::isfinite(out.pixels[k]))
      return bad(path, "source mask value at " + pixel_name(out, k) + " is not finite");
  return out;
}

geom::Result<SourcePicture> read_source_texture(const std::string& path) {
  auto format = picture_format(path, "a source texture");
  if (!format) return format.status();
  SourcePicture out;
  out.name = path;
  out.channels = 3;
  if (*format == PictureFormat::kPng) {
    auto png = read_png(path);
    if (!png) return png.status();
    out.width = png->width, out.height = png->height;
    const size_t n = size_t(out.width) * size_t(out.height);
    out.pixels.resize(n * 3);
    const bool grey = png->channels <= 2;  // grey or grey + alpha
    for (size_t p = 0; p < n; ++p) {
      const float* c = png->pixels.data() + p * size_t(png->channels);
      for (int k = 0; k < 3; ++k) out.pixels[p * 3 + size_t(k)] = grey ? c[0] : c[k];
    }
  } else {
    auto exr = read_exr(path);
    if (!exr) return exr.status();
    const ImageChannel* rgb[3] = {exr->find("R"), exr->find("G"), exr->find("B")};
    if (!(rgb[0] && rgb[1] && rgb[2])) {
      const ImageChannel* g = named_or_only(*exr, {"Y", "V"});
      if (!g)
        return bad(path,
                   "a source texture needs channels R, G and B, or a grey channel Y or V, or a single channel "
                   "(it has " +
                       channel_list(*exr) + ")");
      rgb[0] = rgb[1] = rgb[2] = g;
    }
    for (const ImageChannel* c : rgb)
      if (c->type == PixelType::kUint) return bad(path, "source texture channel " + c->name + " is UINT, not a colour");
    out.width = exr->width, out.height = exr->height;
    const size_t n = size_t(out.width) * size_t(out.height);
    out.pixels.resize(n * 3);
    for (size_t p = 0; p < n; ++p)
      for (int k = 0; k < 3; ++k) out.pixels[p * 3 + size_t(k)] = rgb[k]->f[p];
  }
  for (size_t k = 0; k < out.pixels.size(); ++k)
    if (!std::isfinite(out.pixels[k]) || out.pixels[k] < 0)
      return bad(path, "source texture value at " + pixel_name(out, k) + " is " + std::to_string(out.pixels[k]) +
                           ": colours must be finite and >= 0");
  return out;
}

geom::Result<std::vector<SourceSample>> samples_inside_mask(std::span<const SourceSample> samples,
                                                            const SourcePicture& mask) {
  std::vector<SourceSample> kept;
  for (const SourceSample& s : samples)
    if (*mask.at(s) > 0) kept.push_back(s);
  if (kept.empty())
    return bad(mask.name,
               "none of the " + std::to_string(samples.size()) + " source samples lies where the source mask is > 0");
  return kept;
}

ColorGroups group_samples_by_color(std::span<const SourceSample> samples, const SourcePicture& texture) {
  VISCELL_CHECK_EQ(texture.channels, 3);
  VISCELL_CHECK(!samples.empty());
  ColorGroups out;
  out.num_samples = int(samples.size());
  out.words = int((samples.size() + 63) / 64);
  // Lexicographic float order: +0 and -0 are one colour (NaN is excluded by the reader).
  std::map<std::array<float, 3>, size_t> index;
  for (size_t i = 0; i < samples.size(); ++i) {
    const float* c = texture.at(samples[i]);
    const std::array<float, 3> color{c[0], c[1], c[2]};
    auto [it, added] = index.emplace(color, out.groups.size());
    if (added) {
      ColorGroup& g = out.groups.emplace_back();
      g.color = color;
      g.members.assign(size_t(out.words), 0);
    }
    ColorGroup& g = out.groups[it->second];
    g.members[i >> 6] |= uint64_t(1) << (i & 63);
    ++g.count;
  }
  return out;
}

std::vector<float> colored_shadow(const HiddenMap& map, const ColorGroups& groups) {
  VISCELL_CHECK_EQ(groups.num_samples, map.num_samples);
  VISCELL_CHECK_EQ(groups.words, map.words);
  const size_t texels = size_t(map.width) * size_t(map.height), W = size_t(map.words);
  std::vector<float> out(texels * 3);
  for (size_t t = 0; t < texels; ++t) {
    const uint64_t* hidden = map.bits.data() + t * W;
    double sum[3] = {0, 0, 0};
    for (const ColorGroup& g : groups.groups) {
      int visible = 0;  // members are 0 beyond num_samples, so no tail mask is needed
      for (size_t w = 0; w < W; ++w) visible += std::popcount(g.members[w] & ~hidden[w]);
      for (int k = 0; k < 3; ++k) sum[k] += double(g.color[size_t(k)]) * visible;
    }
    for (int k = 0; k < 3; ++k) out[t * 3 + size_t(k)] = float(sum[k] / map.num_samples);
  }
  return out;
}

}  // namespace vis
