// Tests of the PLY, OFF and STL readers and writers through the public
// read_mesh / write_mesh / parse_mesh: round trips, real files (counts
// measured independently with numpy), hand-made binary files and a corpus of
// malformed files.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "geom/file_util.h"
#include "geom/io.h"
#include "test_files.h"
#include "test_paths.h"

namespace {

namespace fs = std::filesystem;
using geom::Mesh;
using testing_files::TempDir;

geom::Result<Mesh> parse(const std::string& bytes, const std::string& name, bool allow_empty = false) {
  geom::ReadOptions o;
  o.allow_empty = allow_empty;
  return geom::parse_mesh(bytes, name, o);
}

// A mesh with awkward doubles (not representable in float, tiny, huge,
// negative zero), per-vertex normals, uvs and colors on the 1/255 grid, a
// vertex order equal to first-seen order in the triangles (so that STL
// welding gives the same numbering) and no two float32-equal positions.
Mesh sample_mesh() {
  Mesh m;
  m.positions = {{0.1, 0.2, 0.3},
                 {1.0 / 3.0, -2.0 / 7.0, 1e-300},
                 {12345678.123456789, -0.0, 5.5},
                 {-1e15 + 0.5, 2.718281828459045, 3.141592653589793},
                 {7.0, 8.0, -9.25},
                 {0.30000000000000004, 1e-7, -4.9e-324}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {3, 2, 4}, {4, 5, 3}};
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const double t = 0.37 * double(i) + 0.1;
    m.normals.push_back({std::cos(t), std::sin(t) * 0.6, std::sin(t) * 0.8});
    m.uvs.push_back({t / 3.0, 1.0 - t / 7.0});
    const int k = int(37 * i + 11) % 256;
    m.colors.push_back(
        {float(k / 255.0), float((255 - k) / 255.0), float((k * 7 % 256) / 255.0), float((200 + i) / 255.0)});
  }
  return m;
}

double as_float(double v) { return double(float(v)); }

void expect_same_topology(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (size_t t = 0; t < a.triangles.size(); ++t) EXPECT_EQ(a.triangles[t], b.triangles[t]) << "triangle " << t;
}

void expect_colors_near(const Mesh& got, const Mesh& want) {
  ASSERT_EQ(got.colors.size(), want.colors.size());
  for (size_t i = 0; i < want.colors.size(); ++i)
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(got.colors[i][c], want.colors[i][c], 1e-6) << "vertex " << i;
}

// ---------------------------------------------------------------- round trips

// sample_mesh() written to a fresh file `name` with `wo`, and what comes
// back: the file's bytes and the mesh read from it.
struct RoundTrip {
  Mesh written;
  std::string bytes;
  geom::Result<Mesh> read;
};
RoundTrip round_trip(const std::string& name, const geom::WriteOptions& wo = {}) {
  TempDir dir;
  const std::string path = dir.file(name);
  RoundTrip t{sample_mesh(), {}, geom::Status(geom::Error::kIo, "not written")};
  EXPECT_TRUE(geom::write_mesh(path, t.written, wo).is_ok());
  t.bytes = testing_files::read_bytes(path);
  t.read = geom::read_mesh(path);
  return t;
}

class PlyIoRoundTrip : public ::testing::TestWithParam<bool> {};

TEST_P(PlyIoRoundTrip, DoublesExactAttributesAtTheirWrittenPrecision) {
  geom::WriteOptions wo;
  wo.binary = GetParam();
  const auto [m, bytes, r] = round_trip("m.ply", wo);
  EXPECT_NE(bytes.find(wo.binary ? "format binary_little_endian 1.0" : "format ascii 1.0"), std::string::npos);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  expect_same_topology(*r, m);
  for (size_t i = 0; i < m.positions.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(r->positions[i][a], m.positions[i][a]) << "vertex " << i;  // property double: exact
      EXPECT_EQ(r->normals[i][a], as_float(m.normals[i][a]));              // property float
    }
    EXPECT_EQ(std::signbit(r->positions[i][1]), std::signbit(m.positions[i][1]));
    for (int a = 0; a < 2; ++a) EXPECT_EQ(r->uvs[i][a], as_float(m.uvs[i][a]));
  }
  expect_colors_near(*r, m);
}

INSTANTIATE_TEST_SUITE_P(AsciiAndBinary, PlyIoRoundTrip, ::testing::Bool());

TEST(OffIoRoundTrip, ExactDoublesAndColorsAtPrecision17) {
  const auto [m, bytes, r] = round_trip("m.off");
  EXPECT_EQ(bytes.substr(0, 8), "STCNOFF\n");
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  expect_same_topology(*r, m);
  for (size_t i = 0; i < m.positions.size(); ++i) {
    EXPECT_EQ(r->positions[i], m.positions[i]) << "vertex " << i;
    EXPECT_EQ(r->normals[i], m.normals[i]);
    EXPECT_EQ(r->uvs[i], m.uvs[i]);
  }
  expect_colors_near(*r, m);
}

TEST(OffIoRoundTrip, LowerPrecisionRoundsCoordinates) {
  TempDir dir;
  Mesh m;
  m.positions = {{0.123456789, 1, 2}, {3, 4, 5}, {6, 7, 8.987654321}};
  m.triangles = {{0, 1, 2}};
  geom::WriteOptions wo;
  wo.precision = 4;
  ASSERT_TRUE(geom::write_mesh(dir.file("p.off"), m, wo).is_ok());
  EXPECT_EQ(testing_files::read_bytes(dir.file("p.off")), "OFF\n3 1 0\n0.1235 1 2\n3 4 5\n6 7 8.988\n3 0 1 2\n");
}

class StlIoRoundTrip : public ::testing::TestWithParam<bool> {};

TEST_P(StlIoRoundTrip, WeldsBackToTheSameVertices) {
  geom::WriteOptions wo;
  wo.binary = GetParam();
  const auto [m, bytes, r] = round_trip("m.stl", wo);
  if (wo.binary) {
    EXPECT_EQ(bytes.size(), 84u + 50u * m.triangles.size());
    EXPECT_NE(bytes.substr(0, 5), "solid");
  } else {
    EXPECT_EQ(bytes.substr(0, 6), "solid ");
  }
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  expect_same_topology(*r, m);
  // Binary STL stores float32; ascii is written with 17 digits: exact.
  for (size_t i = 0; i < m.positions.size(); ++i)
    for (int a = 0; a < 3; ++a)
      EXPECT_EQ(r->positions[i][a], wo.binary ? as_float(m.positions[i][a]) : m.positions[i][a]) << "vertex " << i;
  EXPECT_TRUE(r->normals.empty());  // STL normals are per facet: not read
  EXPECT_TRUE(r->colors.empty());
}

INSTANTIATE_TEST_SUITE_P(AsciiAndBinary, StlIoRoundTrip, ::testing::Bool());

TEST(StlIo, FacetNormalIsTheUnitNormalOfTheVertexOrder) {
  TempDir dir;
  Mesh m;
  m.positions = {{0, 0, 0}, {2, 0, 0}, {0, 0, 3}};  // normal (0,-1,0) by the right-hand rule
  m.triangles = {{0, 1, 2}};
  ASSERT_TRUE(geom::write_mesh(dir.file("n.stl"), m).is_ok());
  const std::string b = testing_files::read_bytes(dir.file("n.stl"));
  ASSERT_EQ(b.size(), 134u);
  float n[3];
  std::memcpy(n, b.data() + 84, 12);
  EXPECT_EQ(n[0], 0.f);
  EXPECT_EQ(n[1], -1.f);
  EXPECT_EQ(n[2], 0.f);
  uint32_t count;
  std::memcpy(&count, b.data() + 80, 4);
  EXPECT_EQ(count, 1u);
}

TEST(PlyIo, CornerAttributesAreSplitIntoVertices) {
  TempDir dir;
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  m.triangles = {{0, 1, 2}, {2, 1, 3}};
  // Vertices 1 and 2 get different uvs in the two triangles: a seam.
  m.corner_uvs = {{0, 0}, {0.5, 0}, {0, 0.5}, {0.25, 1}, {1, 0.25}, {1, 1}};
  ASSERT_TRUE(geom::write_mesh(dir.file("s.ply"), m).is_ok());
  auto r = geom::read_mesh(dir.file("s.ply"));
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  ASSERT_EQ(r->num_triangles(), 2u);
  EXPECT_EQ(r->num_vertices(), 6u);
  for (size_t t = 0; t < 2; ++t)
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(r->positions[r->triangles[t][k]], m.positions[m.triangles[t][k]]);
      EXPECT_EQ(r->uvs[r->triangles[t][k]], m.corner_uvs[3 * t + k]);
    }
}

// ------------------------------------------------------- hand-made inputs

// Writes scalars in either byte order; used to build the same PLY twice.
struct Bytes {
  bool big;
  std::string s;
  template <class T>
  void put(T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    const bool host_big = std::endian::native == std::endian::big;
    if (big != host_big)
      for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    s.append(reinterpret_cast<const char*>(b), sizeof(T));
  }
};

// Faces before vertices, an unknown element with a list, mixed scalar types,
// a quad, extra properties everywhere.
std::string hand_made_ply(bool big) {
  Bytes b{big, {}};
  b.s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
        " 1.0\n"
        "comment made by hand in the test\n"
        "element camera 2\n"
        "property float focal\n"
        "property list uchar int16 distortion\n"
        "property int8 flag\n"
        "element face 2\n"
        "property uchar flags\n"
        "property list uint8 uint32 vertex_indices\n"
        "property list ushort double weights\n"
        "element vertex 5\n"
        "property float64 x\n"
        "property float32 y\n"
        "property short z\n"
        "property list int int junk\n"
        "property float nx\nproperty float ny\nproperty float nz\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        "property float s\nproperty float t\n"
        "property ushort quality\n"
        "end_header\n";
  // camera: 2 records with lists of 3 and 0 items.
  b.put(float(35.0f));
  b.put(uint8_t(3));
  b.put(int16_t(-1));
  b.put(int16_t(2));
  b.put(int16_t(-3));
  b.put(int8_t(-7));
  b.put(float(50.0f));
  b.put(uint8_t(0));
  b.put(int8_t(1));
  // faces: a triangle and a convex quad.
  b.put(uint8_t(9));
  b.put(uint8_t(3));
  b.put(uint32_t(0));
  b.put(uint32_t(1));
  b.put(uint32_t(2));
  b.put(uint16_t(1));
  b.put(0.5);
  b.put(uint8_t(0));
  b.put(uint8_t(4));
  b.put(uint32_t(1));
  b.put(uint32_t(3));
  b.put(uint32_t(4));
  b.put(uint32_t(2));
  b.put(uint16_t(0));
  const double xs[5] = {0.1, 1.0, 0.0, 2.0, 1.5};
  const float ys[5] = {0.0f, 0.0f, 1.0f, 0.25f, 1.0f};
  const int16_t zs[5] = {-32768, 0, 0, 0, 0};
  for (int i = 0; i < 5; ++i) {
    b.put(xs[i]);
    b.put(ys[i]);
    b.put(zs[i]);
    b.put(int32_t(i % 3));
    for (int k = 0; k < i % 3; ++k) b.put(int32_t(1000 + k));
    b.put(0.0f);
    b.put(0.0f);
    b.put(1.0f);
    b.put(uint8_t(51 * i));
    b.put(uint8_t(255));
    b.put(uint8_t(0));
    b.put(float(i) / 4.0f);
    b.put(1.0f - float(i) / 8.0f);
    b.put(uint16_t(65535));
  }
  return b.s;
}

TEST(PlyIo, BigEndianTwinEqualsLittleEndianAndTheHandValues) {
  auto le = parse(hand_made_ply(false), "le.ply");
  auto be = parse(hand_made_ply(true), "be.ply");
  ASSERT_TRUE(le.is_ok()) << le.status().to_string();
  ASSERT_TRUE(be.is_ok()) << be.status().to_string();
  EXPECT_EQ(le->positions, be->positions);
  EXPECT_EQ(le->triangles, be->triangles);
  EXPECT_EQ(le->normals, be->normals);
  EXPECT_EQ(le->uvs, be->uvs);
  EXPECT_EQ(le->colors, be->colors);

  const std::vector<geom::Vec3d> pos = {{0.1, 0, -32768}, {1, 0, 0}, {0, 1, 0}, {2, 0.25, 0}, {1.5, 1, 0}};
  EXPECT_EQ(le->positions, pos);
  // The quad (1,3,4,2) is convex in its plane's projection: fanned from corner 0.
  const std::vector<geom::Tri> tris = {{0, 1, 2}, {1, 3, 4}, {1, 4, 2}};
  EXPECT_EQ(le->triangles, tris);
  ASSERT_EQ(le->colors.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_FLOAT_EQ(le->colors[i][0], float(51 * i) / 255.f);
    EXPECT_EQ(le->colors[i][1], 1.f);
    EXPECT_EQ(le->colors[i][2], 0.f);
    EXPECT_EQ(le->colors[i][3], 1.f);  // no alpha property: opaque
    EXPECT_EQ(le->uvs[i][0], double(float(i) / 4.0f));
    EXPECT_EQ(le->normals[i], (geom::Vec3d{0, 0, 1}));
  }
}

TEST(PlyIo, TruncatedBigEndianTwinNamesTheByte) {
  std::string be = hand_made_ply(true);
  be.resize(be.size() - 1);  // inside the last vertex's 2-byte `quality`
  auto r = parse(be, "cut.ply");
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().error(), geom::Error::kBadInput);
  ASSERT_TRUE(r.status().loc().has_value());
  EXPECT_EQ(r.status().loc()->byte, int64_t(be.size() - 1));  // where `quality` starts
}

TEST(PlyIo, TristripsWithRestartsAndFaceTexcoords) {
  const std::string strips =
      "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
      "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 1 0\n"
      "8 0 1 2 3 -1 1 4 3\n";
  auto r = parse(strips, "strips.ply");
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  // Strip 0 1 2 3 -> (0,1,2), (2,1,3); after the restart 1 4 3 -> (1,4,3).
  const std::vector<geom::Tri> want = {{0, 1, 2}, {2, 1, 3}, {1, 4, 3}};
  EXPECT_EQ(r->triangles, want);

  const std::string tex =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
      "element face 2\nproperty list uchar int vertex_indices\nproperty list uchar float texcoord\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n1 1 0\n"
      "3 0 1 2 6 0 0 0.5 0 0 0.5\n3 2 1 3 6 0.25 1 1 0.25 1 1\n";
  auto t = parse(tex, "tex.ply");
  ASSERT_TRUE(t.is_ok()) << t.status().to_string();
  ASSERT_EQ(t->corner_uvs.size(), 6u);
  EXPECT_EQ(t->corner_uvs[1], (geom::Vec2d{0.5, 0}));
  EXPECT_EQ(t->corner_uvs[3], (geom::Vec2d{0.25, 1}));
  EXPECT_TRUE(t->uvs.empty());
}

TEST(PlyIo, FloatColorsAreTakenAsIs) {
  const std::string s =
      "ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n"
      "property float red\r\nproperty float green\r\nproperty float blue\r\nproperty float alpha\r\n"
      "element face 1\r\nproperty list uchar int vertex_index\r\nend_header\r\n"
      "0 0 0 0.25 0.5 1 0.75\r\n1 0 0 0 0 0 1\r\n0 1 0 1 1 1 1\r\n3 0 1 2\r\n";
  auto r = parse(s, "crlf.ply");
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  EXPECT_EQ(r->colors[0], (geom::Vec4f{0.25f, 0.5f, 1.f, 0.75f}));
}

TEST(OffIo, VariantsCommentsAndPolygons) {
  // Counts on the keyword's line, comments, a pentagon (non-convex) and a
  // quad, face colors to ignore.
  const std::string s =
      "# leading comment\nOFF 6 2 0 # counts on the same line\n"
      "0 0 0\n4 0 0\n4 4 0\n2 1 0 # a reflex corner\n0 4 0\n9 9 9\n"
      "5 0 1 2 3 4 255 0 0\n"
      "3 0 1 5 0.1 0.2 0.3 1.0\n";
  auto r = parse(s, "poly.off");
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  EXPECT_EQ(r->num_vertices(), 6u);
  ASSERT_EQ(r->num_triangles(), 4u);  // 3 for the pentagon, 1 triangle
  // The pentagon's triangles cover its area (16 - 6 = 10) exactly, with the
  // polygon's orientation (+z).
  double area = 0;
  for (size_t t = 0; t < 3; ++t) {
    const auto& a = r->positions[r->triangles[t][0]];
    const auto& b = r->positions[r->triangles[t][1]];
    const auto& c = r->positions[r->triangles[t][2]];
    const double z = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    EXPECT_GT(z, 0);
    area += z / 2;
  }
  EXPECT_EQ(area, 10.0);
  EXPECT_EQ(r->triangles[3], (geom::Tri{0, 1, 5}));
  EXPECT_TRUE(r->colors.empty());
}

TEST(OffIo, CoffIntegerAndFloatColorsAndNoff) {
  const std::string s = "COFF\n3 1 0\n0 0 0 255 0 51 255\n1 0 0 0.5 0.25 1.0 1.0\n0 1 0 0 0 255\n3 0 1 2\n";
  auto r = parse(s, "c.off");
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  ASSERT_EQ(r->colors.size(), 3u);
  EXPECT_EQ(r->colors[0], (geom::Vec4f{1.f, 0.f, 0.2f, 1.f}));
  EXPECT_EQ(r->colors[1], (geom::Vec4f{0.5f, 0.25f, 1.f, 1.f}));
  EXPECT_EQ(r->colors[2], (geom::Vec4f{0.f, 0.f, 1.f, 1.f}));

  auto n = parse("NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0.6 0.8\n3 0 1 2\n", "n.off");
  ASSERT_TRUE(n.is_ok()) << n.status().to_string();
  EXPECT_EQ(n->normals[2], (geom::Vec3d{0, 0.6, 0.8}));

  auto h = parse("4OFF\n3 1 0\n0 0 0 1\n2 0 0 2\n0 3 0 0.5\n3 0 1 2\n", "h.off");
  ASSERT_TRUE(h.is_ok()) << h.status().to_string();
  EXPECT_EQ(h->positions[2], (geom::Vec3d{0, 6, 0}));
}

TEST(StlIo, BinaryWhoseHeaderStartsWithSolid) {
  std::string b = "solid but binary";
  b.resize(80, ' ');
  const uint32_t n = 2;
  b.append(reinterpret_cast<const char*>(&n), 4);
  const float tris[2][12] = {{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 1, 0, 0, 1, 1, 0, -0.0f, 1, 0}};
  for (const auto& t : tris) {
    b.append(reinterpret_cast<const char*>(t), 48);
    b.append(2, '\0');
  }
  auto r = parse(b, "solidbin.stl");
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  EXPECT_EQ(r->num_triangles(), 2u);
  EXPECT_EQ(r->num_vertices(), 4u);  // -0 welds with +0
  EXPECT_EQ(r->triangles[1], (geom::Tri{1, 3, 2}));
}

TEST(StlIo, WeldingASoupGrowsItsTableAndKeepsFirstSeenOrder) {
  // 3000 facets over a 20×20×20 lattice of corners, drawn by a fixed recurrence: far more distinct
  // positions than the table is first sized for, each repeated; numbered by a brute-force scan.
  const uint32_t n = 3000;
  std::string b(80, ' ');
  b.append(reinterpret_cast<const char*>(&n), 4);
  std::vector<std::array<float, 3>> corners;
  uint32_t x = 12345;
  for (uint32_t t = 0; t < n; ++t) {
    float rec[12] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      std::array<float, 3> p;
      for (int a = 0; a < 3; ++a) {
        x = x * 1103515245u + 12345u;
        p[size_t(a)] = float((x >> 16) % 20) - 10.f;
      }
      corners.push_back(p);
      for (int a = 0; a < 3; ++a) rec[3 + 3 * k + a] = p[size_t(a)];
    }
    b.append(reinterpret_cast<const char*>(rec), 48);
    b.append(2, '\0');
  }
  std::vector<std::array<float, 3>> seen;
  std::vector<uint32_t> expected;
  for (const auto& c : corners) {
    size_t i = 0;
    while (i < seen.size() && seen[i] != c) ++i;
    if (i == seen.size()) seen.push_back(c);
    expected.push_back(uint32_t(i));
  }
  ASSERT_GT(seen.size(), 2000u);
  auto r = parse(b, "soup.stl");
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  ASSERT_EQ(r->num_vertices(), seen.size());
  for (uint32_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(r->triangles[t][size_t(k)], expected[3 * t + size_t(k)]);
  for (size_t i = 0; i < seen.size(); ++i)
    for (int a = 0; a < 3; ++a) ASSERT_EQ(r->positions[i][size_t(a)], double(seen[i][size_t(a)]));
}

TEST(StlIo, AsciiSeveralSolidsUpperCaseAndQuads) {
  const std::string s =
      "solid a\n facet normal 0 0 0\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n vertex 0 1 0\n endloop\n"
      " endfacet\nendsolid a\n"
      "SOLID B\nFACET NORMAL 0 0 1\nOUTER LOOP\nVERTEX 1 0 0\nVERTEX 1 1 0\nVERTEX 0 1 0\nENDLOOP\nENDFACET\n"
      "facet normal nan nan nan\nouter loop vertex 2 0 0 vertex 3 0 0 vertex 3 1 0 vertex 2 1 0 endloop endfacet\n"
      "ENDSOLID B\n";
  auto r = parse(s, "multi.stl");
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  EXPECT_EQ(r->num_triangles(), 4u);
  EXPECT_EQ(r->num_vertices(), 8u);
  EXPECT_EQ(r->triangles[1], (geom::Tri{1, 3, 2}));
}

// ---------------------------------------------------------------- real files

struct RealFile {
  const char* path;
  size_t vertices, triangles;
};

class PlyOffStlRealFiles : public ::testing::TestWithParam<RealFile> {};

TEST_P(PlyOffStlRealFiles, Counts) {
  const RealFile& f = GetParam();
  auto r = geom::read_mesh(testing_paths::shared(f.path));
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  EXPECT_EQ(r->num_vertices(), f.vertices);
  EXPECT_EQ(r->num_triangles(), f.triangles);
}

// Triangle counts from the data README; vertex counts from the headers (PLY,
// OFF) or, for STL, unique positions computed independently with numpy.
INSTANTIATE_TEST_SUITE_P(
    SharedData, PlyOffStlRealFiles,
    ::testing::Values(RealFile{"broken/bunny-pymeshfix.ply", 50000, 99785},
                      RealFile{"broken/lato000.ply", 44461, 86766},       // camera element before vertex
                      RealFile{"broken/cycloidal.ply", 21384, 43368},     // colors
                      RealFile{"scans/horse.ply", 48485, 96966},          // normals
                      RealFile{"broken/bunny-trimesh.ply", 8171, 16301},  // ascii, extra properties
                      RealFile{"scans/igea.ply", 134345, 268686},         // tristrips
                      RealFile{"scans/dragon_vrip_res4.ply", 5205, 11102},
                      RealFile{"scans/bunny-closed.off", 37706, 75408},
                      RealFile{"broken/blobby-shuffled.off", 2027, 4050},  // CGAL header comments
                      RealFile{"broken/mech-holes-shark.off", 5246, 10192},
                      RealFile{"cad/gears.stl", 3944, 7880},       // ascii
                      RealFile{"broken/conrod.stl", 3223, 6442},   // binary
                      RealFile{"broken/heart.stl", 10000, 19602},  // binary, NaN facet normals
                      RealFile{"broken/cat_01.stl", 13258, 26614}));

// A shared PLY file as read_mesh reads it and as bytes, with the offset of
// its body (the first byte after "end_header\n").
struct PlyFile {
  geom::Result<Mesh> mesh;
  std::string bytes;
  size_t body;
};
PlyFile read_ply(const std::string& rel) {
  const std::string path = testing_paths::shared(rel);
  PlyFile f{geom::read_mesh(path), testing_files::read_bytes(path), 0};
  f.body = f.bytes.find("end_header\n") + 11;
  return f;
}

TEST(PlyIoRealFiles, CycloidalColorsMatchTheBytes) {
  const auto [r, b, body] = read_ply("broken/cycloidal.ply");
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  ASSERT_EQ(r->colors.size(), r->positions.size());
  // Vertex record: float x y z, uchar red green blue alpha (16 bytes).
  for (size_t i : {size_t(0), size_t(1), size_t(12345), r->positions.size() - 1}) {
    const char* rec = b.data() + body + 16 * i;
    float x;
    std::memcpy(&x, rec, 4);
    EXPECT_EQ(r->positions[i][0], double(x));
    for (int c = 0; c < 4; ++c)
      EXPECT_FLOAT_EQ(r->colors[i][c], float(static_cast<unsigned char>(rec[12 + c])) / 255.f) << i;
  }
}

TEST(PlyIoRealFiles, HorseNormalsMatchTheBytes) {
  const auto [r, b, body] = read_ply("scans/horse.ply");
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  ASSERT_EQ(r->normals.size(), r->positions.size());
  for (size_t i : {size_t(0), size_t(777), r->positions.size() - 1}) {
    float v[6];
    std::memcpy(v, b.data() + body + 24 * i, 24);
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(r->positions[i][a], double(v[a]));
      EXPECT_EQ(r->normals[i][a], double(v[3 + a]));
    }
  }
  // And the first face, after the 48,485 vertex records: count byte then 3 ints.
  const char* f = b.data() + body + 24 * r->positions.size();
  ASSERT_EQ(f[0], 3);
  int32_t idx[3];
  std::memcpy(idx, f + 1, 12);
  EXPECT_EQ(r->triangles[0], (geom::Tri{uint32_t(idx[0]), uint32_t(idx[1]), uint32_t(idx[2])}));
}

TEST(PlyIoRealFiles, BunnyTrimeshAsciiValues) {
  const auto [r, b, body] = read_ply("broken/bunny-trimesh.ply");
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  // Hand-read from the file: the first vertex line and a late one.
  const std::string first = b.substr(body, b.find('\n', body) - body);
  float x, y, z;  // `property float`: the reader rounds to float, as strtof does
  ASSERT_EQ(std::sscanf(first.c_str(), "%f %f %f", &x, &y, &z), 3);
  EXPECT_EQ(r->positions[0], (geom::Vec3d{x, y, z}));
  EXPECT_TRUE(r->colors.empty());
  EXPECT_TRUE(r->normals.empty());
}

// ---------------------------------------------------------------- bad inputs

struct BadFile {
  const char* name;
  const char* where;  // expected location suffix after the path: ":12" or ": byte 210"; "" = file only
  const char* what;   // a substring of the message
};

class PlyOffStlBadFiles : public ::testing::TestWithParam<BadFile> {};

TEST_P(PlyOffStlBadFiles, BadInputNamingFileAndPlace) {
  const BadFile& f = GetParam();
  const std::string path = testing_paths::data(std::string("bad/") + f.name);
  ASSERT_TRUE(fs::exists(path)) << path;
  EXPECT_LT(fs::file_size(path), 2048u);
  auto r = geom::read_mesh(path);
  ASSERT_FALSE(r.is_ok()) << f.name << " was accepted";
  EXPECT_EQ(r.status().error(), geom::Error::kBadInput) << r.status().to_string();
  const std::string s = r.status().to_string();
  EXPECT_EQ(s.rfind(path + f.where + ": ", 0), 0u) << s;
  EXPECT_NE(s.find(f.what), std::string::npos) << s;
}

// Locations computed by hand from how each file was made (the binary PLY
// header of 3 float vertices and one uchar/int face list is 169 bytes long;
// `char` counts make it 168, `binary_big_endian` 166).
INSTANTIATE_TEST_SUITE_P(
    Corpus, PlyOffStlBadFiles,
    ::testing::Values(
        BadFile{"bad_ply_magic.ply", ":1", "not a PLY file"},
        BadFile{"bad_ply_format.ply", ":2", "unknown PLY format 'binary_middle_endian'"},
        BadFile{"bad_ply_no_end_header.ply", ":8", "no end_header"},
        BadFile{"bad_ply_huge_count.ply", ":3", "claims 2000000000 records"},
        BadFile{"bad_ply_huge_count_ascii.ply", ":7", "claims 1000000 records"},
        BadFile{"bad_ply_truncated.ply", ": byte 210", "unexpected end of file"},
        BadFile{"bad_ply_truncated_ascii.ply", ":12", "unexpected end of file"},
        BadFile{"bad_ply_face2.ply", ":13", "face with 2 vertices"},
        BadFile{"bad_ply_negative_list.ply", ": byte 204", "negative list count -1"},
        BadFile{"bad_ply_negative_element.ply", ":3", "negative element count -5"},
        BadFile{"bad_ply_index_range.ply", ": byte 205", "uses vertex 7"},
        BadFile{"bad_ply_negative_index.ply", ":13", "uses vertex -1"},
        BadFile{"bad_ply_nan.ply", ":11", "vertex 1 has a non-finite coordinate"},
        BadFile{"bad_ply_inf.ply", ": byte 193", "vertex 2 has a non-finite coordinate"},
        BadFile{"bad_ply_utf8.ply", ":11", "0xff is not UTF-8"},
        BadFile{"bad_ply_utf8_header.ply", ":3", "0xe9 is not UTF-8"}, BadFile{"bad_ply_empty.ply", "", "no triangle"},
        BadFile{"bad_ply_no_z.ply", ":3", "lacks one of the properties x, y, z"},
        BadFile{"bad_ply_bad_type.ply", ":4", "unknown PLY type 'float128'"},
        BadFile{"bad_ply_extra_values.ply", ":11", "more values"},
        BadFile{"bad_ply_big_endian_truncated.ply", ": byte 207", "unexpected end of file"},
        BadFile{"bad_off_magic.off", ":1", "not an OFF file"},
        BadFile{"bad_off_huge_count.off", ":2", "claims 2000000000 vertices"},
        BadFile{"bad_off_truncated.off", ":5", "unexpected end of file"},
        BadFile{"bad_off_face2.off", ":6", "face with 2 vertices"},
        BadFile{"bad_off_negative_count.off", ":2", "negative vertex count -3"},
        BadFile{"bad_off_negative_face.off", ":6", "negative vertex count -3"},
        BadFile{"bad_off_index_range.off", ":6", "uses vertex 3"},
        BadFile{"bad_off_nan.off", ":4", "vertex 1 has a non-finite coordinate"},
        BadFile{"bad_off_inf.off", ":4", "vertex 2 has a non-finite coordinate"},
        BadFile{"bad_off_utf8.off", ":4", "0xc0 is not UTF-8"}, BadFile{"bad_off_empty.off", "", "no triangle"},
        BadFile{"bad_off_non_number.off", ":4", "'zero' is not a number"},
        BadFile{"bad_off_coff_no_color.off", ":4", "vertex 1 has 3 values"},
        BadFile{"bad_stl_size_mismatch.stl", ": byte 80", "1000 triangles"},
        BadFile{"bad_stl_solid_header_mismatch.stl", ": byte 80", "but the file has 184 bytes"},
        BadFile{"bad_stl_nan_binary.stl", ": byte 174", "triangle 1 vertex 2 has a non-finite coordinate"},
        BadFile{"bad_stl_empty.stl", "", "no triangle"}, BadFile{"bad_stl_tiny.stl", ": byte 0", "not an STL file"},
        BadFile{"bad_stl_facet2.stl", ":6", "facet with 2 vertices"},
        BadFile{"bad_stl_non_number.stl", ":5", "'zero' is not a number"},
        BadFile{"bad_stl_inf_ascii.stl", ":5", "non-finite coordinate"},
        BadFile{"bad_stl_utf8.stl", ":5", "0xc3 is not UTF-8"},
        BadFile{"bad_stl_truncated_ascii.stl", ":5", "unexpected end of file"},
        BadFile{"bad_stl_missing_endsolid.stl", ":8", "expected 'endsolid'"},
        BadFile{"bad_stl_bad_keyword.stl", ":10", "expected 'loop', found 'loops'"}),
    [](const ::testing::TestParamInfo<BadFile>& i) {
      std::string n = i.param.name;
      return n.substr(0, n.find('.'));
    });

TEST(PlyOffStlBadInput, SizeMismatchNamesBothNumbers) {
  auto r = geom::read_mesh(testing_paths::data("bad/bad_stl_size_mismatch.stl"));
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("1000 triangles"), std::string::npos);
  EXPECT_NE(r.status().message().find("50084 bytes"), std::string::npos);
  EXPECT_NE(r.status().message().find("134 bytes"), std::string::npos);
}

TEST(PlyOffStlBadInput, EmptyMeshesAreAcceptedWhenAllowed) {
  geom::ReadOptions o;
  o.allow_empty = true;
  for (const char* f : {"bad/bad_ply_empty.ply", "bad/bad_off_empty.off", "bad/bad_stl_empty.stl"}) {
    auto r = geom::read_mesh(testing_paths::data(f), o);
    ASSERT_TRUE(r.is_ok()) << r.status().to_string();
    EXPECT_EQ(r->num_triangles(), 0u);
  }
}

TEST(PlyOffStlBadInput, HugeCountIsRefusedBeforeAllocating) {
  // 'element vertex 4000000000' (96 GB of positions) in a few hundred bytes:
  // refused from the header alone, fast, with no allocation attempt.
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty double x\nproperty double y\n"
      "property double z\nend_header\n";
  s.append(200, '\0');
  auto r = parse(s, "huge.ply");
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().error(), geom::Error::kBadInput);
  EXPECT_EQ(r.status().to_string(),
            "huge.ply:3: element 'vertex' claims 4000000000 records of at least 24 bytes "
            "each, but only 200 bytes are left in the file");
}

TEST(PlyOffStlBadInput, RandomTruncationsNeverCrash) {
  // Every prefix of a valid binary PLY, OFF and STL either parses or fails
  // with kBadInput and a location (no crash, no other error kind).
  TempDir dir;
  const Mesh m = sample_mesh();
  for (const char* name : {"t.ply", "t.off", "t.stl"}) {
    for (bool bin : {true, false}) {
      geom::WriteOptions wo;
      wo.binary = bin;
      ASSERT_TRUE(geom::write_mesh(dir.file(name), m, wo).is_ok());
      const std::string full = testing_files::read_bytes(dir.file(name));
      for (size_t n = 0; n + 1 < full.size(); ++n) {
        auto r = parse(full.substr(0, n), name);
        if (r.is_ok()) continue;
        EXPECT_EQ(r.status().error(), geom::Error::kBadInput) << name << " " << n;
        const auto& loc = r.status().loc();
        ASSERT_TRUE(loc.has_value());
      }
    }
  }
}

}  // namespace
