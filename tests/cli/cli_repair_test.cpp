// CLI tests of `viscell repair`: the real binary on the small generated cases
// of tests/data/degenerate/*/repair_*, checked through its JSON report
// (parsed, never substring-matched) and by reading the written output back
// with geom::read_mesh. References: hand-known defect counts and volumes of
// the generated cases, and the input file itself (the perfect mesh's
// positions must come back bit for bit).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geom/diagnostics.h"
#include "geom/file_util.h"
#include "geom/io.h"
#include "run_command.h"
#include "test_files.h"
#include "test_paths.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing_files::process_dir;

struct Out {
  testing_cmd::CommandResult r;
  json j;
};

Out repair(const std::string& rel, const std::string& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> argv{testing_paths::viscell(),
                                "repair",
                                testing_paths::data("degenerate/" + rel),
                                out,
                                "--json",
                                "--check-resolution",
                                "16",
                                "--hausdorff-samples",
                                "5000"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  Out o;
  o.r = testing_cmd::run_command(argv, testing_cmd::with_timeout(120));
  o.j = json::parse(o.r.out, nullptr, false);
  return o;
}

bool contains(const json& arr, const std::string& s) {
  for (const auto& x : arr)
    if (x == s) return true;
  return false;
}

TEST(CliRepair, PerfectCubeComesBackBitForBit) {
  const std::string out = process_dir().file("cube.obj");
  auto o = repair("perfect/repair_cube.obj", out, {"--fill-holes", "100"});
  ASSERT_EQ(o.r.exit_code, 0) << o.r.describe();
  ASSERT_FALSE(o.j.is_discarded());
  EXPECT_TRUE(o.j["unchanged"].get<bool>());
  EXPECT_TRUE(o.j["checks"]["passed"].get<bool>());
  EXPECT_TRUE(o.j["before"]["watertight"].get<bool>());
  auto a = geom::read_mesh(testing_paths::data("degenerate/perfect/repair_cube.obj"));
  auto b = geom::read_mesh(out);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->positions.size(), b->positions.size());
  EXPECT_EQ(std::memcmp(a->positions.data(), b->positions.data(), a->positions.size() * sizeof(geom::Vec3d)), 0);
  EXPECT_EQ(a->triangles, b->triangles);
}

TEST(CliRepair, HoleAndFlipRepaired) {
  const std::string out = process_dir().file("hole.ply");
  auto o = repair("holes/repair_cube_hole.obj", out);
  ASSERT_EQ(o.r.exit_code, 0) << o.r.describe();
  EXPECT_EQ(o.j["before"]["boundary_loops"], 1);
  EXPECT_TRUE(contains(o.j["before"]["defects"], "boundary_loops"));
  EXPECT_TRUE(o.j["checks"]["passed"].get<bool>());
  EXPECT_TRUE(o.j["checks"]["tetgen_run"].get<bool>());
  auto m = geom::read_mesh(out);
  ASSERT_TRUE(m);
  EXPECT_NEAR(*geom::diagnose(*m).volume, 1.0, 1e-12);

  auto f = repair("orientation/repair_cube_flipped.off", process_dir().file("flipped.off"));
  ASSERT_EQ(f.r.exit_code, 0) << f.r.describe();
  EXPECT_EQ(f.j["before"]["inconsistent_edges"], 3);
  EXPECT_NEAR(f.j["change"]["volume_after"].get<double>(), 1.0, 1e-12);
  auto in = repair("orientation/repair_cube_inward.off", process_dir().file("inward.off"));
  ASSERT_EQ(in.r.exit_code, 0) << in.r.describe();
  EXPECT_TRUE(in.j["before"]["inward"].get<bool>());
  EXPECT_NEAR(in.j["change"]["volume_after"].get<double>(), 1.0, 1e-12);
}

TEST(CliRepair, InnerWallFailsWithoutFallbackAndIsNotWritten) {
  const std::string out = process_dir().file("wall.obj");
  fs::remove(out);
  auto o = repair("inner_wall/repair_cube_inner_wall.obj", out, {"--fill-holes", "0", "--fallback", "off"});
  EXPECT_EQ(o.r.exit_code, 3) << o.r.describe();
  EXPECT_GT(o.j["before"]["voxel_disagreements"].get<int>(), 0);
  EXPECT_FALSE(o.j["checks"]["passed"].get<bool>());
  EXPECT_FALSE(o.j["written"].get<bool>());
  EXPECT_FALSE(fs::exists(out));
  auto k =
      repair("inner_wall/repair_cube_inner_wall.obj", out, {"--fill-holes", "0", "--fallback", "off", "--keep-failed"});
  EXPECT_EQ(k.r.exit_code, 3);
  EXPECT_TRUE(fs::exists(out));
  fs::remove(out);
  auto v = repair("inner_wall/repair_cube_inner_wall.obj", out,
                  {"--fill-holes", "0", "--fallback", "vote", "--resolution", "12"});
  ASSERT_EQ(v.r.exit_code, 0) << v.r.describe();
  EXPECT_EQ(v.j["fallback_used"], "vote");
  EXPECT_NEAR(v.j["change"]["volume_after"].get<double>(), 1.0, 0.5);
  EXPECT_TRUE(fs::exists(out));
}

// The default (--fallback auto) resolves both by the arrangement: the wall
// goes, the two boxes become their union, exactly (volume 2 - 0.5^3).
TEST(CliRepair, DefaultArrangementKeepsTheInputSurface) {
  auto w = repair("inner_wall/repair_cube_inner_wall.obj", process_dir().file("wall_auto.obj"), {"--fill-holes", "0"});
  ASSERT_EQ(w.r.exit_code, 0) << w.r.describe();
  EXPECT_EQ(w.j["fallback_used"], "arrangement");
  EXPECT_TRUE(w.j["warnings"].empty());  // the input's own triangles: nothing replaced
  EXPECT_EQ(w.j["change"]["triangles"].get<int>(), 12);
  EXPECT_NEAR(w.j["change"]["volume_after"].get<double>(), 1.0, 1e-12);
  // The cube's six faces kept, the 0.98 x 0.98 wall gone.
  EXPECT_NEAR(w.j["change"]["input_area_kept"].get<double>(), 6 / (6 + 0.98 * 0.98), 1e-12);
  for (const char* stage : {"diagnose", "verify", "measure"}) EXPECT_TRUE(w.j["timings_ms"].contains(stage)) << stage;
  auto b = repair("self_intersecting/repair_two_boxes.off", process_dir().file("two_auto.off"), {});
  ASSERT_EQ(b.r.exit_code, 0) << b.r.describe();
  EXPECT_EQ(b.j["fallback_used"], "arrangement");
  EXPECT_EQ(b.j["fallback_attempts"].size(), 1u);
  EXPECT_NEAR(b.j["change"]["volume_after"].get<double>(), 1.875, 1e-9);
  // --max-deviation: the wall is 0.5 from the cube's faces, 0.29 of the diagonal.
  auto d = repair("inner_wall/repair_cube_inner_wall.obj", process_dir().file("wall_dev.obj"),
                  {"--fill-holes", "0", "--max-deviation", "0.1"});
  EXPECT_EQ(d.r.exit_code, 3) << d.r.describe();
  EXPECT_FALSE(d.j["change"]["within_deviation"].get<bool>());
  EXPECT_FALSE(d.j["written"].get<bool>());
}

TEST(CliRepair, IntersectingShellsByWindingFallback) {
  auto o = repair("self_intersecting/repair_two_boxes.off", process_dir().file("two.off"),
                  {"--fallback", "winding", "--resolution", "12"});
  ASSERT_EQ(o.r.exit_code, 0) << o.r.describe();
  EXPECT_GT(o.j["before"]["self_intersecting_pairs"].get<int>(), 0);
  EXPECT_EQ(o.j["fallback_used"], "winding");
  // The union of the two unit cubes: 2 - 0.5^3; a 12-voxel grid (h = 1/8)
  // loses up to about a voxel layer on the surface (area 7.5).
  EXPECT_NEAR(o.j["change"]["volume_after"].get<double>(), 1.875, 7.5 * 0.125);
}

TEST(CliRepair, OpenSheetByAlphaWrap) {
  auto o = repair("open_sheet/repair_sheet.obj", process_dir().file("sheet.off"),
                  {"--fallback", "alpha-wrap", "--alpha", "0.1", "--offset", "0.02", "--open-surfaces", "fill"});
  ASSERT_EQ(o.r.exit_code, 0) << o.r.describe();
  EXPECT_EQ(o.j["fallback_used"], "alpha-wrap");
  EXPECT_LE(o.j["change"]["hausdorff_out_to_in"].get<double>(), 0.02 * std::sqrt(2.0) * 1.5);
  // A rebuilt surface drops the input's attributes, and the report says so.
  ASSERT_EQ(o.j["warnings"].size(), 1u);
  EXPECT_EQ(o.j["warnings"][0]["code"], "repair_surface_replaced");
}

// The default open-surface policy (auto) makes the sheet a thin closed
// shell: its two triangles stay as they were, an offset copy of them at
// diag / 1000 behind, and two quads per border edge (2 + 2 + 4 x 2).
TEST(CliRepair, OpenSheetShelledByDefault) {
  const std::string out = process_dir().file("sheet_shell.obj");
  auto o = repair("open_sheet/repair_sheet.obj", out);
  ASSERT_EQ(o.r.exit_code, 0) << o.r.describe();
  EXPECT_EQ(o.j["open_surfaces"]["policy"], "auto");
  EXPECT_EQ(o.j["open_surfaces"]["chosen"], "shell");
  EXPECT_EQ(o.j["open_surfaces"]["boundary_edges"], 4);
  EXPECT_EQ(o.j["fallback_used"], "none");
  EXPECT_TRUE(o.j["warnings"].empty());  // the input's own triangles: nothing replaced
  EXPECT_TRUE(o.j["checks"]["passed"].get<bool>());
  EXPECT_DOUBLE_EQ(o.j["open_surfaces"]["thickness"].get<double>(), std::sqrt(2.0) / 1000);
  // The per-site report: the sheet's one border loop, shelled; the changed
  // region (the offset side and the quads) is at most the thickness away.
  ASSERT_GE(o.j["sites"]["list"].size(), 1u);
  const json& site = o.j["sites"]["list"][0];
  EXPECT_EQ(site["kind"], "boundary_loop");
  EXPECT_EQ(site["size"], 4);
  EXPECT_EQ(site["action"], "changed by open_surfaces");
  EXPECT_EQ(site["new_triangles"], 10);
  EXPECT_NEAR(site["deviation"].get<double>(), std::sqrt(2.0) / 1000, 1e-15);
  auto in = geom::read_mesh(testing_paths::data("degenerate/open_sheet/repair_sheet.obj"));
  auto m = geom::read_mesh(out);
  ASSERT_TRUE(in && m);
  ASSERT_EQ(m->triangles.size(), 12u);
  for (const auto& t : in->triangles) {
    bool found = false;
    for (const auto& u : m->triangles)
      for (int r = 0; r < 3 && !found; ++r)
        found = m->positions[u[r]] == in->positions[t[0]] && m->positions[u[(r + 1) % 3]] == in->positions[t[1]] &&
                m->positions[u[(r + 2) % 3]] == in->positions[t[2]];
    EXPECT_TRUE(found);
  }
  EXPECT_NEAR(*geom::diagnose(*m).volume, std::sqrt(2.0) / 1000, 1e-15);
}

// refuse: exit 3 with the boundary-edge count in the report; nothing closes
// the surface and nothing is written.
TEST(CliRepair, OpenSurfacesRefuseExits3) {
  const std::string out = process_dir().file("sheet_refused.obj");
  fs::remove(out);
  auto o = repair("open_sheet/repair_sheet.obj", out, {"--open-surfaces", "refuse"});
  EXPECT_EQ(o.r.exit_code, 3) << o.r.describe();
  ASSERT_FALSE(o.j.is_discarded());
  EXPECT_TRUE(o.j["open_surfaces"]["refused"].get<bool>());
  EXPECT_EQ(o.j["open_surfaces"]["chosen"], "refuse");
  EXPECT_EQ(o.j["open_surfaces"]["boundary_edges"], 4);
  EXPECT_TRUE(o.j["fallback_attempts"].empty());
  EXPECT_FALSE(o.j["written"].get<bool>());
  EXPECT_FALSE(fs::exists(out));
  auto bad = repair("open_sheet/repair_sheet.obj", out, {"--open-surfaces", "thicken"});
  EXPECT_EQ(bad.r.exit_code, 1) << bad.r.describe();
}

TEST(CliRepair, PerfectCubeUnchangedUnderEveryOpenSurfacePolicy) {
  auto a = geom::read_mesh(testing_paths::data("degenerate/perfect/repair_cube.obj"));
  ASSERT_TRUE(a);
  for (const char* policy : {"auto", "shell", "fill", "refuse"}) {
    SCOPED_TRACE(policy);
    const std::string out = process_dir().file(std::string("cube_") + policy + ".obj");
    auto o = repair("perfect/repair_cube.obj", out, {"--open-surfaces", policy});
    ASSERT_EQ(o.r.exit_code, 0) << o.r.describe();
    EXPECT_TRUE(o.j["unchanged"].get<bool>());
    EXPECT_EQ(o.j["open_surfaces"]["policy"], policy);
    EXPECT_EQ(o.j["open_surfaces"]["chosen"], "none");
    auto b = geom::read_mesh(out);
    ASSERT_TRUE(b);
    ASSERT_EQ(a->positions.size(), b->positions.size());
    EXPECT_EQ(std::memcmp(a->positions.data(), b->positions.data(), a->positions.size() * sizeof(geom::Vec3d)), 0);
    EXPECT_EQ(a->triangles, b->triangles);
  }
}

TEST(CliRepair, EmptyMeshIsBadInputAndNothingIsWritten) {
  const std::string out = process_dir().file("empty.obj");
  fs::remove(out);
  auto o = repair("repair_empty.obj", out);
  EXPECT_EQ(o.r.exit_code, 2) << o.r.describe();
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliRepair, CheckOnlyReportsDefectSites) {
  auto o = repair("non_manifold_edges/repair_cubes_touching_edge.off", "-", {"--check-only"});
  EXPECT_EQ(o.r.exit_code, 3) << o.r.describe();
  EXPECT_EQ(o.j["before"]["non_manifold_edges"], 1);
  bool found = false;
  for (const auto& s : o.j["before"]["sites"])
    if (s["kind"] == "non_manifold_edge") {
      found = true;
      EXPECT_EQ(s["point"][0], 1.0);
      EXPECT_EQ(s["point"][1], 1.0);
      EXPECT_EQ(s["point"][2], 0.5);
      EXPECT_EQ(s["size"], 4);
    }
  EXPECT_TRUE(found);
}

// "-" as output: the repaired mesh on standard output, read by a second
// viscell from a pipe; it is the mesh the same repair writes to a file.
TEST(RepairCli, StandardOutputPipeline) {
  const std::string in = testing_paths::shared("cad/spot.obj");
  const std::string v = testing_paths::viscell();
  testing_files::TempDir dir;
  auto piped = testing_cmd::run_command(
      {"/bin/sh", "-c",
       "\"$0\" repair \"$1\" - --out-format ply --no-tetgen --json 2>\"$2\" | \"$0\" info - --in-format ply --json", v,
       in, dir.file("report.json")});
  ASSERT_EQ(piped.exit_code, 0) << piped.describe();
  const auto info = nlohmann::json::parse(piped.out);
  auto direct = testing_cmd::run_command({v, "repair", in, dir.file("r.ply"), "--no-tetgen", "--quiet"});
  ASSERT_EQ(direct.exit_code, 0) << direct.describe();
  auto file = geom::read_mesh(dir.file("r.ply"));
  ASSERT_TRUE(file.is_ok());
  EXPECT_EQ(info["triangles"].get<size_t>(), file->num_triangles());
  EXPECT_EQ(info["vertices"].get<size_t>(), file->num_vertices());
  auto file_info = testing_cmd::run_command({v, "info", dir.file("r.ply"), "--json"});
  ASSERT_EQ(file_info.exit_code, 0) << file_info.describe();
  EXPECT_EQ(info["area"], nlohmann::json::parse(file_info.out)["area"]);
  auto report = geom::read_file(dir.file("report.json"));
  ASSERT_TRUE(report.is_ok());
  EXPECT_EQ(nlohmann::json::parse(*report)["outputs"][0]["path"], "-");
  // Without a format standard output cannot be written.
  auto bad = testing_cmd::run_command({v, "repair", in, "-"});
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
  EXPECT_NE(bad.err.find("--out-format"), std::string::npos) << bad.err;
}

}  // namespace
