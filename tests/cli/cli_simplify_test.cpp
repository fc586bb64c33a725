// CLI tests of `viscell simplify`: a batch over a folder keeps its structure,
// reports one row per asset and exits 3 when one fails; vd's measured error
// (the independent evaluation) stays within the proven bound; --out-mapping
// lists every input vertex; --evaluate measures a given pair of meshes, at
// closest points or at the pairs of a mapping file (--mapping).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "geom/vec.h"
#include "run_command.h"
#include "test_files.h"
#include "test_paths.h"

namespace {

using nlohmann::json;
using testing_cmd::CommandResult;
using testing_cmd::run_command;
namespace fs = std::filesystem;

json run_json(const std::vector<std::string>& args, CommandResult& r) {
  std::vector<std::string> argv{testing_paths::viscell(), "simplify"};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back("--json");
  r = run_command(argv);
  return json::parse(r.out, nullptr, /*allow_exceptions=*/false);
}

// --function bound: without Θ the same collapses as the pieces (same output bytes), a looser proven
// bound; with Θ within it, measured at the vertices' images (the pieces are not kept).
TEST(CliSimplify, BoundFunctionSameCollapsesLooserProof) {
  testing_files::TempDir t;
  ASSERT_TRUE(t.ok());
  const std::string in = testing_paths::shared("cad/fandisk.obj");
  const std::vector<std::string> cell = {"--halfspace", "0", "0", "-10", "0", "0", "-1"};
  auto args = [&](std::vector<std::string> a) {
    a.insert(a.begin(), in);
    a.insert(a.end(), cell.begin(), cell.end());
    return a;
  };
  CommandResult r;
  json jp = run_json(args({"--out", t.file("p.ply"), "--ratio", "0.2", "--samples", "0"}), r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  json jb = run_json(args({"--out", t.file("b.ply"), "--ratio", "0.2", "--samples", "0", "--function", "bound"}), r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  std::ifstream fp(t.file("p.ply"), std::ios::binary), fb(t.file("b.ply"), std::ios::binary);
  const std::string bp((std::istreambuf_iterator<char>(fp)), {}), bb((std::istreambuf_iterator<char>(fb)), {});
  EXPECT_FALSE(bp.empty());
  EXPECT_EQ(bp, bb) << "the same collapses make the same mesh";
  const json &ap = jp["assets"][0], &ab = jb["assets"][0];
  EXPECT_EQ(ab["stats"]["pieces"], 0);
  EXPECT_GT(ap["stats"]["pieces"].get<size_t>(), 0u);
  EXPECT_GE(ab["proven_error_deg"].get<double>(), ap["proven_error_deg"].get<double>());
  EXPECT_LT(ab["mapping_bytes"].get<size_t>(), ap["mapping_bytes"].get<size_t>());
  // With Θ: proven within it, and so measured at the vertices.
  json jt =
      run_json(args({"--out", t.file("t.ply"), "--theta-deg", "0.5", "--samples", "3000", "--function", "bound"}), r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json& at = jt["assets"][0];
  EXPECT_LT(at["triangles_out"].get<size_t>(), at["triangles_in"].get<size_t>());
  EXPECT_LE(at["proven_error_deg"].get<double>(), 0.5);
  EXPECT_EQ(at["measured_with"], "the simplification function at the vertices");
  EXPECT_LE(at["measured_error_deg"].get<double>(), at["proven_error_deg"].get<double>() * (1 + 1e-9));
  EXPECT_LT(at["max_image_offset"].get<double>(), 1e-9);
  EXPECT_GT(at["stats"]["triangles_bounded"].get<size_t>(), 0u);
  json bad =
      run_json(args({"--out", t.file("x.ply"), "--theta-deg", "0.5", "--function", "bound", "--closest-images"}), r);
  EXPECT_EQ(r.exit_code, 3) << r.describe();  // the asset fails, as any failing asset of a batch
  EXPECT_NE(r.err.find("closest images"), std::string::npos) << r.err;
}

TEST(CliSimplify, BatchFolderKeepsStructureAndReportsFailures) {
  testing_files::TempDir in, out;
  ASSERT_TRUE(in.ok() && out.ok());
  fs::create_directories(in.path() + "/sub");
  fs::copy_file(testing_paths::shared("cad/gears.stl"), in.path() + "/sub/gears.stl");
  std::ofstream(in.path() + "/broken.obj") << "v 0 0 0\nf 1 2 3\n";
  CommandResult r;
  // Argument lists read as command lines:
  // clang-format off
  json j = run_json({in.path(), "--out-dir", out.path(), "--out-format", "ply", "--halfspace", "0", "0", "-100", "0", "0", "-1",
                     "--theta-deg", "0.2", "--ratio", "0.5", "--samples", "2000"}, r);
  // clang-format on
  EXPECT_EQ(r.exit_code, 3) << r.describe();
  ASSERT_TRUE(j.is_object()) << r.out;
  ASSERT_EQ(j["assets"].size(), 2u);
  EXPECT_EQ(j["failed"], 1);
  const json& ok =
      j["assets"][1]["input"].get<std::string>().find("gears") != std::string::npos ? j["assets"][1] : j["assets"][0];
  EXPECT_TRUE(fs::exists(out.path() + "/sub/gears.ply"));
  EXPECT_LT(ok["triangles_out"].get<size_t>(), ok["triangles_in"].get<size_t>());
  ASSERT_TRUE(ok["proven_error_deg"].is_number());
  EXPECT_LE(ok["proven_error_deg"].get<double>(), 0.2);
  EXPECT_LE(ok["measured_error_deg"].get<double>(), ok["proven_error_deg"].get<double>() * (1 + 1e-9));
  EXPECT_LE(ok["closed_form_error_deg"].get<double>(), 0.2 * (1 + 1e-9));
  EXPECT_LT(ok["max_image_offset"].get<double>(), 1e-9);
}

TEST(CliSimplify, MappingFileAndEvaluate) {
  testing_files::TempDir t;
  ASSERT_TRUE(t.ok());
  const std::string in = testing_paths::shared("cad/gears.stl");
  CommandResult r;
  // clang-format off
  json j = run_json({in, "--out", t.file("g.obj"), "--eye", "0", "0", "-200", "--theta-deg", "0.3",
                     "--ratio", "0.6", "--out-mapping", t.file("map.txt"), "--samples", "1000"}, r);
  // clang-format on
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  std::ifstream f(t.file("map.txt"));
  std::string line;
  size_t lines = 0;
  while (std::getline(f, line))
    if (!line.empty() && line[0] != '#') ++lines;
  CommandResult info;
  json ji = json::parse(run_command({testing_paths::viscell(), "info", in, "--json"}).out);
  EXPECT_EQ(lines, ji["vertices"].get<size_t>());
  // The evaluation of the written pair with closest points: within Θ as well here.
  json je = run_json({"--evaluate", in, t.file("g.obj"), "--eye", "0", "0", "-200", "--theta-deg", "0.3"}, r);
  EXPECT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_LE(je["measured_error_deg"].get<double>(), 0.3);
  EXPECT_GT(je["measured_error_deg"].get<double>(), 0.0);
  // The same pair measured at the mapping's pairs: what vd proves; the images lie on the output.
  // clang-format off
  json jm = run_json({"--evaluate", in, t.file("g.obj"), "--mapping", t.file("map.txt"),
                      "--eye", "0", "0", "-200", "--theta-deg", "0.3"}, r);
  // clang-format on
  EXPECT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(jm["measured_with"], "mapping");
  EXPECT_EQ(jm["evaluated_pairs"].get<size_t>(), lines);
  EXPECT_LE(jm["measured_error_deg"].get<double>(), 0.3);
  EXPECT_LT(jm["max_image_offset"].get<double>(), 1e-9);
  // A mapping whose images are moved off the surface (x + 1) is caught: offset and error grow.
  {
    std::ifstream src(t.file("map.txt"));
    std::ofstream bad(t.file("bad_map.txt"));
    double mx, my, mz, sx, sy, sz;
    while (std::getline(src, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ls(line);
      ls >> mx >> my >> mz >> sx >> sy >> sz;
      bad.precision(17);
      bad << mx << ' ' << my << ' ' << mz << ' ' << sx + 1.0 << ' ' << sy << ' ' << sz << '\n';
    }
  }
  // clang-format off
  json jb = run_json({"--evaluate", in, t.file("g.obj"), "--mapping", t.file("bad_map.txt"),
                      "--eye", "0", "0", "-200", "--theta-deg", "0.3"}, r);
  // clang-format on
  EXPECT_EQ(r.exit_code, 3) << r.describe();
  EXPECT_GT(jb["max_image_offset"].get<double>(), 0.5);
  EXPECT_GT(jb["measured_error_deg"].get<double>(), 0.3);
}

TEST(CliSimplify, SeamedMeshKeepsItsIndicesAndItsMappingPerInputVertex) {
  // spot has UV seams: vd slides along them, the output OBJ shares positions across them (closed
  // by index, as the input), and the mapping has one pair per input vertex, within Θ.
  testing_files::TempDir t;
  ASSERT_TRUE(t.ok());
  const std::string in = testing_paths::shared("cad/spot.obj");
  CommandResult r;
  // clang-format off
  json j = run_json({in, "--out", t.file("s.obj"), "--halfspace", "0", "0", "-20", "0", "0", "-1",
                     "--theta-deg", "0.5", "--ratio", "0.3", "--out-mapping", t.file("map.txt"),
                     "--samples", "1000"}, r);
  // clang-format on
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  json ji = json::parse(run_command({testing_paths::viscell(), "info", t.file("s.obj"), "--json"}).out);
  EXPECT_TRUE(ji["closed"].get<bool>());
  EXPECT_EQ(ji["components"].get<int>(), 1);
  EXPECT_LE(ji["triangles"].get<size_t>(), 1757u);
  std::ifstream f(t.file("map.txt"));
  std::string line;
  size_t lines = 0;
  while (std::getline(f, line))
    if (!line.empty() && line[0] != '#') ++lines;
  EXPECT_EQ(lines, 2930u);
  // clang-format off
  json jm = run_json({"--evaluate", in, t.file("s.obj"), "--mapping", t.file("map.txt"),
                      "--halfspace", "0", "0", "-20", "0", "0", "-1", "--theta-deg", "0.5"}, r);
  // clang-format on
  EXPECT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_LE(jm["measured_error_deg"].get<double>(), 0.5);
  EXPECT_LT(jm["max_image_offset"].get<double>(), 1e-9);
}

TEST(CliSimplify, SaysWhenTheBoundStopsItAboveTheTarget) {
  // gears cannot reach 100 triangles within 0.1 deg of a half-space: the output is proven, and the
  // report says why it stopped (with the refusal counts), not silently.
  testing_files::TempDir t;
  ASSERT_TRUE(t.ok());
  CommandResult r;
  json j = run_json({testing_paths::shared("cad/gears.stl"), "--out", t.file("g.stl"), "--halfspace", "0", "0", "-20",
                     "0", "0", "-1", "--theta-deg", "0.1", "--target-triangles", "100", "--samples", "500"},
                    r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_FALSE(j["assets"][0]["reached_target"].get<bool>());
  EXPECT_GT(j["assets"][0]["triangles_out"].get<size_t>(), 100u);
  bool warned = false;
  for (const auto& w : j["warnings"])
    warned |= w["code"] == "target_not_reached" &&
              w["message"].get<std::string>().find("refused by the bound") != std::string::npos;
  EXPECT_TRUE(warned) << j["warnings"].dump();
}

TEST(CliSimplify, SameBitsAnyThreadCount) {
  testing_files::TempDir t;
  ASSERT_TRUE(t.ok());
  const std::string in = testing_paths::shared("cad/gears.stl");
  std::vector<json> reports;
  for (const char* threads : {"1", "2"}) {
    CommandResult r;
    // clang-format off
    reports.push_back(run_json({in, "--out", t.file(std::string("g") + threads + ".ply"), "--eye", "0", "0", "-100",
                                "--theta-deg", "0.3", "--ratio", "0.8", "--samples", "1000", "--threads", threads}, r));
    // clang-format on
    ASSERT_EQ(r.exit_code, 0) << r.describe();
  }
  EXPECT_EQ(testing_files::read_bytes(t.file("g1.ply")), testing_files::read_bytes(t.file("g2.ply")));
  EXPECT_EQ(reports[0]["assets"][0]["measured_error_deg"], reports[1]["assets"][0]["measured_error_deg"]);
  EXPECT_EQ(reports[0]["assets"][0]["proven_error_deg"], reports[1]["assets"][0]["proven_error_deg"]);
}

TEST(CliSimplify, PixelsBecomeTheSmallestPixelAngle) {
  // Brute force: every pixel of the centre row and column, its angular width from the eye.
  const int w = 64, h = 48;
  const double fov = 60 * geom::kPi / 180, t = std::tan(fov / 2);
  double smallest = 1e9;
  for (int y = 0; y < h; ++y) {
    const double a = (2.0 * y / h - 1) * t, b = (2.0 * (y + 1) / h - 1) * t;
    smallest = std::min(smallest, std::atan(b) - std::atan(a));
  }
  for (int x = 0; x < w; ++x) {
    const double a = (2.0 * x / w - 1) * t * w / h, b = (2.0 * (x + 1) / w - 1) * t * w / h;
    smallest = std::min(smallest, std::atan(b) - std::atan(a));
  }
  CommandResult r;
  // clang-format off
  json j = run_json({testing_paths::shared("cad/gears.stl"), "--eye", "0", "0", "-200", "--pixels", "2",
                     "--fov-deg", "60", "--res", "64", "48", "--ratio", "0.9", "--samples", "0"}, r);
  // clang-format on
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_NEAR(j["theta_deg"].get<double>(), 2 * smallest * 180 / geom::kPi, 1e-12);
}

TEST(CliSimplify, ClearErrors) {
  CommandResult r;
  const std::string in = testing_paths::shared("cad/gears.stl");
  run_json({in, "--method", "vd", "--theta-deg", "0.1"}, r);
  EXPECT_EQ(r.exit_code, 1) << r.describe();
  EXPECT_NE(r.err.find("viewcell"), std::string::npos) << r.err;
  run_json({in, "--method", "meshopt", "--eye", "0", "0", "5", "--theta-deg", "0.1"}, r);
  EXPECT_EQ(r.exit_code, 1) << r.describe();
  run_json({in, "--mapping", "m.txt", "--eye", "0", "0", "5"}, r);
  EXPECT_EQ(r.exit_code, 1) << r.describe();
  EXPECT_NE(r.err.find("--mapping needs --evaluate"), std::string::npos) << r.err;
}

// --out -: the simplified mesh on standard output, read by a second viscell
// from a pipe; the same simplification written to a file has its counts.
TEST(SimplifyCli, StandardOutputPipeline) {
  const std::string in = testing_paths::shared("cad/spot.obj");
  const std::string v = testing_paths::viscell();
  testing_files::TempDir dir;
  auto piped = testing_cmd::run_command(
      {"/bin/sh", "-c",
       "\"$0\" simplify \"$1\" --out - --out-format obj --ratio 0.5 --quiet | \"$0\" info - --in-format obj --json", v,
       in});
  ASSERT_EQ(piped.exit_code, 0) << piped.describe();
  const auto info = nlohmann::json::parse(piped.out);
  auto direct = testing_cmd::run_command({v, "simplify", in, "--out", dir.file("s.obj"), "--ratio", "0.5", "--json"});
  ASSERT_EQ(direct.exit_code, 0) << direct.describe();
  const auto rep = nlohmann::json::parse(direct.out);
  EXPECT_EQ(info["triangles"], rep["assets"][0]["triangles_out"]) << rep["assets"][0].dump();
  EXPECT_LT(info["triangles"].get<size_t>(), 5856u);
  auto bad = testing_cmd::run_command({v, "simplify", in, "--out", "-", "--ratio", "0.5"});
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
  EXPECT_NE(bad.err.find("--out-format"), std::string::npos) << bad.err;
}

}  // namespace
