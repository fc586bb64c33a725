#pragma once
/// The unblocked rays of a hidden-samples map, for visibility editing
/// (thesis ch. 12 §5: "unblocked rays are returned (reading back the
/// hidden-samples map)"): every (sample, texel) pair whose bit is 0, as a line
/// segment between the pair's two ends (PairPoints), written as PLY.

#include <cstdint>
#include <string>
#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"
#include "vis/bitmask.h"

namespace vis {

/// One unblocked pair: sample `sample` seen from texel (x, y), and its ends
/// PairPoints::sample(sample, x, y) and PairPoints::texel(x, y).
struct UnblockedRay {
  int x = 0, y = 0;
  uint32_t sample = 0;
  geom::Vec3d sample_end{0, 0, 0}, texel_end{0, 0, 0};
};

struct UnblockedRays {
  uint64_t total = 0;              ///< unblocked pairs in the map: W·H·N − hidden bits
  std::vector<UnblockedRay> rays;  ///< the selected ones, in (texel row-major, sample) order
};

/// Selects min(total, max_rays) unblocked pairs with an even stride over the
/// order (texel row-major, then sample index): with T = total > K =
/// max_rays, the pairs of ranks ⌈k·T/K⌉, k = 0 … K−1 (rank 0 is the first
/// unblocked pair). Deterministic. `points` must describe the map's problem
/// (same samples, patches, size and options). Preconditions: max_rays ≤
/// 2^30. Time O(W·H·words + K·words).
UnblockedRays select_unblocked_rays(const HiddenMap& map, const PairPoints& points, uint64_t max_rays);

/// ASCII PLY ("format ascii 1.0"): element vertex (double x, y, z; vertex 2k
/// is ray k's sample end, 2k+1 its texel end, each coordinate printed with 17
/// significant digits so it reads back to the same double) and element edge
/// (int vertex1, vertex2 — the standard edge element — and int texel_x,
/// texel_y, sample). Errors: none beyond the write (kIo).
std::string encode_rays_ply(const std::vector<UnblockedRay>& rays);
geom::Status write_rays_ply(const std::string& path, const std::vector<UnblockedRay>& rays);

}  // namespace vis
