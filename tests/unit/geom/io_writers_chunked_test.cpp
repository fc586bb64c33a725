// The mesh writers encode their records in chunks on threads: a mesh large
// enough for many chunks, with material changes at chunk starts, written in
// every format and read back (the readers are the independent reference), and
// the bytes compared between one thread and all.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <random>
#include <string>

#include "geom/file_util.h"
#include "geom/io.h"
#include "test_files.h"

namespace {

// Float-valued positions (STL and glTF store floats), 400k triangles over 200k vertices (more than
// one 4 MiB streamed chunk of binary PLY vertices and faces), materials that change at random
// triangles and at every multiple of 2^15 (the text chunk size), and faces without one first.
geom::Mesh big_mesh() {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-100.f, 100.f);
  geom::Mesh m;
  const size_t nv = 200003, nt = 400011;
  for (size_t i = 0; i < nv; ++i) m.positions.push_back({double(u(rng)), double(u(rng)), double(u(rng))});
  for (size_t t = 0; t < nt; ++t) {
    uint32_t a = uint32_t(rng() % nv), b = uint32_t(rng() % nv), c = uint32_t(rng() % nv);
    while (b == a) b = uint32_t(rng() % nv);
    while (c == a || c == b) c = uint32_t(rng() % nv);
    m.triangles.push_back({a, b, c});
  }
  m.materials = {{"red", {1, 0, 0, 1}, ""}, {"green", {0, 1, 0, 1}, ""}, {"blue", {0, 0, 1, 1}, ""}};
  // No material on the first 40,000 faces (across the first chunk's end; OBJ can say "none" only
  // before its first usemtl), then changes.
  int32_t cur = -1;
  for (size_t t = 0; t < nt; ++t) {
    if (t >= 40000 && (t == 40000 || t % 32768 == 0 || rng() % 5000 == 0)) cur = (cur + 1) % 3;
    m.triangle_materials.push_back(cur);
  }
  return m;
}

std::string write_bytes(const geom::Mesh& m, const std::string& path, bool binary, int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
  geom::WriteOptions o;
  o.binary = binary;
  EXPECT_TRUE(geom::write_mesh(path, m, o).is_ok()) << path;
  auto bytes = geom::read_file(path);
  return bytes ? *bytes : std::string();
}

TEST(ChunkedWriters, EveryFormatReadsBackTheMeshAndHasTheSameBytesOnOneThread) {
  const geom::Mesh m = big_mesh();
  testing_files::TempDir dir;
  struct Case {
    const char* name;
    bool binary, materials;
  };
  for (const Case& c : {Case{"m.obj", false, true}, Case{"m.glb", true, true}, Case{"m.gltf", true, true},
                        Case{"m.ply", true, false}, Case{"a.ply", false, false}, Case{"m.off", false, false},
                        Case{"m.stl", true, false}, Case{"a.stl", false, false}}) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.file(c.name);
    const std::string all = write_bytes(m, path, c.binary, 2);
    const std::string one = write_bytes(m, path, c.binary, 1);
    EXPECT_TRUE(all == one) << "bytes differ between 1 and 2 threads";
    auto r = geom::read_mesh(path);
    ASSERT_TRUE(r.is_ok()) << r.status().to_string();
    if (std::string(c.name).find(".stl") != std::string::npos) {
      // STL welds by position: the same triangles as corner positions.
      ASSERT_EQ(r->triangles.size(), m.triangles.size());
      for (size_t t = 0; t < m.triangles.size(); t += 997)
        for (int k = 0; k < 3; ++k) EXPECT_EQ(r->positions[r->triangles[t][k]], m.positions[m.triangles[t][k]]);
      continue;
    }
    EXPECT_EQ(r->positions, m.positions);
    if (!c.materials) {
      EXPECT_EQ(r->triangles, m.triangles);
      continue;
    }
    // glTF groups triangles by material (one primitive each): compare as (material, triangle) multisets
    // of positions; OBJ keeps the order.
    ASSERT_EQ(r->triangles.size(), m.triangles.size());
    ASSERT_EQ(r->triangle_materials.size(), m.triangles.size());
    auto key = [](const geom::Mesh& x, size_t t) {
      const int32_t id = x.triangle_materials[t];
      const std::string name = id >= 0 && size_t(id) < x.materials.size() ? x.materials[size_t(id)].name : "none";
      return name + "/" + std::to_string(x.triangles[t][0]) + "/" + std::to_string(x.triangles[t][1]) + "/" +
             std::to_string(x.triangles[t][2]);
    };
    std::vector<std::string> want, got;
    for (size_t t = 0; t < m.triangles.size(); ++t) want.push_back(key(m, t)), got.push_back(key(*r, t));
    if (std::string(c.name) != "m.obj") {
      std::sort(want.begin(), want.end());
      std::sort(got.begin(), got.end());
    }
    EXPECT_TRUE(want == got) << "triangles or their materials changed";
  }
}

}  // namespace
