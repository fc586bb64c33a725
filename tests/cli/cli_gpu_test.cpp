// CLI tests of `viscell gpu voxelize|visibility` and `viscell validate-gpu`:
// the GLSL output in the SPEC.md EXR layout validated bit for bit with
// --rules llvmpipe, explained with --rules gpu, and a corrupted raw dump
// caught (exit 3, listed, heat map written). The GL parts are skipped, with
// the reason, when the binary has no GL harness or no EGL device exists.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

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

std::string cube_obj() {
  const std::string path = process_dir().file("gpu_cube.obj");
  auto cube = test_meshes::box_between({-1, -1, -1}, {1, 1, 1});
  EXPECT_TRUE(geom::write_mesh(path, test_meshes::transformed(cube, test_meshes::rotation(0.3, 0.7, 1.1), {0, 0, 0})));
  return path;
}

// Runs `gpu voxelize`; false (with the reason in `why`) when no GL is available.
bool gpu_voxelize(const std::string& mesh, const std::string& mode, const std::string& out, std::string& why) {
  auto r = run_command({testing_paths::viscell(), "gpu", "voxelize", mesh, "--res", "40", "32", "48", "--mode", mode,
                        "--out", out, "--json"});
  if (r.exit_code == 0) return true;
  why = r.describe();
  return false;
}

json validate(const std::vector<std::string>& extra, int expected_exit) {
  std::vector<std::string> argv = {testing_paths::viscell(), "validate-gpu", "--json"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  auto r = run_command(argv);
  EXPECT_EQ(r.exit_code, expected_exit) << r.describe();
  if (r.exit_code != expected_exit || r.out.empty()) return json();
  return json::parse(r.out);
}

TEST(CliGpu, ValidatesItsOwnOutputAndCatchesACorruptedDump) {
  const std::string mesh = cube_obj();
  for (const std::string mode : {"surface", "solid"}) {
    SCOPED_TRACE(mode);
    const std::string exr = process_dir().file("gpu_" + mode + ".exr");
    std::string why;
    if (!gpu_voxelize(mesh, mode, exr, why)) GTEST_SKIP() << "no GL: " << why;
    const std::vector<std::string> grid = {mesh, "--res", "40", "32", "48", "--mode", mode};

    auto args = grid;
    args.insert(args.end(), {"--gpu", exr, "--rules", "llvmpipe"});
    json j = validate(args, 0);
    EXPECT_EQ(j["command"], "validate-gpu");
    EXPECT_EQ(j["bits"], 40 * 32 * 48);
    EXPECT_EQ(j["differing"], 0) << "llvmpipe's output differs from the llvmpipe rules";

    args = grid;
    args.insert(args.end(), {"--gpu", exr, "--rules", "gpu"});
    j = validate(args, 0);
    EXPECT_EQ(j["classes"]["unexplained"], 0);
    EXPECT_EQ(j["differing"].get<uint64_t>(), j["classes"]["coverage_tie"].get<uint64_t>() +
                                                  j["classes"]["snapping"].get<uint64_t>() +
                                                  j["classes"]["depth_tie"].get<uint64_t>());

    // The same bits as a raw dump (H, W, channels), one bit flipped.
    auto bits = vis::read_slicemap_exr(exr);
    ASSERT_TRUE(bits.is_ok()) << bits.status().to_string();
    const int channels = 2 * bits->words_per_column;
    std::string raw;
    for (int v = 0; v < bits->height; ++v)
      for (int u = 0; u < bits->width; ++u)
        for (int c = 0; c < channels; ++c) {
          uint32_t x =
              uint32_t(bits->bits[(size_t(v) * bits->width + u) * bits->words_per_column + c / 2] >> (32 * (c & 1)));
          if (u == 3 && v == 5 && c == 1) x ^= 1u << 7;  // cell 39 of column (3, 5)
          for (int k = 0; k < 4; ++k) raw.push_back(char((x >> (8 * k)) & 0xff));
        }
    const std::string raw_path = process_dir().file("gpu_" + mode + ".raw");
    ASSERT_TRUE(geom::write_file_atomic(raw_path, raw));
    const std::string heat = process_dir().file("gpu_" + mode + "_heat.png");
    args = grid;
    args.insert(args.end(), {"--gpu", raw_path, "--raw", "40", "32", std::to_string(channels), "--rules", "llvmpipe",
                             "--heatmap", heat});
    j = validate(args, 3);
    EXPECT_EQ(j["differing"], 1);
    EXPECT_EQ(j["classes"]["unexplained"], 1);
    ASSERT_EQ(j["first_differing"].size(), 1u);
    EXPECT_EQ(j["first_differing"][0]["u"], 3);
    EXPECT_EQ(j["first_differing"][0]["v"], 5);
    EXPECT_EQ(j["first_differing"][0]["s"], 39);
    EXPECT_EQ(j["first_differing"][0]["class"], "unexplained");
    // The heat map: the grid's image, row v = 5 column u = 3 (the one differing bit) in another colour.
    auto png = vis::read_png(heat);
    ASSERT_TRUE(png.is_ok()) << png.status().to_string();
    EXPECT_EQ(png->width, 40);
    EXPECT_EQ(png->height, 32);
    auto px = [&](int u, int v) {
      return std::vector<float>(png->pixels.begin() + (size_t(v) * png->width + u) * png->channels,
                                png->pixels.begin() + (size_t(v) * png->width + u + 1) * png->channels);
    };
    EXPECT_NE(px(3, 5), px(0, 0));
    EXPECT_EQ(px(4, 5), px(0, 0));
    // A dump of the wrong size is bad input.
    args = grid;
    args.insert(args.end(), {"--gpu", raw_path, "--raw", "40", "31", std::to_string(channels)});
    validate(args, 2);
  }
}

// --kind hidden: the CPU's --rules glsl output (what the GLSL computes on an
// IEEE binary64 driver; and `gpu visibility`'s own output where GL exists)
// validates with no difference, the stepped kernel's with every difference
// explained, a raw dump with one flipped bit is caught.
TEST(CliGpu, ValidatesHiddenMapsAndCatchesAFlippedBit) {
  const std::string mesh = cube_obj();
  const std::vector<std::string> problem = {mesh,      "--source",
                                            "-1.5",    "-1.5",
                                            "3",       "3",
                                            "0",       "0",
                                            "0",       "3",
                                            "0",       "--receiver",
                                            "-3",      "-3",
                                            "-3",      "6",
                                            "0",       "0",
                                            "0",       "6",
                                            "0",       "--samples",
                                            "100",     "--pattern",
                                            "poisson", "--receiver-res",
                                            "24",      "20"};
  auto produce = [&](std::vector<std::string> cmd, const std::string& out) {
    cmd.insert(cmd.end(), problem.begin(), problem.end());
    cmd.insert(cmd.end(), {"--out-hidden", out});
    return run_command(cmd);
  };
  const std::string glsl = process_dir().file("hidden_glsl.exr"), stepped = process_dir().file("hidden_cpu.exr");
  auto r = produce({testing_paths::viscell(), "visibility", "--method", "hough", "--bound", "aabb", "--rules", "glsl"},
                   glsl);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  r = produce({testing_paths::viscell(), "visibility", "--method", "hough", "--bound", "aabb"}, stepped);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = problem;
    a.insert(a.begin(), {"--kind", "hidden"});
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  json j = validate(with({"--gpu", glsl}), 0);
  EXPECT_EQ(j["bits"], 24 * 20 * 100);
  EXPECT_EQ(j["differing"], 0);
  j = validate(with({"--gpu", stepped}), 0);
  EXPECT_EQ(j["classes"]["unexplained"], 0);
  const std::string gl_out = process_dir().file("hidden_gl.exr");
  r = produce({testing_paths::viscell(), "gpu", "visibility"}, gl_out);
  if (r.exit_code == 0) {
    j = validate(with({"--gpu", gl_out}), 0);
    EXPECT_EQ(j["differing"], 0) << "the GLSL output differs from --rules glsl";
  } else {
    std::printf("no GL for gpu visibility (%s): the GLSL output is not validated here\n", r.describe().c_str());
  }
  // As a raw dump, sample 70 of texel (5, 7) flipped.
  auto bits = vis::read_slicemap_exr(glsl);
  ASSERT_TRUE(bits.is_ok()) << bits.status().to_string();
  ASSERT_EQ(bits->words_per_column, 2);
  std::string raw;
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 24; ++x)
      for (int c = 0; c < 4; ++c) {
        uint32_t v = uint32_t(bits->bits[(size_t(y) * 24 + x) * 2 + c / 2] >> (32 * (c & 1)));
        if (x == 5 && y == 7 && c == 2) v ^= 1u << 6;  // sample 64 + 6
        for (int k = 0; k < 4; ++k) raw.push_back(char((v >> (8 * k)) & 0xff));
      }
  const std::string raw_path = process_dir().file("hidden.raw");
  ASSERT_TRUE(geom::write_file_atomic(raw_path, raw));
  j = validate(with({"--gpu", raw_path, "--raw", "24", "20", "4", "--heatmap", process_dir().file("hidden.png")}), 3);
  EXPECT_EQ(j["differing"], 1);
  EXPECT_EQ(j["classes"]["unexplained"], 1);
  ASSERT_EQ(j["first_differing"].size(), 1u);
  EXPECT_EQ(j["first_differing"][0]["x"], 5);
  EXPECT_EQ(j["first_differing"][0]["y"], 7);
  EXPECT_EQ(j["first_differing"][0]["sample"], 70);
  // Without the patches: a usage error.
  r = run_command({testing_paths::viscell(), "validate-gpu", mesh, "--kind", "hidden", "--gpu", glsl});
  EXPECT_EQ(r.exit_code, 1) << r.describe();
}

}  // namespace
