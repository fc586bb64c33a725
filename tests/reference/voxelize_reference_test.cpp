// The slicemap voxelization against the Embree multi-hit parity reference,
// every disagreement classified exactly, through the same functions as
// `viscell check voxelize` (check::check_voxelize_with_embree), on
// generated scenes and on the real closed meshes of ../shared/data; the
// three-axis agreement of exact results on watertight meshes; gpu vs exact
// differences within snapping distance.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "check/voxelize_check.h"
#include "geom/io.h"
#include "test_meshes.h"
#include "test_names.h"
#include "test_paths.h"
#include "vis/slicemap.h"

namespace {

using geom::Vec3d;

using test_meshes::append;
using test_meshes::box_between;
using test_meshes::rotation;
using test_meshes::transformed;

// Our voxelization, then the same comparison `viscell check voxelize` makes.
check::VoxelCheckCounts compare_with_embree(const geom::Mesh& mesh, const vis::GridSpec& grid, vis::RasterRules rules,
                                            vis::VoxelMode mode = vis::VoxelMode::kSolid) {
  vis::VoxelizeOptions o;
  o.rules = rules;
  o.mode = mode;
  auto ours = vis::voxelize(mesh, grid, o);
  EXPECT_TRUE(ours.is_ok()) << ours.status().to_string();
  if (!ours) return {};
  auto c = check::check_voxelize_with_embree(mesh, *ours, mode, rules);
  EXPECT_TRUE(c.is_ok()) << c.status().to_string();
  if (!c) return {};
  return c->counts;
}

void expect_clean(const check::VoxelCheckCounts& c, const std::string& what) {
  EXPECT_EQ(c.ours_wrong, 0u) << what;
  if (!c.ours_wrong_examples.empty()) {
    auto& e = c.ours_wrong_examples[0];
    ADD_FAILURE() << what << ": first wrong voxel " << e[0] << " " << e[1] << " " << e[2];
  }
  EXPECT_EQ(c.embree_wrong_elsewhere, 0u) << what << ": Embree wrong away from edges and ties";
}

vis::GridSpec padded_grid(const geom::Mesh& m, std::array<int, 3> res, int axis, double pad = 0.05) {
  auto g = vis::grid_around(m, res, axis);
  for (int c = 0; c < 3; ++c) {
    const double e = g.max[c] - g.min[c];
    g.min[c] -= pad * e;
    g.max[c] += pad * e;
  }
  return g;
}

TEST(VoxelizeReference, GeneratedScenes) {
  auto cube = box_between({-1, -1, -1}, {1, 1, 1});
  std::vector<std::pair<std::string, geom::Mesh>> scenes;
  for (int i = 0; i < 3; ++i)
    scenes.push_back({"rotated cube " + std::to_string(i),
                      transformed(cube, rotation(0.3 + i, 0.7 * i, 1.1 + 0.5 * i), {0, 0, 0}, 1)});
  geom::Mesh nested = box_between({-1, -1, -1}, {1, 1, 1});
  append(nested, transformed(cube, rotation(0.2, 0.3, 0.4), {0.05, 0, 0}, 0.5));
  scenes.push_back({"nested shells", nested});
  geom::Mesh inter = transformed(cube, rotation(0.1, 0.2, 0.3), {-0.3, 0, 0}, 0.8);
  append(inter, transformed(cube, rotation(0.5, 0.1, 0.9), {0.4, 0.1, 0}, 0.8));
  scenes.push_back({"intersecting cubes", inter});
  // Grazing: an axis-aligned box (side faces parallel to the columns) with
  // faces on cell boundaries and a sliver fan.
  geom::Mesh graze = box_between({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  scenes.push_back({"grazing box", graze});
  geom::Mesh sliver = transformed(cube, rotation(0.0, 0.0, 0.0), {0, 0, 0}, 1);
  sliver.positions.push_back({-1, -1 + 1e-7, 0.3});
  sliver.positions.push_back({1, -1 + 2e-7, 0.31});
  sliver.positions.push_back({0, -1 + 1.5e-7, 0.9});
  sliver.triangles.push_back({8, 9, 10});
  sliver.triangles.push_back({8, 10, 9});  // a closed two-sided sliver
  scenes.push_back({"sliver", sliver});
  scenes.push_back({"far 1e5", transformed(cube, rotation(0.4, 0.5, 0.6), {1e5, 2e5, -1e5}, 1)});
  scenes.push_back({"tiny 1e-5", transformed(cube, rotation(0.4, 0.5, 0.6), {1e-5, 0, 0}, 1e-5)});
  for (auto& [name, mesh] : scenes) {
    for (int axis = 0; axis < 3; ++axis) {
      auto g = padded_grid(mesh, {40, 36, 44}, axis);
      for (auto rules : {vis::RasterRules::kGpu, vis::RasterRules::kExact}) {
        SCOPED_TRACE(name + " axis " + std::to_string(axis) + " rules " + std::to_string(int(rules)));
        auto c = compare_with_embree(mesh, g, rules);
        expect_clean(c, name);
        if (rules == vis::RasterRules::kExact) {
          EXPECT_EQ(c.gpu_snapping, 0u);
        }
        auto s = compare_with_embree(mesh, g, rules, vis::VoxelMode::kSurface);
        expect_clean(s, name + " surface");
      }
    }
  }
}

struct RealMesh {
  const char* path;
  bool watertight;
};

class RealMeshes : public ::testing::TestWithParam<RealMesh> {};

TEST_P(RealMeshes, EmbreeParityThreeAxesAndGpuVsExact) {
  const RealMesh rm = GetParam();
  auto mesh = geom::read_mesh(testing_paths::shared(rm.path));
  ASSERT_TRUE(mesh.is_ok()) << mesh.status().to_string();
  const int res = 128;
  std::vector<std::vector<uint8_t>> dense_exact;
  for (int axis = 0; axis < 3; ++axis) {
    auto g = padded_grid(*mesh, {res, res, res}, axis, 0.02);
    for (auto rules : {vis::RasterRules::kGpu, vis::RasterRules::kExact}) {
      SCOPED_TRACE(std::string(rm.path) + " axis " + std::to_string(axis) + " rules " + std::to_string(int(rules)));
      auto c = compare_with_embree(*mesh, g, rules);
      expect_clean(c, rm.path);
      RecordProperty(std::string("disagreements_axis") + std::to_string(axis) +
                         (rules == vis::RasterRules::kGpu ? "_gpu" : "_exact"),
                     int(c.disagreements));
    }
    vis::VoxelizeOptions ex;
    ex.rules = vis::RasterRules::kExact;
    auto se = vis::voxelize(*mesh, g, ex);
    ASSERT_TRUE(se.is_ok());
    dense_exact.push_back(se->to_dense());
    if (axis != 2) continue;
    // gpu vs exact: every differing voxel lies within snapping distance of a
    // projected edge, or of the surface in depth (brute force over all triangles).
    auto sg = vis::voxelize(*mesh, g, {});
    ASSERT_TRUE(sg.is_ok());
    int differ = 0;
    for (int v = 0; v < g.height(); ++v)
      for (int u = 0; u < g.width(); ++u) {
        bool col_differs = false;
        for (int k = 0; k < g.depth() && !col_differs; ++k) col_differs = sg->cell(u, v, k) != se->cell(u, v, k);
        if (!col_differs) continue;
        const double px = u + 0.5, py = v + 0.5;
        double edge = 1e300;
        std::vector<std::pair<double, double>> crossings;  // (depth, tolerance)
        for (auto& t : mesh->triangles) {
          std::array<Vec3d, 3> q{g.to_grid_space(mesh->positions[t[0]]), g.to_grid_space(mesh->positions[t[1]]),
                                 g.to_grid_space(mesh->positions[t[2]])};
          for (int e = 0; e < 3; ++e) {
            const Vec3d& a = q[e];
            const Vec3d& b = q[(e + 1) % 3];
            const double dx = b[0] - a[0], dy = b[1] - a[1], L2 = dx * dx + dy * dy;
            const double s = L2 > 0 ? std::clamp(((px - a[0]) * dx + (py - a[1]) * dy) / L2, 0.0, 1.0) : 0.0;
            edge = std::min(edge, std::hypot(px - a[0] - s * dx, py - a[1] - s * dy));
          }
          vis::TriangleSetup st;
          if (vis::setup_triangle(q, st) != vis::SetupResult::kOk) continue;
          bool cov = false;
          vis::for_each_covered_pixel(st, u, u, v, v, [&](int, int) { cov = true; });
          if (cov)
            crossings.push_back(
                {vis::depth_at_pixel(st, u, v), (std::fabs(st.plane.gx) + std::fabs(st.plane.gy) + 1) * (2.0 / 256)});
        }
        for (int k = 0; k < g.depth(); ++k) {
          if (sg->cell(u, v, k) == se->cell(u, v, k)) continue;
          ++differ;
          if (edge <= 2.0 / 256) continue;
          bool near = false;
          for (auto& [d, tol] : crossings) near = near || std::fabs(d - (k + 0.5)) <= tol;
          EXPECT_TRUE(near) << "gpu/exact difference away from edges and surface at column " << u << " " << v
                            << " cell " << k << " (edge distance " << edge << " px)";
        }
      }
    RecordProperty("gpu_vs_exact_voxels", differ);
  }
  // The thesis' definition of watertight: the three axes agree voxel for voxel.
  size_t dxy = 0;
  for (size_t i = 0; i < dense_exact[0].size(); ++i)
    dxy += (dense_exact[0][i] != dense_exact[2][i]) + (dense_exact[1][i] != dense_exact[2][i]);
  RecordProperty("three_axis_disagreements", int(dxy));
  if (rm.watertight) {
    EXPECT_EQ(dxy, 0u) << rm.path;
  } else {  // NOLINT
    EXPECT_GT(dxy, 0u) << rm.path << " has holes: the axes should disagree somewhere";
    std::printf("%s: %zu voxels differ between axes (not watertight)\n", rm.path, dxy);
  }
}

TEST(VoxelizeReference, PerspectiveRealAndGeneratedScenes) {
  auto spot = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  ASSERT_TRUE(spot.is_ok()) << spot.status().to_string();
  const geom::Box3 bb = geom::bounding_box(*spot);
  Vec3d c, e;
  double ext = 0;
  for (int a = 0; a < 3; ++a) c[a] = 0.5 * (bb.min[a] + bb.max[a]), ext = std::max(ext, bb.max[a] - bb.min[a]);
  e = {c[0] + 1.1 * ext, c[1] - 1.3 * ext, c[2] + 0.6 * ext};
  struct Case {
    std::string name;
    geom::Mesh mesh;
    vis::GridSpec grid;
  };
  std::vector<Case> cases;
  auto g = vis::perspective_grid_around(*spot, e, c, {0, 0, 0}, 45, {112, 96, 128});
  ASSERT_TRUE(g.is_ok()) << g.status().to_string();
  cases.push_back({"spot", *spot, *g});
  // The eye inside spot's bounding box, looking across it (triangles behind the eye are clipped).
  auto gi = vis::perspective_grid_around(*spot, {c[0] - 0.3 * ext, c[1], c[2]}, {c[0] + ext, c[1] + 0.2 * ext, c[2]},
                                         {0, 0, 0}, 80, {96, 80, 96});
  ASSERT_TRUE(gi.is_ok()) << gi.status().to_string();
  cases.push_back({"spot, eye inside the box", *spot, *gi});
  auto cube = box_between({-1, -1, -1}, {1, 1, 1});
  geom::Mesh inter = transformed(cube, rotation(0.1, 0.2, 0.3), {-0.3, 0, 0}, 0.8);
  append(inter, transformed(cube, rotation(0.5, 0.1, 0.9), {0.4, 0.1, 0}, 0.8));
  auto gc = vis::perspective_grid_around(inter, {0.1, 0.05, 0.02}, {1, 0.3, 0.4}, {0, 0, 0}, 90, {64, 64, 64}, 0.01);
  ASSERT_TRUE(gc.is_ok());
  cases.push_back({"eye inside intersecting cubes", inter, *gc});
  auto far = transformed(cube, rotation(0.4, 0.5, 0.6), {1e5, 2e5, -1e5}, 1);
  auto gf =
      vis::perspective_grid_around(far, {1e5 + 3, 2e5 - 4, -1e5 + 2}, {1e5, 2e5, -1e5}, {0, 0, 0}, 40, {48, 48, 48});
  ASSERT_TRUE(gf.is_ok());
  cases.push_back({"far 1e5", far, *gf});
  auto tiny = transformed(cube, rotation(0.4, 0.5, 0.6), {1e-5, 0, 0}, 1e-5);
  auto gt = vis::perspective_grid_around(tiny, {4e-5, -3e-5, 2e-5}, {1e-5, 0, 0}, {0, 0, 0}, 50, {48, 40, 48});
  ASSERT_TRUE(gt.is_ok());
  cases.push_back({"tiny 1e-5", tiny, *gt});
  // The eye in the plane of two faces (x = 1): they are seen edge-on and give no crossing.
  auto ge = vis::perspective_grid_around(cube, {1, 0.3, 3}, {0, 0, 0}, {0, 0, 0}, 60, {64, 48, 64});
  ASSERT_TRUE(ge.is_ok());
  cases.push_back({"eye in a face plane", cube, *ge});
  for (auto& cs : cases)
    for (auto rules : {vis::RasterRules::kGpu, vis::RasterRules::kExact}) {
      SCOPED_TRACE(cs.name + (rules == vis::RasterRules::kGpu ? " gpu" : " exact"));
      auto r = compare_with_embree(cs.mesh, cs.grid, rules);
      expect_clean(r, cs.name);
      if (rules == vis::RasterRules::kExact) {
        EXPECT_EQ(r.gpu_snapping, 0u);
      }
      RecordProperty(cs.name + (rules == vis::RasterRules::kGpu ? "_gpu" : "_exact") + "_disagreements",
                     int(r.disagreements));
      auto s = compare_with_embree(cs.mesh, cs.grid, rules, vis::VoxelMode::kSurface);
      expect_clean(s, cs.name + " surface");
    }
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealMeshes,
                         ::testing::Values(RealMesh{"cad/spot.obj", true}, RealMesh{"cad/fandisk.obj", true},
                                           RealMesh{"scans/bunny-closed.off", true},
                                           RealMesh{"scans/armadillo.obj", true},
                                           RealMesh{"scans/stanford-bunny.obj", false}),
                         [](const auto& info) { return testing_names::identifier(info.param.path); });

}  // namespace
