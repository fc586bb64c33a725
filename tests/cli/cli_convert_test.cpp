// CLI tests of `viscell convert`: real meshes with uvs, normals and colours
// through every format and back, checked with `viscell info --json` against
// the independent counts of tests/reference_counts/mesh_counts.json, with
// bounds for the float32 (STL, glTF) and Draco quantization losses; output
// hashes against coreutils' sha256sum; refusal to overwrite the input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geom/file_util.h"
#include "run_command.h"
#include "test_files.h"
#include "test_names.h"
#include "test_paths.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing_cmd::CommandResult;
using testing_cmd::run_command;

const json& reference() {
  static const json ref = [] {
    bool ok = false;
    std::string text = testing_files::read_bytes(testing_paths::data("../reference_counts/mesh_counts.json"), &ok);
    json j = json::parse(text, nullptr, false);
    return ok && j.is_object() && j.contains("meshes") ? j : json();
  }();
  return ref;
}

CommandResult viscell(const std::vector<std::string>& args) {
  std::vector<std::string> argv{testing_paths::viscell()};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_command(argv, testing_cmd::with_timeout(300));
}

json info(const std::string& path, CommandResult& r) {
  r = viscell({"info", path, "--json"});
  return json::parse(r.out, nullptr, false);
}

// How a format stores positions.
enum class Loss { kExact, kFloat32, kQuantized };

struct Target {
  const char* ext;
  std::vector<std::string> flags;
  Loss loss;
  int bits = 0;  ///< Draco position bits when kQuantized
  const char* label;
  bool per_vertex = true;  ///< splits OBJ's per-corner uvs into vertices
  bool welds = false;      ///< STL: vertices are welded by position when read
};

const std::vector<Target>& targets() {
  static const std::vector<Target> t = {
      {"obj", {}, Loss::kExact, 0, "obj", false, false},
      {"ply", {}, Loss::kExact, 0, "ply_binary"},
      {"ply", {"--ascii"}, Loss::kExact, 0, "ply_ascii"},
      {"off", {}, Loss::kExact, 0, "off"},
      {"stl", {}, Loss::kFloat32, 0, "stl_binary", false, true},
      {"stl", {"--ascii"}, Loss::kFloat32, 0, "stl_ascii", false, true},
      {"gltf", {}, Loss::kFloat32, 0, "gltf"},
      {"glb", {}, Loss::kFloat32, 0, "glb"},
      // Draco's default is 14 position bits (geom::WriteOptions).
      {"drc", {}, Loss::kQuantized, 14, "drc_default"},
      {"drc", {"--quantize-position-bits", "11", "--draco-level", "3"}, Loss::kQuantized, 11, "drc_11bits"},
      {"drc", {"--quantize-position-bits", "0", "--draco-level", "10"}, Loss::kFloat32, 0, "drc_lossless"},
  };
  return t;
}

struct Source {
  const char* name;
  const char* ext;
  bool float32_positions;  ///< positions are float32 values already (binary PLY): float32 formats lose nothing
  bool corner_uvs;         ///< OBJ with vt: per-vertex formats split seams
};

const std::vector<Source>& sources() {
  static const std::vector<Source> s = {
      {"cad/spot.obj", "obj", false, true},          // uvs with seams
      {"scans/horse.ply", "ply", true, false},       // per-vertex normals
      {"broken/cycloidal.ply", "ply", true, false},  // per-vertex colours, non-manifold
  };
  return s;
}

struct Case {
  size_t source, target;
};

std::string case_name(const Case& c);
void PrintTo(const Case& c, std::ostream* os) { *os << case_name(c); }

std::vector<Case> cases() {
  std::vector<Case> c;
  for (size_t s = 0; s < sources().size(); ++s)
    for (size_t t = 0; t < targets().size(); ++t) c.push_back({s, t});
  return c;
}

std::string case_name(const Case& c) {
  return testing_names::identifier(std::string(sources()[c.source].name) + "_to_" + targets()[c.target].label);
}

/// Largest error a coordinate may pick up in `t`, for a mesh whose reference
/// bbox is `bbox`.
double coordinate_tolerance(const Target& t, const Source& s, const json& bbox, double x) {
  switch (t.loss) {
    case Loss::kExact: return 0;
    case Loss::kFloat32:
      // Round to nearest float32: |fl(x) - x| <= 2^-24 |x|.
      return s.float32_positions ? 0 : std::ldexp(std::fabs(x), -24);
    case Loss::kQuantized: {
      // Draco: one step over the largest extent in 2^bits - 1 steps; the
      // decoder reconstructs in float32, hence the extra rounding.
      double range = 0;
      for (int a = 0; a < 3; ++a) range = std::max(range, bbox["max"][a].get<double>() - bbox["min"][a].get<double>());
      return range / (std::ldexp(1.0, t.bits) - 1) + std::ldexp(std::fabs(x), -23);
    }
  }
  return 0;
}

void expect_bbox_near(const json& got, const json& want, const Target& t, const Source& s) {
  ASSERT_TRUE(got.contains("bbox"));
  for (const char* mm : {"min", "max"})
    for (int a = 0; a < 3; ++a) {
      const double g = got["bbox"][mm][a].get<double>(), w = want["bbox"][mm][a].get<double>();
      const double tol = coordinate_tolerance(t, s, want["bbox"], w);
      if (tol == 0) {
        EXPECT_EQ(g, w) << "bbox." << mm << "[" << a << "]";
      } else {
        EXPECT_NEAR(g, w, tol) << "bbox." << mm << "[" << a << "]";
      }
    }
}

int64_t expected_vertices(const Source& s, const Target& t, const json& want) {
  const json& d = want["detail"];
  if (t.welds) return d["distinct_referenced_positions"].get<int64_t>();
  if (s.corner_uvs && t.per_vertex) return d["obj_position_uv_pairs"].get<int64_t>();
  return want["vertices"].get<int64_t>();
}

const char* kTopologyKeys[] = {"components",          "boundary_edges",        "boundary_loops",
                               "non_manifold_edges",  "non_manifold_vertices", "degenerate_triangles",
                               "duplicate_triangles", "consistently_oriented", "closed"};

/// Every output file is the named one or its sidecar (stem.bin, stem.mtl):
/// no temporary file is left.
void expect_only_outputs(const testing_files::TempDir& tmp, const std::vector<std::string>& names) {
  for (const std::string& e : tmp.entries()) {
    bool ok = false;
    for (const std::string& n : names) {
      const std::string stem = fs::path(n).stem().string();
      ok = ok || e == n || e == stem + ".bin" || e == stem + ".mtl";
    }
    EXPECT_TRUE(ok) << "unexpected file left in the output folder: " << e;
  }
}

class ConvertRoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(ConvertRoundTrip, CountsAndBoundsSurvive) {
  ASSERT_FALSE(reference().is_null()) << "cannot read tests/reference_counts/mesh_counts.json";
  const Source& src = sources()[GetParam().source];
  const Target& tgt = targets()[GetParam().target];
  const json& want = reference()["meshes"][src.name];
  testing_files::TempDir tmp;
  ASSERT_TRUE(tmp.ok());

  // There: source -> target format.
  const std::string mid = tmp.file(std::string("mid.") + tgt.ext);
  std::vector<std::string> args{"convert", testing_paths::shared(src.name), mid, "--json"};
  args.insert(args.end(), tgt.flags.begin(), tgt.flags.end());
  CommandResult r = viscell(args);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  json rep = json::parse(r.out, nullptr, false);
  ASSERT_TRUE(rep.is_object()) << "stdout is not one JSON object: " << r.out.substr(0, 500);
  EXPECT_EQ(rep.value("command", ""), "convert");
  ASSERT_EQ(rep["inputs"].size(), 1u);
  EXPECT_EQ(rep["inputs"][0].value("sha256", ""), want["sha256"].get<std::string>());
  ASSERT_TRUE(rep.contains("outputs") && rep["outputs"].is_array() && !rep["outputs"].empty());
  bool listed = false;
  for (const json& o : rep["outputs"])
    if (o.value("path", "") == mid) {
      listed = true;
      // SPEC.md names no keys for outputs beyond the list; where the report
      // gives a hash and a size, they must be the file's.
      if (o.contains("sha256")) {
        EXPECT_EQ(o.value("sha256", ""), testing_cmd::sha256sum(mid)) << "the report's hash is not the file's";
      }
      if (o.contains("bytes")) {
        EXPECT_EQ(o.value("bytes", int64_t(-1)), int64_t(fs::file_size(mid)));
      }
    }
  EXPECT_TRUE(listed) << "outputs does not list " << mid << ": " << rep["outputs"];
  expect_only_outputs(tmp, {"mid." + std::string(tgt.ext)});

  json got = info(mid, r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  ASSERT_TRUE(got.is_object()) << r.out.substr(0, 500);
  EXPECT_EQ(got["triangles"].get<int64_t>(), want["triangles"].get<int64_t>());
  const bool quantized = tgt.loss == Loss::kQuantized;
  const bool draco = std::string(tgt.ext) == "drc";
  if (!draco) {
    EXPECT_EQ(got["vertices"].get<int64_t>(), expected_vertices(src, tgt, want));
  }
  {
    SCOPED_TRACE("bbox after conversion");
    expect_bbox_near(got, want, tgt, src);
  }
  // Same vertices and exact positions: the whole diagnosis must survive.
  const bool exact_positions = tgt.loss == Loss::kExact || (tgt.loss == Loss::kFloat32 && src.float32_positions);
  const bool same_vertices = !(src.corner_uvs && tgt.per_vertex);
  if (exact_positions && same_vertices && !draco) {
    for (const char* k : kTopologyKeys) EXPECT_EQ(got[k], want[k]) << k;
    EXPECT_NEAR(got["area"].get<double>(), want["area"].get<double>(), 1e-9 * want["area"].get<double>());
    if (want["volume"].is_null()) {
      EXPECT_TRUE(got["volume"].is_null());
    } else {
      EXPECT_NEAR(got["volume"].get<double>(), want["volume"].get<double>(),
                  1e-9 * std::fabs(want["volume"].get<double>()));
    }
  } else if (!quantized) {
    // Float32 rounding moves each vertex by ~1e-7 relative: area within 1e-5.
    EXPECT_NEAR(got["area"].get<double>(), want["area"].get<double>(), 1e-5 * want["area"].get<double>());
  }
  if (draco && want["closed"].get<bool>()) {
    // A closed manifold mesh keeps its topology through Draco's edgebreaker.
    if (!src.corner_uvs) {
      EXPECT_EQ(got["vertices"].get<int64_t>(), want["vertices"].get<int64_t>());
      EXPECT_EQ(got["closed"], true);
      EXPECT_EQ(got["components"], want["components"]);
    }
  }

  // And back to the source's format: lossless from here (obj / ply write
  // exact doubles), so it must agree with what the intermediate file holds.
  const std::string back = tmp.file(std::string("back.") + src.ext);
  r = viscell({"convert", mid, back});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  json again = info(back, r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  ASSERT_TRUE(again.is_object());
  SCOPED_TRACE("after converting back to ." + std::string(src.ext));
  EXPECT_EQ(again["triangles"], got["triangles"]);
  EXPECT_EQ(again["vertices"], got["vertices"]);
  EXPECT_EQ(again["bbox"], got["bbox"]);
  for (const char* k : kTopologyKeys) EXPECT_EQ(again[k], got[k]) << k;
  expect_bbox_near(again, want, tgt, src);
  expect_only_outputs(tmp, {"mid." + std::string(tgt.ext), "back." + std::string(src.ext)});
}

INSTANTIATE_TEST_SUITE_P(RealMeshes, ConvertRoundTrip, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& i) { return case_name(i.param); });

// convert refuses to overwrite its own input, however the path is spelled.
TEST(ConvertCli, RefusesToOverwriteItsInput) {
  testing_files::TempDir tmp;
  ASSERT_TRUE(tmp.ok());
  bool ok = false;
  const std::string bytes = testing_files::read_bytes(testing_paths::shared("cad/spot.obj"), &ok);
  ASSERT_TRUE(ok);
  const std::string in = tmp.file("spot.obj");
  ASSERT_TRUE(testing_files::write_bytes(in, bytes));
  const std::string sha = testing_cmd::sha256sum(in);
  const std::vector<std::vector<std::string>> forms = {
      {"convert", in, in},
      {"convert", in, tmp.path() + "/./spot.obj"},
      {"convert", in, tmp.path() + "/../" + fs::path(tmp.path()).filename().string() + "/spot.obj"},
      {"convert", in, in, "--out-format", "ply"},
  };
  for (const auto& args : forms) {
    SCOPED_TRACE(args[2]);
    CommandResult r = viscell(args);
    EXPECT_TRUE(r.exit_code == 1 || r.exit_code == 2) << r.describe();
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_EQ(testing_cmd::sha256sum(in), sha) << "the input was changed";
    EXPECT_EQ(tmp.entries(), std::vector<std::string>{"spot.obj"});
  }
}

// SPEC.md's --binary (the default) is accepted and gives the same file as no flag.
TEST(ConvertCli, BinaryFlagIsTheDefault) {
  testing_files::TempDir tmp;
  ASSERT_TRUE(tmp.ok());
  const std::string in = testing_paths::shared("scans/horse.ply");
  for (const char* ext : {"ply", "stl"}) {
    SCOPED_TRACE(ext);
    const std::string a = tmp.file(std::string("a.") + ext), b = tmp.file(std::string("b.") + ext);
    CommandResult r = viscell({"convert", in, a});
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    r = viscell({"convert", in, b, "--binary"});
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    EXPECT_EQ(testing_cmd::sha256sum(a), testing_cmd::sha256sum(b));
  }
}

// Converting twice gives the same bytes (no time stamps, no unordered output).
TEST(ConvertCli, OutputIsDeterministic) {
  testing_files::TempDir tmp;
  ASSERT_TRUE(tmp.ok());
  for (const char* ext : {"obj", "ply", "off", "stl", "glb", "drc"}) {
    SCOPED_TRACE(ext);
    const std::string a = tmp.file(std::string("a.") + ext), b = tmp.file(std::string("b.") + ext);
    ASSERT_EQ(viscell({"convert", testing_paths::shared("cad/spot.obj"), a}).exit_code, 0);
    ASSERT_EQ(viscell({"convert", testing_paths::shared("cad/spot.obj"), b, "--threads", "1"}).exit_code, 0);
    EXPECT_EQ(testing_cmd::sha256sum(a), testing_cmd::sha256sum(b));
  }
}

}  // namespace

namespace {

// "-" as output: the mesh on stdout, the report on stderr; the pipeline of SPEC.md runs.
TEST(ConvertCli, StandardOutputPipeline) {
  const std::string off = testing_paths::shared("scans/bunny-closed.off");
  const std::string v = testing_paths::viscell();
  const std::string report_path = testing_files::process_dir().file("convert_report.json");
  auto r = testing_cmd::run_command({"/bin/sh", "-c",
                                     "\"$0\" convert - - --in-format off --out-format ply --json < \"$1\" 2>\"$2\""
                                     " | \"$0\" info - --in-format ply --json",
                                     v, off, report_path});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const auto info = nlohmann::json::parse(r.out);
  auto direct = testing_cmd::run_command({v, "info", off, "--json"});
  ASSERT_EQ(direct.exit_code, 0) << direct.describe();
  const auto want = nlohmann::json::parse(direct.out);
  EXPECT_EQ(info["triangles"], want["triangles"]);
  EXPECT_EQ(info["vertices"], want["vertices"]);
  EXPECT_EQ(info["area"], want["area"]);
  // Standard output carried only the mesh: the convert report went to stderr, whole.
  auto report = geom::read_file(report_path);
  ASSERT_TRUE(report);
  const auto rep = nlohmann::json::parse(*report);
  EXPECT_EQ(rep["command"], "convert");
  EXPECT_EQ(rep["outputs"][0]["path"], "-");
}

// Data is never written to a terminal (a pseudo-terminal made by Python's pty module).
TEST(ConvertCli, RefusesToWriteDataToATerminal) {
  const std::string python = "/usr/bin/python3";
  const std::string script =
      "import os, pty, subprocess, sys\n"
      "m, s = pty.openpty()\n"
      "p = subprocess.run(sys.argv[1:], stdout=s, stderr=subprocess.PIPE)\n"
      "os.close(s)\n"
      "sys.stderr.write(p.stderr.decode())\n"
      "sys.exit(p.returncode)\n";
  auto r = testing_cmd::run_command({python, "-c", script, testing_paths::viscell(), "convert",
                                     testing_paths::shared("scans/bunny-closed.off"), "-", "--out-format", "ply"});
  EXPECT_EQ(r.exit_code, 1) << r.describe();
  EXPECT_NE(r.err.find("terminal"), std::string::npos) << r.err;
}

}  // namespace

namespace {

// A Draco option with a glTF output compresses it (it used to be ignored); without one it does not.
TEST(ConvertCli, DracoLevelCompressesGlb) {
  const std::string in = testing_paths::shared("cad/spot.obj");
  const std::string plain = testing_files::process_dir().file("plain.glb");
  const std::string draco = testing_files::process_dir().file("draco.glb");
  auto a = testing_cmd::run_command({testing_paths::viscell(), "convert", in, plain, "--quiet"});
  auto b = testing_cmd::run_command({testing_paths::viscell(), "convert", in, draco, "--draco-level", "7", "--quiet"});
  ASSERT_EQ(a.exit_code, 0) << a.describe();
  ASSERT_EQ(b.exit_code, 0) << b.describe();
  const auto pa = geom::read_file(plain), pb = geom::read_file(draco);
  ASSERT_TRUE(pa && pb);
  EXPECT_EQ(pa->find("KHR_draco_mesh_compression"), std::string::npos);
  EXPECT_NE(pb->find("KHR_draco_mesh_compression"), std::string::npos);
  EXPECT_LT(pb->size(), pa->size() / 4);
  auto info = testing_cmd::run_command({testing_paths::viscell(), "info", draco, "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.describe();
  EXPECT_EQ(nlohmann::json::parse(info.out)["triangles"], 5856);
}

}  // namespace
