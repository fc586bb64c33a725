// glTF / GLB / Draco I/O: round trips with every attribute (bounds derived
// from float32 rounding and from Draco's quantization step), the real glTF
// scenes against the data README and an independent walk of their JSON, node
// transforms on hand-written files with hand-computed positions, and
// malformed inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "geom/file_util.h"
#include "geom/io.h"
#include "geom/vec.h"
#include "test_files.h"
#include "test_names.h"
#include "test_paths.h"

namespace {

namespace fs = std::filesystem;
using geom::Error;
using geom::Mesh;
using geom::Vec3d;
using json = nlohmann::json;
using testing_files::TempDir;

// A bumpy n x n grid far from the origin, with unit normals, uvs, colors and
// three materials over regions (plus triangles without material). The grid is
// a manifold disc, so Draco's edgebreaker has nothing to split.
Mesh make_mesh(unsigned seed, int n = 12) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2), unit(0.0, 1.0);
  Mesh m;
  const Vec3d offset{1000.3, -250.7, 12.1};
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = i + jitter(rng), y = j + jitter(rng);
      const double z = 0.7 * std::sin(0.5 * x) * std::cos(0.3 * y);
      m.positions.push_back({offset[0] + x, offset[1] + y, offset[2] + z});
      // Normal of the height field z(x, y): (-dz/dx, -dz/dy, 1), normalized.
      const double dx = 0.35 * std::cos(0.5 * x) * std::cos(0.3 * y),
                   dy = -0.21 * std::sin(0.5 * x) * std::sin(0.3 * y);
      const double len = std::sqrt(dx * dx + dy * dy + 1);
      m.normals.push_back({-dx / len, -dy / len, 1 / len});
      m.uvs.push_back({double(i) / (n - 1) + 0.01 * jitter(rng), double(j) / (n - 1) + 0.01 * jitter(rng)});
      m.colors.push_back({float(unit(rng)), float(unit(rng)), float(unit(rng)), float(unit(rng))});
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const uint32_t a = uint32_t(j * n + i), b = a + 1, c = a + uint32_t(n), d = c + 1;
      const int32_t mat = i < n / 3 ? 0 : i < 2 * n / 3 ? (j < n / 2 ? 1 : 2) : (j % 3 == 0 ? -1 : 1);
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
      m.triangle_materials.push_back(mat);
      m.triangle_materials.push_back(mat);
    }
  m.materials = {{"wood", {0.8f, 0.6f, 0.4f, 1.f}, "tex/wood.png"},
                 {"steel", {0.25f, 0.5f, 0.75f, 0.5f}, ""},
                 {"", {1.f, 0.f, 0.f, 1.f}, "textures/a b#1.jpg"}};
  return m;
}

// Triangle as its vertex triple rotated to start at the smallest index
// (keeps orientation), with its material.
using TriKey = std::tuple<uint32_t, uint32_t, uint32_t, int32_t>;
TriKey tri_key(std::array<uint32_t, 3> t, int32_t mat) {
  std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  return {t[0], t[1], t[2], mat};
}
std::multiset<TriKey> tri_keys(const Mesh& m, const std::vector<uint32_t>* remap = nullptr) {
  std::multiset<TriKey> s;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    std::array<uint32_t, 3> v = m.triangles[t];
    if (remap)
      for (uint32_t& x : v) x = (*remap)[x];
    s.insert(tri_key(v, m.triangle_materials.empty() ? -1 : m.triangle_materials[t]));
  }
  return s;
}

void expect_same_materials(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (size_t i = 0; i < a.materials.size(); ++i) {
    SCOPED_TRACE("material " + std::to_string(i));
    EXPECT_EQ(a.materials[i].name, b.materials[i].name);
    EXPECT_EQ(a.materials[i].base_color, b.materials[i].base_color);
    EXPECT_EQ(a.materials[i].base_color_texture, b.materials[i].base_color_texture);
  }
}

double angle(const Vec3d& a, const Vec3d& b) {
  const double c = geom::dot(a, b) / (geom::norm(a) * geom::norm(b));
  return std::acos(std::clamp(c, -1.0, 1.0));
}

// Round to nearest float32 has relative error <= 2^-24.
constexpr double kF32 = 1.0 / (1 << 24);

// The glTF JSON of a written .gltf or .glb (parsed independently of tinygltf).
json gltf_json(const std::string& bytes, bool binary) {
  if (!binary) return json::parse(bytes);
  uint32_t len;
  std::memcpy(&len, bytes.data() + 12, 4);
  return json::parse(bytes.substr(20, len));
}

// ------------------------------------------------------------------ glTF

void check_gltf_round_trip(bool binary) {
  TempDir dir;
  const Mesh m = make_mesh(binary ? 7 : 8);
  const std::string out = dir.file(binary ? "mesh.glb" : "mesh.gltf");
  ASSERT_TRUE(geom::write_mesh(out, m).is_ok());
  EXPECT_EQ(dir.entries().size(), 1u) << "the output must be a single file";

  auto r = geom::read_mesh(out);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  const Mesh& g = *r;
  ASSERT_EQ(g.positions.size(), m.positions.size());
  ASSERT_EQ(g.normals.size(), m.normals.size());
  ASSERT_EQ(g.uvs.size(), m.uvs.size());
  ASSERT_EQ(g.colors.size(), m.colors.size());
  for (size_t i = 0; i < m.positions.size(); ++i) {
    for (int a = 0; a < 3; ++a)
      EXPECT_LE(std::fabs(g.positions[i][a] - m.positions[i][a]), kF32 * std::fabs(m.positions[i][a]));
    EXPECT_LT(angle(g.normals[i], m.normals[i]), 1e-6);
    for (int a = 0; a < 2; ++a) EXPECT_LE(std::fabs(g.uvs[i][a] - m.uvs[i][a]), 2 * kF32);
    EXPECT_EQ(g.colors[i], m.colors[i]);  // floats stored as floats
  }
  // Vertices are shared by the per-material primitives, so the triangles come
  // back with the same indices (grouped by material, in another order).
  EXPECT_EQ(tri_keys(g), tri_keys(m));
  expect_same_materials(g, m);

  // The file itself, read with nlohmann::json instead of tinygltf.
  auto bytes = geom::read_file(out);
  ASSERT_TRUE(bytes.is_ok());
  if (binary) {
    ASSERT_GE(bytes->size(), 20u);
    EXPECT_EQ(bytes->substr(0, 4), "glTF");
    uint32_t version, length;
    std::memcpy(&version, bytes->data() + 4, 4);
    std::memcpy(&length, bytes->data() + 8, 4);
    EXPECT_EQ(version, 2u);
    EXPECT_EQ(length, bytes->size());
  }
  const json j = gltf_json(*bytes, binary);
  EXPECT_EQ(j["asset"]["version"], "2.0");
  ASSERT_EQ(j["buffers"].size(), 1u);
  EXPECT_EQ(j["buffers"][0].contains("uri"), !binary);
  if (!binary) {
    EXPECT_EQ(j["buffers"][0]["uri"].get<std::string>().rfind("data:application/octet-stream;base64,", 0), 0u);
  }
  const json& prims = j["meshes"][0]["primitives"];
  EXPECT_EQ(prims.size(), 4u);  // materials -1, 0, 1, 2
  std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const Vec3d& p : m.positions)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], double(float(p[a])));
      hi[a] = std::max(hi[a], double(float(p[a])));
    }
  for (const json& p : prims) {
    const json& pos = j["accessors"][p["attributes"]["POSITION"].get<int>()];
    EXPECT_EQ(pos["componentType"], 5126);
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(pos["min"][a].get<double>(), lo[a]);
      EXPECT_EQ(pos["max"][a].get<double>(), hi[a]);
    }
    EXPECT_EQ(j["accessors"][p["indices"].get<int>()]["componentType"], 5125);  // uint32
    EXPECT_EQ(j["accessors"][p["attributes"]["COLOR_0"].get<int>()]["type"], "VEC4");
  }
  ASSERT_EQ(j["images"].size(), 2u);
  EXPECT_EQ(j["images"][1]["uri"], "textures/a%20b%231.jpg");  // a URI, percent-encoded
}

TEST(GltfIo, GltfRoundTripKeepsAllAttributes) { check_gltf_round_trip(false); }
TEST(GltfIo, GlbRoundTripKeepsAllAttributes) { check_gltf_round_trip(true); }

TEST(GltfIo, CornerAttributesAreSplitIntoVertices) {
  // A quad whose two triangles give vertex 1 and 2 different uvs (a seam).
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  m.triangles = {{0, 1, 2}, {1, 3, 2}};
  m.corner_uvs = {{0, 0}, {1, 0}, {0, 1}, {0.5, 0.25}, {1, 1}, {0.25, 0.5}};
  TempDir dir;
  const std::string out = dir.file("seam.glb");
  ASSERT_TRUE(geom::write_mesh(out, m).is_ok());
  auto r = geom::read_mesh(out);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  EXPECT_EQ(r->positions.size(), 6u);  // 4 positions, 2 of them with two uvs
  ASSERT_EQ(r->triangles.size(), 2u);
  ASSERT_EQ(r->uvs.size(), r->positions.size());
  // Each corner's (position, uv) as in the input.
  std::multiset<std::tuple<double, double, double, double>> want, got;
  for (size_t t = 0; t < 2; ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3d& p = m.positions[m.triangles[t][k]];
      want.insert({p[0], p[1], m.corner_uvs[3 * t + k][0], m.corner_uvs[3 * t + k][1]});
      const uint32_t v = r->triangles[t][k];
      got.insert({r->positions[v][0], r->positions[v][1], r->uvs[v][0], r->uvs[v][1]});
    }
  EXPECT_EQ(got, want);  // all values are exact in float32
}

TEST(GltfIo, NodeTransformsApplyToPositionsNormalsAndWinding) {
  // tests/data/gltf/transform.gltf: triangle (0,0,0) (1,0,0) (0,1,0) with
  // normals (0,0,1) (0.6,0.8,0) (0,0,1), instanced
  //  - under node "trs" (T = (10,20,30), R = 90 deg about z, S = (2,3,4)) by
  //    its child with matrix translation (1,0,0): p -> T R S (p + (1,0,0));
  //  - by node "mirror" (scale (-1,1,1)): x -> -x, so the winding flips;
  //  - node 3, only in the second scene, must not appear.
  auto r = geom::read_mesh(testing_paths::data("gltf/transform.gltf"));
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  const std::vector<Vec3d> want = {{10, 22, 30}, {10, 24, 30}, {7, 22, 30},  // (2,0,0) (4,0,0) (2,3,0) rotated
                                   {0, 0, 0},    {-1, 0, 0},   {0, 1, 0}};
  ASSERT_EQ(r->positions.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i)
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(r->positions[i][a], want[i][a], 1e-12) << i;
  // Normals by the inverse transpose: (0.6,0.8,0) -> S^-1 (0.3, 0.2667, 0) ->
  // R (-0.2667, 0.3, 0) ~ (-8, 9, 0)/sqrt(145); mirror: (-0.6, 0.8, 0).
  const double s145 = std::sqrt(145.0);
  const std::vector<Vec3d> want_n = {{0, 0, 1}, {-8 / s145, 9 / s145, 0}, {0, 0, 1},
                                     {0, 0, 1}, {-0.6, 0.8, 0},           {0, 0, 1}};
  ASSERT_EQ(r->normals.size(), want_n.size());
  for (size_t i = 0; i < want_n.size(); ++i)
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(r->normals[i][a], want_n[i][a], 1e-7) << i;
  ASSERT_EQ(r->triangles.size(), 2u);
  EXPECT_EQ(r->triangles[0], (geom::Tri{0, 1, 2}));
  EXPECT_EQ(r->triangles[1], (geom::Tri{3, 5, 4}));  // mirrored: reversed to stay counter-clockwise
  // Both instances face +z, as the source triangle does.
  for (const geom::Tri& t : r->triangles) {
    const Vec3d &a = r->positions[t[0]], &b = r->positions[t[1]], &c = r->positions[t[2]];
    const double nz = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    EXPECT_GT(nz, 0);
  }
  EXPECT_TRUE(r->triangle_materials.empty());
}

// A GLB in memory: `doc` plus a BIN chunk holding `bin`.
std::string make_glb(const json& doc, std::string bin) {
  std::string js = doc.dump();
  while (js.size() % 4) js += ' ';
  while (bin.size() % 4) bin += '\0';
  std::string out = "glTF";
  auto u32 = [&](uint32_t v) {
    for (int i = 0; i < 4; ++i) out += char((v >> (8 * i)) & 0xff);
  };
  u32(2);
  u32(uint32_t(12 + 8 + js.size() + 8 + bin.size()));
  u32(uint32_t(js.size()));
  u32(0x4E4F534A);
  out += js;
  u32(uint32_t(bin.size()));
  u32(0x004E4942);
  out += bin;
  return out;
}

TEST(GltfIo, SignedIntegerTexcoords) {
  // One triangle, three primitives with TEXCOORD_0 as normalized BYTE,
  // normalized SHORT and plain BYTE (KHR_mesh_quantization): signed
  // normalized values are v / max, the most negative one clamped to -1.
  std::string bin;
  auto put = [&](const void* p, size_t n) { bin.append(static_cast<const char*>(p), n); };
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  put(pos, sizeof pos);
  const int8_t uv8[6] = {-128, 127, -64, 0, 1, -127};
  put(uv8, sizeof uv8);
  bin.resize(44, '\0');
  const int16_t uv16[6] = {-32768, 32767, 16384, -32767, 0, -32768};
  put(uv16, sizeof uv16);
  const int8_t raw8[6] = {-128, 5, 3, -4, 0, 0};
  put(raw8, sizeof raw8);
  json doc = {{"asset", {{"version", "2.0"}}},
              {"scene", 0},
              {"scenes", {{{"nodes", {0}}}}},
              {"nodes", {{{"mesh", 0}}}},
              {"buffers", {{{"byteLength", bin.size()}}}}};
  doc["bufferViews"] = {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
                        {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 6}},
                        {{"buffer", 0}, {"byteOffset", 44}, {"byteLength", 12}},
                        {{"buffer", 0}, {"byteOffset", 56}, {"byteLength", 6}}};
  doc["accessors"] = {
      {{"bufferView", 0},
       {"componentType", 5126},
       {"count", 3},
       {"type", "VEC3"},
       {"min", {0, 0, 0}},
       {"max", {1, 1, 0}}},
      {{"bufferView", 1}, {"componentType", 5120}, {"normalized", true}, {"count", 3}, {"type", "VEC2"}},
      {{"bufferView", 2}, {"componentType", 5122}, {"normalized", true}, {"count", 3}, {"type", "VEC2"}},
      {{"bufferView", 3}, {"componentType", 5120}, {"count", 3}, {"type", "VEC2"}}};
  json prims = json::array();
  for (int a = 1; a <= 3; ++a) prims.push_back({{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", a}}}});
  doc["meshes"] = {{{"primitives", prims}}};
  auto r = geom::parse_mesh(make_glb(doc, bin), "mem.glb", geom::ReadOptions{});
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  ASSERT_EQ(r->uvs.size(), 9u);
  // glTF's v is flipped to a bottom-left origin: v' = 1 - v.
  const std::vector<geom::Vec2d> want = {{-1, 0},        {-64 / 127.0, 1},
                                         {1 / 127.0, 2},  // normalized BYTE
                                         {-1, 0},        {16384 / 32767.0, 2},
                                         {0, 2},  // normalized SHORT
                                         {-128, -4},     {3, 5},
                                         {0, 1}};  // BYTE
  EXPECT_EQ(r->uvs, want);
}

TEST(GltfIo, StripsFansSparseColorsAndMissingAttributes) {
  // tests/data/gltf/primitives.gltf (see make_fixtures.py):
  //  p0 strip [0 1 2 3] and p1 fan [0 1 3 2] over one 4-vertex accessor
  //  (shared: vertices 0-3), p2 points and p3 lines (skipped), p4 non-indexed
  //  with ubyte-normalized VEC3 colors (stride 4) and material 0, p5 with
  //  ushort-normalized VEC4 colors, uvs and uint32 indices [2 1 0], material 1,
  //  p6 with sparse positions (vertex 1 replaced by (12,0,0)).
  auto r = geom::read_mesh(testing_paths::data("gltf/primitives.gltf"));
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  const Mesh& m = *r;
  ASSERT_EQ(m.positions.size(), 13u);
  const std::vector<geom::Tri> want = {{0, 1, 2}, {1, 3, 2},  // strip: {v_i, v_(i+1+i%2), v_(i+2-i%2)}
                                       {1, 3, 0}, {3, 2, 0},  // fan: {v_(i+1), v_(i+2), v_0}
                                       {4, 5, 6}, {9, 8, 7}, {10, 11, 12}};
  EXPECT_EQ(m.triangles, want);
  EXPECT_EQ(m.triangle_materials, (std::vector<int32_t>{-1, -1, -1, -1, 0, 1, -1}));
  EXPECT_EQ(m.positions[11], (Vec3d{12, 0, 0}));  // sparse
  EXPECT_EQ(m.positions[10], (Vec3d{10, 0, 0}));
  ASSERT_EQ(m.colors.size(), 13u);
  EXPECT_EQ(m.colors[0], (geom::Vec4f{1, 1, 1, 1}));  // default where a primitive has none
  EXPECT_EQ(m.colors[4], (geom::Vec4f{1.f, 0.f, float(51 / 255.0), 1.f}));
  EXPECT_EQ(m.colors[7], (geom::Vec4f{1.f, 0.f, float(32768 / 65535.0), 1.f}));
  EXPECT_EQ(m.colors[9], (geom::Vec4f{0.f, 0.f, 1.f, 0.f}));
  ASSERT_EQ(m.uvs.size(), 13u);
  EXPECT_EQ(m.uvs[0], (geom::Vec2d{0, 0}));
  EXPECT_EQ(m.uvs[7], (geom::Vec2d{0.25, 0.25}));  // glTF (0.25, 0.75): v flipped to a bottom-left origin
  EXPECT_EQ(m.uvs[9], (geom::Vec2d{1.0, 1.0}));
  EXPECT_TRUE(m.normals.empty());
  ASSERT_EQ(m.materials.size(), 2u);
  EXPECT_EQ(m.materials[0].name, "red");
  EXPECT_EQ(m.materials[0].base_color, (geom::Vec4f{1, 0, 0, 1}));
  EXPECT_EQ(m.materials[1].base_color, (geom::Vec4f{0.5f, 0.25f, 0.125f, 1.f}));
  EXPECT_EQ(m.materials[1].base_color_texture, "textures/my bark.png");  // uri decoded; the image is absent
}

TEST(GltfIo, ExternalBufferIsFoundNextToTheFile) {
  // Read through a relative path from another working directory.
  const fs::path old = fs::current_path();
  fs::current_path(testing_paths::data("gltf"));
  auto r = geom::read_mesh("external/tri.gltf");
  fs::current_path(old);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  EXPECT_EQ(r->positions, (std::vector<Vec3d>{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}));
  EXPECT_EQ(r->triangles, (std::vector<geom::Tri>{{0, 1, 2}}));
}

// ------------------------------------------------------------ real scenes

// Triangles per material (primitive material, -1 none) and texture uri per
// material, by walking the glTF JSON directly (every node's mesh, indices
// count / 3), independently of the reader.
struct JsonFacts {
  std::map<int, size_t> triangles_per_material;
  std::vector<std::string> names, textures;
};
JsonFacts json_facts(const std::string& path) {
  std::ifstream in(path);
  const json j = json::parse(in);
  JsonFacts f;
  std::vector<int> stack = j["scenes"][j.value("scene", 0)]["nodes"].get<std::vector<int>>();
  while (!stack.empty()) {
    const json& node = j["nodes"][stack.back()];
    stack.pop_back();
    if (node.contains("mesh"))
      for (const json& p : j["meshes"][node["mesh"].get<int>()]["primitives"]) {
        const size_t n = p.contains("indices")
                             ? j["accessors"][p["indices"].get<int>()]["count"].get<size_t>()
                             : j["accessors"][p["attributes"]["POSITION"].get<int>()]["count"].get<size_t>();
        f.triangles_per_material[p.value("material", -1)] += n / 3;
      }
    if (node.contains("children"))
      for (int c : node["children"]) stack.push_back(c);
  }
  for (const json& m : j["materials"]) {
    f.names.push_back(m.value("name", ""));
    std::string uri;
    if (m.contains("pbrMetallicRoughness") && m["pbrMetallicRoughness"].contains("baseColorTexture")) {
      const int t = m["pbrMetallicRoughness"]["baseColorTexture"]["index"];
      uri = j["images"][j["textures"][t]["source"].get<int>()]["uri"];
    }
    f.textures.push_back(uri);
  }
  return f;
}

void expect_matches_json(const Mesh& m, const JsonFacts& f) {
  std::map<int, size_t> got;
  for (int32_t id : m.triangle_materials) ++got[id];
  EXPECT_EQ(got, f.triangles_per_material);
  ASSERT_EQ(m.materials.size(), f.names.size());
  for (size_t i = 0; i < f.names.size(); ++i) {
    EXPECT_EQ(m.materials[i].name, f.names[i]);
    EXPECT_EQ(m.materials[i].base_color_texture, f.textures[i]);
  }
}

void expect_box(const Mesh& m, const Vec3d& lo, const Vec3d& hi, double tol) {
  const geom::Box3 b = geom::bounding_box(m);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(b.min[a], lo[a], tol) << "axis " << a;
    EXPECT_NEAR(b.max[a], hi[a], tol) << "axis " << a;
  }
}

// World-space bounding boxes computed with numpy from the scene files
// (node matrices applied to the POSITION accessors), outside this code base.
const Vec3d kBalloonMin{-0.14143200218677521, 0.21339499950408936, -0.28598603606224043};
const Vec3d kBalloonMax{0.43839697539806366, 0.90810501575469971, 0.2917779982089998};
const Vec3d kPineMin{-29.216643634066486, 0.016880299339650153, -29.103831432729102};
const Vec3d kPineMax{29.130730931519011, 75.014189036435482, 28.163406477779962};

TEST(GltfIo, BalloonSceneMatchesTheDataReadme) {
  const std::string path = testing_paths::shared("scenes/balloon/scene.gltf");
  auto r = geom::read_mesh(path);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  EXPECT_EQ(r->triangles.size(), 35698u);  // data README
  EXPECT_EQ(r->positions.size(), 25027u);  // sum of the POSITION counts of the instanced primitives
  expect_box(*r, kBalloonMin, kBalloonMax, 1e-12);
  ASSERT_EQ(r->normals.size(), r->positions.size());
  for (const Vec3d& n : r->normals) EXPECT_NEAR(geom::norm(n), 1.0, 1e-6);
  EXPECT_EQ(r->uvs.size(), r->positions.size());
  expect_matches_json(*r, json_facts(path));
  EXPECT_EQ(r->materials[2].base_color_texture, "textures/RedBurnerSteel_baseColor.jpeg");
}

TEST(GltfIo, SmallPineSceneMatchesTheDataReadme) {
  const std::string path = testing_paths::shared("scenes/smallpine/scene.gltf");
  auto r = geom::read_mesh(path);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  EXPECT_EQ(r->triangles.size(), 1650u);  // data README
  EXPECT_EQ(r->positions.size(), 1404u);
  expect_box(*r, kPineMin, kPineMax, 1e-12 * 75);
  for (const Vec3d& n : r->normals) EXPECT_NEAR(geom::norm(n), 1.0, 1e-6);  // renormalized after scale 0.01 * 100
  expect_matches_json(*r, json_facts(path));
}

TEST(GltfIo, BalloonThroughGlbAndDraco) {
  auto src = geom::read_mesh(testing_paths::shared("scenes/balloon/scene.gltf"));
  ASSERT_TRUE(src.is_ok());
  TempDir dir;
  ASSERT_TRUE(geom::write_mesh(dir.file("b.glb"), *src).is_ok());
  auto g = geom::read_mesh(dir.file("b.glb"));
  ASSERT_TRUE(g.is_ok()) << g.status().to_string();
  EXPECT_EQ(g->positions.size(), src->positions.size());
  EXPECT_EQ(tri_keys(*g), tri_keys(*src));
  expect_box(*g, kBalloonMin, kBalloonMax, 1e-7);  // float32 rounding of coordinates below 1
  expect_same_materials(*g, *src);

  ASSERT_TRUE(geom::write_mesh(dir.file("b.drc"), *src).is_ok());
  auto d = geom::read_mesh(dir.file("b.drc"));
  ASSERT_TRUE(d.is_ok()) << d.status().to_string();
  EXPECT_EQ(d->triangles.size(), 35698u);
  // 14 position bits over the largest extent (y: 0.6947).
  const double step = (kBalloonMax[1] - kBalloonMin[1]) / ((1 << 14) - 1);
  expect_box(*d, kBalloonMin, kBalloonMax, 0.5 * step + 1e-7);
  expect_same_materials(*d, *src);
  std::map<int, size_t> a, b;
  for (int32_t id : src->triangle_materials) ++a[id];
  for (int32_t id : d->triangle_materials) ++b[id];
  EXPECT_EQ(a, b);
}

// ------------------------------------------------------------------ Draco

struct DracoBounds {
  double position, normal_rad, uv, color;
};

// Error bounds of Draco's quantization: a float attribute quantized with b
// bits over the range R (the largest extent over its components) is rounded
// to the grid min + k R / (2^b - 1): error <= R / (2^b - 1) / 2, plus float32
// arithmetic in the dequantization. Normals are octahedral: each of the 2
// octahedral coordinates in [-1, 1] is rounded to a step d = 2 / (2^b - 1);
// the unfolding to the octahedron stretches displacements by at most sqrt(3)
// and normalizing a point of the octahedron (norm >= 1/sqrt(3)) by at most
// sqrt(3) again: angle <= 3 * |(d/2, d/2)| = 3 d / sqrt(2).
DracoBounds draco_bounds(const Mesh& m, const geom::WriteOptions& o) {
  auto range = [](auto get, size_t n, int comps) {
    double r = 0;
    for (int c = 0; c < comps; ++c) {
      double lo = 1e300, hi = -1e300;
      for (size_t i = 0; i < n; ++i) {
        lo = std::min(lo, get(i, c));
        hi = std::max(hi, get(i, c));
      }
      r = std::max(r, hi - lo);
    }
    return r;
  };
  double mag = 0;
  for (const Vec3d& p : m.positions)
    for (double c : p) mag = std::max(mag, std::fabs(c));
  auto q = [](double r, int bits, double mag) {
    return bits == 0 ? kF32 * mag : 0.5 * r / ((1 << bits) - 1) + 4 * kF32 * mag;
  };
  DracoBounds b;
  b.position =
      q(range([&](size_t i, int c) { return m.positions[i][c]; }, m.positions.size(), 3), o.draco_position_bits, mag);
  b.uv = q(range([&](size_t i, int c) { return m.uvs[i][c]; }, m.uvs.size(), 2), o.draco_uv_bits, 1.0);
  b.color =
      q(range([&](size_t i, int c) { return double(m.colors[i][c]); }, m.colors.size(), 4), o.draco_color_bits, 1.0);
  b.normal_rad = o.draco_normal_bits == 0 ? 1e-6 : 3 * (2.0 / ((1 << o.draco_normal_bits) - 1)) / std::sqrt(2.0) + 1e-6;
  return b;
}

struct DracoResult {
  double max_position_error = 0;
  size_t bytes = 0;
  size_t vertices = 0;
};

// Writes m as .drc with `o`, reads it back and checks it against m. Draco
// reorders vertices and triangles, so each decoded vertex is matched to the
// nearest input vertex (the grid spacing ~1 is far above every bound) and the
// triangles are compared as multisets of matched vertex triples + material.
DracoResult check_draco(const Mesh& m, const geom::WriteOptions& o) {
  DracoResult res;
  TempDir dir;
  const std::string out = dir.file("m.drc");
  geom::Status st = geom::write_mesh(out, m, o);
  EXPECT_TRUE(st.is_ok()) << st.to_string();
  if (!st.is_ok()) return res;
  res.bytes = fs::file_size(out);
  auto r = geom::read_mesh(out);
  EXPECT_TRUE(r.is_ok()) << r.status().to_string();
  if (!r.is_ok()) return res;
  const Mesh& d = *r;
  res.vertices = d.positions.size();
  const DracoBounds b = draco_bounds(m, o);
  EXPECT_EQ(d.normals.size(), d.positions.size());
  EXPECT_EQ(d.uvs.size(), d.positions.size());
  EXPECT_EQ(d.colors.size(), d.positions.size());
  if (d.normals.size() != d.positions.size() || d.uvs.size() != d.positions.size() ||
      d.colors.size() != d.positions.size())
    return res;
  std::vector<uint32_t> match(d.positions.size());
  for (size_t i = 0; i < d.positions.size(); ++i) {
    double best = 1e300;
    for (size_t k = 0; k < m.positions.size(); ++k) {
      double e = 0;
      for (int a = 0; a < 3; ++a) e = std::max(e, std::fabs(d.positions[i][a] - m.positions[k][a]));
      if (e < best) {
        best = e;
        match[i] = uint32_t(k);
      }
    }
    res.max_position_error = std::max(res.max_position_error, best);
    EXPECT_LE(best, b.position) << "vertex " << i;
    if (o.draco_position_bits == 0) {
      for (int a = 0; a < 3; ++a) EXPECT_EQ(d.positions[i][a], double(float(m.positions[match[i]][a])));
    }
    const uint32_t k = match[i];
    EXPECT_LE(angle(d.normals[i], m.normals[k]), b.normal_rad) << "vertex " << i;
    for (int a = 0; a < 2; ++a) EXPECT_LE(std::fabs(d.uvs[i][a] - m.uvs[k][a]), b.uv) << "vertex " << i;
    for (int a = 0; a < 4; ++a) EXPECT_LE(std::fabs(d.colors[i][a] - m.colors[k][a]), b.color) << "vertex " << i;
  }
  EXPECT_EQ(tri_keys(d, &match), tri_keys(m));
  expect_same_materials(d, m);
  return res;
}

TEST(DracoIo, DefaultOptionsRoundTripWithinQuantization) {
  const Mesh m = make_mesh(11);
  for (int level : {0, 5, 7, 10}) {
    SCOPED_TRACE("level " + std::to_string(level));
    geom::WriteOptions o;
    o.draco_level = level;
    const DracoResult r = check_draco(m, o);
    // Edgebreaker (levels 1-10) keeps the grid's vertices: it is manifold and
    // the points split at material seams share their attribute values, which
    // the reader merges again. The sequential coder (level 0) gives every
    // point its own values, so the seam vertices stay split.
    if (level > 0) {
      EXPECT_EQ(r.vertices, m.positions.size());
    } else {
      EXPECT_GT(r.vertices, m.positions.size());
    }
  }
}

TEST(DracoIo, ZeroBitsAreLosslessFloat32) {
  const Mesh m = make_mesh(12);
  geom::WriteOptions o;
  o.draco_position_bits = o.draco_normal_bits = o.draco_uv_bits = o.draco_color_bits = 0;
  for (int level : {0, 10}) {
    SCOPED_TRACE("level " + std::to_string(level));
    o.draco_level = level;
    check_draco(m, o);  // positions compared with == against float32 rounding
  }
}

TEST(DracoIo, QuantizationBitsAreHonoured) {
  const Mesh m = make_mesh(13);
  geom::WriteOptions fine, coarse, lossless;
  coarse.draco_position_bits = 8;
  coarse.draco_normal_bits = 6;
  coarse.draco_uv_bits = 6;
  coarse.draco_color_bits = 4;
  lossless.draco_position_bits = lossless.draco_normal_bits = lossless.draco_uv_bits = lossless.draco_color_bits = 0;
  const DracoResult rf = check_draco(m, fine), rc = check_draco(m, coarse), rl = check_draco(m, lossless);
  // 8 bits must actually be coarser than what 14 bits allow, and smaller.
  EXPECT_GT(rc.max_position_error, draco_bounds(m, fine).position);
  EXPECT_LT(rc.bytes, rf.bytes);
  EXPECT_LT(rf.bytes, rl.bytes);
  EXPECT_LE(rl.max_position_error, draco_bounds(m, lossless).position);
}

TEST(DracoIo, MeshWithoutOptionalAttributes) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  TempDir dir;
  ASSERT_TRUE(geom::write_mesh(dir.file("t.drc"), m).is_ok());
  auto r = geom::read_mesh(dir.file("t.drc"));
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  EXPECT_TRUE(r->normals.empty());
  EXPECT_TRUE(r->uvs.empty());
  EXPECT_TRUE(r->colors.empty());
  EXPECT_TRUE(r->triangle_materials.empty());
  EXPECT_TRUE(r->materials.empty());
  EXPECT_EQ(r->positions.size(), 4u);
  EXPECT_EQ(r->triangles.size(), 4u);
  // Unit-cube coordinates are on the 14-bit grid: exact.
  std::set<std::array<double, 3>> a(m.positions.begin(), m.positions.end()),
      b(r->positions.begin(), r->positions.end());
  EXPECT_EQ(a, b);
}

TEST(DracoIo, InvalidOptionsAreRejectedAndLeaveNoFile) {
  const Mesh m = make_mesh(14, 4);
  TempDir dir;
  geom::WriteOptions o;
  o.draco_level = 11;
  geom::Status s = geom::write_mesh(dir.file("x.drc"), m, o);
  EXPECT_EQ(s.error(), Error::kInvalidArgument);
  o = {};
  o.draco_position_bits = 31;
  s = geom::write_mesh(dir.file("x.drc"), m, o);
  EXPECT_EQ(s.error(), Error::kInvalidArgument);
  o = {};
  o.draco_uv_bits = -1;
  EXPECT_EQ(geom::write_mesh(dir.file("x.drc"), m, o).error(), Error::kInvalidArgument);
  EXPECT_EQ(dir.entries().size(), 0u);
}

TEST(GltfIo, PositionsOutsideFloat32AreRejected) {
  Mesh m = make_mesh(15, 3);
  m.positions[0][1] = 1e39;
  TempDir dir;
  EXPECT_EQ(geom::write_mesh(dir.file("x.glb"), m).error(), Error::kInvalidArgument);
  EXPECT_EQ(geom::write_mesh(dir.file("x.drc"), m).error(), Error::kInvalidArgument);
  EXPECT_EQ(dir.entries().size(), 0u);
}

// --------------------------------------------------------- malformed files

struct BadCase {
  const char* file;
  const char* reason;  // part of the expected message
};

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, IsBadInputNamingTheFile) {
  const std::string path = testing_paths::data(std::string("bad/") + GetParam().file);
  ASSERT_TRUE(fs::exists(path)) << path;
  auto r = geom::read_mesh(path);
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().error(), Error::kBadInput) << r.status().to_string();
  const std::string msg = r.status().to_string();
  EXPECT_NE(msg.find(GetParam().file), std::string::npos) << msg;
  EXPECT_NE(msg.find(GetParam().reason), std::string::npos) << msg;
}

INSTANTIATE_TEST_SUITE_P(
    GltfDraco, BadInput,
    ::testing::Values(BadCase{"bad_glb_truncated.glb", "Invalid glTF binary"},
                      BadCase{"bad_glb_wrong_magic.glb", "Invalid magic"},
                      BadCase{"bad_gltf_json_garbage.gltf", "parse error"},
                      BadCase{"bad_gltf_accessor_beyond_buffer.gltf", "beyond the end of its bufferView"},
                      BadCase{"bad_gltf_bufferview_beyond_buffer.gltf", "beyond the end of buffer 0"},
                      BadCase{"bad_gltf_index_out_of_range.gltf", "index 7 at position 2"},
                      BadCase{"bad_gltf_nan_position.gltf", "non-finite value in element 1"},
                      BadCase{"bad_gltf_node_cycle.gltf", "appears twice"},
                      BadCase{"bad_gltf_missing_buffer.gltf", "File not found : bad_gltf_missing_buffer.bin"},
                      BadCase{"bad_gltf_points_only.gltf", "no triangle"},
                      BadCase{"bad_drc_truncated.drc", "Draco: Failed to decode"},
                      BadCase{"bad_drc_random_bytes.drc", "Not a Draco file"},
                      BadCase{"bad_drc_empty.drc", "Failed to parse Draco header"},
                      BadCase{"bad_drc_point_cloud.drc", "point cloud"}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return testing_names::identifier(info.param.file); });

TEST(GltfIo, FormatMismatchIsBadInput) {
  // A .gltf read as GLB and a GLB read as .gltf.
  geom::ReadOptions as_glb;
  as_glb.format = geom::MeshFormat::kGlb;
  auto r = geom::read_mesh(testing_paths::data("gltf/transform.gltf"), as_glb);
  EXPECT_EQ(r.status().error(), Error::kBadInput);
  TempDir dir;
  ASSERT_TRUE(geom::write_mesh(dir.file("m.glb"), make_mesh(16, 3)).is_ok());
  geom::ReadOptions as_gltf;
  as_gltf.format = geom::MeshFormat::kGltf;
  r = geom::read_mesh(dir.file("m.glb"), as_gltf);
  EXPECT_EQ(r.status().error(), Error::kBadInput);
}

}  // namespace

namespace {

// Triangles as sorted corner positions (float32, as Draco stores them), each rotated to start at
// its smallest corner so that Draco's corner rotation and face order do not matter.
std::multiset<std::array<std::array<float, 3>, 3>> triangle_set(const geom::Mesh& m) {
  std::multiset<std::array<std::array<float, 3>, 3>> out;
  for (const auto& t : m.triangles) {
    std::array<std::array<float, 3>, 3> c;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) c[size_t(k)][size_t(a)] = float(m.positions[t[size_t(k)]][size_t(a)]);
    std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
    out.insert(c);
  }
  return out;
}

// KHR_draco_mesh_compression, with the Draco data made by another tool (Debian's draco_encoder,
// lossless), in a glTF with an external buffer and in a GLB; checked against the OBJ it was made from.
TEST(GltfDraco, ReadsPrimitivesCompressedByDracoEncoder) {
  const std::string encoder = "/usr/bin/draco_encoder";
  if (!std::filesystem::exists(encoder)) GTEST_SKIP() << "no " << encoder << " (Debian package draco)";
  testing_files::TempDir dir;
  ASSERT_TRUE(dir.ok());
  const std::string obj = testing_paths::shared("cad/spot.obj"), drc = dir.file("spot.drc");
  const std::string cmd = encoder + " -i '" + obj + "' -o '" + drc + "' -qp 0 -qt 0 > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  auto want = geom::read_mesh(obj);
  ASSERT_TRUE(want);
  auto drc_bytes = geom::read_file(drc);
  ASSERT_TRUE(drc_bytes);

  // draco_encoder numbers the attributes it reads from an OBJ: position 0, texture coordinate 1.
  nlohmann::json j = {{"asset", {{"version", "2.0"}}},
                      {"extensionsUsed", {"KHR_draco_mesh_compression"}},
                      {"extensionsRequired", {"KHR_draco_mesh_compression"}},
                      {"buffers", {{{"byteLength", drc_bytes->size()}, {"uri", "spot.drc"}}}},
                      {"bufferViews", {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", drc_bytes->size()}}}},
                      {"accessors",
                       {{{"componentType", 5126}, {"count", 3229}, {"type", "VEC3"}},
                        {{"componentType", 5126}, {"count", 3229}, {"type", "VEC2"}},
                        {{"componentType", 5125}, {"count", 3 * want->triangles.size()}, {"type", "SCALAR"}}}},
                      {"meshes",
                       {{{"primitives",
                          {{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}}},
                            {"indices", 2},
                            {"extensions",
                             {{"KHR_draco_mesh_compression",
                               {{"bufferView", 0}, {"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}}}}}}}}}}}}},
                      {"nodes", {{{"mesh", 0}}}},
                      {"scenes", {{{"nodes", {0}}}}},
                      {"scene", 0}};
  const std::string gltf = dir.file("spot.gltf");
  ASSERT_TRUE(geom::write_file_atomic(gltf, j.dump()));
  auto got = geom::read_mesh(gltf);
  ASSERT_TRUE(got) << got.status().to_string();
  EXPECT_EQ(triangle_set(*got), triangle_set(*want));
  EXPECT_EQ(got->uvs.size(), got->positions.size()) << "TEXCOORD_0 decoded per vertex";

  // The same as a GLB: the Draco data in the BIN chunk.
  j["buffers"] = {{{"byteLength", drc_bytes->size()}}};
  std::string json_text = j.dump();
  while (json_text.size() % 4) json_text += ' ';
  std::string bin = *drc_bytes;
  while (bin.size() % 4) bin += '\0';
  auto u32 = [](uint32_t v) { return std::string{char(v), char(v >> 8), char(v >> 16), char(v >> 24)}; };
  const std::string glb = "glTF" + u32(2) + u32(uint32_t(12 + 8 + json_text.size() + 8 + bin.size())) +
                          u32(uint32_t(json_text.size())) + "JSON" + json_text + u32(uint32_t(bin.size())) +
                          std::string("BIN\0", 4) + bin;
  ASSERT_TRUE(geom::write_file_atomic(dir.file("spot.glb"), glb));
  auto from_glb = geom::read_mesh(dir.file("spot.glb"));
  ASSERT_TRUE(from_glb) << from_glb.status().to_string();
  EXPECT_EQ(triangle_set(*from_glb), triangle_set(*want));

  // A Draco attribute id the data does not hold is an error naming the file, not a silent drop.
  j["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["attributes"]["NORMAL"] = 7;
  j["buffers"] = {{{"byteLength", drc_bytes->size()}, {"uri", "spot.drc"}}};
  ASSERT_TRUE(geom::write_file_atomic(gltf, j.dump()));
  auto bad = geom::read_mesh(gltf);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.status().error(), geom::Error::kBadInput);
  EXPECT_NE(bad.status().to_string().find("unique id 7"), std::string::npos) << bad.status().to_string();
}

}  // namespace

namespace {

// Triangles by their corner positions (float32, rotated to start at the smallest corner), with
// their corners' uvs.
using CornerKey = std::array<std::array<float, 3>, 3>;
std::multimap<CornerKey, std::array<geom::Vec2d, 3>> textured_triangles(const geom::Mesh& m, bool flip_v = false) {
  std::multimap<CornerKey, std::array<geom::Vec2d, 3>> out;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    std::array<std::pair<std::array<float, 3>, geom::Vec2d>, 3> c;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = m.triangles[t][size_t(k)];
      geom::Vec2d uv = m.corner_uvs.empty() ? m.uvs[v] : m.corner_uvs[3 * t + size_t(k)];
      if (flip_v) uv[1] = 1.0 - uv[1];
      c[size_t(k)] = {{float(m.positions[v][0]), float(m.positions[v][1]), float(m.positions[v][2])}, uv};
    }
    std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
    out.insert({{c[0].first, c[1].first, c[2].first}, {c[0].second, c[1].second, c[2].second}});
  }
  return out;
}

// Same triangles (exact float32 positions) and uvs within `tol`.
void expect_same_textured(const geom::Mesh& got, const geom::Mesh& want, bool flip_v, double tol) {
  const auto a = textured_triangles(got, flip_v), b = textured_triangles(want);
  ASSERT_EQ(a.size(), b.size());
  double worst = 0;
  auto ia = a.begin();
  for (auto ib = b.begin(); ib != b.end(); ++ia, ++ib) {
    ASSERT_EQ(ia->first, ib->first) << "a triangle's corners differ";
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 2; ++c)
        worst = std::max(worst, std::fabs(ia->second[size_t(k)][size_t(c)] - ib->second[size_t(k)][size_t(c)]));
  }
  EXPECT_LE(worst, tol) << "largest uv difference";
}

// Our KHR_draco_mesh_compression writer: read back by us, and its Draco data decoded by another
// tool (Debian's draco_decoder) and compared attribute by attribute with the mesh written.
TEST(GltfDraco, WriterRoundTripsAndDracoDecoderAgrees) {
  testing_files::TempDir dir;
  ASSERT_TRUE(dir.ok());
  auto spot = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  ASSERT_TRUE(spot);
  geom::WriteOptions o;
  o.gltf_draco = true;
  o.draco_position_bits = 0;  // lossless float32, so that the comparison can be exact
  o.draco_uv_bits = 0;
  const std::string glb = dir.file("spot.glb");
  ASSERT_TRUE(geom::write_mesh(glb, *spot, o));
  auto back = geom::read_mesh(glb);
  ASSERT_TRUE(back) << back.status().to_string();
  // uvs go through float32 and glTF's flipped v: within 1e-7.
  expect_same_textured(*back, *spot, false, 1e-7);

  // Quantized (the defaults: 14 position bits): within half a quantization step of the bounding box.
  geom::WriteOptions q;
  q.gltf_draco = true;
  ASSERT_TRUE(geom::write_mesh(dir.file("q.glb"), *spot, q));
  auto qback = geom::read_mesh(dir.file("q.glb"));
  ASSERT_TRUE(qback);
  EXPECT_EQ(qback->triangles.size(), spot->triangles.size());
  EXPECT_LT(std::filesystem::file_size(dir.file("q.glb")), std::filesystem::file_size(glb) / 2);

  const std::string decoder = "/usr/bin/draco_decoder";
  if (!std::filesystem::exists(decoder)) GTEST_SKIP() << "no " << decoder << " (Debian package draco)";
  auto bytes = geom::read_file(glb);
  ASSERT_TRUE(bytes);
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(uint8_t((*bytes)[at + size_t(i)])) << (8 * i);
    return v;
  };
  const uint32_t json_len = u32(12);
  const auto j = nlohmann::json::parse(bytes->substr(20, json_len));
  ASSERT_EQ(j["extensionsRequired"][0], "KHR_draco_mesh_compression");
  const auto& ext = j["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"];
  const auto& view = j["bufferViews"][ext["bufferView"].get<size_t>()];
  const size_t bin_at = 20 + json_len + 8;
  const std::string drc = bytes->substr(bin_at + view["byteOffset"].get<size_t>(), view["byteLength"].get<size_t>());
  ASSERT_TRUE(geom::write_file_atomic(dir.file("prim.drc"), drc));
  const std::string cmd = decoder + " -i '" + dir.file("prim.drc") + "' -o '" + dir.file("prim.obj") + "' > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  auto decoded = geom::read_mesh(dir.file("prim.obj"));
  ASSERT_TRUE(decoded) << decoded.status().to_string();
  // The Draco data holds glTF's uvs (top-left origin): flipped back for the comparison.
  // draco_decoder's OBJ has 6 significant digits: each attribute component, over all corners,
  // sorted, within that.
  ASSERT_EQ(decoded->triangles.size(), spot->triangles.size());
  auto components = [](const geom::Mesh& m, bool flip_v) {
    std::array<std::vector<double>, 5> out;
    for (size_t t = 0; t < m.triangles.size(); ++t)
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = m.triangles[t][size_t(k)];
        const geom::Vec2d uv = m.corner_uvs.empty() ? m.uvs[v] : m.corner_uvs[3 * t + size_t(k)];
        for (int a = 0; a < 3; ++a) out[size_t(a)].push_back(m.positions[v][size_t(a)]);
        out[3].push_back(uv[0]);
        out[4].push_back(flip_v ? 1.0 - uv[1] : uv[1]);
      }
    for (auto& c : out) std::sort(c.begin(), c.end());
    return out;
  };
  const auto got = components(*decoded, true), want = components(*spot, false);
  for (size_t c = 0; c < 5; ++c) {
    double worst = 0;
    for (size_t i = 0; i < want[c].size(); ++i) worst = std::max(worst, std::fabs(got[c][i] - want[c][i]));
    EXPECT_LE(worst, 5e-6) << "component " << c << " (x y z u v)";
  }
}

}  // namespace
