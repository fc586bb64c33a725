#pragma once
// Scenes for the GL comparisons: the real meshes of ../shared/data and
// generated stiff cases (vertices on pixel centres and cell boundaries,
// shared edges through sample points, slivers, far from the origin).
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "geom/io.h"
#include "test_meshes.h"
#include "test_paths.h"
#include "vis/grid.h"

namespace gl_scenes {

using geom::Vec3d;

struct Scene {
  std::string name;
  geom::Mesh mesh;
  vis::GridSpec grid;
};

// A fan of triangles around a vertex at a pixel centre, whose edges run
// through other pixel centres and whose depths cross cell boundaries exactly
// (grid space = world space on a 32³ grid of unit cells).
inline geom::Mesh pixel_center_fan() {
  geom::Mesh m;
  m.positions.push_back({16.5, 16.5, 8.0});
  const int k = 12;
  for (int i = 0; i < k; ++i) {
    const double dx[12] = {8, 8, 0, -8, -8, -8, 0, 8, 4, -4, -4, 4};
    const double dy[12] = {0, 8, 8, 8, 0, -8, -8, -8, 12, 12, -12, -12};
    m.positions.push_back({16.5 + dx[i], 16.5 + dy[i], 8.0 + 0.5 * i});
  }
  for (int i = 0; i < 8; ++i) m.triangles.push_back({0, uint32_t(1 + i), uint32_t(1 + (i + 1) % 8)});
  return m;
}

inline vis::GridSpec unit_grid(int n) {
  vis::GridSpec g;
  g.min = {0, 0, 0};
  g.max = {double(n), double(n), double(n)};
  g.res = {n, n, n};
  return g;
}

// Random closed boxes and loose triangles with vertices snapped to 1/2^k of
// a cell: many exact ties of coverage and depth.
inline geom::Mesh tie_soup(uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> q(0, 4 * n);
  geom::Mesh m;
  for (int t = 0; t < 200; ++t) {
    const uint32_t b = uint32_t(m.positions.size());
    for (int i = 0; i < 3; ++i) m.positions.push_back({q(rng) * 0.25, q(rng) * 0.25, q(rng) * 0.25});
    m.triangles.push_back({b, b + 1, b + 2});
  }
  return m;
}

inline std::vector<Scene> generated_scenes() {
  std::vector<Scene> s;
  s.push_back({"pixel centre fan", pixel_center_fan(), unit_grid(32)});
  for (uint64_t seed = 1; seed <= 3; ++seed)
    s.push_back({"tie soup " + std::to_string(seed), tie_soup(seed, 32), unit_grid(32)});
  auto cube = test_meshes::box_between({-1, -1, -1}, {1, 1, 1});
  for (int i = 0; i < 3; ++i) {
    geom::Mesh m = test_meshes::transformed(cube, test_meshes::rotation(0.3 + i, 0.7 * i, 1.1 + 0.5 * i), {0, 0, 0});
    s.push_back({"rotated cube " + std::to_string(i), m, vis::grid_around(m, {64, 48, 96})});
  }
  // Faces exactly on cell boundaries and centres, sides parallel to the columns.
  geom::Mesh graze = test_meshes::box_between({4, 4, 4}, {20.5, 12, 24});
  s.push_back({"grazing box", graze, unit_grid(32)});
  // Far from the origin: large coordinates, small cells.
  geom::Mesh far = test_meshes::transformed(cube, test_meshes::rotation(0.4, 0.9, 0.2), {1e6, -2e6, 3e6}, 0.01);
  s.push_back({"far rotated cube", far, vis::grid_around(far, {64, 64, 64})});
  // Deep columns: several draws of 1024 cells.
  geom::Mesh deep = test_meshes::transformed(cube, test_meshes::rotation(0.2, 0.5, 0.8), {0, 0, 0});
  s.push_back({"deep columns", deep, vis::grid_around(deep, {24, 24, 1300})});
  return s;
}

// Real meshes of ../shared/data (skipped when missing), with their grids.
inline std::vector<std::pair<std::string, std::array<int, 3>>> real_meshes() {
  return {{"scans/bunny-closed.off", {128, 128, 128}},
          {"cad/fandisk.obj", {96, 160, 64}},
          {"scans/dragon_vrip_res4.ply", {160, 112, 80}},
          {"cad/spot.obj", {128, 128, 256}}};
}

}  // namespace gl_scenes
