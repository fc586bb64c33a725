// CLI tests of `viscell validity`: the JSON report against hand-computed
// extents (2 tan(Θ/2)·h for a horizontal move above a line), exit codes of
// --test and --mapping, the SVG and OBJ outputs, and bad input naming the
// file and line.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geom/vec.h"
#include "run_command.h"
#include "test_files.h"
#include "test_paths.h"

namespace {

using geom::kPi;
using nlohmann::json;
using testing_cmd::CommandResult;
using testing_cmd::run_command;

json run_json(const std::vector<std::string>& args, CommandResult& r) {
  std::vector<std::string> argv{testing_paths::viscell(), "validity"};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back("--json");
  r = run_command(argv);
  return json::parse(r.out, nullptr, /*allow_exceptions=*/false);
}

TEST(CliValidity, ExtentAndTest2d) {
  CommandResult r;
  json j = run_json({"--point", "0", "2", "--viewcell-segment", "-50", "0", "50", "0", "--theta-deg", "10",
                     "--direction", "3", "0", "--test", "0.1", "2"},
                    r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  ASSERT_TRUE(j.is_object()) << r.out;
  EXPECT_EQ(j["command"], "validity");
  EXPECT_NEAR(j["extent"].get<double>(), 2 * std::tan(5 * kPi / 180) * 2, 1e-13);
  EXPECT_NEAR(j["max_viewpoint"][0].get<double>(), std::tan(5 * kPi / 180) * 2, 1e-13);
  EXPECT_NEAR(j["theta"]["rad"].get<double>(), 10 * kPi / 180, 1e-15);
  EXPECT_NEAR(j["theta"]["deg"].get<double>(), 10, 1e-12);
  EXPECT_TRUE(j["test"]["valid"].get<bool>());
  // The error of a 0.1 sideways move at height 2: seen best from right below
  // its middle, 2·atan(0.05 / 2).
  EXPECT_NEAR(j["test"]["error"]["rad"].get<double>(), 2 * std::atan(0.05 / 2), 1e-13);
  EXPECT_TRUE(j["timings_ms"].contains("total"));
  EXPECT_EQ(j["params"]["theta-deg"], 10);
}

TEST(CliValidity, InvalidTestExits3AndUnboundedIsNull) {
  CommandResult r;
  json j = run_json(
      {"--point", "0", "2", "--viewpoint", "0", "0", "--theta-deg", "5", "--direction", "0", "1", "--test", "1", "2"},
      r);
  EXPECT_EQ(r.exit_code, 3) << r.describe();
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(j["extent"].is_null());  // moving straight away from the only viewpoint
  EXPECT_FALSE(j["test"]["valid"].get<bool>());
  EXPECT_NEAR(j["test"]["error"]["rad"].get<double>(), std::atan(0.5), 1e-13);
}

TEST(CliValidity, RegionSvgAndFace) {
  testing_files::TempDir dir;
  ASSERT_TRUE(dir.ok());
  const std::string svg = dir.file("r.svg");
  CommandResult r;
  json j = run_json({"--point", "0",        "2", "--point", "1.5",         "1", "--viewcell-segment",
                     "-1",      "0",        "1", "0",       "--theta-deg", "8", "--region",
                     "64",      "--svg",    svg, "--face",  "-3",          "1", "3",
                     "1.5",     "--normal", "0", "1"},
                    r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  ASSERT_EQ(j["region"]["regions"].size(), 2u);
  EXPECT_EQ(j["region"]["regions"][0]["extents"].size(), 64u);
  const std::string text = testing_files::read_bytes(svg);
  EXPECT_EQ(text.rfind("<?xml", 0), 0u);
  EXPECT_NE(text.find("</svg>"), std::string::npos);
  ASSERT_EQ(j["outputs"].size(), 1u);
  EXPECT_EQ(j["outputs"][0]["sha256"], testing_cmd::sha256sum(svg));
  // The face's own line (offset between its ends' heights) is never valid
  // for a tilted face collapsed on a horizontal line, but the interval
  // brackets the face's heights from the outside.
  EXPECT_LE(j["face"]["lower"].get<double>(), j["face"]["upper"].get<double>());
  EXPECT_LT(j["face"]["upper"].get<double>(), 1.0 + 2);
}

TEST(CliValidity, MappingReportsWorstPair) {
  testing_files::TempDir dir;
  const std::string pairs = dir.file("pairs.txt");
  ASSERT_TRUE(testing_files::write_bytes(pairs, "# mx my sx sy\n0 2 0.01 2\n\n0 2 0.3 2\n0 4 0 4.2\n"));
  CommandResult r;
  json j = run_json({"--mapping", pairs, "--viewcell-segment", "-1", "0", "1", "0", "--theta-deg", "2"}, r);
  EXPECT_EQ(r.exit_code, 3) << r.describe();
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["mapping"]["pairs"], 3);
  EXPECT_EQ(j["mapping"]["worst_pair"]["line"], 4);
  EXPECT_EQ(j["mapping"]["invalid_pairs"], 1);
  EXPECT_NEAR(j["mapping"]["max_error"]["rad"].get<double>(), 2 * std::atan(0.15 / 2), 1e-13);
  // A malformed line names the file and the line.
  ASSERT_TRUE(testing_files::write_bytes(pairs, "0 2 0.01 2\n0 2 x 2\n"));
  CommandResult bad = run_command({testing_paths::viscell(), "validity", "--mapping", pairs, "--viewcell-segment", "-1",
                                   "0", "1", "0", "--theta-deg", "2"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find(pairs + ":2"), std::string::npos) << bad.err;
  EXPECT_TRUE(bad.out.empty());
}

TEST(CliValidity, ThreeDimensionalHalfspaceAndMesh) {
  testing_files::TempDir dir;
  const std::string obj = dir.file("region.obj");
  CommandResult r;
  json j = run_json({"--point",     "0",  "0",           "2", "--halfspace", "0", "0",        "0", "0",     "0", "-1",
                     "--theta-deg", "10", "--direction", "1", "0",           "0", "--region", "6", "--out", obj},
                    r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(j["dimension"], 3);
  EXPECT_NEAR(j["extent"].get<double>(), 2 * std::tan(5 * kPi / 180) * 2, 1e-13);
  EXPECT_TRUE(j["certified"].get<bool>());
  EXPECT_LE(j["extent_bracket"][0].get<double>(), j["extent"].get<double>());
  EXPECT_GE(j["extent_bracket"][1].get<double>(), j["extent"].get<double>());
  EXPECT_EQ(j["region"]["triangles"], 2 * 12 * 5);
  CommandResult info = run_command({testing_paths::viscell(), "info", obj, "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.describe();
  json ji = json::parse(info.out);
  EXPECT_EQ(ji["triangles"], 2 * 12 * 5);
  EXPECT_TRUE(ji["closed"].get<bool>());
}

TEST(CliValidity, UsageAndBadInput) {
  CommandResult r = run_command({testing_paths::viscell(), "validity", "--point", "0", "1", "--viewcell-segment", "0",
                                 "0", "1", "0", "--theta-deg", "95", "--direction", "1", "0"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(r.out.empty());
  testing_files::TempDir dir;
  const std::string poly = dir.file("cell.txt");
  ASSERT_TRUE(testing_files::write_bytes(poly, "0 0\n1 0\n1 oops\n"));
  r = run_command({testing_paths::viscell(), "validity", "--point", "3", "3", "--viewcell", poly, "--theta-deg", "5",
                   "--direction", "1", "0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(poly + ":3"), std::string::npos) << r.err;
}

}  // namespace
