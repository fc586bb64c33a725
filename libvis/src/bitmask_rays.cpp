// The unblocked rays of a hidden-samples map: an evenly strided, deterministic
// selection and its PLY line-segment encoding.
// Based on: thesis ch. 12 §5 (assisted visibility edition: unblocked rays).
#include "vis/bitmask_rays.h"

#include <bit>
#include <cstdio>

#include "geom/file_util.h"

namespace vis {
namespace {

// The mask of valid sample bits of word w (the last word may be partial).
uint64_t valid_bits(const HiddenMap& map, int w) {
  const int rest = map.num_samples - 64 * w;
  return rest >= 64 ? ~uint64_t(0) : (uint64_t(1) << rest) - 1;
}

// The index of the j-th (from 0) unblocked sample of a texel that has more than j.
uint32_t nth_unblocked(const HiddenMap& map, const uint64_t* hidden, uint64_t j) {
  for (int w = 0;; ++w) {
    uint64_t open = ~hidden[w] & valid_bits(map, w);
    const uint64_t c = uint64_t(std::popcount(open));
    if (j >= c) {
      j -= c;
      continue;
    }
    for (; j > 0; --j) open &= open - 1;  // clear the j lowest set bits
    return uint32_t(64 * w + std::countr_zero(open));
  }
}

}  // namespace

UnblockedRays select_unblocked_rays(const HiddenMap& map, const PairPoints& points, uint64_t max_rays) {
  VISCELL_CHECK_LE(max_rays, uint64_t(1) << 30);
  UnblockedRays out;
  const size_t texels = size_t(map.width) * size_t(map.height);
  std::vector<uint32_t> open_count(texels);
  for (size_t t = 0; t < texels; ++t) {
    const uint64_t* h = map.bits.data() + t * size_t(map.words);
    int c = 0;
    for (int w = 0; w < map.words; ++w) c += std::popcount(~h[w] & valid_bits(map, w));
    open_count[t] = uint32_t(c);
    out.total += uint64_t(c);
  }
  const uint64_t T = out.total, K = std::min(T, max_rays);
  if (K == 0) return out;
  out.rays.reserve(K);
  // rank(k) = ⌈k·T/K⌉ = k·q + ⌈k·r/K⌉ with T = q·K + r: no product exceeds K² ≤ 2^60.
  const uint64_t q = T / K, r = T % K;
  auto rank = [&](uint64_t k) { return k * q + (k * r + K - 1) / K; };
  uint64_t k = 0, next = rank(0), before = 0;  // before: unblocked pairs in earlier texels
  for (size_t t = 0; t < texels && k < K; ++t) {
    const int x = int(t % size_t(map.width)), y = int(t / size_t(map.width));
    const uint64_t* h = map.bits.data() + t * size_t(map.words);
    for (; k < K && next < before + open_count[t]; next = rank(++k)) {
      UnblockedRay& ray = out.rays.emplace_back();
      ray.x = x, ray.y = y;
      ray.sample = nth_unblocked(map, h, next - before);
      ray.sample_end = points.sample(ray.sample, x, y);
      ray.texel_end = points.texel(x, y);
    }
    before += open_count[t];
  }
  return out;
}

std::string encode_rays_ply(const std::vector<UnblockedRay>& rays) {
  std::string s =
      "ply\nformat ascii 1.0\n"
      "comment viscell unblocked rays: edge k joins vertex 2k (the sample's end) and 2k+1 (the texel's end)\n"
      "element vertex " +
      std::to_string(2 * rays.size()) +
      "\nproperty double x\nproperty double y\nproperty double z\n"
      "element edge " +
      std::to_string(rays.size()) +
      "\nproperty int vertex1\nproperty int vertex2\nproperty int texel_x\nproperty int texel_y\nproperty int sample\n"
      "end_header\n";
  char line[128];
  for (const UnblockedRay& r : rays)
    for (const geom::Vec3d* p : {&r.sample_end, &r.texel_end}) {
      std::snprintf(line, sizeof line, "%.17g %.17g %.17g\n", (*p)[0], (*p)[1], (*p)[2]);
      s += line;
    }
  for (size_t k = 0; k < rays.size(); ++k) {
    std::snprintf(line, sizeof line, "%zu %zu %d %d %u\n", 2 * k, 2 * k + 1, rays[k].x, rays[k].y,
                  unsigned(rays[k].sample));
    s += line;
  }
  return s;
}

geom::Status write_rays_ply(const std::string& path, const std::vector<UnblockedRay>& rays) {
  return geom::write_file_atomic(path, encode_rays_ply(rays));
}

}  // namespace vis
