#pragma once
// Source samples, patches and the far-from-origin real scene that the bitmask visibility tests share.
#include <vector>

#include "geom/io.h"
#include "test_paths.h"
#include "vis/bitmask.h"

namespace visibility_scenes {

/// n samples on the regular grid (n a square).
inline std::vector<vis::SourceSample> grid(int n) { return *vis::make_source_samples(vis::SamplePattern::kGrid, n, 1); }

/// The unit square at z = 0 (sample (u, v) is the point (u, v, 0)) and a
/// 2 × 2 receiver at z = 2 centred above it (normal +z; texel centres
/// −0.5 + (x + ½)·2/W: dyadic for power-of-two W).
inline const vis::Patch kSrc{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
inline const vis::Patch kRec{{-0.5, -0.5, 2}, {2, 0, 0}, {0, 2, 0}};

/// cad/spot.obj (closed, consistently oriented; z ∈ [-0.67, 1.05]) moved to
/// x = 1e5, far from the origin, between kFarSpotSrc above and kFarSpotRec below.
inline geom::Result<geom::Mesh> far_spot() {
  auto mesh = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  if (mesh)
    for (auto& p : mesh->positions) p[0] += 1e5;
  return mesh;
}
inline const vis::Patch kFarSpotSrc{{1e5 - 0.65, -0.55, 2}, {1.3, 0, 0}, {0, 1.1, 0}};
inline const vis::Patch kFarSpotRec{{1e5 - 1.5, -1.5, -1.5}, {3, 0, 0}, {0, 3, 0}};

}  // namespace visibility_scenes
