// CLI tests of the slicemap applications (density, morph, csg, query,
// transmittance) on real meshes of shared/data: every output is recomputed
// from `viscell voxelize`'s .npy by the definitions written out here (sums
// of 8 voxels, the kernel's voxels, voxel-wise Booleans), and the
// --reference comparisons (CGAL exact volume and point-in-mesh, Embree
// crossings) are held to measured error bounds.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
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
const std::string kBunny = testing_paths::shared("scans/bunny-closed.off");
const std::string kPine = testing_paths::shared("scenes/smallpine/scene.gltf");

json run_json(std::vector<std::string> args, int want_exit = 0) {
  args.insert(args.begin(), testing_paths::viscell());
  args.push_back("--json");
  auto r = run_command(args);
  EXPECT_EQ(r.exit_code, want_exit) << r.describe();
  return r.exit_code == want_exit && want_exit == 0 ? json::parse(r.out) : json();
}

std::vector<uint8_t> load_u8(const std::string& path, std::vector<uint64_t>* shape) {
  auto a = vis::read_npy(path);
  EXPECT_TRUE(a.is_ok()) << path;
  if (!a.is_ok()) return {};
  *shape = a->shape;
  return *a->get<uint8_t>();
}

// The grid options shared by a voxelize run and the command under test.
const std::vector<std::string> kGrid = {"--res", "66", "71", "129", "--axis", "x"};

std::vector<std::string> with_grid(std::vector<std::string> a) {
  a.insert(a.end(), kGrid.begin(), kGrid.end());
  return a;
}

TEST(CliDensity, NpyEqualsTheSumOfEightVoxelsOfTheVoxelization) {
  TempDir dir;
  run_json(with_grid({"voxelize", kSpot, "--out", dir.file("v.npy")}));
  const json r = run_json(with_grid({"density", kSpot, "--out", dir.file("d.npy"), "--normals", dir.file("n.npy")}));
  std::vector<uint64_t> vs, ds;
  const std::vector<uint8_t> v = load_u8(dir.file("v.npy"), &vs), d = load_u8(dir.file("d.npy"), &ds);
  ASSERT_EQ(vs, (std::vector<uint64_t>{66, 71, 129}));
  ASSERT_EQ(ds, (std::vector<uint64_t>{33, 36, 65}));
  uint64_t total = 0;
  for (uint64_t i = 0; i < ds[0]; ++i)
    for (uint64_t j = 0; j < ds[1]; ++j)
      for (uint64_t k = 0; k < ds[2]; ++k) {
        int sum = 0;
        for (uint64_t a = 2 * i; a < std::min(2 * i + 2, vs[0]); ++a)
          for (uint64_t b = 2 * j; b < std::min(2 * j + 2, vs[1]); ++b)
            for (uint64_t c = 2 * k; c < std::min(2 * k + 2, vs[2]); ++c) sum += v[(a * vs[1] + b) * vs[2] + c];
        ASSERT_EQ(d[(i * ds[1] + j) * ds[2] + k], sum) << i << "," << j << "," << k;
        total += sum;
      }
  EXPECT_EQ(r["sum"].get<uint64_t>(), total);
  auto n = vis::read_npy(dir.file("n.npy"));
  ASSERT_TRUE(n.is_ok());
  EXPECT_EQ(n->shape, (std::vector<uint64_t>{33, 36, 65, 3}));
  // Unit length or zero.
  const auto& f = *n->get<float>();
  for (size_t i = 0; i < f.size(); i += 3) {
    const double l = std::sqrt(double(f[i]) * f[i] + double(f[i + 1]) * f[i + 1] + double(f[i + 2]) * f[i + 2]);
    ASSERT_TRUE(l == 0 || std::fabs(l - 1) < 1e-6) << l;
  }
}

TEST(CliMorph, ErosionAndDilationEqualTheKernelOnTheVoxelization) {
  TempDir dir;
  const std::vector<std::string> grid = {"--res", "40", "37", "70"};
  auto g = [&](std::vector<std::string> a) {
    a.insert(a.end(), grid.begin(), grid.end());
    return a;
  };
  run_json(g({"voxelize", kBunny, "--out", dir.file("v.npy")}));
  std::vector<uint64_t> s;
  const std::vector<uint8_t> v = load_u8(dir.file("v.npy"), &s);
  for (bool erode : {true, false}) {
    const json r =
        run_json(g({"morph", kBunny, erode ? "--erode" : "--dilate", "1", "2", "3", "--out", dir.file("m.npy")}));
    std::vector<uint64_t> ms;
    const std::vector<uint8_t> m = load_u8(dir.file("m.npy"), &ms);
    ASSERT_EQ(ms, s);
    const int R[3] = {1, 2, 3};
    uint64_t set = 0;
    for (int i = 0; i < int(s[0]); ++i)
      for (int j = 0; j < int(s[1]); ++j)
        for (int k = 0; k < int(s[2]); ++k) {
          bool all = true, any = false;
          for (int a = i - R[0]; a <= i + R[0]; ++a)
            for (int b = j - R[1]; b <= j + R[1]; ++b)
              for (int c = k - R[2]; c <= k + R[2]; ++c) {
                const bool in = a >= 0 && b >= 0 && c >= 0 && a < int(s[0]) && b < int(s[1]) && c < int(s[2]) &&
                                v[(size_t(a) * s[1] + b) * s[2] + c];
                all = all && in;
                any = any || in;
              }
          const uint8_t want = erode ? all : any;
          ASSERT_EQ(m[(size_t(i) * s[1] + j) * s[2] + k], want) << (erode ? "erode " : "dilate ") << i << "," << j;
          set += want;
        }
    EXPECT_EQ(r["set_voxels"].get<uint64_t>(), set);
  }
  auto bad = run_command({testing_paths::viscell(), "morph", kBunny, "--erode", "1", "-1", "0"});
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();  // a usage error (SPEC.md)
  auto none = run_command({testing_paths::viscell(), "morph", kBunny});
  EXPECT_EQ(none.exit_code, 1) << none.describe();
}

// The voxel volume of spot ∩ bunny (they overlap) converges to CGAL's exact
// volume of the same intersection; identical meshes give an empty difference.
TEST(CliCsg, IntersectionVolumeConvergesToTheExactCorefinement) {
  double last = 1;
  for (const char* res : {"64", "256"}) {
    const json r = run_json({"csg", kSpot, kBunny, "--op", "intersection", "--res", res, "--reference"});
    const double exact = r["reference"]["exact_volume"].get<double>();
    EXPECT_GT(exact, 0.1);
    const double rel = std::fabs(r["reference"]["relative_error"].get<double>());
    EXPECT_LT(rel, 0.02) << res;
    last = rel;
  }
  EXPECT_LT(last, 2e-3);
  const json same = run_json({"csg", kSpot, kSpot, "--op", "difference", "--res", "96", "--reference"});
  EXPECT_EQ(same["set_voxels"].get<uint64_t>(), 0u);
  EXPECT_EQ(same["reference"]["exact_volume"].get<double>(), 0.0);
}

TEST(CliQuery, PointsAgreeWithExactInsideExceptWithinAVoxelOfTheSurface) {
  TempDir dir;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> x(-0.5, 0.5), y(-0.75, 0.96), z(-0.7, 1.05);
  std::string pts = "# x y z\n", segs;
  for (int i = 0; i < 3000; ++i)
    pts += std::to_string(x(rng)) + " " + std::to_string(y(rng)) + " " + std::to_string(z(rng)) + "\n";
  for (int i = 0; i < 1000; ++i)
    segs += std::to_string(x(rng)) + "," + std::to_string(y(rng)) + "," + std::to_string(z(rng)) + "," +
            std::to_string(x(rng)) + "," + std::to_string(y(rng)) + "," + std::to_string(z(rng)) + "\n";
  ASSERT_TRUE(testing_files::write_bytes(dir.file("p.txt"), pts));
  ASSERT_TRUE(testing_files::write_bytes(dir.file("s.txt"), segs));
  const json p = run_json({"query", kSpot, "--res", "128", "--points", dir.file("p.txt"), "--reference"});
  EXPECT_EQ(p["queries"].get<uint64_t>(), 3000u);
  EXPECT_EQ(p["reference"]["mismatches_elsewhere"].get<uint64_t>(), 0u);
  EXPECT_LT(p["reference"]["mismatch_rate"].get<double>(), 0.01);
  const json s = run_json(
      {"query", kSpot, "--res", "128", "--segments", dir.file("s.txt"), "--reference", "--out", dir.file("s.csv")});
  const json& ref = s["reference"];
  EXPECT_GT(ref["both_hit"].get<uint64_t>(), 300u);
  // Crossings missed on the voxels: thin parts (horns, ears) a segment clips within a voxel.
  EXPECT_LE(ref["only_embree"].get<uint64_t>(), ref["both_hit"].get<uint64_t>() / 100);
  EXPECT_LT(ref["impact_distance_mean_voxel_diagonals"].get<double>(), 0.5);
  auto bad = run_command({testing_paths::viscell(), "query", kSpot, "--points", dir.file("s.txt")});
  EXPECT_EQ(bad.exit_code, 2) << bad.describe();  // six numbers per line where three are expected
  EXPECT_NE(bad.err.find("s.txt:1"), std::string::npos) << bad.err;
}

// Transmittance of the small pine's foliage on a ground receiver from a point
// light: the mismatch with Embree's surface counts falls with the slices.
TEST(CliTransmittance, CellCountsApproachEmbreeSurfaceCountsWithMoreSlices) {
  TempDir dir;
  std::vector<double> rates;
  for (const char* slices : {"32", "256"}) {
    const json r = run_json({"transmittance",
                             kPine,
                             "--light-point",
                             "60",
                             "150",
                             "40",
                             "--receiver",
                             "-60",
                             "0",
                             "-60",
                             "120",
                             "0",
                             "0",
                             "0",
                             "0",
                             "120",
                             "--receiver-res",
                             "96",
                             "96",
                             "--res",
                             "256",
                             "256",
                             slices,
                             "--reference",
                             "--out",
                             dir.file("t.exr")});
    rates.push_back(r["reference"]["mismatch_rate"].get<double>());
    EXPECT_GT(r["fully_lit"].get<uint64_t>(), 96u * 96 / 2);  // the shadow covers part of the ground
    EXPECT_LT(r["fully_lit"].get<uint64_t>(), 96u * 96);
    // Most of the ground is lit or behind few leaves (measured 0.81 at both slice counts).
    EXPECT_GT(r["mean_transmittance"].get<double>(), 0.7);
    EXPECT_LT(r["mean_transmittance"].get<double>(), 0.95);
  }
  EXPECT_LT(rates[1], rates[0]);
  EXPECT_LT(rates[1], 0.07);  // measured 0.053 (256² columns: two leaves in one column cell)
  auto img = vis::read_exr(dir.file("t.exr"));
  ASSERT_TRUE(img.is_ok());
  EXPECT_EQ(img->width, 96);
  const json d = run_json(
      {"transmittance", kPine, "--light-dir", "-0.3", "-1", "-0.2", "--receiver",     "-60", "0",  "-60",
       "120",           "0",   "0",           "0",    "0",  "120",  "--receiver-res", "64",  "64", "--reference"});
  EXPECT_LT(d["reference"]["mismatch_rate"].get<double>(), 0.05);
  auto inside = run_command({testing_paths::viscell(), "transmittance", kPine, "--light-point", "0", "30", "0",
                             "--receiver", "-60", "0", "-60", "120", "0", "0", "0", "0", "120"});
  EXPECT_EQ(inside.exit_code, 1) << inside.describe();  // a light inside the scene's box
}

// Coloured transmittance with an opaque material, on planes whose crossings
// are counted here: red (z = 1) and green (z = 2) filters over the whole
// square, an opaque wall (z = 3) over x < 0.5, light travelling along −z.
// Per channel a filter of colour k passes (1 − σ) + σ·k.
TEST(CliTransmittance, ColouredFiltersAndAnOpaqueMaterialMatchTheCountedPlanes) {
  TempDir dir;
  testing_files::write_bytes(dir.file("p.mtl"),
                             "newmtl red\nKd 1 0 0\nnewmtl green\nKd 0 1 0\nnewmtl wall\nKd 0.5 0.5 0.5\n");
  std::string obj = "mtllib p.mtl\n";
  const struct {
    const char* mat;
    double z, x1;
  } planes[] = {{"red", 1, 1}, {"green", 2, 1}, {"wall", 3, 0.5}};
  int base = 1;
  for (const auto& p : planes) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "usemtl %s\nv 0 0 %g\nv %g 0 %g\nv %g 1 %g\nv 0 1 %g\nf %d %d %d\nf %d %d %d\n",
                  p.mat, p.z, p.x1, p.z, p.x1, p.z, p.z, base, base + 1, base + 2, base, base + 2, base + 3);
    obj += buf;
    base += 4;
  }
  testing_files::write_bytes(dir.file("p.obj"), obj);
  std::string pts;
  std::vector<std::array<double, 3>> q;
  for (double z : {0.5, 1.5, 2.5, 3.5})
    for (double x : {0.2, 0.8})
      for (double y : {0.3, 0.7}) {
        q.push_back({x, y, z});
        pts += std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) + "\n";
      }
  testing_files::write_bytes(dir.file("q.txt"), pts);
  const double sigma = 0.5;
  const json r = run_json({"transmittance", dir.file("p.obj"), "--light-dir", "0", "0", "-1", "--points",
                           dir.file("q.txt"), "--res", "32", "--color", "material", "--opaque", "wall", "--sigma",
                           "0.5", "--reference", "--out", dir.file("t.csv")});
  EXPECT_EQ(r["layers"].size(), 3u);
  EXPECT_EQ(r["reference"]["mismatches"].get<uint64_t>(), 0u);
  EXPECT_EQ(r["reference"]["opaque_mismatches"].get<uint64_t>(), 0u);
  std::ifstream csv(dir.file("t.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "x,y,z,cells,opaque_cells,r,g,b,embree_surfaces");
  for (const auto& p : q) {
    ASSERT_TRUE(std::getline(csv, line));
    std::array<double, 3> want{1, 1, 1};
    for (const auto& pl : planes) {
      if (!(pl.z > p[2] && p[0] < pl.x1)) continue;  // the plane is not between the point and the light
      const bool opaque = std::string(pl.mat) == "wall";
      const std::array<double, 3> k =
          std::string(pl.mat) == "red" ? std::array<double, 3>{1, 0, 0} : std::array<double, 3>{0, 1, 0};
      for (int c = 0; c < 3; ++c) want[c] *= opaque ? 0 : (1 - sigma) + sigma * k[c];
    }
    std::vector<double> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(std::stod(cell));
    ASSERT_EQ(f.size(), 9u) << line;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(f[5 + c], want[c], 1e-6) << line;
  }
  // An unknown opaque material is a usage error naming the ones the scene has.
  auto bad = run_command({testing_paths::viscell(), "transmittance", dir.file("p.obj"), "--light-dir", "0", "0", "-1",
                          "--points", dir.file("q.txt"), "--opaque", "glass"});
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
  EXPECT_NE(bad.err.find("red, green, wall"), std::string::npos) << bad.err;
}

}  // namespace

namespace {

// `--out - --out-format F` of morph and csg: the same bytes as the file the same command writes, the
// JSON report on standard error; without --out-format "-" has no format (usage error).
TEST(CliSlicemapOps, MorphAndCsgStreamTheirGridToStandardOutput) {
  TempDir dir;
  const std::vector<std::vector<std::string>> commands = {
      {"morph", kBunny, "--dilate", "1", "1", "2", "--res", "30", "33", "41"},
      {"csg", kSpot, kBunny, "--op", "union", "--res", "30", "33", "41"}};
  for (const auto& c : commands) {
    for (const char* fmt : {"npy", "binvox", "exr"}) {
      SCOPED_TRACE(c[0] + std::string(" ") + fmt);
      const std::string file = dir.file(std::string("g.") + fmt);
      std::vector<std::string> to_file = c;
      to_file.insert(to_file.begin(), testing_paths::viscell());
      to_file.insert(to_file.end(), {"--out", file, "--quiet"});
      ASSERT_EQ(run_command(to_file).exit_code, 0);
      std::string cmd = "\"$0\"";
      for (size_t i = 0; i < c.size(); ++i) cmd += " '" + c[i] + "'";
      cmd += std::string(" --out - --out-format ") + fmt + " --json 2>\"$1\" >\"$2\"";
      const auto r = run_command({"/bin/sh", "-c", cmd, testing_paths::viscell(), dir.file("report.json"),
                                  dir.file(std::string("piped.") + fmt)});
      ASSERT_EQ(r.exit_code, 0) << r.describe();
      std::ifstream a(file, std::ios::binary), b(dir.file(std::string("piped.") + fmt), std::ios::binary);
      const std::string fa((std::istreambuf_iterator<char>(a)), {}), fb((std::istreambuf_iterator<char>(b)), {});
      EXPECT_GT(fa.size(), 100u);
      EXPECT_TRUE(fa == fb) << fa.size() << " vs " << fb.size() << " bytes";
      std::ifstream rep(dir.file("report.json"));
      const json j = json::parse(rep);
      EXPECT_GT(j["set_voxels"].get<uint64_t>(), 0u);
    }
    std::vector<std::string> bad = c;
    bad.insert(bad.begin(), testing_paths::viscell());
    bad.insert(bad.end(), {"--out", "-"});
    EXPECT_EQ(run_command(bad).exit_code, 1);
  }
}

}  // namespace

namespace {

// density and transmittance stream their outputs too: `--out - --out-format F` gives the bytes of the
// file the same command writes (npy, and the csv of points), and '-' without a format is a usage error.
TEST(CliSlicemapOps, DensityAndTransmittanceStreamToStandardOutput) {
  TempDir dir;
  {
    std::ofstream pts(dir.file("points.txt"));
    pts << "0 0 0\n0.1 0.2 0.3\n-0.2 0.1 0.4\n0.3 -0.4 0.1\n";
  }
  const std::vector<std::pair<std::vector<std::string>, std::string>> commands = {
      {{"density", kSpot, "--res", "40", "31", "27"}, "npy"},
      {{"transmittance", kPine, "--light-dir", "0", "-1", "0", "--points", dir.file("points.txt"), "--res", "32"},
       "csv"}};
  for (const auto& [c, fmt] : commands) {
    SCOPED_TRACE(c[0]);
    const std::string file = dir.file("out." + fmt);
    std::vector<std::string> to_file = c;
    to_file.insert(to_file.begin(), testing_paths::viscell());
    to_file.insert(to_file.end(), {"--out", file, "--quiet"});
    ASSERT_EQ(run_command(to_file).exit_code, 0);
    std::string cmd = "\"$0\"";
    for (const std::string& a : c) cmd += " '" + a + "'";
    cmd += " --out - --out-format " + fmt + " --json 2>\"$1\" >\"$2\"";
    const auto r =
        run_command({"/bin/sh", "-c", cmd, testing_paths::viscell(), dir.file("report.json"), dir.file("piped")});
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    std::ifstream a(file, std::ios::binary), b(dir.file("piped"), std::ios::binary);
    const std::string fa((std::istreambuf_iterator<char>(a)), {}), fb((std::istreambuf_iterator<char>(b)), {});
    EXPECT_GT(fa.size(), 20u);
    EXPECT_TRUE(fa == fb) << fa.size() << " vs " << fb.size() << " bytes";
    std::ifstream rep(dir.file("report.json"));
    const json j = json::parse(rep);
    ASSERT_EQ(j["outputs"].size(), 1u);
    EXPECT_EQ(j["outputs"][0]["path"], "-");
    std::vector<std::string> bad = c;
    bad.insert(bad.begin(), testing_paths::viscell());
    bad.insert(bad.end(), {"--out", "-"});
    EXPECT_EQ(run_command(bad).exit_code, 1);
  }
}

}  // namespace
