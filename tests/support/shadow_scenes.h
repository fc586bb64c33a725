#pragma once
// The lights and the open test scene the soft-shadow reference tests share
// (tests/reference/shadows_*_test.cpp).
#include <gtest/gtest.h>

#include <vector>

#include "geom/mesh.h"
#include "geom/vec.h"
#include "test_meshes.h"
#include "vis/soft_shadows.h"

namespace shadow_scenes {

/// A shadow problem: casters and receivers, camera, light and its samples, culling.
struct Problem {
  geom::Mesh mesh;
  vis::ShadowCamera cam;
  vis::ShadowLight light;
  std::vector<geom::Vec3d> samples;
  bool culling = false;
};

/// A light of each kind near `at`: a 1.2 x 0.8 rectangle (tilted), a disc of radius 0.7, a sphere of
/// radius 0.5, an ellipsoid, or the point itself.
inline vis::ShadowLight light(vis::ShadowLightKind kind, geom::Vec3d at) {
  using geom::Vec3d;
  vis::ShadowLight l;
  l.kind = kind;
  l.origin = at;
  switch (kind) {
    case vis::ShadowLightKind::kRect:
      l.origin = geom::add(at, {-0.6, -0.4, 0});
      l.axes = {Vec3d{1.2, 0, 0.1}, Vec3d{0, 0.8, 0}, Vec3d{0, 0, 0}};
      break;
    case vis::ShadowLightKind::kDisc:
      l.axes[0] = {0.2, -0.1, -1};
      l.radius = 0.7;
      break;
    case vis::ShadowLightKind::kSphere: l.radius = 0.5; break;
    case vis::ShadowLightKind::kEllipsoid: l.axes = {Vec3d{0.6, 0.2, 0}, Vec3d{-0.1, 0.3, 0}, Vec3d{0, 0, 0.25}}; break;
    case vis::ShadowLightKind::kPoint: break;
  }
  return l;
}

/// n Poisson-disc light samples of `l`.
inline std::vector<geom::Vec3d> poisson_samples(const vis::ShadowLight& l, int n, uint64_t seed) {
  auto uv = vis::make_source_samples(vis::SamplePattern::kPoisson, n, seed);
  EXPECT_TRUE(uv.is_ok());
  return vis::light_sample_points(l, *uv);
}

/// A ground quad (open), a box, optionally a small box on it, an icosphere and a floating tilted
/// triangle, all moved by `shift`.
inline geom::Mesh open_scene(geom::Vec3d shift = {0, 0, 0}, bool small_box = true) {
  geom::Mesh m;
  m.positions = {{-4, -4, 0}, {4, -4, 0}, {4, 4, 0}, {-4, 4, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  test_meshes::append(m, test_meshes::box({-1.5, -1, 0}, {1, 1.2, 1.5}));
  if (small_box) test_meshes::append(m, test_meshes::box({0.7, 0.4, 0.3}, {0.8, 0.6, 0.4}));
  test_meshes::append(
      m, test_meshes::transformed(test_meshes::icosphere(2), test_meshes::rotation(0, 0, 0), {1.2, -1.3, 0.9}, 0.6));
  const uint32_t b = uint32_t(m.positions.size());
  m.positions.push_back({-0.5, 1.0, 2.0});
  m.positions.push_back({0.8, 1.6, 2.3});
  m.positions.push_back({-0.2, 2.2, 1.8});
  m.triangles.push_back({b, b + 1, b + 2});
  for (geom::Vec3d& p : m.positions) p = geom::add(p, shift);
  return m;
}

}  // namespace shadow_scenes
