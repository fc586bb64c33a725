// CLI tests of `viscell voxelize` and `viscell check voxelize`: the JSON
// report, .npy / .binvox / .exr outputs checked against hand-computed voxel
// sets of an axis-aligned box, exit statuses (1, 2, 3-free check, 4).
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geom/file_util.h"
#include "geom/io.h"
#include "run_command.h"
#include "test_files.h"
#include "test_meshes.h"
#include "test_paths.h"
#include "vis/image_io.h"

namespace {

using nlohmann::json;
using testing_cmd::run_command;
using testing_files::process_dir;

// Box [0.13, 0.71] x [0.21, 0.83] x [0.37, 0.64] (test_meshes::box_between's
// vertices and outward triangles), written by libgeom's OBJ writer.
std::string box_obj() {
  const std::string path = process_dir().file("box.obj");
  EXPECT_TRUE(geom::write_mesh(path, test_meshes::box_between({0.13, 0.21, 0.37}, {0.71, 0.83, 0.64})));
  return path;
}

// Voxel centres (i+0.5)/n inside the box, per axis.
std::vector<int> inside_range(double lo, double hi, int n) {
  std::vector<int> r;
  for (int i = 0; i < n; ++i) {
    const double c = (i + 0.5) / n;
    if (c > lo && c < hi) r.push_back(i);
  }
  return r;
}

std::vector<std::string> base(const std::string& mesh) {
  return {testing_paths::viscell(), "voxelize", mesh, "--bbox", "0", "0", "0", "1", "1", "1"};
}

TEST(CliVoxelize, JsonReportAndNpyMatchHandCount) {
  const std::string mesh = box_obj();
  const std::string out = process_dir().file("box.npy");
  auto args = base(mesh);
  for (std::string a : {"--res", "20", "16", "24", "--json", "--out"}) args.push_back(a);
  args.push_back(out);
  auto r = run_command(args);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  json j = json::parse(r.out);
  auto ii = inside_range(0.13, 0.71, 20), jj = inside_range(0.21, 0.83, 16), kk = inside_range(0.37, 0.64, 24);
  EXPECT_EQ(j["set_voxels"].get<uint64_t>(), ii.size() * jj.size() * kk.size());
  EXPECT_EQ(j["occupied_columns"].get<uint64_t>(), ii.size() * jj.size());
  EXPECT_EQ(j["fragments"].get<uint64_t>(), 2 * ii.size() * jj.size());  // top and bottom faces
  EXPECT_EQ(j["command"], "voxelize");
  EXPECT_TRUE(j["timings_ms"].contains("raster"));
  EXPECT_TRUE(j["timings_ms"].contains("total"));
  EXPECT_EQ(j["params"]["mode"], "solid");
  // .npy: header then NX*NY*NZ bytes in C order.
  bool ok = false;
  std::string bytes = testing_files::read_bytes(out, &ok);
  ASSERT_TRUE(ok);
  ASSERT_EQ(bytes.substr(1, 5), "NUMPY");
  const size_t hlen = uint8_t(bytes[8]) | (size_t(uint8_t(bytes[9])) << 8);
  const std::string header = bytes.substr(10, hlen);
  EXPECT_NE(header.find("(20, 16, 24)"), std::string::npos) << header;
  const std::string data = bytes.substr(10 + hlen);
  ASSERT_EQ(data.size(), 20u * 16 * 24);
  for (int i = 0; i < 20; ++i)
    for (int jx = 0; jx < 16; ++jx)
      for (int k = 0; k < 24; ++k) {
        const bool in = std::count(ii.begin(), ii.end(), i) && std::count(jj.begin(), jj.end(), jx) &&
                        std::count(kk.begin(), kk.end(), k);
        ASSERT_EQ(data[(size_t(i) * 16 + jx) * 24 + k], in ? 1 : 0) << i << " " << jx << " " << k;
      }
}

TEST(CliVoxelize, AxesRulesAndFormats) {
  const std::string mesh = box_obj();
  uint64_t want = 0;
  for (std::string axis : {"x", "y", "z"})
    for (std::string rules : {"gpu", "exact"})
      for (std::string ext : {"binvox", "exr"}) {
        SCOPED_TRACE(axis + " " + rules + " " + ext);
        auto args = base(mesh);
        const std::string out = process_dir().file("box_" + axis + rules + "." + ext);
        for (std::string a :
             std::vector<std::string>{"--res", "16", "--axis", axis, "--rules", rules, "--json", "--out", out})
          args.push_back(a);
        auto r = run_command(args);
        ASSERT_EQ(r.exit_code, 0) << r.describe();
        json j = json::parse(r.out);
        if (want == 0) want = j["set_voxels"].get<uint64_t>();
        EXPECT_EQ(j["set_voxels"].get<uint64_t>(), want);
        EXPECT_TRUE(std::filesystem::exists(out));
        bool ok = false;
        std::string b = testing_files::read_bytes(out, &ok);
        if (ext == "binvox") {
          EXPECT_EQ(b.substr(0, 10), "#binvox 1\n");
        } else {
          EXPECT_EQ(b.substr(0, 4), std::string("\x76\x2f\x31\x01", 4));
        }
      }
  auto ii = inside_range(0.13, 0.71, 16), jj = inside_range(0.21, 0.83, 16), kk = inside_range(0.37, 0.64, 16);
  EXPECT_EQ(want, ii.size() * jj.size() * kk.size());
}

TEST(CliVoxelize, ModesAndLocalSlicing) {
  const std::string mesh = box_obj();
  for (std::string mode : {"surface", "conservative-surface", "conservative-solid", "interior"})
    for (std::string slicing : {"uniform", "local"}) {
      auto args = base(mesh);
      for (std::string a : std::vector<std::string>{"--res", "12", "--mode", mode, "--slicing", slicing, "--json"})
        args.push_back(a);
      auto r = run_command(args);
      ASSERT_EQ(r.exit_code, 0) << mode << " " << slicing << " " << r.describe();
      json j = json::parse(r.out);
      EXPECT_GT(j["set_voxels"].get<uint64_t>(), 0u);
    }
}

TEST(CliVoxelize, ExitStatuses) {
  const std::string mesh = box_obj();
  auto args = base(mesh);
  for (std::string a :
       std::vector<std::string>{"--res", "2048", "--max-memory", "1M", "--out", process_dir().file("big.npy")})
    args.push_back(a);
  auto r = run_command(args);
  EXPECT_EQ(r.exit_code, 4) << r.describe();
  EXPECT_NE(r.err.find("MiB"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(process_dir().file("big.npy")));
  auto bad_mode = run_command({testing_paths::viscell(), "voxelize", mesh, "--mode", "fluffy"});
  EXPECT_EQ(bad_mode.exit_code, 1) << bad_mode.describe();
  auto missing = run_command({testing_paths::viscell(), "voxelize", process_dir().file("nope.obj")});
  EXPECT_EQ(missing.exit_code, 2) << missing.describe();
  auto bad_out = run_command({testing_paths::viscell(), "voxelize", mesh, "--out", process_dir().file("x.txt")});
  EXPECT_EQ(bad_out.exit_code, 1) << bad_out.describe();
  // A perspective grid needs --eye, --target and --fov-deg; --bbox / --axis and .binvox do not apply.
  auto persp =
      run_command({testing_paths::viscell(), "voxelize", mesh, "--eye", "0", "0", "5", "--target", "0", "0", "0"});
  EXPECT_EQ(persp.exit_code, 1) << persp.describe();
  EXPECT_NE(persp.err.find("--fov-deg"), std::string::npos) << persp.err;
  // Argument lists read as command lines:
  // clang-format off
  auto pbox = run_command({testing_paths::viscell(), "voxelize", mesh, "--eye", "0", "0", "5", "--target", "0", "0", "0",
                           "--fov-deg", "40", "--bbox", "0", "0", "0", "1", "1", "1"});
  // clang-format on
  EXPECT_EQ(pbox.exit_code, 1) << pbox.describe();
  auto pbin = run_command({testing_paths::viscell(), "voxelize", mesh, "--eye", "0.4", "0.5", "5", "--target", "0.4",
                           "0.5", "0", "--fov-deg", "40", "--out", process_dir().file("p.binvox")});
  EXPECT_EQ(pbin.exit_code, 1) << pbin.describe();
  EXPECT_FALSE(std::filesystem::exists(process_dir().file("p.binvox")));
  auto behind = run_command({testing_paths::viscell(), "voxelize", mesh, "--eye", "0.4", "0.5", "5", "--target", "0.4",
                             "0.5", "9", "--fov-deg", "40"});
  EXPECT_EQ(behind.exit_code, 1) << behind.describe();
  EXPECT_NE(behind.err.find("behind the eye"), std::string::npos) << behind.err;
}

TEST(CliVoxelize, PerspectiveGridNpyShapeAndDefaults) {
  const std::string mesh = box_obj();
  const std::string out = process_dir().file("persp.npy");
  // Looking along +Z from below the box: default up +Y, right = +Z × +Y = −X.
  // Argument lists read as command lines:
  // clang-format off
  auto r = run_command({testing_paths::viscell(), "voxelize", mesh, "--eye", "0.42", "0.52", "-2", "--target", "0.42", "0.52",
                        "0.5", "--fov-deg", "30", "--res", "20", "16", "24", "--json", "--out", out});
  // clang-format on
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  json j = json::parse(r.out);
  EXPECT_EQ(j["grid"]["type"], "perspective");
  EXPECT_NEAR(j["grid"]["near"].get<double>(), 2.37, 1e-12);  // the box's view-depth range
  EXPECT_NEAR(j["grid"]["far"].get<double>(), 2.64, 1e-12);
  EXPECT_NEAR(j["grid"]["frame"]["right"][0].get<double>(), -1, 1e-12);
  EXPECT_NEAR(j["grid"]["up"][1].get<double>(), 1, 0);
  EXPECT_GT(j["set_voxels"].get<uint64_t>(), 0u);
  bool ok = false;
  std::string bytes = testing_files::read_bytes(out, &ok);
  ASSERT_TRUE(ok);
  const size_t hlen = uint8_t(bytes[8]) | (size_t(uint8_t(bytes[9])) << 8);
  EXPECT_NE(bytes.substr(10, hlen).find("(20, 16, 24)"), std::string::npos) << bytes.substr(10, hlen);
  const std::string data = bytes.substr(10 + hlen);
  ASSERT_EQ(data.size(), 20u * 16 * 24);
  size_t set = 0;
  for (char ch : data) set += ch == 1;
  EXPECT_EQ(set, j["set_voxels"].get<uint64_t>());
  // The box seen straight on covers whole columns: in a solid column the
  // slices between the box's depths are set, here the whole [near, far] range.
  // Column (10, 8) looks at the box's centre region: every slice is set.
  for (int k = 0; k < 24; ++k) EXPECT_EQ(data[(size_t(10) * 16 + 8) * 24 + k], 1) << k;
  // Explicit --near/--far, --up, and the exr output.
  // Argument lists read as command lines:
  // clang-format off
  auto e = run_command({testing_paths::viscell(), "voxelize", mesh, "--eye", "0.42", "0.52", "-2", "--target", "0.42", "0.52",
                        "0.5", "--up", "1", "0", "0", "--fov-deg", "30", "--near", "2", "--far", "3", "--res", "16",
                        "--json", "--out", process_dir().file("persp.exr")});
  // clang-format on
  ASSERT_EQ(e.exit_code, 0) << e.describe();
  json je = json::parse(e.out);
  EXPECT_EQ(je["grid"]["near"].get<double>(), 2.0);
  EXPECT_EQ(je["grid"]["far"].get<double>(), 3.0);
  EXPECT_NEAR(je["grid"]["frame"]["down"][0].get<double>(), -1, 1e-12);  // up +X: down −X
  EXPECT_TRUE(std::filesystem::exists(process_dir().file("persp.exr")));
}

TEST(CliCheckVoxelize, PerspectiveRealMeshNoOursWrong) {
  for (std::string rules : {"gpu", "exact"}) {
    // Argument lists read as command lines:
    // clang-format off
    auto r = run_command({testing_paths::viscell(), "check", "voxelize", testing_paths::shared("cad/spot.obj"), "--eye", "2",
                          "-3", "1.5", "--target", "0", "0", "0.3", "--fov-deg", "35", "--res", "48", "40", "56", "--rules",
                          rules, "--json"});
    // clang-format on
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    json j = json::parse(r.out);
    EXPECT_EQ(j["classes"]["ours_wrong"].get<uint64_t>(), 0u);
    EXPECT_EQ(j["voxels"].get<uint64_t>(), 48u * 40 * 56);
    EXPECT_EQ(j["grid"]["type"], "perspective");
    EXPECT_GT(j["set_voxels"].get<uint64_t>(), 0u);
  }
}

TEST(CliCheckVoxelize, RealMeshNoOursWrong) {
  for (std::string rules : {"gpu", "exact"}) {
    auto r = run_command({testing_paths::viscell(), "check", "voxelize", testing_paths::shared("cad/spot.obj"), "--res",
                          "64", "--rules", rules, "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    json j = json::parse(r.out);
    EXPECT_EQ(j["classes"]["ours_wrong"].get<uint64_t>(), 0u);
    EXPECT_EQ(j["check"], "voxelize");
    EXPECT_EQ(j["voxels"].get<uint64_t>(), 64u * 64 * 64);
    EXPECT_EQ(j["params"]["voxelize"]["rules"], rules);
  }
  auto usage = run_command({testing_paths::viscell(), "check"});
  EXPECT_EQ(usage.exit_code, 1) << usage.describe();
}

}  // namespace

namespace {

// --npy-packed, unpacked by numpy itself as SPEC.md states it, against the hand count of the box.
TEST(CliVoxelize, PackedNpyIsWhatNumpyUnpacks) {
  const std::string python = "/usr/bin/python3";
  if (run_command({python, "-c", "import numpy"}).exit_code != 0) GTEST_SKIP() << "no numpy for " << python;
  const std::string mesh = box_obj();
  const std::string packed = process_dir().file("box_packed.npy"), dense = process_dir().file("box_dense.npy");
  for (int axis = 0; axis < 3; ++axis) {
    const std::string ax = std::string(1, "xyz"[axis]);
    auto args = base(mesh);
    for (std::string a : {"--res", "20", "16", "27", "--axis", ax.c_str(), "--npy-packed", "--out"}) args.push_back(a);
    args.push_back(packed);
    auto r = run_command(args);
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    const std::string script =
        "import numpy as np, sys\n"
        "a = np.load(sys.argv[1])\n"
        "assert a.dtype == np.uint8 and a.shape == (20, 16, 4), (a.dtype, a.shape)\n"
        "g = np.unpackbits(a, axis=2, bitorder='little')[..., :27]\n"
        "i = [n for n in range(20) if 0.13 < (n + .5) / 20 < 0.71]\n"
        "j = [n for n in range(16) if 0.21 < (n + .5) / 16 < 0.83]\n"
        "k = [n for n in range(27) if 0.37 < (n + .5) / 27 < 0.64]\n"
        "want = np.zeros((20, 16, 27), np.uint8)\n"
        "want[np.ix_(i, j, k)] = 1\n"
        "assert (g == want).all(), int((g != want).sum())\n"
        "assert not np.unpackbits(a, axis=2, bitorder='little')[..., 27:].any()\n";
    auto py = run_command({python, "-c", script, packed});
    EXPECT_EQ(py.exit_code, 0) << "axis " << ax << ": " << py.describe();
  }
}

}  // namespace

namespace {

// --out - streams the grid to standard output (numpy reads it from a pipe); the report goes to stderr.
TEST(CliVoxelize, StandardOutputPipeline) {
  const std::string python = "/usr/bin/python3";
  if (run_command({python, "-c", "import numpy"}).exit_code != 0) GTEST_SKIP() << "no numpy for " << python;
  const std::string report = process_dir().file("stdout_report.json");
  auto r = run_command({"/bin/sh", "-c",
                        "\"$0\" voxelize \"$1\" --bbox 0 0 0 1 1 1 --res 20 16 24 --out - --out-format npy --json "
                        "2>\"$2\" | \"$3\" -c 'import numpy as np, sys, io; "
                        "a = np.load(io.BytesIO(sys.stdin.buffer.read())); print(a.shape, int(a.sum()))'",
                        testing_paths::viscell(), box_obj(), report, python});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  auto ii = inside_range(0.13, 0.71, 20), jj = inside_range(0.21, 0.83, 16), kk = inside_range(0.37, 0.64, 24);
  EXPECT_EQ(r.out, "(20, 16, 24) " + std::to_string(ii.size() * jj.size() * kk.size()) + "\n");
  auto rep = geom::read_file(report);
  ASSERT_TRUE(rep);
  EXPECT_EQ(json::parse(*rep)["set_voxels"].get<uint64_t>(), ii.size() * jj.size() * kk.size());
  // Without --out-format, "-" has no format to give.
  auto bad = run_command({testing_paths::viscell(), "voxelize", box_obj(), "--out", "-"});
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
}

}  // namespace

namespace {

// The report's warnings of `viscell [check] voxelize MESH --res 32 --mode MODE --json`.
nlohmann::json voxelize_warnings(const std::vector<std::string>& command, const std::string& mesh,
                                 const std::string& mode) {
  std::vector<std::string> a{testing_paths::viscell()};
  a.insert(a.end(), command.begin(), command.end());
  a.insert(a.end(), {mesh, "--res", "32", "--mode", mode, "--json"});
  const auto r = testing_cmd::run_command(a);
  EXPECT_EQ(r.exit_code, 0) << r.describe();
  return nlohmann::json::parse(r.out)["warnings"];
}

}  // namespace

// Solid modes of an open mesh warn with its boundary-edge count (the open
// Stanford bunny scan: 223, as `info` and the reference counts say) and point
// to repair; a closed mesh and the surface mode do not warn.
TEST(CliVoxelize, SolidOfAnOpenMeshWarns) {
  const std::string open = testing_paths::shared("scans/stanford-bunny.obj");
  for (const char* mode : {"solid", "interior", "conservative-solid"}) {
    const auto w = voxelize_warnings({"voxelize"}, open, mode);
    ASSERT_EQ(w.size(), 1u) << mode << ": " << w.dump();
    EXPECT_EQ(w[0]["code"], "solid_of_open_mesh");
    const std::string m = w[0]["message"];
    EXPECT_NE(m.find("223 boundary edges"), std::string::npos) << m;
    EXPECT_NE(m.find("viscell repair"), std::string::npos) << m;
  }
  const auto checked = voxelize_warnings({"check", "voxelize"}, open, "solid");
  ASSERT_EQ(checked.size(), 1u) << checked.dump();
  EXPECT_EQ(checked[0]["code"], "solid_of_open_mesh");
  // With the data on standard output, standard error carries the report alone (the warning inside it).
  const auto piped = testing_cmd::run_command({testing_paths::viscell(), "voxelize", open, "--res", "16", "--mode",
                                               "solid", "--out", "-", "--out-format", "npy", "--json"});
  ASSERT_EQ(piped.exit_code, 0) << piped.describe();
  const auto report = nlohmann::json::parse(piped.err, nullptr, /*allow_exceptions=*/false);
  ASSERT_FALSE(report.is_discarded()) << piped.err;
  ASSERT_EQ(report["warnings"].size(), 1u);
  EXPECT_EQ(report["warnings"][0]["code"], "solid_of_open_mesh");
  EXPECT_TRUE(voxelize_warnings({"voxelize"}, open, "surface").empty());
  EXPECT_TRUE(voxelize_warnings({"voxelize"}, testing_paths::shared("cad/spot.obj"), "solid").empty());
}

namespace {

// Every --exr-compression holds the same cells: each file decoded by OpenEXR, its channels read as
// SPEC lays them out (pixel (i, j) of an NX×NY image, bit b of channel S_c = cell k = 32c + b along
// z), against the .npy of the same command (another writer, one byte per voxel).
TEST(CliVoxelize, EveryExrCompressionHoldsTheSameCells) {
  const std::string mesh = testing_paths::shared("scans/bunny-closed.off");
  const std::string npy = process_dir().file("bunny_cells.npy");
  auto base_args = [&](const std::string& out) {
    return std::vector<std::string>{testing_paths::viscell(),
                                    "voxelize",
                                    mesh,
                                    "--res",
                                    "37",
                                    "40",
                                    "45",
                                    "--mode",
                                    "solid",
                                    "--quiet",
                                    "--out",
                                    out};
  };
  auto r = run_command(base_args(npy));
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  auto arr = vis::read_npy(npy);
  ASSERT_TRUE(arr.is_ok()) << arr.status().message();
  ASSERT_EQ(arr->shape, (std::vector<uint64_t>{37, 40, 45}));
  const std::vector<uint8_t>& cells = *arr->get<uint8_t>();
  uint64_t set = 0;
  for (uint8_t v : cells) set += v;
  ASSERT_GT(set, 1000u);
  std::vector<uintmax_t> sizes;
  for (std::string c : {"zip", "rle", "none", "piz", "zips"}) {
    SCOPED_TRACE(c);
    const std::string exr = process_dir().file("bunny_cells_" + c + ".exr");
    auto args = base_args(exr);
    args.insert(args.end(), {"--exr-compression", c});
    auto rc = run_command(args);
    ASSERT_EQ(rc.exit_code, 0) << rc.describe();
    auto img = vis::read_exr(exr);
    ASSERT_TRUE(img.is_ok()) << img.status().message();
    ASSERT_EQ(img->width, 37);
    ASSERT_EQ(img->height, 40);
    ASSERT_EQ(img->channels.size(), 2u);  // 45 cells: two 32-bit channels
    uint64_t mismatches = 0;
    for (int j = 0; j < 40; ++j)
      for (int i = 0; i < 37; ++i)
        for (int k = 0; k < 64; ++k) {
          const vis::ImageChannel* ch = nullptr;
          for (const vis::ImageChannel& x : img->channels)
            if (x.name == "S" + std::to_string(k / 32)) ch = &x;
          ASSERT_NE(ch, nullptr);
          const bool bit = (ch->u[size_t(j) * 37 + size_t(i)] >> (k % 32)) & 1;
          const bool want = k < 45 && cells[(size_t(i) * 40 + size_t(j)) * 45 + size_t(k)] != 0;
          mismatches += bit != want;
        }
    EXPECT_EQ(mismatches, 0u);
    sizes.push_back(std::filesystem::file_size(exr));
    // The header's compression attribute (name, type, size 1, the method's number).
    const std::string bytes = testing_files::read_bytes(exr);
    const std::string attr("compression\0compression\0\x01\0\0\0", 28);
    const size_t at = bytes.find(attr);
    ASSERT_NE(at, std::string::npos);
    const std::map<std::string, int> method = {{"none", 0}, {"rle", 1}, {"zips", 2}, {"zip", 3}, {"piz", 4}};
    EXPECT_EQ(int(uint8_t(bytes[at + attr.size()])), method.at(c));
  }
  // Each method really was applied: none is the largest, zip and rle differ.
  EXPECT_LT(sizes[0], sizes[2]) << "zip should be smaller than no compression";
  EXPECT_LT(sizes[1], sizes[2]) << "rle should be smaller than no compression";
  EXPECT_NE(sizes[0], sizes[1]);
  auto unused = run_command({testing_paths::viscell(), "voxelize", mesh, "--res", "16", "--exr-compression", "rle",
                             "--out", process_dir().file("cells_rle.npy"), "--json"});
  ASSERT_EQ(unused.exit_code, 0) << unused.describe();
  EXPECT_EQ(json::parse(unused.out)["warnings"][0]["code"], "exr_compression_unused") << unused.out;
  auto bad = run_command(
      {testing_paths::viscell(), "voxelize", mesh, "--exr-compression", "lzma", "--out", process_dir().file("x.exr")});
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
}

}  // namespace
