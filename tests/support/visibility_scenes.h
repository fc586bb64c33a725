#pragma once
// Source samples, patches and the far-from-origin real scene that the bitmask visibility tests share.
#include <random>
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

/// Three triangles against kSrc / kRec: one crossing the source plane, one
/// touching the receiver plane, one with a vertex in the source plane.
inline geom::Mesh planes_mesh() {
  geom::Mesh m;
  m.positions = {{0.2, 0.2, -0.5}, {0.8, 0.4, 0.7}, {0.3, 0.9, 0.4}, {0.0, 0.0, 2.0}, {1.0, 0.5, 2.0},
                 {0.2, 1.4, 1.0},  {0.5, 0.5, 0.0}, {0.9, 0.5, 0.0}, {0.5, 0.9, 0.5}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};
  return m;
}

/// Tilted patches (source near z = −1, receiver near z = 1.5) and `triangles`
/// random triangles between and across them, at x + 1e5 when `far`;
/// deterministic for a seed (std::mt19937_64, values drawn in declaration order).
struct TiltedScene {
  vis::Patch src, rec;
  geom::Mesh mesh;
};
inline TiltedScene random_tilted_scene(uint64_t seed, bool far, int triangles) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  const double off = far ? 1e5 : 0;
  TiltedScene s{
      {{off + U(rng) * 0.1, U(rng) * 0.1, -1}, {1.2, 0.1 * U(rng), 0.2 * U(rng)}, {0.1 * U(rng), 0.9, 0.3 * U(rng)}},
      {{off - 1, -1, 1.5 + 0.2 * U(rng)}, {2.5, 0.2 * U(rng), 0.3 * U(rng)}, {0.1 * U(rng), 2.2, 0.5 * U(rng)}},
      {}};
  for (int t = 0; t < triangles; ++t) {
    const geom::Vec3d c{off + U(rng) * 0.8, U(rng) * 0.8, U(rng) * 1.2};
    for (int k = 0; k < 3; ++k)
      s.mesh.positions.push_back({c[0] + 0.4 * U(rng), c[1] + 0.4 * U(rng), c[2] + 0.4 * U(rng)});
    s.mesh.triangles.push_back({uint32_t(3 * t), uint32_t(3 * t + 1), uint32_t(3 * t + 2)});
  }
  return s;
}

}  // namespace visibility_scenes
