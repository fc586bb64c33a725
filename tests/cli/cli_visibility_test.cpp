// CLI tests of `viscell visibility` and `viscell check visibility`: the JSON
// report, the .npy hidden-samples layout (read here by an independent
// parser) and the shadow against a hand-computed half-plane occluder.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.h"
#include "test_paths.h"

namespace {

using nlohmann::json;
using testing_cmd::run_command;

std::string tmp_dir() {
  static const std::string d = [] {
    auto p = std::filesystem::temp_directory_path() / ("viscell_cli_visibility_" + std::to_string(getpid()));
    std::filesystem::create_directories(p);
    return p.string();
  }();
  return d;
}

// Two triangles covering x ∈ [-10, 0.4], y ∈ [-10, 10] at z = 1.
std::string half_plane_obj() {
  const std::string path = tmp_dir() + "/half.obj";
  testing_cmd::write_bytes(path, "v -10 -10 1\nv 0.4 -10 1\nv 0.4 10 1\nv -10 10 1\nf 1 2 3\nf 1 3 4\n");
  return path;
}

std::vector<std::string> base(const std::string& cmd) {
  std::vector<std::string> a{testing_paths::viscell()};
  if (cmd == "check") a.push_back("check");
  a.insert(a.end(), {"visibility", half_plane_obj(), "--source", "0", "0", "0", "1", "0", "0", "0", "1", "0",
                     "--receiver", "0", "0", "2", "1", "0", "0", "0", "1", "0", "--receiver-res", "2", "1",
                     "--samples", "4", "--json"});
  return a;
}

// Minimal .npy v1 reader for '<u8' arrays: shape and words.
bool read_npy_u64(const std::string& path, std::vector<uint64_t>& shape, std::vector<uint64_t>& data) {
  const std::string b = testing_cmd::read_bytes(path);
  if (b.size() < 10 || b.compare(0, 6, "\x93NUMPY") != 0 || b[6] != 1) return false;
  const size_t hl = uint8_t(b[8]) | (size_t(uint8_t(b[9])) << 8);
  const std::string h = b.substr(10, hl);
  if (h.find("'<u8'") == std::string::npos || h.find("'fortran_order': False") == std::string::npos) return false;
  const size_t p0 = h.find("'shape': (") + 10, p1 = h.find(')', p0);
  std::string sh = h.substr(p0, p1 - p0);
  shape.clear();
  for (size_t i = 0; i < sh.size();) {
    const size_t j = sh.find(',', i);
    const std::string tok = sh.substr(i, j == std::string::npos ? std::string::npos : j - i);
    if (tok.find_first_of("0123456789") != std::string::npos) shape.push_back(std::stoull(tok));
    if (j == std::string::npos) break;
    i = j + 1;
  }
  data.resize((b.size() - 10 - hl) / 8);
  std::memcpy(data.data(), b.data() + 10 + hl, data.size() * 8);
  return true;
}

TEST(CliVisibility, HalfPlaneOccluderByHand) {
  // Segment (sx, sy, 0) → (rx, ry, 2) crosses z = 1 at x = (sx + rx) / 2: hidden iff ≤ 0.4.
  // Samples a, b ∈ {0, 1} at 0.25 / 0.75; texel 0 at rx = 0.25 hides the a = 0 samples (bits 0, 2).
  auto a = base("visibility");
  const std::string npy = tmp_dir() + "/hidden.npy", png = tmp_dir() + "/shadow.png";
  a.insert(a.end(), {"--out-hidden", npy, "--out-shadow", png});
  auto r = run_command(a);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json j = json::parse(r.out);
  EXPECT_EQ(j["num_samples"], 4);
  EXPECT_EQ(j["source_samples"][1][0], 0.75);
  EXPECT_EQ(j["source_samples"][1][1], 0.25);
  EXPECT_EQ(j["stats"]["hidden_bits"], 2);
  std::vector<uint64_t> shape, data;
  ASSERT_TRUE(read_npy_u64(npy, shape, data));
  EXPECT_EQ(shape, (std::vector<uint64_t>{1, 2, 1}));
  ASSERT_EQ(data.size(), 2u);
  EXPECT_EQ(data[0], 5u);
  EXPECT_EQ(data[1], 0u);
  EXPECT_TRUE(std::filesystem::file_size(png) > 0);
}

TEST(CliVisibility, CheckAgreesWithEmbreeAndBadInput) {
  auto r = run_command(base("check"));
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json j = json::parse(r.out);
  EXPECT_EQ(j["pairs"], 8);
  EXPECT_EQ(j["classes"]["ours_wrong"], 0);
  EXPECT_EQ(j["ours_hidden"], 2);
  EXPECT_EQ(j["embree_hidden"], 2);
  auto bad = base("visibility");
  bad.insert(bad.end(), {"--out-hidden", tmp_dir() + "/x.txt"});
  EXPECT_EQ(run_command(bad).exit_code, 1);
  auto grid = base("visibility");
  for (size_t i = 0; i + 1 < grid.size(); ++i)
    if (grid[i] == "--samples") grid[i + 1] = "5";  // grid needs a square
  EXPECT_EQ(run_command(grid).exit_code, 1);
  // A sample file with a value outside [0, 1]: bad input (2), naming the line.
  const std::string f = tmp_dir() + "/samples.txt";
  testing_cmd::write_bytes(f, "# u v\n0.5 0.5\n0.5 2\n");
  auto file = base("visibility");
  for (size_t i = 0; i + 1 < file.size(); ++i)
    if (file[i] == "--samples") file.erase(file.begin() + long(i), file.begin() + long(i) + 2);
  file.insert(file.end(), {"--pattern", f});
  auto fr = run_command(file);
  EXPECT_EQ(fr.exit_code, 2);
  EXPECT_NE(fr.err.find("samples.txt:3"), std::string::npos) << fr.err;
  auto method = base("visibility");
  method.insert(method.end(), {"--method", "magic"});
  EXPECT_EQ(run_command(method).exit_code, 1);
}

}  // namespace
