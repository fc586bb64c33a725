// Reference tests of geom::check_watertight / repair_watertight on real
// meshes of ../shared/data. References: the independent counts of the
// shared data's README (boundary / non-manifold edges, components, flipped
// edges, measured by another script), the closed meshes' volumes as
// diagnose() computes them independently of the repair (divergence
// theorem), and TetGen's tet volume (inside verify_watertight).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <string>

#include "geom/diagnostics.h"
#include "geom/io.h"
#include "geom/vec.h"
#include "geom/watertight.h"
#include "test_paths.h"

namespace {

geom::Mesh load(const std::string& rel) {
  auto m = geom::read_mesh(testing_paths::shared(rel));
  EXPECT_TRUE(m) << m.status().to_string();
  return m ? *m : geom::Mesh{};
}

// The shared mesh `rel`, read into `m`, repaired with `o`; a read failure is
// the result's error, and a repair must pass its own verification.
geom::Result<geom::RepairResult> repaired(const std::string& rel, geom::Mesh& m, const geom::RepairOptions& o = {}) {
  m = load(rel);
  if (m.empty()) return geom::Status(geom::Error::kIo, "no mesh read from " + rel);
  auto r = geom::repair_watertight(m, o);
  if (r) {
    EXPECT_TRUE(r->verify.passed()) << rel << ": " << r->verify.tetgen_message;
  }
  return r;
}

bool has(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

// README: 223 / 0 / 1, holes of the scan. Repaired by hole filling alone.
TEST(RepairReference, StanfordBunnyHolesFilled) {
  geom::Mesh m;
  auto r = repaired("scans/stanford-bunny.obj", m);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->before.diag.boundary_edges, 223u);
  EXPECT_EQ(r->before.diag.non_manifold_edges, 0u);
  EXPECT_TRUE(has(r->before.defects(), "boundary_loops"));
  EXPECT_GT(r->before.voxel_disagreements, 0u);  // the holes break the three-axis agreement
  EXPECT_EQ(r->fallback_used, "none");
  // Every input triangle survives (no step removes one here).
  EXPECT_GE(r->mesh.num_triangles(), m.num_triangles());
  // The input surface is kept up to small local changes (the soup repair and
  // the fill's refinement near the borders): well under 1% of the diagonal.
  const auto bb = geom::bounding_box(m);
  const double diag = geom::dist(bb.max, bb.min);
  EXPECT_LE(*r->hausdorff_in_to_out, 0.01 * diag);
}

// README: closed, but faces point inwards (negative volume).
TEST(RepairReference, HorseInwardFlipped) {
  geom::RepairOptions o;
  o.verify.tetgen = false;  // 97k triangles: TetGen alone takes most of the budget
  geom::Mesh m;
  auto r = repaired("scans/horse.ply", m, o);
  ASSERT_TRUE(r) << r.status().to_string();
  const auto d = geom::diagnose(m);
  ASSERT_TRUE(d.volume.has_value());
  ASSERT_LT(*d.volume, 0);
  EXPECT_TRUE(r->before.inward);
  // The scan also has a few self-intersecting triangles, which the
  // experimental removal resolves locally: the volume is the input's negated
  // up to that change (1e-5 relative), nearly every triangle survives.
  EXPECT_NEAR(*r->volume_after, -*d.volume, 1e-5 * std::abs(*d.volume));
  EXPECT_GE(r->mesh.num_triangles() + 100, m.num_triangles());
}

// README: closed, 3,069 edges with flipped neighbours.
TEST(RepairReference, BlobbyShuffledReoriented) {
  geom::Mesh m;
  auto r = repaired("broken/blobby-shuffled.off", m);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->before.diag.inconsistent_edges, 3069u);
  EXPECT_EQ(r->mesh.num_triangles(), m.num_triangles());
  EXPECT_NEAR(*r->hausdorff_in_to_out, 0.0, 1e-12);
}

// README: 304 / 0 / 1, holes.
TEST(RepairReference, MechHolesSharkFilled) {
  geom::Mesh m;
  auto r = repaired("broken/mech-holes-shark.off", m);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->before.diag.boundary_edges, 304u);
}

// README: 396 / 0 / 1, inward faces.
TEST(RepairReference, HeartHolesAndInward) {
  geom::Mesh m;
  auto r = repaired("broken/heart.stl", m);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->before.diag.boundary_edges, 396u);
  EXPECT_GT(*r->volume_after, 0);
}

// README: 0 / 3 / 1, 5,149 edges with mismatched orientation.
TEST(RepairReference, ConrodNonManifoldAndMisoriented) {
  geom::RepairOptions o;
  o.fallback = geom::RepairFallback::kAlphaWrap;
  geom::Mesh m;
  auto r = repaired("broken/conrod.stl", m, o);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->before.diag.non_manifold_edges, 3u);
  EXPECT_EQ(r->before.diag.inconsistent_edges, 5149u);
}

// README: 86,766 triangles, 1,774 boundary edges, 9 components: a raw range
// scan (MeshLab sample data). The default (open surfaces auto) finds it is
// sheet and shells it: verified, every input triangle kept bit for bit with
// its orientation, the offset side diag / 1000 behind it.
TEST(RepairReference, Lato000RangeScanShelled) {
  geom::Mesh m;
  auto r = repaired("broken/lato000.ply", m);
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->open_surfaces.policy, "auto");
  EXPECT_EQ(r->open_surfaces.chosen, "shell") << r->open_surfaces.reason;
  EXPECT_EQ(r->fallback_used, "none");
  EXPECT_EQ(r->open_surfaces.shell_intersections, 0u);
  std::set<std::array<geom::Vec3d, 3>> out;
  auto key = [](std::array<geom::Vec3d, 3> c) {
    std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
    return c;
  };
  for (const auto& t : r->mesh.triangles)
    out.insert(key({r->mesh.positions[t[0]], r->mesh.positions[t[1]], r->mesh.positions[t[2]]}));
  size_t kept = 0;
  for (const auto& t : m.triangles) kept += out.count(key({m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]}));
  EXPECT_EQ(kept, m.num_triangles());
  const auto bb = geom::bounding_box(m);
  const double diag = geom::dist(bb.max, bb.min);
  EXPECT_DOUBLE_EQ(r->open_surfaces.thickness, diag / 1000);
  EXPECT_LE(*r->hausdorff_out_to_in, diag / 1000 * (1 + 1e-9));
  EXPECT_LE(*r->hausdorff_in_to_out, 1e-9 * diag);
}

}  // namespace
