// The parallel reader of plain OFF bodies against the line-by-line one:
// identical meshes on the real OFF files and on generated bodies (blank lines,
// CR, '+' signs, trailing values and lines); bodies it does not take (comments,
// polygons, malformed values, prefixed keywords) go to the line reader, whose
// meshes and error messages stay those of the file.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "geom/file_util.h"
#include "internal/formats.h"
#include "test_paths.h"

namespace {

// Returns whether the parallel reader took the body at every chunk size; the meshes (or the
// errors) must equal the line reader's in every case.
bool expect_same(const std::string& bytes, const std::string& what) {
  auto slow = geom::detail::parse_off(bytes, what, 0);
  bool all_parallel = true;
  for (size_t chunk : {size_t(1) << 20, size_t(333), size_t(16), size_t(1)}) {
    bool parallel = false;
    auto fast = geom::detail::parse_off(bytes, what, chunk, &parallel);
    all_parallel &= parallel;
    const std::string at = what + " (chunk " + std::to_string(chunk) + ")";
    EXPECT_EQ(fast.is_ok(), slow.is_ok()) << at;
    if (!fast.is_ok() || !slow.is_ok()) {
      if (!fast.is_ok() && !slow.is_ok()) EXPECT_EQ(fast.status().message(), slow.status().message()) << at;
      continue;
    }
    EXPECT_EQ(fast->positions, slow->positions) << at;
    EXPECT_EQ(fast->triangles, slow->triangles) << at;
    EXPECT_EQ(fast->normals, slow->normals) << at;
    EXPECT_EQ(fast->colors, slow->colors) << at;
    EXPECT_EQ(fast->uvs, slow->uvs) << at;
  }
  return all_parallel;
}

TEST(OffParallel, EqualsTheLineReaderOnRealFiles) {
  for (const char* f : {"scans/bunny-closed.off"}) {
    auto bytes = geom::read_file(testing_paths::shared(f));
    ASSERT_TRUE(bytes.is_ok()) << f;
    EXPECT_TRUE(expect_same(*bytes, f)) << f << " was not read in parallel";
  }
}

TEST(OffParallel, EqualsTheLineReaderOnGeneratedBodies) {
  std::mt19937 rng(5);
  auto real = [&] { return std::to_string(std::uniform_real_distribution<double>(-3, 3)(rng)); };
  for (int file = 0; file < 30; ++file) {
    const int nv = 20 + int(rng() % 200), nf = 10 + int(rng() % 300);
    std::string s = file % 3 == 0 ? "OFF " + std::to_string(nv) + " " + std::to_string(nf) + "\n"
                                  : "OFF\n" + std::to_string(nv) + " " + std::to_string(nf) + " 0\n";
    for (int i = 0; i < nv; ++i) {
      s += (rng() % 5 == 0 ? "  +" : "") + real() + "\t" + real() + " " + real();
      if (file % 4 == 0) s += " 0.25 7";  // extra values on a plain OFF vertex line: ignored
      s += rng() % 7 == 0 ? " \r\n" : "\n";
      if (rng() % 13 == 0) s += "\n   \n";  // blank lines
    }
    for (int f = 0; f < nf; ++f) {
      s += "3";
      for (int k = 0; k < 3; ++k) s += " " + std::to_string(rng() % unsigned(nv));
      if (file % 5 == 0) s += " 255 0 0";  // a face colour
      s += "\n";
    }
    if (file % 6 == 0) s += "trailing words the line reader ignores\n";
    EXPECT_TRUE(expect_same(s, "generated " + std::to_string(file))) << file;
  }
}

TEST(OffParallel, BodiesItRefusesKeepTheLineReadersMeshesAndMessages) {
  const std::string head = "OFF\n3 1 0\n";
  for (const char* body : {"0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",    // index out of range
                           "0 0 0\n1 0 0\n0 1 0\n3 0 1\n",      // a missing index
                           "0 0 0\n1 0 0\n0 1 0\n4 0 1 2 2\n",  // a polygon (triangulated by the line reader)
                           "0 0 0\n1 0 0\n0 1 0\n2 0 1\n",      // two corners
                           "0 0 0\n1 0 0\n0 1 0\n3.0 0 1 2\n",  // not an integer count
                           "0 0 0\n1 0 0\n0 1 0\n",             // a face missing
                           "0 0 x\n1 0 0\n0 1 0\n3 0 1 2\n",    // not a number
                           "0 0 nan\n1 0 0\n0 1 0\n3 0 1 2\n",  // not finite
                           "0 0\n1 0 0\n0 1 0\n3 0 1 2\n",      // a value missing
                           "0 0 0 # a comment\n1 0 0\n0 1 0\n3 0 1 2\n"}) {
    EXPECT_FALSE(expect_same(head + body, body)) << body;
  }
  // Prefixed keywords stay with the line reader.
  EXPECT_FALSE(expect_same("COFF\n3 1 0\n0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n", "COFF"));
}

}  // namespace
