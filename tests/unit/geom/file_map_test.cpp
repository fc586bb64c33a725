// geom::map_file: the same bytes and errors as read_file (mapped where it can
// be, read otherwise), and a file rewritten after it was mapped is reported.
#include <gtest/gtest.h>
#include <zlib.h>

#include <fstream>
#include <string>

#include "geom/file_util.h"
#include "test_files.h"

namespace {

void put(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

TEST(FileMap, SameBytesAndErrorsAsReadFile) {
  testing_files::TempDir dir;
  std::string big(3 << 20, 'x');
  for (size_t i = 0; i < big.size(); i += 4093) big[i] = char(i % 251);
  put(dir.file("big.bin"), big);
  put(dir.file("empty.bin"), "");
  for (const char* name : {"big.bin", "empty.bin"}) {
    auto m = geom::map_file(dir.file(name));
    auto r = geom::read_file(dir.file(name));
    ASSERT_TRUE(m.is_ok() && r.is_ok()) << name;
    EXPECT_TRUE(m->view() == *r) << name;
    EXPECT_EQ(m->mapped(), std::string(name) == "big.bin");  // an empty file is read, not mapped
  }
  // A .gz is decompressed, not mapped.
  gzFile gz = gzopen(dir.file("x.txt.gz").c_str(), "wb");
  ASSERT_NE(gz, nullptr);
  gzwrite(gz, "hello mapped world", 18);
  gzclose(gz);
  auto g = geom::map_file(dir.file("x.txt.gz"));
  ASSERT_TRUE(g.is_ok()) << g.status().to_string();
  EXPECT_FALSE(g->mapped());
  EXPECT_EQ(g->view(), "hello mapped world");
  // Errors: missing file, a folder, over the limit.
  EXPECT_EQ(geom::map_file(dir.file("missing")).status().error(),
            geom::read_file(dir.file("missing")).status().error());
  EXPECT_EQ(geom::map_file(dir.path()).status().error(), geom::Error::kIo);
  EXPECT_EQ(geom::map_file(dir.file("big.bin"), 1000).status().error(), geom::Error::kResourceLimit);
  // Moved: the bytes follow, the source is empty.
  auto m = geom::map_file(dir.file("big.bin"));
  ASSERT_TRUE(m.is_ok());
  geom::FileBytes moved = std::move(*m);
  EXPECT_TRUE(moved.view() == big);
  EXPECT_EQ(m->size(), 0u);
}

TEST(FileMap, ARewrittenFileIsSeenAsChanged) {
  testing_files::TempDir dir;
  const std::string path = dir.file("mesh.off");
  put(path, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  auto m = geom::map_file(path);
  ASSERT_TRUE(m.is_ok());
  ASSERT_TRUE(m->mapped());
  EXPECT_FALSE(m->changed_since_mapped());
  put(path, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n# and a comment\n");
  EXPECT_TRUE(m->changed_since_mapped());
}

}  // namespace
