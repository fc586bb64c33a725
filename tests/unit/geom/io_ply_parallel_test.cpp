// The parallel reader of ascii PLY bodies against the record-by-record one:
// identical meshes (positions, normals, colours, triangles) on the real
// ascii PLY files and on generated ones with every element order and extra
// properties; bodies it does not read, or reads differently, go to the
// record reader, whose error messages stay those of the file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "geom/file_util.h"
#include "geom/io.h"
#include "internal/formats.h"
#include "test_files.h"
#include "test_paths.h"

namespace {

void compare(const geom::Result<geom::Mesh>& fast, const geom::Result<geom::Mesh>& slow,
             const std::vector<geom::Warning>& w1, const std::vector<geom::Warning>& w2, const std::string& what) {
  ASSERT_EQ(fast.is_ok(), slow.is_ok()) << what << ": " << (fast ? slow.status() : fast.status()).message();
  if (!slow) {
    EXPECT_EQ(fast.status().message(), slow.status().message()) << what;
    return;
  }
  EXPECT_EQ(fast->positions, slow->positions) << what;
  EXPECT_EQ(fast->triangles, slow->triangles) << what;
  EXPECT_EQ(fast->normals, slow->normals) << what;
  EXPECT_EQ(fast->colors, slow->colors) << what;
  EXPECT_EQ(fast->uvs, slow->uvs) << what;
  EXPECT_EQ(w1.size(), w2.size()) << what;
}

// Returns whether the parallel reader took the body (at every chunk size).
bool expect_same(const std::string& bytes, const std::string& what) {
  std::vector<geom::Warning> w2;
  auto slow = geom::detail::parse_ply(bytes, what, w2, 0);
  bool all_parallel = true;
  for (size_t chunk : {size_t(1) << 20, size_t(333), size_t(16), size_t(1)}) {
    std::vector<geom::Warning> w1;
    bool parallel = false;
    auto fast = geom::detail::parse_ply(bytes, what, w1, chunk, &parallel);
    all_parallel &= parallel;
    compare(fast, slow, w1, w2, what + " (chunk " + std::to_string(chunk) + ")");
  }
  return all_parallel;
}

TEST(PlyParallelAscii, EqualsTheRecordReaderOnRealFiles) {
  for (const char* f : {"scans/dragon_vrip_res2.ply", "scans/dragon_vrip_res3.ply", "scans/dragon_vrip_res4.ply",
                        "broken/bunny-trimesh.ply"}) {
    auto bytes = geom::read_file(testing_paths::shared(f));
    ASSERT_TRUE(bytes.is_ok()) << f;
    EXPECT_TRUE(expect_same(*bytes, f)) << f << " was not read in parallel";
  }
}

TEST(PlyParallelAscii, EqualsTheRecordReaderOnGeneratedBodies) {
  std::mt19937 rng(11);
  auto real = [&] { return std::to_string(std::uniform_real_distribution<double>(-3, 3)(rng)); };
  for (int file = 0; file < 30; ++file) {
    const int nv = 20 + int(rng() % 200), nf = 10 + int(rng() % 300);
    const bool normals = file % 2, colors = file % 3 == 0, extra = file % 4 == 0, faces_first = file % 5 == 0;
    std::string vh = "element vertex " + std::to_string(nv) + "\nproperty float x\nproperty double y\n" +
                     (extra ? "property int flags\n" : "") + "property float z\n" +
                     (normals ? "property float nx\nproperty float ny\nproperty float nz\n" : "") +
                     (colors ? "property uchar red\nproperty uchar green\nproperty uchar blue\n" : "");
    std::string fh = "element face " + std::to_string(nf) + "\nproperty list uchar int vertex_indices\n" +
                     (extra ? "property float quality\n" : "");
    std::string oh = extra ? "element marker 2\nproperty int id\n" : "";
    std::string ply =
        "ply\nformat ascii 1.0\ncomment generated\n" + (faces_first ? fh + vh : vh + fh) + oh + "end_header\n";
    std::string vb, fb;
    for (int i = 0; i < nv; ++i) {
      vb += real() + " " + (rng() % 5 == 0 ? "+" : "") + real();
      if (extra) vb += " " + std::to_string(int(rng() % 7) - 3);
      vb += " " + real();
      if (normals) vb += " " + real() + " " + real() + " " + real();
      if (colors) vb += " " + std::to_string(rng() % 256) + " " + std::to_string(rng() % 256) + " 17";
      vb += rng() % 7 == 0 ? " \r\n" : "\n";
      if (rng() % 13 == 0) vb += "\n";  // a blank line
    }
    for (int f = 0; f < nf; ++f) {
      const int n = rng() % 4 == 0 ? 4 + int(rng() % 3) : 3;
      fb += std::to_string(n);
      for (int k = 0; k < n; ++k) fb += " " + std::to_string(rng() % unsigned(nv));
      if (extra) fb += " 0.5";
      fb += "\n";
    }
    ply += (faces_first ? fb + vb : vb + fb) + (extra ? "1\n2\n" : "");
    EXPECT_TRUE(expect_same(ply, "generated " + std::to_string(file))) << file;
  }
}

TEST(PlyParallelAscii, BodiesItRefusesKeepTheRecordReadersMessages) {
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty "
      "float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  for (const char* body : {"0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",         // index out of range
                           "0 0 0\n1 0 0\n0 1 0\n3 0 1\n",           // a missing index
                           "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 7\n",       // a value too many
                           "0 0 0\n1 0 0\n0 1 0\n2 0 1\n",           // two corners
                           "0 0 0\n1 0 0\n0 1 0\n3.0 0 1 2\n",       // "3.0": read by the record reader
                           "0 0 0\n1 0 0\n0 1 0\n",                  // a record missing
                           "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n1 2 3\n",  // one too many
                           "0 0 x\n1 0 0\n0 1 0\n3 0 1 2\n",         // not a number
                           "0 0 nan\n1 0 0\n0 1 0\n3 0 1 2\n",       // not finite
                           "0 0 1e39\n1 0 0\n0 1 0\n3 0 1 2\n"}) {   // not a float32
    EXPECT_FALSE(expect_same(head + body, body)) << body;
  }
  std::vector<geom::Warning> w;
  auto integral = geom::detail::parse_ply(head + "0 0 0\n1 0 0\n0 1 0\n3.0 0 1 2\n", "x.ply", w);
  ASSERT_TRUE(integral.is_ok()) << integral.status().message();
  EXPECT_EQ(integral->triangles.size(), 1u);
}

// Binary bodies: vertices and all-triangle face elements are decoded on threads. The same mesh
// written binary and ascii (our writer, doubles round-trip in both) reads back the same through
// the two readers; among several bad records the first is the one reported.
TEST(PlyParallelBinary, EqualsTheAsciiReaderAndReportsTheFirstBadRecord) {
  auto mesh = geom::read_mesh(testing_paths::shared("scans/bunny-closed.off"));
  ASSERT_TRUE(mesh.is_ok());
  // Written through write_mesh (the binary body is streamed to the file, not held by encode_ply).
  testing_files::TempDir dir;
  geom::WriteOptions bin, txt;
  txt.binary = false;
  ASSERT_TRUE(geom::write_mesh(dir.file("b.ply"), *mesh, bin).is_ok());
  ASSERT_TRUE(geom::write_mesh(dir.file("t.ply"), *mesh, txt).is_ok());
  auto b = geom::read_file(dir.file("b.ply")), t = geom::read_file(dir.file("t.ply"));
  ASSERT_TRUE(b.is_ok() && t.is_ok());
  std::vector<geom::Warning> w;
  auto fb = geom::detail::parse_ply(*b, "b.ply", w), ft = geom::detail::parse_ply(*t, "t.ply", w, 0);
  ASSERT_TRUE(fb.is_ok() && ft.is_ok());
  EXPECT_EQ(fb->positions, ft->positions);
  EXPECT_EQ(fb->triangles, ft->triangles);
  EXPECT_EQ(fb->positions, mesh->positions);
  EXPECT_EQ(fb->triangles, mesh->triangles);
  // Our binary layout: 3 doubles per vertex, then per face a uchar 3 and 3 int32.
  const size_t body = b->find("end_header\n") + 11, nv = mesh->positions.size();
  auto with = [&](auto&& edit) {
    std::string x = *b;
    edit(x);
    std::vector<geom::Warning> w2;
    return geom::detail::parse_ply(x, "x.ply", w2);
  };
  auto bad_faces = with([&](std::string& x) {
    for (size_t f : {40000u, 30000u, 60000u}) {
      const int32_t big = int32_t(nv + f);
      std::memcpy(&x[body + 24 * nv + 13 * f + 1 + 4], &big, 4);
    }
  });
  ASSERT_FALSE(bad_faces.is_ok());
  EXPECT_NE(bad_faces.status().message().find("face 30000 uses vertex " + std::to_string(nv + 30000)),
            std::string::npos)
      << bad_faces.status().message();
  auto bad_vertices = with([&](std::string& x) {
    const double nan = std::nan("");
    for (size_t v : {25000u, 20000u, 30000u}) std::memcpy(&x[body + 24 * v + 8], &nan, 8);
  });
  ASSERT_FALSE(bad_vertices.is_ok());
  EXPECT_NE(bad_vertices.status().message().find("vertex 20000 has a non-finite coordinate"), std::string::npos)
      << bad_vertices.status().message();
}

}  // namespace
