// OBJ reading and writing: corner attributes, materials, polygons, errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "geom/diagnostics.h"
#include "geom/file_util.h"
#include "geom/io.h"
#include "test_files.h"
#include "test_paths.h"

namespace {

namespace fs = std::filesystem;

geom::Result<geom::Mesh> parse(const std::string& text) {
  return geom::parse_mesh(text, "mem.obj", geom::ReadOptions{});
}

TEST(ObjIo, NegativeAndSlashIndices) {
  auto m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf -3/-3/-1 -2/-2/-1 -1/-1/-1\n");
  ASSERT_TRUE(m) << m.status().to_string();
  ASSERT_EQ(m->triangles.size(), 1u);
  EXPECT_EQ(m->triangles[0], (geom::Tri{0, 1, 2}));
  ASSERT_EQ(m->uvs.size(), 3u);  // one uv per position: per-vertex domain
  EXPECT_EQ(m->uvs[1], (geom::Vec2d{1, 0}));
  ASSERT_EQ(m->normals.size(), 3u);
}

TEST(ObjIo, SeamsBecomeCornerAttributes) {
  // Two triangles sharing edge 1-2 with different uvs on each side.
  auto m = parse(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 0.5 0.5\n"
      "f 1/1 2/2 3/3\nf 2/4 4/2 3/1\n");
  ASSERT_TRUE(m) << m.status().to_string();
  EXPECT_TRUE(m->uvs.empty());
  ASSERT_EQ(m->corner_uvs.size(), 6u);
  EXPECT_EQ(m->corner_uvs[3], (geom::Vec2d{0.5, 0.5}));
  // Topology stays on positions: the shared edge is interior.
  EXPECT_EQ(geom::diagnose(*m).boundary_edges, 4u);
  geom::Mesh split = geom::split_corners(*m);
  EXPECT_EQ(split.positions.size(), 6u);
  EXPECT_EQ(split.uvs.size(), 6u);
}

TEST(ObjIo, NonConvexPolygonIsEarClipped) {
  // An L-shaped hexagon of area 3; a fan from corner 0 would overlap itself.
  auto m = parse("v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nf 1 2 3 4 5 6\n");
  ASSERT_TRUE(m) << m.status().to_string();
  EXPECT_EQ(m->triangles.size(), 4u);
  EXPECT_DOUBLE_EQ(geom::diagnose(*m).area, 3.0);
  // Every triangle keeps the polygon's (counter-clockwise, +z) orientation.
  for (auto& t : m->triangles) {
    auto& a = m->positions[t[0]];
    auto& b = m->positions[t[1]];
    auto& c = m->positions[t[2]];
    EXPECT_GT((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]), 0);
  }
}

TEST(ObjIo, ErrorsNameTheLine) {
  auto m = parse("v 0 0 0\nv 1 0 0\n# comment\nv 0 1 0\nf 1 2 7\n");
  ASSERT_FALSE(m);
  EXPECT_EQ(m.status().error(), geom::Error::kBadInput);
  EXPECT_EQ(m.status().loc()->line, 5);
  EXPECT_NE(m.status().to_string().find("mem.obj:5"), std::string::npos);
  auto n = parse("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
  ASSERT_FALSE(n);
  EXPECT_EQ(n.status().loc()->line, 2);
}

TEST(ObjIo, RoundTripWithMaterialsColorsAndCornerUvs) {
  auto m = parse(
      "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nv 1 1 0 1 1 1\nvt 0 0\nvt 1 0\nvt 0 1\nvt 0.25 0.75\n"
      "usemtl red\nf 1/1 2/2 3/3\nusemtl blue\nf 2/4 4/2 3/1\n");
  ASSERT_TRUE(m) << m.status().to_string();
  m->materials[0].base_color = {1, 0, 0, 1};
  m->materials[0].base_color_texture = "red.png";
  m->positions[3] = {0.1, 1.0 / 3.0, 1e-300};  // exact round trip of doubles
  const testing_files::TempDir dir;
  ASSERT_TRUE(dir.ok());
  ASSERT_TRUE(geom::write_mesh(dir.file("rt.obj"), *m));
  ASSERT_TRUE(fs::exists(dir.file("rt.mtl")));
  auto r = geom::read_mesh(dir.file("rt.obj"));
  ASSERT_TRUE(r) << r.status().to_string();
  EXPECT_EQ(r->positions, m->positions);
  EXPECT_EQ(r->triangles, m->triangles);
  EXPECT_EQ(r->corner_uvs, m->corner_uvs);
  ASSERT_EQ(r->colors.size(), 4u);
  EXPECT_EQ(r->colors[1], (geom::Vec4f{0, 1, 0, 1}));
  ASSERT_EQ(r->materials.size(), 2u);
  EXPECT_EQ(r->materials[0].name, "red");
  EXPECT_EQ(r->materials[0].base_color_texture, "red.png");
  EXPECT_EQ(r->triangle_materials, (std::vector<int32_t>{0, 1}));
}

// precision <= 0 means the shortest exact text, as in the other text writers
// (it used to give 1 digit for 0 and 6 for negative values).
TEST(ObjIo, PrecisionZeroOrNegativeWritesExactDoubles) {
  geom::Mesh m;
  m.positions = {{0.1, 1.0 / 3.0, 123456.789}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  const testing_files::TempDir dir;
  ASSERT_TRUE(dir.ok());
  auto first_line = [&](int precision) {
    geom::WriteOptions wo;
    wo.precision = precision;
    EXPECT_TRUE(geom::write_mesh(dir.file("p.obj"), m, wo));
    auto text = geom::read_file(dir.file("p.obj"));
    EXPECT_TRUE(text);
    const std::string s = text ? *text : std::string();
    const size_t b = s.find("\nv ") + 1;
    return s.substr(b, s.find('\n', b) - b);
  };
  EXPECT_EQ(first_line(17), "v 0.1 0.3333333333333333 123456.789");
  EXPECT_EQ(first_line(0), "v 0.1 0.3333333333333333 123456.789");
  EXPECT_EQ(first_line(-1), "v 0.1 0.3333333333333333 123456.789");
  EXPECT_EQ(first_line(4), "v 0.1 0.3333 1.235e+05");  // %.4g
  EXPECT_EQ(first_line(1), "v 0.1 0.3 1e+05");
}

TEST(ObjIo, FailedWriteLeavesNothing) {
  geom::Mesh empty_positions;
  empty_positions.triangles = {{0, 1, 2}};  // indices out of range: refused before writing
  const testing_files::TempDir dir;
  ASSERT_TRUE(dir.ok());
  EXPECT_FALSE(geom::write_mesh(dir.file("bad.obj"), empty_positions));
  EXPECT_FALSE(fs::exists(dir.file("bad.obj")));
  EXPECT_EQ(dir.entries(), std::vector<std::string>{});  // no file and no temporary either
}

TEST(ObjIo, RealMeshWithTextureCoordinates) {
  auto m = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  ASSERT_TRUE(m) << m.status().to_string();
  EXPECT_EQ(m->positions.size(), 2930u);
  EXPECT_EQ(m->triangles.size(), 5856u);
  EXPECT_EQ(m->corner_uvs.size(), 3 * 5856u);  // 3,225 vt over 2,930 positions: seams
}

}  // namespace
