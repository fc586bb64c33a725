// CLI tests of `viscell visibility` and `viscell check visibility`: the JSON
// report, the .npy hidden-samples layout (read here by an independent
// parser) and the shadow against a hand-computed half-plane occluder; the
// §4-5 extensions (source mask and texture, unblocked rays, --swap,
// --decorrelate, --receiver-height) against hand-computed answers, brute
// force with CGAL's exact predicate, and Embree (`check visibility`).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "geom/predicates.h"
#include "run_command.h"
#include "test_files.h"
#include "test_paths.h"
#include "vis/bitmask.h"
#include "vis/image_io.h"

namespace {

using nlohmann::json;
using testing_cmd::run_command;
using testing_files::process_dir;

// Two triangles covering x ∈ [-10, 0.4], y ∈ [-10, 10] at z = 1.
std::string half_plane_obj() {
  const std::string path = process_dir().file("half.obj");
  testing_files::write_bytes(path, "v -10 -10 1\nv 0.4 -10 1\nv 0.4 10 1\nv -10 10 1\nf 1 2 3\nf 1 3 4\n");
  return path;
}

std::vector<std::string> base(const std::string& cmd) {
  std::vector<std::string> a{testing_paths::viscell()};
  if (cmd == "check") a.push_back("check");
  // Argument lists read as command lines:
  // clang-format off
  a.insert(a.end(), {"visibility", half_plane_obj(), "--source", "0", "0", "0", "1", "0", "0", "0", "1", "0",
                     "--receiver", "0", "0", "2", "1", "0", "0", "0", "1", "0", "--receiver-res", "2", "1",
                     "--samples", "4", "--json"});
  // clang-format on
  return a;
}

// Minimal .npy v1 reader for '<u8' arrays: shape and words.
bool read_npy_u64(const std::string& path, std::vector<uint64_t>& shape, std::vector<uint64_t>& data) {
  const std::string b = testing_files::read_bytes(path);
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
  const std::string npy = process_dir().file("hidden.npy"), png = process_dir().file("shadow.png");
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
  bad.insert(bad.end(), {"--out-hidden", process_dir().file("x.txt")});
  EXPECT_EQ(run_command(bad).exit_code, 1);
  auto grid = base("visibility");
  for (size_t i = 0; i + 1 < grid.size(); ++i)
    if (grid[i] == "--samples") grid[i + 1] = "5";  // grid needs a square
  EXPECT_EQ(run_command(grid).exit_code, 1);
  // A sample file with a value outside [0, 1]: bad input (2), naming the line.
  const std::string f = process_dir().file("samples.txt");
  testing_files::write_bytes(f, "# u v\n0.5 0.5\n0.5 2\n");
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

// ---------------------------------------------------------------------------
// §4-5 extensions
// ---------------------------------------------------------------------------

using geom::Vec3d;

const vis::Patch kSource{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
const vis::Patch kReceiver{{0, 0, 2}, {1, 0, 0}, {0, 1, 0}};

// The half plane plus a tilted triangle, as a mesh for the brute force and as an .obj.
geom::Mesh tilted_scene() {
  geom::Mesh m;
  m.positions = {{-10, -10, 1},   {0.4, -10, 1},   {0.4, 10, 1},   {-10, 10, 1},
                 {0.5, 0.2, 0.8}, {0.9, 0.3, 1.2}, {0.7, 0.9, 1.0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}};
  return m;
}
std::string tilted_obj() {
  const std::string path = process_dir().file("tilted.obj");
  std::string text;
  char line[128];
  for (const Vec3d& p : tilted_scene().positions) {
    std::snprintf(line, sizeof line, "v %.17g %.17g %.17g\n", p[0], p[1], p[2]);
    text += line;
  }
  text += "f 1 2 3\nf 1 3 4\nf 5 6 7\n";
  testing_files::write_bytes(path, text);
  return path;
}

// `viscell [check] visibility MESH` between kSource and kReceiver with a grid of `samples`.
std::vector<std::string> args(const std::string& cmd, const std::string& mesh, int samples, int w, int h) {
  std::vector<std::string> a{testing_paths::viscell()};
  if (cmd == "check") a.push_back("check");
  // Argument lists read as command lines:
  // clang-format off
  a.insert(a.end(), {"visibility", mesh, "--source", "0", "0", "0", "1", "0", "0", "0", "1", "0", "--receiver",
                     "0", "0", "2", "1", "0", "0", "0", "1", "0", "--receiver-res", std::to_string(w),
                     std::to_string(h), "--samples", std::to_string(samples), "--json"});
  // clang-format on
  return a;
}
std::vector<std::string> operator+(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

bool blocked_by_brute_force(const geom::Mesh& m, const Vec3d& s, const Vec3d& r) {
  for (const auto& t : m.triangles)  // the scenes here have no zero-area triangle
    if (geom::segment_meets_triangle(s, r, m.positions[t[0]], m.positions[t[1]], m.positions[t[2]])) return true;
  return false;
}

bool bit(const std::vector<uint64_t>& data, uint64_t words, uint64_t texel, uint64_t i) {
  return (data[texel * words + i / 64] >> (i % 64)) & 1;
}

TEST(CliVisibility, SourceMaskKeepsTheSamplesOverLitPixelsByHand) {
  // 4 × 2 mask, row 0 = v ∈ [0, ½): lit pixels (0, 0), (2, 1), (3, 1).
  vis::PngImage img;
  img.width = 4, img.height = 2, img.channels = 1, img.pixels = {1, 0, 0, 0, 0, 0, 0.5f, 1};
  const std::string mask = process_dir().file("mask.png"), npy = process_dir().file("masked.npy");
  ASSERT_TRUE(vis::write_png(mask, img));
  auto r = run_command(args("visibility", half_plane_obj(), 16, 2, 1) +
                       std::vector<std::string>{"--source-mask", mask, "--out-hidden", npy});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json j = json::parse(r.out);
  // Grid u, v ∈ {1/8, 3/8, 5/8, 7/8}; pixel (floor(4u), floor(2v)), read off the picture above.
  const std::vector<std::array<double, 2>> kept{{0.125, 0.125}, {0.125, 0.375}, {0.625, 0.625},
                                                {0.875, 0.625}, {0.625, 0.875}, {0.875, 0.875}};
  ASSERT_EQ(j["num_samples"], kept.size());
  for (size_t i = 0; i < kept.size(); ++i) {
    EXPECT_EQ(j["source_samples"][i][0], kept[i][0]);
    EXPECT_EQ(j["source_samples"][i][1], kept[i][1]);
  }
  EXPECT_EQ(j["source_mask"]["pattern_samples"], 16);
  EXPECT_EQ(j["source_mask"]["kept"], 6);
  // Half plane: hidden iff u + rx ≤ 0.8 (rx = ¼, ¾): texel 0 hides the two u = 1/8 samples.
  std::vector<uint64_t> shape, data;
  ASSERT_TRUE(read_npy_u64(npy, shape, data));
  EXPECT_EQ(shape, (std::vector<uint64_t>{1, 2, 1}));
  EXPECT_EQ(data, (std::vector<uint64_t>{0b11, 0}));
}

TEST(CliVisibility, ColoredShadowOfAHalfPlaneByHand) {
  // 2 × 2 texture: (0, 0) red, (1, 0) blue, (0, 1) white, (1, 1) red.
  vis::Image tex;
  tex.width = 2, tex.height = 2;
  tex.add_channel("R", vis::PixelType::kFloat).f = {1, 0, 1, 1};
  tex.add_channel("G", vis::PixelType::kFloat).f = {0, 0, 1, 0};
  tex.add_channel("B", vis::PixelType::kFloat).f = {0, 1, 1, 0};
  const std::string texture = process_dir().file("four.exr"), exr = process_dir().file("rgb.exr"),
                    png = process_dir().file("rgb.png");
  ASSERT_TRUE(vis::write_exr(texture, tex));
  for (const std::string& out : {exr, png}) {
    auto r = run_command(args("visibility", half_plane_obj(), 16, 2, 1) +
                         std::vector<std::string>{"--source-texture", texture, "--out-shadow", out});
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    const json j = json::parse(r.out);
    ASSERT_EQ(j["color_groups"].size(), 3u);
    EXPECT_EQ(j["color_groups"][0]["color"], json::array({1.0, 0.0, 0.0}));
    EXPECT_EQ(j["color_groups"][0]["samples"], 8);
    EXPECT_EQ(j["color_groups"][1]["color"], json::array({0.0, 0.0, 1.0}));
    EXPECT_EQ(j["color_groups"][2]["color"], json::array({1.0, 1.0, 1.0}));
  }
  // Texel 0 (rx = ¼) hides u ≤ 0.55, i.e. the red (0,0) and white (0,1) quadrants:
  // it sees 4 red and 4 blue of 16 → (¼, 0, ¼); texel 1 sees all → (¾, ¼, ½).
  const float want[2][3] = {{0.25f, 0, 0.25f}, {0.75f, 0.25f, 0.5f}};
  auto e = vis::read_exr(exr);
  ASSERT_TRUE(e) << e.status().message();
  for (int k = 0; k < 3; ++k) {
    const vis::ImageChannel* c = e->find(std::string(1, "RGB"[k]));
    ASSERT_NE(c, nullptr);
    ASSERT_EQ(c->type, vis::PixelType::kFloat);
    for (int x = 0; x < 2; ++x) EXPECT_EQ(c->f[size_t(x)], want[x][k]);
  }
  auto p = vis::read_png(png);
  ASSERT_TRUE(p);
  ASSERT_EQ(p->channels, 3);
  for (int x = 0; x < 2; ++x)
    for (int k = 0; k < 3; ++k)
      EXPECT_FLOAT_EQ(p->pixels[size_t(x * 3 + k)], float(std::floor(want[x][k] * 255.0 + 0.5) / 255.0));
}

// A minimal reader of the ASCII PLY of --out-rays: vertices, and edges as
// (vertex1, vertex2, texel_x, texel_y, sample).
bool read_rays_ply(const std::string& path, std::vector<Vec3d>& vertices, std::vector<std::array<long, 5>>& edges) {
  std::istringstream in(testing_files::read_bytes(path));
  std::string line, word;
  size_t nv = 0, ne = 0;
  std::vector<std::string> edge_props;
  if (!std::getline(in, line) || line != "ply" || !std::getline(in, line) || line != "format ascii 1.0") return false;
  bool in_edge = false;
  while (std::getline(in, line) && line != "end_header") {
    std::istringstream l(line);
    l >> word;
    if (word == "element") {
      std::string what;
      l >> what;
      in_edge = what == "edge";
      l >> (in_edge ? ne : nv);
    } else if (word == "property" && in_edge) {
      std::string type, name;
      l >> type >> name;
      edge_props.push_back(name);
    }
  }
  if (edge_props != std::vector<std::string>{"vertex1", "vertex2", "texel_x", "texel_y", "sample"}) return false;
  for (size_t i = 0; i < nv && std::getline(in, line); ++i) {
    Vec3d p;
    char* end = line.data();
    for (int k = 0; k < 3; ++k) p[k] = std::strtod(end, &end);
    vertices.push_back(p);
  }
  for (size_t i = 0; i < ne; ++i) {
    std::array<long, 5> e;
    for (long& v : e) in >> v;
    if (!in) return false;
    edges.push_back(e);
  }
  return vertices.size() == nv;
}

TEST(CliVisibility, OutRaysAreUnblockedByBruteForceAndCountTheVisibleBits) {
  const geom::Mesh scene = tilted_scene();
  const int W = 5, H = 4, N = 16;
  const auto grid_uv = [](uint64_t i) { return std::array<double, 2>{(i % 4 + 0.5) / 4, (i / 4 + 0.5) / 4}; };
  const std::string npy = process_dir().file("rays_hidden.npy");
  for (const int cap : {100000, 10}) {
    SCOPED_TRACE(cap);
    const std::string ply = process_dir().file("rays.ply");
    auto r = run_command(
        args("visibility", tilted_obj(), N, W, H) +
        std::vector<std::string>{"--out-rays", ply, "--max-rays", std::to_string(cap), "--out-hidden", npy});
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    const json j = json::parse(r.out);
    std::vector<uint64_t> shape, data;
    ASSERT_TRUE(read_npy_u64(npy, shape, data));
    uint64_t visible = 0;
    for (uint64_t w : data) visible += uint64_t(N - std::popcount(w));
    EXPECT_EQ(j["unblocked_rays"], visible);
    EXPECT_EQ(visible, uint64_t(W * H * N) - j["stats"]["hidden_bits"].get<uint64_t>());
    ASSERT_GT(visible, 10u);
    ASSERT_LT(visible, uint64_t(W * H * N));
    std::vector<Vec3d> v;
    std::vector<std::array<long, 5>> e;
    ASSERT_TRUE(read_rays_ply(ply, v, e));
    const uint64_t written = std::min<uint64_t>(visible, uint64_t(cap));
    EXPECT_EQ(j["rays_written"], written);
    ASSERT_EQ(e.size(), written);
    ASSERT_EQ(v.size(), 2 * written);
    for (size_t k = 0; k < e.size(); ++k) {
      ASSERT_EQ(e[k][0], long(2 * k));
      ASSERT_EQ(e[k][1], long(2 * k + 1));
      const int x = int(e[k][2]), y = int(e[k][3]);
      const uint64_t i = uint64_t(e[k][4]);
      // The ends are the SPEC.md points, computed here independently.
      const auto uv = grid_uv(i);
      EXPECT_EQ(v[2 * k], kSource.at(uv[0], uv[1]));
      EXPECT_EQ(v[2 * k + 1], kReceiver.at((x + 0.5) / W, (y + 0.5) / H));
      EXPECT_FALSE(bit(data, 1, uint64_t(y * W + x), i));
      EXPECT_FALSE(blocked_by_brute_force(scene, v[2 * k], v[2 * k + 1])) << "ray " << k;
    }
  }
}

TEST(CliVisibility, SwapGivesTheTransposedHiddenMapBitForBit) {
  // Grid n × n with --receiver-res n n: sample (a, b) and texel (a, b) are the same
  // doubles ((a+½)/n, (b+½)/n), so swapping the patches transposes (texel, sample).
  const int n = 4;
  const std::string plain = process_dir().file("plain.npy"), swapped = process_dir().file("swapped.npy");
  auto r0 =
      run_command(args("visibility", tilted_obj(), n * n, n, n) + std::vector<std::string>{"--out-hidden", plain});
  ASSERT_EQ(r0.exit_code, 0) << r0.describe();
  EXPECT_EQ(json::parse(r0.out)["orientation"], "samples_on_source");
  auto r1 = run_command(args("visibility", tilted_obj(), n * n, n, n) +
                        std::vector<std::string>{"--swap", "--out-hidden", swapped});
  ASSERT_EQ(r1.exit_code, 0) << r1.describe();
  EXPECT_EQ(json::parse(r1.out)["orientation"], "samples_on_receiver");
  std::vector<uint64_t> s0, d0, s1, d1;
  ASSERT_TRUE(read_npy_u64(plain, s0, d0));
  ASSERT_TRUE(read_npy_u64(swapped, s1, d1));
  ASSERT_EQ(d0.size(), size_t(n * n));
  ASSERT_EQ(d1.size(), size_t(n * n));
  uint64_t hidden = 0;
  for (int x = 0; x < n; ++x)
    for (int y = 0; y < n; ++y)
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          const bool h0 = bit(d0, 1, uint64_t(y * n + x), uint64_t(b * n + a));
          EXPECT_EQ(h0, bit(d1, 1, uint64_t(b * n + a), uint64_t(y * n + x)));
          hidden += h0;
        }
  EXPECT_GT(hidden, 0u);
  EXPECT_LT(hidden, uint64_t(n * n * n * n));
  // And check agrees with Embree in the swapped orientation.
  auto c = run_command(args("check", tilted_obj(), n * n, n, n) + std::vector<std::string>{"--swap"});
  ASSERT_EQ(c.exit_code, 0) << c.describe();
  EXPECT_EQ(json::parse(c.out)["classes"]["ours_wrong"], 0);
}

TEST(CliVisibility, ExrHiddenMapReadsBackAsTheNpyBits) {
  // 100 samples: two words per texel, the second partial (odd channel count 4 → S0..S3).
  const std::string npy = process_dir().file("h100.npy"), exr = process_dir().file("h100.exr");
  for (const std::string& out : {npy, exr}) {
    auto r = run_command(args("visibility", tilted_obj(), 100, 7, 3) + std::vector<std::string>{"--out-hidden", out});
    ASSERT_EQ(r.exit_code, 0) << r.describe();
  }
  std::vector<uint64_t> shape, data;
  ASSERT_TRUE(read_npy_u64(npy, shape, data));
  EXPECT_EQ(shape, (std::vector<uint64_t>{3, 7, 2}));
  auto bits = vis::read_slicemap_exr(exr);
  ASSERT_TRUE(bits) << bits.status().message();
  EXPECT_EQ(bits->width, 7);
  EXPECT_EQ(bits->height, 3);
  EXPECT_EQ(bits->words_per_column, 2);
  EXPECT_EQ(bits->bits, data);
  uint64_t hidden = 0;
  for (uint64_t w : data) hidden += uint64_t(std::popcount(w));
  EXPECT_GT(hidden, 0u);
}

// A one-channel FLOAT height map of w × h: h(x, y) = 0.1·((x + 2y) mod 5) − 0.2.
std::string height_exr(int w, int h, const std::string& name) {
  vis::Image img;
  img.width = w, img.height = h;
  auto& c = img.add_channel("Z", vis::PixelType::kFloat).f;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) c[size_t(y * w + x)] = float(0.1 * ((x + 2 * y) % 5) - 0.2);
  const std::string path = process_dir().file(name);
  EXPECT_TRUE(vis::write_exr(path, img));
  return path;
}

TEST(CliVisibility, HeightFieldReceiverByBruteForceAndAgainstEmbree) {
  const int W = 6, H = 5, N = 16;
  const std::string hf = height_exr(W, H, "heights.exr"), npy = process_dir().file("hf.npy");
  auto r = run_command(args("visibility", tilted_obj(), N, W, H) +
                       std::vector<std::string>{"--receiver-height", hf, "--out-hidden", npy});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json j = json::parse(r.out);
  EXPECT_EQ(j["receiver_height"]["min"], double(float(-0.2)));
  EXPECT_EQ(j["receiver_height"]["max"], double(float(0.1 * 4 - 0.2)));
  std::vector<uint64_t> shape, data;
  ASSERT_TRUE(read_npy_u64(npy, shape, data));
  // The receiver's normal is +z exactly: texel (x, y) at (rx, ry, 2 + h(x, y)).
  const geom::Mesh scene = tilted_scene();
  uint64_t wrong = 0, hidden = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const Vec3d flat = kReceiver.at((x + 0.5) / W, (y + 0.5) / H);
      const Vec3d R{flat[0], flat[1], flat[2] + double(float(0.1 * ((x + 2 * y) % 5) - 0.2))};
      for (uint64_t i = 0; i < uint64_t(N); ++i) {
        const bool b = blocked_by_brute_force(scene, kSource.at((i % 4 + 0.5) / 4, (i / 4 + 0.5) / 4), R);
        wrong += b != bit(data, 1, uint64_t(y * W + x), i);
        hidden += b;
      }
    }
  EXPECT_EQ(wrong, 0u);
  EXPECT_GT(hidden, 0u);
  auto c = run_command(args("check", tilted_obj(), N, W, H) + std::vector<std::string>{"--receiver-height", hf});
  ASSERT_EQ(c.exit_code, 0) << c.describe();
  EXPECT_EQ(json::parse(c.out)["classes"]["ours_wrong"], 0);
}

TEST(CliVisibility, DecorrelationIsDeterministicAndAgreesWithEmbree) {
  const std::string a = process_dir().file("dec_a.npy"), b = process_dir().file("dec_b.npy"),
                    flat = process_dir().file("dec_0.npy");
  for (const std::string& out : {a, b}) {
    auto r = run_command(args("visibility", tilted_obj(), 16, 8, 6) +
                         std::vector<std::string>{"--decorrelate", "--seed", "5", "--threads", out == a ? "1" : "2",
                                                  "--out-hidden", out});
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    const json j = json::parse(r.out);
    EXPECT_EQ(j["decorrelation"]["max_offset"], 0.125);  // half a cell of the 4 × 4 grid
    EXPECT_EQ(j["decorrelation"]["seed"], 5);
  }
  auto r = run_command(args("visibility", tilted_obj(), 16, 8, 6) + std::vector<std::string>{"--out-hidden", flat});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(testing_files::read_bytes(a), testing_files::read_bytes(b));
  EXPECT_NE(testing_files::read_bytes(a), testing_files::read_bytes(flat));  // the offsets change some pairs
  for (const char* seed : {"5", "6"}) {
    auto c =
        run_command(args("check", tilted_obj(), 16, 8, 6) + std::vector<std::string>{"--decorrelate", "--seed", seed});
    ASSERT_EQ(c.exit_code, 0) << c.describe();
    EXPECT_EQ(json::parse(c.out)["classes"]["ours_wrong"], 0);
  }
}

TEST(CliVisibility, BadSourceAndHeightFilesExit2NamingTheFile) {
  vis::PngImage black;
  black.width = 3, black.height = 3, black.channels = 1, black.pixels.assign(9, 0.0f);
  const std::string empty = process_dir().file("black_mask.png");
  ASSERT_TRUE(vis::write_png(empty, black));
  const std::string missing = process_dir().file("no_such_mask.png");
  const std::string small = height_exr(3, 2, "small_heights.exr"), missing_h = process_dir().file("no_heights.exr");
  const std::string garbage = process_dir().file("garbage_texture.png");
  testing_files::write_bytes(garbage, "not a png");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases{
      {{"--source-mask", empty}, "black_mask.png"},           {{"--source-mask", missing}, "no_such_mask.png"},
      {{"--source-texture", garbage}, "garbage_texture.png"}, {{"--receiver-height", small}, "small_heights.exr"},
      {{"--receiver-height", missing_h}, "no_heights.exr"},
  };
  for (const auto& [extra, name] : cases) {
    SCOPED_TRACE(name);
    for (const char* cmd : {"visibility", "check"}) {
      auto r = run_command(args(cmd, half_plane_obj(), 16, 4, 4) + extra);
      EXPECT_EQ(r.exit_code, 2) << r.describe();
      EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
    }
  }
  // Incompatible or dangling options are usage errors.
  EXPECT_EQ(run_command(args("visibility", half_plane_obj(), 16, 4, 4) +
                        std::vector<std::string>{"--swap", "--source-mask", empty})
                .exit_code,
            1);
  EXPECT_EQ(run_command(args("visibility", half_plane_obj(), 16, 4, 4) + std::vector<std::string>{"--max-rays", "5"})
                .exit_code,
            1);
  EXPECT_EQ(run_command(args("visibility", half_plane_obj(), 16, 4, 4) +
                        std::vector<std::string>{"--out-rays", process_dir().file("rays.obj")})
                .exit_code,
            1);
}

// --backface-culling auto / --bound auto (the defaults) on every bundled closed
// mesh, source above and receiver below its box: the same bits as no culling
// with the thesis' box region, and the choice reported with its reason.
// Closed meshes with inverted components (horse.ply; legocar.obj, whose total
// volume is positive) and an open one are not culled, and an explicit `on`
// for them is refused.
TEST(CliVisibility, AutoCullingIsBitIdenticalOnEveryClosedMesh) {
  testing_files::TempDir t;
  ASSERT_TRUE(t.ok());
  struct Case {
    const char* mesh;
    bool culled;
    const char* reason = "";  // why auto did not cull
  };
  const Case cases[] = {{"cad/spot.obj", true},
                        {"cad/fandisk.obj", true},
                        {"cad/gears.stl", true},
                        {"scans/bunny-closed.off", true},
                        {"scans/armadillo.obj", true},
                        {"scans/horse.ply", false, "oriented inward"},     // closed, inverted
                        {"scenes/legocar.obj", false, "oriented inward"},  // total volume > 0, 4 inverted parts
                        {"scans/stanford-bunny.obj", false, "not closed"}};
  for (const Case& c : cases) {
    const std::string mesh = testing_paths::shared(c.mesh);
    const json info = json::parse(run_command({testing_paths::viscell(), "info", mesh, "--json"}).out);
    std::vector<double> lo = info["bbox"]["min"], hi = info["bbox"]["max"];
    const double dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
    auto num = [](double v) {
      std::ostringstream o;
      o.precision(17);
      o << v;
      return o.str();
    };
    // clang-format off
    const std::vector<std::string> patches{
        "--source", num(lo[0] + 0.25 * dx), num(lo[1] + 0.25 * dy), num(hi[2] + 0.5 * dz), num(0.5 * dx), "0", "0",
                    "0", num(0.5 * dy), "0",
        "--receiver", num(lo[0] - 0.5 * dx), num(lo[1] - 0.5 * dy), num(lo[2] - 0.25 * dz), num(2 * dx), "0", "0",
                      "0", num(2 * dy), "0",
        "--receiver-res", "32", "32", "--samples", "64", "--json"};
    // clang-format on
    auto run = [&](const std::string& out, std::vector<std::string> extra) {
      std::vector<std::string> a{testing_paths::viscell(), "visibility", mesh, "--out-hidden", t.file(out)};
      a.insert(a.end(), patches.begin(), patches.end());
      a.insert(a.end(), extra.begin(), extra.end());
      return run_command(a);
    };
    const auto by_default = run("auto.npy", {});
    ASSERT_EQ(by_default.exit_code, 0) << c.mesh << ": " << by_default.describe();
    const json r = json::parse(by_default.out);
    EXPECT_EQ(r["auto"]["backface_culling"]["chosen"].get<bool>(), c.culled) << c.mesh << ": " << r["auto"].dump();
    EXPECT_EQ(r["bound"], c.culled ? "hull-one-sided" : "hull") << c.mesh;
    const auto plain = run("plain.npy", {"--backface-culling", "off", "--bound", "aabb"});
    ASSERT_EQ(plain.exit_code, 0) << c.mesh << ": " << plain.describe();
    const std::string a = testing_files::read_bytes(t.file("auto.npy")),
                      b = testing_files::read_bytes(t.file("plain.npy"));
    EXPECT_FALSE(a.empty());
    EXPECT_TRUE(a == b) << c.mesh << ": auto culling changed the hidden-samples bits";
    if (c.culled) {
      EXPECT_GT(r["stats"]["culled"]["backface"].get<uint64_t>(), 0u) << c.mesh;
    } else {
      const auto refused = run("on.npy", {"--backface-culling", "on"});
      EXPECT_EQ(refused.exit_code, 1) << c.mesh << ": " << refused.describe();
      EXPECT_NE(refused.err.find("would give wrong bits"), std::string::npos) << refused.err;
      EXPECT_NE(r["auto"]["backface_culling"]["reason"].get<std::string>().find(c.reason), std::string::npos)
          << r["auto"].dump();
    }
  }
}

// A receiver that meets the casters' box (an object resting on it) is not
// culled by auto, and an explicit `on` there warns.
TEST(CliVisibility, AutoCullingStaysOffWhenAPatchMeetsTheCasters) {
  const std::string mesh = testing_paths::shared("cad/spot.obj");  // box z in [-0.67, 1.05]
  // clang-format off
  std::vector<std::string> a{testing_paths::viscell(), "visibility", mesh,
                             "--source", "-0.5", "-0.5", "2", "1", "0", "0", "0", "1", "0",
                             "--receiver", "-1", "-1", "-0.668909", "2", "0", "0", "0", "2", "0",
                             "--receiver-res", "8", "8", "--samples", "16", "--json"};
  // clang-format on
  auto r = run_command(a);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  json j = json::parse(r.out);
  EXPECT_FALSE(j["auto"]["backface_culling"]["chosen"].get<bool>());
  EXPECT_NE(j["auto"]["backface_culling"]["reason"].get<std::string>().find("receiver patch meets"), std::string::npos);
  a.insert(a.end(), {"--backface-culling", "on", "--bound", "hull-one-sided"});
  r = run_command(a);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  j = json::parse(r.out);
  ASSERT_EQ(j["warnings"].size(), 1u) << j["warnings"].dump();
  EXPECT_EQ(j["warnings"][0]["code"], "backface_culling_patch_meets_casters");
}

// --hough-res auto sizes the table from --hough-error (rate ~ k/T, k <= 1.4
// measured): 0.01 gives 256; the bits equal the explicit 256 x 256 table,
// and the measured mismatch rate with the exact method stays under 0.01.
TEST(CliVisibility, HoughResAutoMeetsTheStatedError) {
  testing_files::TempDir t;
  ASSERT_TRUE(t.ok());
  // clang-format off
  const std::vector<std::string> a{testing_paths::viscell(), "visibility", testing_paths::shared("cad/spot.obj"),
                                   "--source", "-0.5", "-0.5", "2", "1", "0", "0", "0", "1", "0",
                                   "--receiver", "-1", "-1", "-1", "2", "0", "0", "0", "2", "0",
                                   "--receiver-res", "48", "48", "--samples", "64", "--json"};
  // clang-format on
  auto run = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> c = a;
    c.insert(c.end(), {"--out-hidden", t.file(out)});
    c.insert(c.end(), extra.begin(), extra.end());
    return run_command(c);
  };
  const auto autores = run("auto.npy", {"--method", "hough", "--hough-res", "auto", "--hough-error", "0.01"});
  ASSERT_EQ(autores.exit_code, 0) << autores.describe();
  const json r = json::parse(autores.out);
  EXPECT_EQ(r["auto"]["hough_res"]["chosen"], json::array({256, 256})) << r["auto"].dump();
  ASSERT_EQ(run("explicit.npy", {"--method", "hough", "--hough-res", "256", "256"}).exit_code, 0);
  ASSERT_EQ(run("exact.npy", {"--method", "exact"}).exit_code, 0);
  std::vector<uint64_t> shape, hough, same, exact;
  ASSERT_TRUE(read_npy_u64(t.file("auto.npy"), shape, hough));
  ASSERT_TRUE(read_npy_u64(t.file("explicit.npy"), shape, same));
  ASSERT_TRUE(read_npy_u64(t.file("exact.npy"), shape, exact));
  EXPECT_TRUE(hough == same);
  ASSERT_EQ(hough.size(), exact.size());
  uint64_t differing = 0;
  for (size_t k = 0; k < hough.size(); ++k) differing += uint64_t(std::popcount(hough[k] ^ exact[k]));
  const double rate = double(differing) / (48.0 * 48.0 * 64.0);
  EXPECT_LE(rate, 0.01) << differing << " differing bits";
  EXPECT_GT(differing, 0u);  // the table is approximate: the comparison is not vacuous
  const auto bad = run("bad.npy", {"--method", "hough", "--hough-res", "300", "x"});
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
  EXPECT_NE(bad.err.find("--hough-res"), std::string::npos) << bad.err;
}

TEST(CliVisibility, HelpDescribesEveryNewOption) {
  for (const char* cmd : {"visibility", "check"}) {
    std::vector<std::string> a{testing_paths::viscell()};
    if (std::string(cmd) == "check") a.push_back("check");
    a.insert(a.end(), {"visibility", "--help"});
    auto r = run_command(a);
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    for (const char* opt : {"--source-mask", "--source-texture", "--receiver-height", "--swap", "--decorrelate"})
      EXPECT_NE(r.out.find(opt), std::string::npos) << cmd << " " << opt;
    if (std::string(cmd) == "visibility") {
      for (const char* opt : {"--out-rays", "--max-rays"}) EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
    }
  }
}

}  // namespace

namespace {

// `--out-hidden -` / `--out-shadow -` with --out-format: the same bytes as the file the same
// command writes, the report alone on standard error; refused without a format or twice.
TEST(CliVisibility, MapsToStandardOutputAreTheFilesBytes) {
  for (const auto& [flag, format] : std::vector<std::pair<std::string, std::string>>{
           {"--out-hidden", "npy"}, {"--out-hidden", "exr"}, {"--out-shadow", "png"}, {"--out-shadow", "exr"}}) {
    SCOPED_TRACE(flag + " " + format);
    const std::string file = process_dir().file("stdout_map." + format);
    auto to_file = run_command(args("visibility", tilted_obj(), 100, 7, 3) + std::vector<std::string>{flag, file});
    ASSERT_EQ(to_file.exit_code, 0) << to_file.describe();
    auto piped = run_command(args("visibility", tilted_obj(), 100, 7, 3) +
                             std::vector<std::string>{flag, "-", "--out-format", format});
    ASSERT_EQ(piped.exit_code, 0) << piped.describe();
    EXPECT_EQ(piped.out, testing_files::read_bytes(file));
    const json report = json::parse(piped.err);
    ASSERT_EQ(report["outputs"].size(), 1u) << report["outputs"].dump();
    EXPECT_EQ(report["outputs"][0]["path"], "-");
    EXPECT_EQ(report["outputs"][0]["stdout"], true);
  }
  auto no_format =
      run_command(args("visibility", tilted_obj(), 100, 7, 3) + std::vector<std::string>{"--out-hidden", "-"});
  EXPECT_EQ(no_format.exit_code, 1) << no_format.describe();
  EXPECT_NE(no_format.err.find("--out-format"), std::string::npos) << no_format.err;
  auto twice = run_command(args("visibility", tilted_obj(), 100, 7, 3) +
                           std::vector<std::string>{"--out-hidden", "-", "--out-shadow", "-", "--out-format", "exr"});
  EXPECT_EQ(twice.exit_code, 1) << twice.describe();
  auto wrong = run_command(args("visibility", tilted_obj(), 100, 7, 3) +
                           std::vector<std::string>{"--out-shadow", "-", "--out-format", "npy"});
  EXPECT_EQ(wrong.exit_code, 1) << wrong.describe();
  // A file's format is its extension: --out-format beside no - output would be ignored, so it is refused.
  auto ignored =
      run_command(args("visibility", tilted_obj(), 100, 7, 3) +
                  std::vector<std::string>{"--out-hidden", process_dir().file("x.exr"), "--out-format", "npy"});
  EXPECT_EQ(ignored.exit_code, 1) << ignored.describe();
}

}  // namespace

namespace {

// Slab fragments set up four at a time in AVX2 registers give the bits and counts of one at a time
// (VISCELL_EXACT_SETUP=scalar), on a real mesh and on planes through texel centres, slivers and
// edge-on triangles.
TEST(CliVisibility, ExactSetupFourAtATimeEqualsOneAtATime) {
  const std::string stiff = process_dir().file("stiff_exact.obj");
  // clang-format off
  testing_files::write_bytes(stiff,
      "v 0.3125 0.1 0.5\nv 0.3125 0.9 0.8\nv 0.3125 0.5 1.5\n"        // plane x = a texel centre
      "v 0.2 0.2 1\nv 0.8 0.8 1\nv 0.5 0.5000001 1\n"                 // sliver
      "v 0.1 0.1 0.7\nv 0.9 0.2 1.3\nv 0.4 0.9 1.0\n"                 // tilted
      "v 0.0625 0.0625 1.9\nv 0.9375 0.0625 1.9\nv 0.5 0.9375 0.1\n"  // nearly spans the slab
      "v 0.6 0.1 0.4\nv 0.6 0.1 1.6\nv 0.6 0.7 1.0\n"                 // edge-on, along y
      "f 1 2 3\nf 4 5 6\nf 7 8 9\nf 10 11 12\nf 13 14 15\n");
  const std::vector<std::vector<std::string>> scenes = {
      {"visibility", stiff, "--source", "0", "0", "0", "1", "0", "0", "0", "1", "0", "--receiver", "0", "0", "2",
       "1", "0", "0", "0", "1", "0", "--receiver-res", "8", "8", "--samples", "256"},
      {"visibility", testing_paths::shared("cad/spot.obj"), "--source", "-0.65", "-0.55", "2", "1.3", "0", "0", "0",
       "1.1", "0", "--receiver", "-1.5", "-1.5", "-1.5", "3", "0", "0", "0", "3", "0", "--receiver-res", "24", "20",
       "--samples", "100"}};
  // clang-format on
  for (size_t i = 0; i < scenes.size(); ++i) {
    SCOPED_TRACE("scene " + std::to_string(i));
    std::string bytes[2];
    json stats[2];
    for (int scalar = 0; scalar < 2; ++scalar) {
      const std::string out = process_dir().file("setup_" + std::to_string(i) + "_" + std::to_string(scalar) + ".npy");
      std::vector<std::string> argv{testing_paths::viscell()};
      argv.insert(argv.end(), scenes[i].begin(), scenes[i].end());
      argv.insert(argv.end(), {"--json", "--out-hidden", out});
      testing_cmd::CommandOptions opt;
      if (scalar) opt.extra_env.push_back("VISCELL_EXACT_SETUP=scalar");
      auto r = run_command(argv, opt);
      ASSERT_EQ(r.exit_code, 0) << r.describe();
      stats[scalar] = json::parse(r.out)["stats"];
      bytes[scalar] = testing_files::read_bytes(out);
    }
    EXPECT_EQ(bytes[0], bytes[1]);
    EXPECT_EQ(stats[0], stats[1]);
    EXPECT_GT(stats[0]["hidden_bits"].get<uint64_t>(), 0u);
  }
}

}  // namespace
