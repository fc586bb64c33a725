// The parallel OBJ reader against the line-by-line one, part by part, on the
// real OBJ files of shared/data and tests/data and on generated files that
// put every statement kind next to a chunk boundary (chunks of a few bytes);
// files it must give up on are handed back (nullopt), and parse_obj then
// reports the line reader's error.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "geom/file_util.h"
#include "internal/formats.h"
#include "internal/obj_parts.h"
#include "test_paths.h"

namespace {

using geom::detail::ObjParts;

void expect_same_parts(const ObjParts& fast, const ObjParts& lines, const std::string& what) {
  EXPECT_EQ(fast.m.positions, lines.m.positions) << what;
  ASSERT_EQ(fast.m.triangles.size(), lines.m.triangles.size()) << what;
  for (size_t t = 0; t < lines.m.triangles.size(); ++t)
    ASSERT_EQ(fast.m.triangles[t], lines.m.triangles[t]) << what << " triangle " << t;
  ASSERT_EQ(fast.any_material, lines.any_material) << what;
  if (lines.any_material) {
    EXPECT_EQ(fast.m.triangle_materials, lines.m.triangle_materials) << what;
    ASSERT_EQ(fast.m.materials.size(), lines.m.materials.size()) << what;
    for (size_t k = 0; k < lines.m.materials.size(); ++k)
      EXPECT_EQ(fast.m.materials[k].name, lines.m.materials[k].name) << what;
  }
  EXPECT_EQ(fast.mtllibs, lines.mtllibs) << what;
  EXPECT_EQ(fast.vts, lines.vts) << what;
  EXPECT_EQ(fast.vns, lines.vns) << what;
  ASSERT_EQ(fast.any_color, lines.any_color) << what;
  if (lines.any_color) {
    EXPECT_EQ(fast.vcolors, lines.vcolors) << what;
  }
  EXPECT_EQ(fast.has_vt, lines.has_vt) << what;
  EXPECT_EQ(fast.has_vn, lines.has_vn) << what;
  ASSERT_EQ(fast.corners.size(), lines.corners.size()) << what;
  for (size_t i = 0; i < lines.corners.size(); ++i) {
    ASSERT_EQ(fast.corners[i].v, lines.corners[i].v) << what << " corner " << i;
    ASSERT_EQ(fast.corners[i].vt, lines.corners[i].vt) << what << " corner " << i;
    ASSERT_EQ(fast.corners[i].vn, lines.corners[i].vn) << what << " corner " << i;
  }
  EXPECT_EQ(fast.lines, lines.lines) << what;
  EXPECT_EQ(fast.points, lines.points) << what;
  EXPECT_EQ(fast.first_skipped, lines.first_skipped) << what;
}

// Both readers on `bytes`; the fast one at several chunk sizes. Returns
// whether the fast one accepted the file (at the default chunk size).
bool compare(const std::string& bytes, const std::string& what) {
  auto lines = geom::detail::parse_obj_parts_by_lines(bytes, what);
  bool accepted = false;
  for (size_t chunk : {size_t(1) << 20, size_t(4096), size_t(97), size_t(7), size_t(1)}) {
    auto fast = geom::detail::parse_obj_fast(bytes, chunk);
    if (!lines) {
      EXPECT_FALSE(fast.has_value()) << what << ": the line reader refuses it (" << lines.status().message()
                                     << ") but the fast one accepts it at chunk " << chunk;
      continue;
    }
    if (!fast) continue;  // handed back: parse_obj reads it by lines
    if (chunk == (size_t(1) << 20)) accepted = true;
    expect_same_parts(*fast, *lines, what + " (chunk " + std::to_string(chunk) + ")");
  }
  return accepted;
}

TEST(ObjParallelReader, EqualsTheLineReaderOnRealFiles) {
  std::vector<std::string> files;
  for (const char* dir : {"scans", "scenes", "broken", "cad"}) {
    const std::string d = testing_paths::shared(dir);
    if (!std::filesystem::exists(d)) continue;
    for (const auto& e : std::filesystem::recursive_directory_iterator(d))
      if (e.path().extension() == ".obj") files.push_back(e.path().string());
  }
  for (const auto& e : std::filesystem::recursive_directory_iterator(testing_paths::data("")))
    if (e.path().extension() == ".obj") files.push_back(e.path().string());
  ASSERT_GE(files.size(), 20u);
  int accepted = 0;
  for (const std::string& f : files) {
    auto bytes = geom::read_file(f);
    ASSERT_TRUE(bytes.is_ok()) << f;
    // Large files once at the default chunk size (they cut into many chunks anyway).
    if (bytes->size() > (size_t(4) << 20)) {
      auto lines = geom::detail::parse_obj_parts_by_lines(*bytes, f);
      auto fast = geom::detail::parse_obj_fast(*bytes, size_t(1) << 20);
      ASSERT_TRUE(lines.is_ok() && fast.has_value()) << f;
      expect_same_parts(*fast, *lines, f);
      ++accepted;
      continue;
    }
    accepted += compare(*bytes, f);
  }
  // Every good real file is taken by the fast path (the bad and tolerant fixtures are not).
  EXPECT_GE(accepted, 15) << "of " << files.size();
}

// Every statement kind, relative and absolute indices, polygons (convex,
// concave, forward-referencing), attributes on some faces only, colours on
// some vertices only, materials, comments, CRLF, tabs and '+' signs.
TEST(ObjParallelReader, EqualsTheLineReaderOnGeneratedFilesCutEverywhere) {
  std::mt19937 rng(7);
  int accepted = 0;
  auto real = [&] { return std::to_string(std::uniform_real_distribution<double>(-2, 2)(rng)); };
  for (int file = 0; file < 40; ++file) {
    std::string obj = "# generated " + std::to_string(file) + "\nmtllib a.mtl\n";
    int nv = 0, nvt = 0, nvn = 0;
    const bool crlf = file % 3 == 1;
    const std::string eol = crlf ? "\r\n" : "\n";
    for (int line = 0; line < 120; ++line) {
      const int kind = int(rng() % 11);
      if (kind <= 3 || nv < 6) {
        obj += (rng() % 2 ? "v " : "v\t") + real() + " +" + real().substr(real()[0] == '-' ? 1 : 0) + " " + real();
        if (file % 4 == 0 && rng() % 3 == 0) obj += " 0.25 0.5 1";  // a coloured vertex
        ++nv;
      } else if (kind == 4) {
        obj += "vt " + real() + (rng() % 2 ? " " + real() : "");
        ++nvt;
      } else if (kind == 5) {
        obj += "vn " + real() + " " + real() + " " + real();
        ++nvn;
      } else if (kind <= 8) {
        const int corners = rng() % 3 == 0 ? 3 + int(rng() % 4) : 3;
        obj += "f";
        const bool with_vt = nvt > 0 && rng() % 3 == 0, with_vn = nvn > 0 && rng() % 3 == 0;
        for (int c = 0; c < corners; ++c) {
          int v = 1 + int(rng() % unsigned(nv));
          const bool relative = rng() % 4 == 0;
          const bool forward = !relative && rng() % 25 == 0;  // a vertex defined later (the file defines enough)
          std::string idx = relative ? std::to_string(v - nv - 1) : std::to_string(forward ? nv + 1 : v);
          if (with_vt || with_vn) idx += "/" + (with_vt ? std::to_string(1 + int(rng() % unsigned(nvt))) : "");
          if (with_vn) idx += "/" + std::to_string(relative ? -1 : 1 + int(rng() % unsigned(nvn)));
          obj += " " + idx;
        }
      } else if (kind == 9) {
        obj += rng() % 2 ? "usemtl m" + std::to_string(rng() % 4) : "g group # a comment";
      } else {
        obj += rng() % 2 ? "s off" : (rng() % 2 ? "l 1 2" : "  # only a comment");
      }
      obj += eol;
    }
    obj += "v 0 0 0" + eol;  // the vertex forward references point at (nv + 1 at most)
    accepted += compare(obj, "generated " + std::to_string(file));
  }
  EXPECT_EQ(accepted, 40);  // all of them are read by the fast path
}

// Files the fast reader hands back: continuation lines, malformed numbers
// and indices, out-of-range and relative-before-start indices, non-UTF-8
// bytes; parse_obj still reads or refuses them exactly as the line reader.
TEST(ObjParallelReader, HandsBackWhatItDoesNotReadAndParseObjSaysWhy) {
  const std::pair<const char*, bool> cases[] = {
      {"v 0 0 0\nv 1 0 \\\n0\nv 0 1 0\nf 1 2 3\n", true},     // a continuation: read by lines
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", false},        // out of range
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 2 3\n", false},       // relative before the first vertex
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", false},        // index 0
      {"v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", false},      // non-finite
      {"v 0 0 0x\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", false},       // not a number
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", false},          // two corners
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", false},  // texture index out of range
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n\xff\n", false},  // not UTF-8
  };
  for (const auto& [text, good] : cases) {
    const std::string bytes(text);
    EXPECT_FALSE(geom::detail::parse_obj_fast(bytes, 1).has_value()) << bytes;
    EXPECT_FALSE(geom::detail::parse_obj_fast(bytes).has_value()) << bytes;
    std::vector<geom::Warning> w;
    auto m = geom::detail::parse_obj(bytes, "case.obj", w);
    auto lines = geom::detail::parse_obj_parts_by_lines(bytes, "case.obj");
    ASSERT_EQ(m.is_ok(), good) << bytes;
    ASSERT_EQ(lines.is_ok(), good) << bytes;
    if (!good) {
      EXPECT_EQ(m.status().message(), lines.status().message());
      EXPECT_TRUE(m.status().loc().has_value()) << m.status().message();
    } else {
      EXPECT_EQ(m->triangles.size(), 1u);
    }
  }
}

}  // namespace
