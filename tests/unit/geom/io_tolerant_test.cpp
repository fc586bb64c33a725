// What real exporters write that bends a format's rules (tests/data/tolerant,
// made by its make_fixtures.py): each file is read, its geometry is the unit
// square it was written as, and the report carries the warning that says what
// was tolerated. What is really broken still fails with the file and byte.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "geom/file_util.h"
#include "geom/io.h"
#include "test_paths.h"

namespace {

using geom::Mesh;

struct Read {
  Mesh mesh;
  std::vector<std::string> codes;
};

Read read(const std::string& name) {
  std::vector<geom::Warning> warnings;
  geom::ReadOptions o;
  o.warnings = &warnings;
  auto m = geom::read_mesh(testing_paths::data("tolerant/" + name), o);
  EXPECT_TRUE(m) << name << ": " << m.status().to_string();
  Read r;
  if (m) r.mesh = std::move(*m);
  for (const auto& w : warnings) {
    r.codes.push_back(w.code);
    EXPECT_FALSE(w.message.empty());
    EXPECT_NE(w.location.path.find(name), std::string::npos) << "a warning names its file";
  }
  return r;
}

// The unit square z = 0 of make_fixtures.py, as two triangles over four distinct corners.
void expect_unit_square(const Mesh& m, const std::string& name) {
  SCOPED_TRACE(name);
  ASSERT_EQ(m.triangles.size(), 2u);
  std::set<std::array<double, 3>> corners;
  for (const auto& t : m.triangles)
    for (uint32_t v : t) corners.insert(m.positions[v]);
  EXPECT_EQ(corners, (std::set<std::array<double, 3>>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
  double area = 0;
  for (const auto& t : m.triangles) {
    const auto &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    area += 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
  }
  EXPECT_DOUBLE_EQ(area, 1.0) << "both triangles counter-clockwise, seen from +z";
}

TEST(TolerantReaders, PlyLineEndsAndExtraElements) {
  for (const char* name : {"ply_crlf.ply", "ply_extra_elements.ply"}) {
    Read r = read(name);
    expect_unit_square(r.mesh, name);
    EXPECT_TRUE(r.codes.empty()) << name << " bends no rule";
  }
  for (const char* name : {"ply_cr_ascii.ply", "ply_cr_binary.ply"}) {
    Read r = read(name);
    expect_unit_square(r.mesh, name);
    EXPECT_EQ(r.codes, std::vector<std::string>{"ply_cr_line_ends"}) << name;
  }
}

TEST(TolerantReaders, ObjContinuationRelativeIndicesSkippedElementsMissingMaterial) {
  Read r = read("obj_tolerant.obj");
  expect_unit_square(r.mesh, "obj_tolerant.obj");
  EXPECT_EQ(r.codes, (std::vector<std::string>{"obj_elements_skipped", "obj_missing_material"}));
  ASSERT_EQ(r.mesh.materials.size(), 1u);
  EXPECT_EQ(r.mesh.materials[0].name, "nowhere");
}

TEST(TolerantReaders, StlTrailingBytesSolidHeaderAndColours) {
  Read t = read("stl_trailing_bytes.stl");
  expect_unit_square(t.mesh, "stl_trailing_bytes.stl");
  EXPECT_EQ(t.codes, std::vector<std::string>{"stl_trailing_bytes"});
  Read s = read("stl_solid_header_binary.stl");
  expect_unit_square(s.mesh, "stl_solid_header_binary.stl");
  EXPECT_EQ(s.codes, std::vector<std::string>{"stl_binary_solid_header"});

  // VisCAM: facet 0 (corners 0 1 2) red, facet 1 (0 2 3) blue; shared corners get the mean.
  auto colour_at = [](const Mesh& m, std::array<double, 3> p) {
    for (size_t v = 0; v < m.positions.size(); ++v)
      if (m.positions[v] == p) return m.colors.at(v);
    ADD_FAILURE() << "no vertex at the corner";
    return geom::Vec4f{};
  };
  Read v = read("stl_viscam_colors.stl");
  expect_unit_square(v.mesh, "stl_viscam_colors.stl");
  EXPECT_EQ(v.codes, std::vector<std::string>{"stl_facet_colors"});
  ASSERT_EQ(v.mesh.colors.size(), v.mesh.positions.size());
  EXPECT_EQ(colour_at(v.mesh, {1, 0, 0}), (geom::Vec4f{1, 0, 0, 1}));
  EXPECT_EQ(colour_at(v.mesh, {0, 1, 0}), (geom::Vec4f{0, 0, 1, 1}));
  EXPECT_EQ(colour_at(v.mesh, {0, 0, 0}), (geom::Vec4f{0.5f, 0, 0.5f, 1}));
  // Materialise: "COLOR=" header, bit 15 clear = valid, red in the low bits; facet 1 has none.
  Read mat = read("stl_materialise_colors.stl");
  EXPECT_EQ(mat.codes, std::vector<std::string>{"stl_facet_colors"});
  EXPECT_EQ(colour_at(mat.mesh, {1, 0, 0}), (geom::Vec4f{1, 0, 0, 1}));
  EXPECT_EQ(colour_at(mat.mesh, {0, 1, 0}), (geom::Vec4f{1, 1, 1, 1})) << "no coloured facet: white";
}

TEST(TolerantReaders, OffKeywordVariantsAndComments) {
  for (const char* name : {"off_coff.off", "off_noff.off", "off_stoff.off", "off_4off.off", "off_noff_dim.off"}) {
    Read r = read(name);
    expect_unit_square(r.mesh, name);
    EXPECT_TRUE(r.codes.empty()) << name;
  }
  EXPECT_EQ(read("off_coff.off").mesh.colors.at(2), (geom::Vec4f{1, 0, 0, 1}));
  EXPECT_EQ(read("off_noff.off").mesh.normals.at(3), (geom::Vec3d{0, 0, 1}));
  EXPECT_EQ(read("off_stoff.off").mesh.uvs.at(2), (geom::Vec2d{1, 1}));
}

TEST(TolerantReaders, WhatIsReallyBrokenStillFails) {
  // A whole facet's worth of extra bytes: the count is wrong, not padding.
  auto bytes = geom::read_file(testing_paths::data("tolerant/stl_trailing_bytes.stl"));
  ASSERT_TRUE(bytes);
  std::string longer = *bytes + std::string(50, '\0');
  geom::ReadOptions o;
  o.format = geom::MeshFormat::kStl;
  auto m = geom::parse_mesh(longer, "long.stl", o);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.status().error(), geom::Error::kBadInput);
  EXPECT_NE(m.status().to_string().find("byte 80"), std::string::npos) << m.status().to_string();
  // A CR-only PLY header without end_header.
  o.format = geom::MeshFormat::kPly;
  auto p = geom::parse_mesh("ply\rformat ascii 1.0\relement vertex 0\r", "cr.ply", o);
  ASSERT_FALSE(p);
  EXPECT_EQ(p.status().error(), geom::Error::kBadInput);
}

}  // namespace
