// CLI tests of `viscell info --json` on the real meshes, against the
// independent counts of tests/reference_counts/mesh_counts.py (numpy), plus
// --version / --help and standard input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geom/file_util.h"
#include "run_command.h"
#include "test_files.h"
#include "test_names.h"
#include "test_paths.h"

namespace {

using nlohmann::json;
using testing_cmd::CommandOptions;
using testing_cmd::CommandResult;
using testing_cmd::run_command;

// Meshes over this many triangles run only with VISCELL_SLOW_TESTS=1.
constexpr int64_t kSlowTriangles = 500000;

std::string reference_path() { return testing_paths::data("../reference_counts/mesh_counts.json"); }

const json& reference() {
  static const json ref = [] {
    bool ok = false;
    std::string text = testing_files::read_bytes(reference_path(), &ok);
    json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
    return ok && j.is_object() && j.contains("meshes") ? j : json();
  }();
  return ref;
}

std::vector<std::string> mesh_names() {
  std::vector<std::string> names;
  if (reference().is_null()) return {"missing_reference_counts"};
  for (const auto& [name, _] : reference()["meshes"].items()) names.push_back(name);
  return names;
}

bool slow_tests_enabled() {
  const char* e = std::getenv("VISCELL_SLOW_TESTS");
  return e && std::string(e) == "1";
}

bool is_slow(const std::string& name) {
  const json& m = reference()["meshes"][name];
  return m.value("triangles", int64_t(0)) > kSlowTriangles;
}

std::string test_name(const std::string& mesh) {
  return (reference().is_null() || !is_slow(mesh) ? "" : "slow_") + testing_names::identifier(mesh);
}

/// Runs viscell with `args`; parses stdout, which must be exactly one JSON object.
json run_json(const std::vector<std::string>& args, CommandResult& r, const CommandOptions& opt = {}) {
  std::vector<std::string> argv{testing_paths::viscell()};
  argv.insert(argv.end(), args.begin(), args.end());
  r = run_command(argv, opt);
  json j = json::parse(r.out, nullptr, /*allow_exceptions=*/false);
  return j;
}

bool rel_close(double a, double b, double rel) {
  return std::fabs(a - b) <= rel * std::max(std::fabs(a), std::fabs(b));
}

/// Compares the diagnostics in `got` (viscell's report) with the reference
/// record `want` of mesh_counts.json, except keys listed in
/// `triangulation_dependent`.
void expect_matches_reference(const json& got, const json& want) {
  std::vector<std::string> skip = want.value("triangulation_dependent", std::vector<std::string>{});
  auto skipped = [&](const std::string& k) { return std::find(skip.begin(), skip.end(), k) != skip.end(); };
  const json tol = want.value("tolerance", json::object());
  for (const char* k : {"vertices", "triangles", "components", "boundary_edges", "boundary_loops", "non_manifold_edges",
                        "non_manifold_vertices", "degenerate_triangles", "duplicate_triangles"}) {
    if (skipped(k)) continue;
    ASSERT_TRUE(got.contains(k) && got[k].is_number_integer()) << k << " missing or not an integer";
    EXPECT_EQ(got[k].get<int64_t>(), want[k].get<int64_t>()) << k;
  }
  for (const char* k : {"consistently_oriented", "closed"}) {
    if (skipped(k)) continue;
    ASSERT_TRUE(got.contains(k) && got[k].is_boolean()) << k << " missing or not a boolean";
    EXPECT_EQ(got[k].get<bool>(), want[k].get<bool>()) << k;
  }
  if (!skipped("bbox")) {
    ASSERT_TRUE(got.contains("bbox") && got["bbox"].contains("min") && got["bbox"].contains("max"));
    const double bbox_abs = tol.value("bbox_abs", 0.0);
    for (const char* mm : {"min", "max"}) {
      ASSERT_EQ(got["bbox"][mm].size(), 3u) << "bbox." << mm;
      for (int a = 0; a < 3; ++a) {
        const double g = got["bbox"][mm][a].get<double>(), w = want["bbox"][mm][a].get<double>();
        if (bbox_abs == 0) {
          EXPECT_EQ(g, w) << "bbox." << mm << "[" << a << "]";
        } else {
          EXPECT_NEAR(g, w, bbox_abs) << "bbox." << mm << "[" << a << "]";
        }
      }
    }
  }
  if (!skipped("area")) {
    ASSERT_TRUE(got.contains("area") && got["area"].is_number());
    const double g = got["area"].get<double>(), w = want["area"].get<double>();
    EXPECT_TRUE(rel_close(g, w, tol.value("area_rel", 1e-9))) << "area " << g << " vs reference " << w;
  }
  if (!skipped("volume")) {
    ASSERT_TRUE(got.contains("volume"));
    if (want["volume"].is_null()) {
      EXPECT_TRUE(got["volume"].is_null())
          << "volume should be null (not closed, or inconsistently oriented), got " << got["volume"];
    } else {
      ASSERT_TRUE(got["volume"].is_number()) << "volume: " << got["volume"];
      const double g = got["volume"].get<double>(), w = want["volume"].get<double>();
      EXPECT_TRUE(rel_close(g, w, tol.value("volume_rel", 1e-9))) << "volume " << g << " vs reference " << w;
    }
  }
}

/// The keys every --json report has (SPEC.md), and the one input.
void expect_report_envelope(const json& j, const std::string& command, const std::string& path,
                            const std::string& sha256, int64_t bytes) {
  EXPECT_EQ(j.value("command", ""), command);
  ASSERT_TRUE(j.contains("version") && j["version"].is_string());
  EXPECT_FALSE(j["version"].get<std::string>().empty());
  EXPECT_TRUE(j.contains("params") && j["params"].is_object());
  ASSERT_TRUE(j.contains("inputs") && j["inputs"].is_array());
  ASSERT_EQ(j["inputs"].size(), 1u);
  const json& in = j["inputs"][0];
  EXPECT_EQ(in.value("path", ""), path);
  EXPECT_EQ(in.value("sha256", ""), sha256);
  EXPECT_EQ(in.value("bytes", int64_t(-1)), bytes);
  EXPECT_TRUE(j.contains("outputs") && j["outputs"].is_array());
  ASSERT_TRUE(j.contains("timings_ms") && j["timings_ms"].is_object());
  ASSERT_TRUE(j["timings_ms"].contains("total") && j["timings_ms"]["total"].is_number());
  EXPECT_GE(j["timings_ms"]["total"].get<double>(), 0.0);
}

class InfoRealMesh : public ::testing::TestWithParam<std::string> {};

TEST_P(InfoRealMesh, MatchesIndependentCounts) {
  const std::string name = GetParam();
  ASSERT_FALSE(reference().is_null()) << "cannot read " << reference_path()
                                      << " (run tests/reference_counts/mesh_counts.py)";
  const json& want = reference()["meshes"][name];
  if (is_slow(name) && !slow_tests_enabled()) GTEST_SKIP() << name << " is large: set VISCELL_SLOW_TESTS=1";
  SCOPED_TRACE(name);

  std::string path = testing_paths::shared(name);
  std::string sha = want["sha256"].get<std::string>();
  int64_t bytes = want["bytes"].get<int64_t>();
  testing_files::TempDir tmp;
  if (name.size() > 3 && name.compare(name.size() - 3, 3, ".gz") == 0) {
    // viscell reads no .gz: gunzip into a temporary file first.
    ASSERT_TRUE(tmp.ok());
    CommandResult z = run_command({"gzip", "-dc", path}, testing_cmd::with_timeout(120));
    ASSERT_EQ(z.exit_code, 0) << z.describe();
    std::string base = name.substr(name.rfind('/') + 1);
    path = tmp.file(base.substr(0, base.size() - 3));
    ASSERT_TRUE(testing_files::write_bytes(path, z.out));
    sha = want["sha256_uncompressed"].get<std::string>();
    bytes = want["bytes_uncompressed"].get<int64_t>();
  }

  CommandResult r;
  json j = run_json({"info", path, "--json"}, r, testing_cmd::with_timeout(600));
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  ASSERT_TRUE(j.is_object()) << "stdout is not one JSON object: " << r.out.substr(0, 500);
  expect_report_envelope(j, "info", path, sha, bytes);
  expect_matches_reference(j, want);
}

INSTANTIATE_TEST_SUITE_P(Shared, InfoRealMesh, ::testing::ValuesIn(mesh_names()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return test_name(i.param); });

// The same mesh through standard input (`-` with --in-format).
TEST(InfoCli, ReadsStandardInput) {
  ASSERT_FALSE(reference().is_null());
  const std::string name = "cad/spot.obj";
  const json& want = reference()["meshes"][name];
  bool ok = false;
  CommandOptions opt;
  opt.stdin_data = testing_files::read_bytes(testing_paths::shared(name), &ok);
  ASSERT_TRUE(ok);
  CommandResult r;
  json j = run_json({"info", "-", "--in-format", "obj", "--json"}, r, opt);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  ASSERT_TRUE(j.is_object()) << r.out.substr(0, 500);
  ASSERT_EQ(j["inputs"].size(), 1u);
  EXPECT_EQ(j["inputs"][0].value("sha256", ""), want["sha256"].get<std::string>());
  expect_matches_reference(j, want);
}

// Without --json: a human summary on stdout, not JSON, exit 0.
TEST(InfoCli, HumanSummaryWithoutJson) {
  CommandResult r = run_command({testing_paths::viscell(), "info", testing_paths::shared("cad/spot.obj")});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_FALSE(r.out.empty());
  EXPECT_FALSE(json::accept(r.out)) << "expected a summary, got JSON";
  EXPECT_NE(r.out.find("5856"), std::string::npos) << "the summary should give the triangle count: " << r.out;
}

// `--version` prints the version that the JSON reports carry.
TEST(InfoCli, VersionMatchesReport) {
  CommandResult v = run_command({testing_paths::viscell(), "--version"});
  ASSERT_EQ(v.exit_code, 0) << v.describe();
  CommandResult r;
  json j = run_json({"info", testing_paths::shared("cad/spot.obj"), "--json"}, r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  ASSERT_TRUE(j.is_object() && j["version"].is_string());
  const std::string version = j["version"].get<std::string>();
  ASSERT_FALSE(version.empty());
  EXPECT_NE(v.out.find(version), std::string::npos) << "--version printed '" << v.out << "', reports say " << version;
}

// Help is on stdout with exit 0, in all the spellings SPEC.md and STYLE.md name.
TEST(InfoCli, HelpGoesToStdout) {
  const std::vector<std::vector<std::string>> forms = {{"--help"}, {"help", "info"}, {"info", "--help"}};
  for (const auto& args : forms) {
    std::vector<std::string> argv{testing_paths::viscell()};
    argv.insert(argv.end(), args.begin(), args.end());
    CommandResult r = run_command(argv);
    std::string shown;
    for (const auto& a : args) shown += a + " ";
    SCOPED_TRACE(shown);
    EXPECT_EQ(r.exit_code, 0) << r.describe();
    EXPECT_NE(r.out.find("info"), std::string::npos) << "help should mention the info command: " << r.out;
    if (args.size() > 1) {  // the help of `info` itself
      EXPECT_NE(r.out.find("--json"), std::string::npos) << "help of info should list --json: " << r.out;
    }
  }
  // The exit statuses once per help text, with or without a command's own notes (CLI11 hands a
  // new subcommand its parent's footer: it was printed twice).
  for (const char* command : {"info", "visibility", "simplify"}) {
    CommandResult r = run_command({testing_paths::viscell(), command, "--help"});
    const size_t first = r.out.find("Exit status:");
    EXPECT_NE(first, std::string::npos) << command;
    EXPECT_EQ(r.out.find("Exit status:", first + 1), std::string::npos) << command << " --help:\n" << r.out;
  }
  // The top-level help lists the convert command too.
  CommandResult r = run_command({testing_paths::viscell(), "--help"});
  EXPECT_NE(r.out.find("convert"), std::string::npos) << r.out;
}

}  // namespace

namespace {

// Warnings are part of the report: {code, message, location}, and on stderr without --json.
TEST(CliInfo, ReaderWarningsAreInTheReport) {
  const std::string file = testing_paths::data("tolerant/stl_trailing_bytes.stl");
  auto r = testing_cmd::run_command({testing_paths::viscell(), "info", file, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["warnings"].size(), 1u) << j["warnings"].dump();
  const auto& w = j["warnings"][0];
  EXPECT_EQ(w["code"], "stl_trailing_bytes");
  EXPECT_NE(w["message"].get<std::string>().find("3 bytes"), std::string::npos);
  EXPECT_EQ(w["location"], file + ": byte 184");
  auto human = testing_cmd::run_command({testing_paths::viscell(), "info", file});
  ASSERT_EQ(human.exit_code, 0) << human.describe();
  EXPECT_NE(human.err.find("warning: " + file + ": byte 184"), std::string::npos) << human.err;
  // A clean file: an empty array, not a missing key.
  auto clean = testing_cmd::run_command(
      {testing_paths::viscell(), "info", testing_paths::data("tolerant/ply_crlf.ply"), "--json"});
  ASSERT_EQ(clean.exit_code, 0) << clean.describe();
  EXPECT_TRUE(nlohmann::json::parse(clean.out)["warnings"].is_array());
  EXPECT_TRUE(nlohmann::json::parse(clean.out)["warnings"].empty());
}

}  // namespace

namespace {

// NAME.EXT.gz is read decompressed (by zlib), as gzip -c writes it, concatenated members too;
// broken gzip data is bad input naming the file.
TEST(CliInfo, ReadsGzipCompressedInputs) {
  const std::string off = testing_paths::shared("scans/bunny-closed.off");
  const std::string gz = testing_files::process_dir().file("bunny.off.gz");
  const std::string two = testing_files::process_dir().file("two_members.off.gz");
  // Two members: the OFF's first 1000 bytes, then the rest.
  auto z =
      testing_cmd::run_command({"/bin/sh", "-c",
                                "gzip -c \"$0\" > \"$1\" && (head -c 1000 \"$0\" | gzip -c; tail -c +1001 \"$0\" | "
                                "gzip -c) > \"$2\"",
                                off, gz, two});
  ASSERT_EQ(z.exit_code, 0) << z.describe();
  auto plain = testing_cmd::run_command({testing_paths::viscell(), "info", off, "--json"});
  ASSERT_EQ(plain.exit_code, 0) << plain.describe();
  const auto want = nlohmann::json::parse(plain.out);
  for (const std::string& f : {gz, two}) {
    auto r = testing_cmd::run_command({testing_paths::viscell(), "info", f, "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    const auto got = nlohmann::json::parse(r.out);
    EXPECT_EQ(got["triangles"], want["triangles"]) << f;
    EXPECT_EQ(got["area"], want["area"]) << f;
    EXPECT_EQ(got["inputs"][0]["sha256"], want["inputs"][0]["sha256"]) << "the hash is of the decompressed bytes";
  }
  // Truncated and corrupt gzip data.
  auto bytes = geom::read_file(off);
  ASSERT_TRUE(bytes);
  const std::string cut = testing_files::process_dir().file("cut.off.gz");
  auto c = testing_cmd::run_command({"/bin/sh", "-c", "head -c 20000 \"$0\" > \"$1\"", gz, cut});
  ASSERT_EQ(c.exit_code, 0);
  auto r = testing_cmd::run_command({testing_paths::viscell(), "info", cut});
  EXPECT_EQ(r.exit_code, 2) << r.describe();
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
}

}  // namespace
