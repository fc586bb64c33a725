// EXT_meshopt_compression glTF as gltfpack writes it (tests/data/meshopt,
// made by Debian's gltfpack 0.18 from meshes of shared/data): every triangle,
// position, uv and normal against the source mesh within the quantization
// step gltfpack used; the compressed data against gltfpack's own uncompressed
// fallback copy, bit for bit; broken compressed data refused by name.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geom/io.h"
#include "geom/vec.h"
#include "test_files.h"
#include "test_paths.h"

namespace {

using geom::Mesh;
using geom::Vec2d;
using geom::Vec3d;
using json = nlohmann::json;

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

double extent(const Mesh& m) {
  Vec3d lo = m.positions[0], hi = m.positions[0];
  for (const Vec3d& p : m.positions)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  return std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
}

// For each triangle of `out`, the triangle of `src` with the same three positions (within `tol`, in the
// same cyclic order: gltfpack may rotate a triangle's corners, never flip it) and the rotation: corner k
// of out is corner (k + rot) % 3 of the match. Positions are matched by brute force.
struct Match {
  size_t tri;
  int rot;
};
std::vector<Match> match_triangles(const Mesh& src, const Mesh& out, double tol) {
  std::vector<Vec3d> classes;  // distinct source positions
  std::vector<int> src_class(src.positions.size());
  std::map<std::array<double, 3>, int> seen;
  for (size_t i = 0; i < src.positions.size(); ++i) {
    const auto& p = src.positions[i];
    auto [it, fresh] = seen.emplace(std::array<double, 3>{p[0], p[1], p[2]}, int(classes.size()));
    if (fresh) classes.push_back(p);
    src_class[i] = it->second;
  }
  std::vector<int> out_class(out.positions.size(), -1);
  for (size_t i = 0; i < out.positions.size(); ++i) {
    double best = 1e300;
    for (size_t c = 0; c < classes.size(); ++c) {
      const double d = geom::dist(out.positions[i], classes[c]);
      if (d < best) best = d, out_class[i] = int(c);
    }
    EXPECT_LE(best, tol) << "output vertex " << i << " is " << best << " from every source position";
  }
  auto canonical = [](std::array<int, 3> t, int* rot) {
    const int m = int(std::min_element(t.begin(), t.end()) - t.begin());
    *rot = m;
    return std::array<int, 3>{t[size_t(m)], t[size_t(m + 1) % 3], t[size_t(m + 2) % 3]};
  };
  std::multimap<std::array<int, 3>, std::pair<size_t, int>> by_key;
  for (size_t t = 0; t < src.triangles.size(); ++t) {
    int rot;
    const auto& tr = src.triangles[t];
    by_key.emplace(canonical({src_class[tr[0]], src_class[tr[1]], src_class[tr[2]]}, &rot), std::make_pair(t, rot));
  }
  std::vector<Match> matches;
  for (size_t t = 0; t < out.triangles.size(); ++t) {
    int rot;
    const auto& tr = out.triangles[t];
    auto it = by_key.find(canonical({out_class[tr[0]], out_class[tr[1]], out_class[tr[2]]}, &rot));
    if (it == by_key.end()) {
      ADD_FAILURE() << "output triangle " << t << " matches no source triangle";
      return {};
    }
    // out corner rot is the canonical first corner, source corner it->second.second too.
    matches.push_back({it->second.first, (it->second.second - rot + 3) % 3});
    by_key.erase(it);  // each source triangle once
  }
  EXPECT_TRUE(by_key.empty()) << by_key.size() << " source triangles have no output triangle";
  return matches;
}

TEST(GltfMeshopt, GltfpackQuantizedPositionsAndTrianglesMatchTheSourceObj) {
  auto src = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  ASSERT_TRUE(bool(src)) << src.status().message();
  auto out = geom::read_mesh(testing_paths::data("meshopt/spot_c.glb"));
  ASSERT_TRUE(bool(out)) << out.status().message();
  ASSERT_EQ(out->num_triangles(), src->num_triangles());
  // 14-bit positions over the largest extent, dequantized by the node's scale: half a step per axis.
  const double tol = extent(*src) / 16383 * std::sqrt(3.0);
  const auto m = match_triangles(*src, *out, tol);
  EXPECT_EQ(m.size(), src->num_triangles());
}

// Per output vertex: among the source vertices at its position (within `pos_tol`; foliage cards put
// several vertices with different uvs and normals at one position), the closest uv and normal must be
// within the bounds. A wrong dequantization (no texture transform, no octahedral filter) misses them all.
void expect_vertex_attributes(const Mesh& src, const Mesh& out, double pos_tol, double uv_tol, double normal_cos) {
  ASSERT_EQ(out.uvs.size(), out.positions.size());
  ASSERT_EQ(out.normals.size(), out.positions.size());
  double worst_uv = 0, worst_cos = 1;
  for (size_t o = 0; o < out.positions.size(); ++o) {
    double best_uv = 1e300, best_cos = -2;
    for (size_t s = 0; s < src.positions.size(); ++s) {
      if (geom::dist(out.positions[o], src.positions[s]) > pos_tol) continue;
      const double du = std::max(std::abs(out.uvs[o][0] - src.uvs[s][0]), std::abs(out.uvs[o][1] - src.uvs[s][1]));
      const double c = geom::dot(out.normals[o], src.normals[s]);
      if (du <= uv_tol && c >= normal_cos) {
        best_uv = du, best_cos = c;
        break;
      }
      if (du < best_uv) best_uv = du, best_cos = c;
    }
    worst_uv = std::max(worst_uv, best_uv);
    worst_cos = std::min(worst_cos, best_cos);
  }
  EXPECT_LE(worst_uv, uv_tol);
  EXPECT_GE(worst_cos, normal_cos);
}

TEST(GltfMeshopt, GltfpackOctahedralNormalsAndTransformedUvsMatchTheSourceGltf) {
  auto src = geom::read_mesh(testing_paths::shared("scenes/smallpine/scene.gltf"));
  ASSERT_TRUE(bool(src)) << src.status().message();
  ASSERT_EQ(src->uvs.size(), src->positions.size());
  for (const char* name : {"meshopt/pine_cc.glb", "meshopt/pine_cf.gltf"}) {
    SCOPED_TRACE(name);
    auto out = geom::read_mesh(testing_paths::data(name));
    ASSERT_TRUE(bool(out)) << out.status().message();
    ASSERT_EQ(out->num_triangles(), src->num_triangles());
    ASSERT_EQ(out->materials.size(), src->materials.size());
    const double pos_tol = extent(*src) / 16383 * std::sqrt(3.0);
    const auto m = match_triangles(*src, *out, pos_tol);
    ASSERT_EQ(m.size(), src->num_triangles());
    for (size_t t = 0; t < m.size(); ++t)
      ASSERT_EQ(out->triangle_materials[t], src->triangle_materials[m[t].tri]) << "triangle " << t;
    // 12-bit uvs over each material's uv range (gltfpack's KHR_texture_transform scales reach 151), and
    // 8-bit octahedral normals (at most ~1.3 degrees off).
    double uv_range = 0;
    for (const Vec2d& uv : src->uvs) uv_range = std::max({uv_range, std::abs(uv[0]), std::abs(uv[1])});
    expect_vertex_attributes(*src, *out, pos_tol, 2 * uv_range / 4095, std::cos(2.0 * M_PI / 180));
  }
}

// gltfpack -cf writes the data twice: compressed, and plain in the fallback buffer that a reader
// without the extension uses. Dropping the extension from every bufferView makes our reader take the
// fallback; the two meshes must be the same bits (triangles up to the rotation the codec may apply).
TEST(GltfMeshopt, DecodedDataEqualsGltfpacksUncompressedFallback) {
  testing_files::TempDir dir;
  ASSERT_TRUE(dir.ok());
  json doc = json::parse(slurp(testing_paths::data("meshopt/pine_cf.gltf")));
  int dropped = 0;
  for (json& v : doc["bufferViews"])
    if (v.contains("extensions") && v["extensions"].contains("EXT_meshopt_compression")) {
      v.erase("extensions");
      ++dropped;
    }
  ASSERT_GT(dropped, 0);
  doc["extensionsUsed"].erase(
      std::remove(doc["extensionsUsed"].begin(), doc["extensionsUsed"].end(), json("EXT_meshopt_compression")),
      doc["extensionsUsed"].end());
  for (const char* f : {"pine_cf.bin", "pine_cf.fallback.bin"}) {
    std::ofstream(dir.file(f), std::ios::binary) << slurp(testing_paths::data(std::string("meshopt/") + f));
  }
  std::ofstream(dir.file("plain.gltf")) << doc.dump();
  auto plain = geom::read_mesh(dir.file("plain.gltf"));
  ASSERT_TRUE(bool(plain)) << plain.status().message();
  auto decoded = geom::read_mesh(testing_paths::data("meshopt/pine_cf.gltf"));
  ASSERT_TRUE(bool(decoded)) << decoded.status().message();
  ASSERT_EQ(decoded->num_triangles(), plain->num_triangles());
  // meshoptimizer's index codec may rotate a triangle's corners (never flip it): same cyclic order.
  auto rotated_min_first = [](geom::Tri t) {
    while (t[0] > t[1] || t[0] > t[2]) t = {t[1], t[2], t[0]};
    return t;
  };
  size_t rotated = 0;
  for (size_t t = 0; t < plain->num_triangles(); ++t) {
    ASSERT_EQ(rotated_min_first(decoded->triangles[t]), rotated_min_first(plain->triangles[t])) << "triangle " << t;
    rotated += decoded->triangles[t] != plain->triangles[t];
  }
  EXPECT_GT(rotated, 0u);  // the codec did rotate some: the comparison above is not vacuous
  ASSERT_EQ(decoded->positions.size(), plain->positions.size());
  EXPECT_EQ(0,
            std::memcmp(decoded->positions.data(), plain->positions.data(), plain->positions.size() * sizeof(Vec3d)));
  ASSERT_EQ(decoded->normals.size(), plain->normals.size());
  EXPECT_EQ(0, std::memcmp(decoded->normals.data(), plain->normals.data(), plain->normals.size() * sizeof(Vec3d)));
  ASSERT_EQ(decoded->uvs.size(), plain->uvs.size());
  EXPECT_EQ(0, std::memcmp(decoded->uvs.data(), plain->uvs.data(), plain->uvs.size() * sizeof(Vec2d)));
}

// The GLB's JSON chunk and the byte offset of its BIN chunk's data.
std::pair<json, size_t> glb_json(const std::string& glb) {
  uint32_t len;
  std::memcpy(&len, glb.data() + 12, 4);
  return {json::parse(glb.substr(20, len)), 20 + size_t((len + 3) & ~3u) + 8};
}

TEST(GltfMeshopt, BrokenCompressedDataIsRefusedNamingTheBufferView) {
  const std::string glb = slurp(testing_paths::data("meshopt/spot_c.glb"));
  auto [doc, bin] = glb_json(glb);
  const json& e = doc["bufferViews"][1]["extensions"]["EXT_meshopt_compression"];
  ASSERT_EQ(e["mode"], "TRIANGLES");
  testing_files::TempDir dir;
  ASSERT_TRUE(dir.ok());
  {
    std::string bad = glb;
    bad[bin + e["byteOffset"].get<size_t>()] ^= 0x5a;  // the index codec's header byte
    std::ofstream(dir.file("header.glb"), std::ios::binary) << bad;
    auto r = geom::read_mesh(dir.file("header.glb"));
    ASSERT_FALSE(bool(r));
    EXPECT_EQ(r.status().error(), geom::Error::kBadInput);
    EXPECT_NE(r.status().message().find("bufferView 1"), std::string::npos) << r.status().message();
  }
  {
    // The compressed range reaching past the BIN chunk.
    json d = doc;
    d["bufferViews"][1]["extensions"]["EXT_meshopt_compression"]["byteLength"] = 1 << 20;
    std::string js = d.dump();
    while (js.size() % 4) js += ' ';
    std::string out = glb.substr(0, 12);
    const uint32_t jl = uint32_t(js.size());
    out.append(reinterpret_cast<const char*>(&jl), 4);
    out += "JSON" + js + glb.substr(bin - 8);
    const uint32_t total = uint32_t(out.size());
    std::memcpy(out.data() + 8, &total, 4);
    std::ofstream(dir.file("range.glb"), std::ios::binary) << out;
    auto r = geom::read_mesh(dir.file("range.glb"));
    ASSERT_FALSE(bool(r));
    EXPECT_EQ(r.status().error(), geom::Error::kBadInput);
    EXPECT_NE(r.status().message().find("lie beyond buffer 0"), std::string::npos) << r.status().message();
  }
}

}  // namespace
