// Binary PLY layouts drawn at random (every scalar type for coordinates,
// colours and list counts and indices, extra properties before and after
// each one, polygons, both byte orders), each read against the values the
// generator wrote and against its ascii twin, which the text reader parses;
// and malformed records at random places, whose messages must name the
// record and byte the record-by-record reader names.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "geom/io.h"

namespace {

enum class T { i8, u8, i16, u16, i32, u32, f32, f64 };
const char* name(T t) {
  static const char* k[] = {"char", "uchar", "short", "ushort", "int", "uint", "float", "double"};
  return k[int(t)];
}
bool is_float(T t) { return t == T::f32 || t == T::f64; }
double max_of(T t) {
  static const double k[] = {127, 255, 32767, 65535, 2147483647.0, 4294967295.0, 1, 1};
  return k[int(t)];
}
double min_of(T t) {
  static const double k[] = {-128, 0, -32768, 0, -2147483648.0, 0, -1, -1};
  return k[int(t)];
}

// One PLY written twice, binary (either byte order) and ascii, from the same values.
struct Twin {
  bool big = false;
  std::string bin, text;
  template <class V>
  void put_raw(V v) {
    unsigned char b[sizeof(V)];
    std::memcpy(b, &v, sizeof(V));
    if (big != (std::endian::native == std::endian::big))
      for (size_t i = 0; i < sizeof(V) / 2; ++i) std::swap(b[i], b[sizeof(V) - 1 - i]);
    bin.append(reinterpret_cast<const char*>(b), sizeof(V));
  }
  // Writes v (representable in t) and returns the value a reader must see.
  double put(T t, double v) {
    char buf[40];
    switch (t) {
      case T::i8: put_raw(int8_t(v)); break;
      case T::u8: put_raw(uint8_t(v)); break;
      case T::i16: put_raw(int16_t(v)); break;
      case T::u16: put_raw(uint16_t(v)); break;
      case T::i32: put_raw(int32_t(v)); break;
      case T::u32: put_raw(uint32_t(v)); break;
      case T::f32: v = double(float(v)), put_raw(float(v)); break;
      case T::f64: put_raw(v); break;
    }
    std::snprintf(buf, sizeof buf, is_float(t) ? "%.17g " : "%.0f ", v);
    text += buf;
    return v;
  }
  void end_record() { text += "\n"; }
};

struct Prop {
  std::string name;
  T type;
};

// A random value of type t; integers within the type's range, floats of any magnitude.
double draw(std::mt19937& rng, T t) {
  if (is_float(t)) return std::ldexp(std::uniform_real_distribution<double>(-1, 1)(rng), int(rng() % 40) - 20);
  return std::floor(std::uniform_real_distribution<double>(min_of(t), max_of(t))(rng));
}

struct Case {
  std::string bin, text;
  geom::Mesh expected;  // what the generator wrote (triangles only when every face is one)
  bool all_triangles = true;
  size_t face_record_start = 0;  // byte offset of the first face record in `bin`
};

Case make_case(uint32_t seed) {
  std::mt19937 rng(seed);
  auto pick = [&](std::initializer_list<T> ts) { return *(ts.begin() + rng() % ts.size()); };
  const T all[] = {T::i8, T::u8, T::i16, T::u16, T::i32, T::u32, T::f32, T::f64};
  Case c;
  Twin w;
  w.big = rng() % 2;
  const size_t nv = 3 + rng() % 300, nf = 1 + rng() % 400;
  // Vertex properties: the roles in random order among skipped extras of random types.
  std::vector<Prop> vp;
  const T coord = pick({T::f32, T::f64, T::i16, T::i32, T::u8});
  for (const char* n : {"x", "y", "z"}) vp.push_back({n, coord});
  const bool normals = rng() % 2, colors = rng() % 2, alpha = colors && rng() % 2, uvs = rng() % 2;
  if (normals)
    for (const char* n : {"nx", "ny", "nz"}) vp.push_back({n, T::f32});
  const T ct = pick({T::u8, T::u16, T::f32, T::i8});
  if (colors)
    for (const char* n : {"red", "green", "blue"}) vp.push_back({n, ct});
  if (alpha) vp.push_back({"alpha", ct});
  if (uvs)
    for (const char* n : {"s", "t"}) vp.push_back({n, pick({T::f32, T::f64})});
  for (int k = int(rng() % 3); k > 0; --k) vp.push_back({"extra" + std::to_string(k), all[rng() % 8]});
  std::shuffle(vp.begin(), vp.end(), rng);
  // Faces: the index list among scalars before and after it.
  std::vector<Prop> pre, post;
  for (int k = int(rng() % 3); k > 0; --k) pre.push_back({"pre" + std::to_string(k), all[rng() % 8]});
  for (int k = int(rng() % 3); k > 0; --k) post.push_back({"post" + std::to_string(k), all[rng() % 8]});
  const T count_t = pick({T::u8, T::i8, T::u16, T::i16, T::i32, T::u32});
  std::vector<T> index_ts = {T::i32, T::u32};
  if (nv < 32768) index_ts.insert(index_ts.end(), {T::i16, T::u16});
  if (nv < 128) index_ts.insert(index_ts.end(), {T::u8, T::i8});
  const T index_t = index_ts[rng() % index_ts.size()];
  const bool polygons = rng() % 4 == 0;

  std::string head = "element vertex " + std::to_string(nv) + "\n";
  for (const Prop& p : vp) head += "property " + std::string(name(p.type)) + " " + p.name + "\n";
  head += "element face " + std::to_string(nf) + "\n";
  for (const Prop& p : pre) head += "property " + std::string(name(p.type)) + " " + p.name + "\n";
  head += "property list " + std::string(name(count_t)) + " " + name(index_t) + " vertex_indices\n";
  for (const Prop& p : post) head += "property " + std::string(name(p.type)) + " " + p.name + "\n";
  head += "end_header\n";
  w.bin = std::string("ply\nformat ") + (w.big ? "binary_big_endian" : "binary_little_endian") + " 1.0\n" + head;
  w.text = "ply\nformat ascii 1.0\n" + head;

  geom::Mesh& m = c.expected;
  m.positions.assign(nv, {0, 0, 0});
  if (normals) m.normals.assign(nv, {0, 0, 0});
  if (colors) m.colors.assign(nv, {0, 0, 0, 1});
  if (uvs) m.uvs.assign(nv, {0, 0});
  for (size_t i = 0; i < nv; ++i) {
    for (const Prop& p : vp) {
      const double v = w.put(p.type, draw(rng, p.type));
      if (p.name == "x") m.positions[i][0] = v;
      if (p.name == "y") m.positions[i][1] = v;
      if (p.name == "z") m.positions[i][2] = v;
      if (p.name == "nx") m.normals[i][0] = v;
      if (p.name == "ny") m.normals[i][1] = v;
      if (p.name == "nz") m.normals[i][2] = v;
      const double scale = is_float(p.type) ? 1.0 : max_of(p.type);
      if (p.name == "red") m.colors[i][0] = float(v / scale);
      if (p.name == "green") m.colors[i][1] = float(v / scale);
      if (p.name == "blue") m.colors[i][2] = float(v / scale);
      if (p.name == "alpha") m.colors[i][3] = float(v / scale);
      if (p.name == "s") m.uvs[i][0] = v;
      if (p.name == "t") m.uvs[i][1] = v;
    }
    w.end_record();
  }
  c.face_record_start = w.bin.size();
  for (size_t f = 0; f < nf; ++f) {
    for (const Prop& p : pre) w.put(p.type, draw(rng, p.type));
    const size_t n = polygons && rng() % 2 ? 4 + rng() % 3 : 3;
    c.all_triangles &= n == 3;
    w.put(count_t, double(n));
    std::vector<uint32_t> corners;
    for (size_t k = 0; k < n; ++k) corners.push_back(uint32_t(rng() % nv));
    for (uint32_t v : corners) w.put(index_t, double(v));
    if (n == 3) m.triangles.push_back({corners[0], corners[1], corners[2]});
    for (const Prop& p : post) w.put(p.type, draw(rng, p.type));
    w.end_record();
  }
  c.bin = w.bin;
  c.text = w.text;
  return c;
}

geom::Result<geom::Mesh> parse(const std::string& bytes, const std::string& name) {
  return geom::parse_mesh(bytes, name, geom::ReadOptions{});
}

TEST(PlyBinaryLayouts, EveryRandomLayoutReadsWhatWasWrittenAndEqualsItsAsciiTwin) {
  int polygon_cases = 0;
  for (uint32_t seed = 1; seed <= 120; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Case c = make_case(seed);
    auto b = parse(c.bin, "b.ply");
    auto a = parse(c.text, "a.ply");
    ASSERT_TRUE(b.is_ok()) << b.status().to_string();
    ASSERT_TRUE(a.is_ok()) << a.status().to_string();
    EXPECT_EQ(b->positions, c.expected.positions);
    EXPECT_EQ(b->normals, c.expected.normals);
    EXPECT_EQ(b->colors, c.expected.colors);
    EXPECT_EQ(b->uvs, c.expected.uvs);
    if (c.all_triangles) {
      EXPECT_EQ(b->triangles, c.expected.triangles);
    }
    polygon_cases += !c.all_triangles;
    EXPECT_EQ(b->positions, a->positions);
    EXPECT_EQ(b->triangles, a->triangles);
    EXPECT_EQ(b->colors, a->colors);
    EXPECT_EQ(b->uvs, a->uvs);
  }
  EXPECT_GT(polygon_cases, 5);  // the draw reaches polygons
}

// A face record broken at a random place: the message names that face and the byte where its record starts.
TEST(PlyBinaryLayouts, ABrokenFaceIsNamedWhereverItIs) {
  for (uint32_t seed = 200; seed < 240; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    // Little-endian triangles, uint8 counts, int32 indices, no extra face properties, so that
    // face k's record is 13 bytes at a known offset.
    std::string bin;
    const size_t nv = 10, nf = 50;
    bin =
        "ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\nproperty float y\n"
        "property float z\nelement face 50\nproperty list uchar int vertex_indices\nend_header\n";
    for (size_t i = 0; i < 3 * nv; ++i) {
      const float f = float(i);
      bin.append(reinterpret_cast<const char*>(&f), 4);
    }
    const size_t faces_at = bin.size();
    for (size_t f = 0; f < nf; ++f) {
      bin.push_back(char(3));
      for (int32_t v : {int32_t(f % nv), int32_t((f + 1) % nv), int32_t((f + 2) % nv)})
        bin.append(reinterpret_cast<const char*>(&v), 4);
    }
    const size_t k = rng() % nf;
    const size_t rec = faces_at + 13 * k;
    const int what = int(rng() % 3);
    if (what == 0) {  // an index out of range
      const int32_t bad = int32_t(nv);
      std::memcpy(&bin[rec + 1 + 4 * (rng() % 3)], &bad, 4);
    } else if (what == 1) {  // a negative index
      const int32_t bad = -5;
      std::memcpy(&bin[rec + 1 + 4 * (rng() % 3)], &bad, 4);
    } else {  // two corners
      bin[rec] = char(2);
    }
    auto r = parse(bin, "bad.ply");
    ASSERT_FALSE(r.is_ok());
    EXPECT_EQ(r.status().error(), geom::Error::kBadInput);
    const std::string msg = r.status().message();
    if (what == 2) {
      EXPECT_NE(msg.find("face with 2 vertices (face " + std::to_string(k) + ")"), std::string::npos) << msg;
    } else {
      EXPECT_NE(msg.find("face " + std::to_string(k) + " uses vertex " + (what == 0 ? "10" : "-5")), std::string::npos)
          << msg;
    }
    ASSERT_TRUE(r.status().loc().has_value());
    EXPECT_EQ(r.status().loc()->byte, int64_t(rec));
  }
}

TEST(PlyBinaryLayouts, ANonFiniteVertexAndATruncatedFileAreNamed) {
  for (uint32_t seed = 300; seed < 320; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Case c = make_case(seed);
    std::mt19937 rng(seed);
    // Cut inside the faces: an unexpected end of file (or, when the header's count cannot fit what
    // is left, that count refused up front), never a mesh.
    std::string cut = c.bin.substr(0, c.face_record_start + rng() % (c.bin.size() - c.face_record_start));
    auto r = parse(cut, "cut.ply");
    ASSERT_FALSE(r.is_ok());
    EXPECT_EQ(r.status().error(), geom::Error::kBadInput);
    const std::string msg = r.status().message();
    EXPECT_TRUE(msg.find("end of file") != std::string::npos || msg.find("bytes are left in the file") != msg.npos)
        << msg;
  }
  // A NaN y in vertex 7 of float coordinates.
  std::string bin =
      "ply\nformat binary_little_endian 1.0\nelement vertex 9\nproperty float x\nproperty float y\n"
      "property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n";
  const size_t at = bin.size();
  for (int i = 0; i < 27; ++i) {
    const float f = i == 7 * 3 + 1 ? std::nanf("") : float(i);
    bin.append(reinterpret_cast<const char*>(&f), 4);
  }
  geom::ReadOptions o;
  o.allow_empty = true;
  auto r = geom::parse_mesh(bin, "nan.ply", o);
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("vertex 7 has a non-finite coordinate"), std::string::npos)
      << r.status().message();
  ASSERT_TRUE(r.status().loc().has_value());
  EXPECT_EQ(r.status().loc()->byte, int64_t(at + 7 * 12));
}

}  // namespace

namespace {

// No vertex and no face: read as an empty mesh (nothing to point a column into).
TEST(PlyBinaryLayouts, EmptyElementsReadAsAnEmptyMesh) {
  const std::string bin =
      "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n"
      "property float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n";
  geom::ReadOptions o;
  o.allow_empty = true;
  auto r = geom::parse_mesh(bin, "empty.ply", o);
  ASSERT_TRUE(r.is_ok()) << r.status().to_string();
  EXPECT_TRUE(r->positions.empty());
  EXPECT_TRUE(r->triangles.empty());
}

}  // namespace
