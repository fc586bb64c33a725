// CLI tests of `viscell voxelize --out F.vdb` on a real mesh: the OpenVDB
// grid read back with io::File must hold, voxel by voxel, what the same
// command writes as .npy, with the report's grid as its transform; vdb_print
// (Debian's libopenvdb-tools) must read it; standard output gives the same
// bytes; perspective grids and local slicing are refused before any work.
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.h"
#include "test_files.h"
#include "test_paths.h"
#include "vis/image_io.h"

namespace {

using nlohmann::json;
using testing_cmd::run_command;
using testing_files::TempDir;

const std::string kSpot = testing_paths::shared("cad/spot.obj");
const std::string kVdbPrint = "/usr/bin/vdb_print";

json voxelize_json(std::vector<std::string> args) {
  args.insert(args.begin(), {testing_paths::viscell(), "voxelize"});
  args.push_back("--json");
  auto r = run_command(args);
  EXPECT_EQ(r.exit_code, 0) << r.describe();
  return r.exit_code == 0 ? json::parse(r.out) : json();
}

openvdb::BoolGrid::Ptr read_vdb(const std::string& path) {
  openvdb::initialize();
  openvdb::io::File f(path);
  f.open(/*delayLoad=*/false);
  auto grid = openvdb::gridPtrCast<openvdb::BoolGrid>(f.readGrid("voxels"));
  f.close();
  return grid;
}

// The .vdb against the .npy of the same voxelization, voxel by voxel, and against the report's grid.
void expect_vdb_equals_npy(const std::vector<std::string>& grid_args) {
  TempDir dir;
  std::vector<std::string> a = {kSpot, "--out", dir.file("x.vdb")}, b = {kSpot, "--out", dir.file("x.npy")};
  a.insert(a.end(), grid_args.begin(), grid_args.end());
  b.insert(b.end(), grid_args.begin(), grid_args.end());
  const json rv = voxelize_json(a), rn = voxelize_json(b);
  ASSERT_FALSE(rv.is_null());
  ASSERT_FALSE(rn.is_null());
  EXPECT_EQ(rv["set_voxels"], rn["set_voxels"]);
  EXPECT_TRUE(rv["timings_ms"].contains("write"));
  ASSERT_EQ(rv["outputs"].size(), 1u);
  EXPECT_EQ(rv["outputs"][0]["bytes"].get<uint64_t>(), std::filesystem::file_size(dir.file("x.vdb")));
  auto npy = vis::read_npy(dir.file("x.npy"));
  ASSERT_TRUE(npy.is_ok()) << npy.status().message();
  const std::vector<uint64_t> shape = npy->shape;
  ASSERT_EQ(shape.size(), 3u);
  const std::vector<uint8_t>& dense = *npy->get<uint8_t>();
  const openvdb::BoolGrid::Ptr vdb = read_vdb(dir.file("x.vdb"));
  ASSERT_TRUE(vdb);
  auto acc = vdb->getConstAccessor();
  uint64_t set = 0, mismatches = 0;
  for (uint64_t i = 0; i < shape[0]; ++i)
    for (uint64_t j = 0; j < shape[1]; ++j)
      for (uint64_t k = 0; k < shape[2]; ++k) {
        const bool want = dense[(i * shape[1] + j) * shape[2] + k] != 0;
        set += want;
        const openvdb::Coord c{int(i), int(j), int(k)};
        if ((acc.isValueOn(c) != want || acc.getValue(c) != want) && ++mismatches <= 5)
          ADD_FAILURE() << "voxel " << i << "," << j << "," << k << ": npy " << want;
      }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_GT(set, 1000u);
  EXPECT_EQ(vdb->activeVoxelCount(), set);  // nothing outside the grid either
  EXPECT_EQ(rv["set_voxels"].get<uint64_t>(), set);
  // Index (i, j, k) is the centre min + (i + 0.5) · cell_size of the report's grid.
  const json& g = rv["grid"];
  const openvdb::math::Transform& t = vdb->constTransform();
  for (const auto& idx : std::vector<std::array<uint64_t, 3>>{{0, 0, 0}, {shape[0] - 1, shape[1] / 2, shape[2] - 1}}) {
    const openvdb::Vec3d w = t.indexToWorld(openvdb::Vec3d(double(idx[0]), double(idx[1]), double(idx[2])));
    for (int ax = 0; ax < 3; ++ax) {
      const double lo = g["min"][ax], hi = g["max"][ax], h = g["cell_size"][ax];
      EXPECT_NEAR(w[ax], lo + (double(idx[ax]) + 0.5) * h, 1e-12 * (std::fabs(lo) + std::fabs(hi)));
    }
  }
}

TEST(CliVoxelizeVdb, SolidSpotEqualsTheNpyVoxelByVoxel) { expect_vdb_equals_npy({"--res", "128", "--mode", "solid"}); }

TEST(CliVoxelizeVdb, SurfaceSpotOnOddSizesAndAnotherAxisEqualsTheNpy) {
  expect_vdb_equals_npy({"--res", "70", "129", "65", "--axis", "y", "--mode", "surface"});
  expect_vdb_equals_npy({"--res", "63", "64", "130", "--axis", "x", "--mode", "conservative-solid"});
}

// vdb_print -l lists the grid by name with its tree type and active voxel count ("Number of active
// voxels:  550,027"): Debian's OpenVDB tools read the file.
TEST(CliVoxelizeVdb, VdbPrintReadsTheFile) {
  if (!std::filesystem::exists(kVdbPrint)) GTEST_SKIP() << kVdbPrint << " is not installed (libopenvdb-tools)";
  TempDir dir;
  const json r = voxelize_json({kSpot, "--res", "128", "--mode", "solid", "--out", dir.file("x.vdb")});
  ASSERT_FALSE(r.is_null());
  const auto p = run_command({kVdbPrint, "-l", dir.file("x.vdb")});
  ASSERT_EQ(p.exit_code, 0) << p.describe();
  EXPECT_NE(p.out.find("Name: voxels"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("Tree_bool_5_4_3"), std::string::npos) << p.out;
  const std::string key = "Number of active voxels:";
  const size_t at = p.out.find(key);
  ASSERT_NE(at, std::string::npos) << p.out;
  std::string digits;
  for (size_t i = at + key.size(); i < p.out.size() && p.out[i] != '\n'; ++i)
    if (std::isdigit(static_cast<unsigned char>(p.out[i]))) digits += p.out[i];
  EXPECT_EQ(digits, std::to_string(r["set_voxels"].get<uint64_t>())) << p.out;
  EXPECT_NE(p.out.find("file_voxel_count: " + digits), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("grid_res: [128, 128, 128]"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("class: unknown"), std::string::npos) << p.out;
}

// "-" with --out-format vdb streams the same bytes a file gets (and two runs give the same bytes).
TEST(CliVoxelizeVdb, StandardOutputGivesTheFileBytes) {
  TempDir dir;
  ASSERT_FALSE(voxelize_json({kSpot, "--res", "96", "--out", dir.file("a.vdb")}).is_null());
  const auto r =
      run_command({"/bin/sh", "-c", "\"$0\" voxelize \"$1\" --res 96 --out - --out-format vdb --json >\"$2\" 2>\"$3\"",
                   testing_paths::viscell(), kSpot, dir.file("b.vdb"), dir.file("report.json")});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const std::string a = testing_files::read_bytes(dir.file("a.vdb")), b = testing_files::read_bytes(dir.file("b.vdb"));
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << a.size() << " vs " << b.size() << " bytes";
  EXPECT_TRUE(read_vdb(dir.file("b.vdb")));
}

TEST(CliVoxelizeVdb, PerspectiveAndLocalSlicingAreRefusedBeforeAnyWork) {
  TempDir dir;
  const auto persp = run_command({testing_paths::viscell(), "voxelize", kSpot, "--eye", "0", "-3", "0.2", "--target",
                                  "0", "0", "0", "--fov-deg", "40", "--out", dir.file("p.vdb")});
  EXPECT_EQ(persp.exit_code, 1) << persp.describe();
  EXPECT_NE(persp.err.find("perspective"), std::string::npos) << persp.err;
  const auto local =
      run_command({testing_paths::viscell(), "voxelize", kSpot, "--slicing", "local", "--out", dir.file("l.vdb")});
  EXPECT_EQ(local.exit_code, 1) << local.describe();
  EXPECT_NE(local.err.find("--slicing local"), std::string::npos) << local.err;
  const auto bad = run_command({testing_paths::viscell(), "voxelize", kSpot, "--out", dir.file("x.vdbx")});
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
  EXPECT_NE(bad.err.find(".vdb"), std::string::npos) << bad.err;
  EXPECT_TRUE(dir.entries().empty());
  // The help names the format.
  const auto help = run_command({testing_paths::viscell(), "voxelize", "--help"});
  EXPECT_EQ(help.exit_code, 0) << help.describe();
  EXPECT_NE(help.out.find(".vdb"), std::string::npos);
  const auto top = run_command({testing_paths::viscell(), "--help"});
  EXPECT_EQ(top.exit_code, 0) << top.describe();
  EXPECT_NE(top.out.find(".vdb"), std::string::npos) << top.out;
}

// OpenVDB is a module loaded by the first .vdb write: viscell itself does not link libopenvdb, whose
// BIND_NOW relocations would add about 75 ms to the start of every command.
TEST(CliVoxelizeVdb, ViscellDoesNotLinkOpenVdb) {
  const std::string readelf = "/usr/bin/readelf";
  if (!std::filesystem::exists(readelf)) GTEST_SKIP() << readelf << " is not installed (binutils)";
  const auto r = run_command({readelf, "-d", testing_paths::viscell()});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  ASSERT_NE(r.out.find("(NEEDED)"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("libopenvdb"), std::string::npos) << r.out;
}

}  // namespace
