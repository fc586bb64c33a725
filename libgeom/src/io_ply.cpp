// PLY reader (ascii, binary little and big endian) and writer (binary little
// endian or ascii), our own rather than OpenMesh's so that every face is kept
// exactly as the file has it and errors carry a line or byte offset.
//
// Reader: any element order; unknown elements and properties (lists included)
// are skipped; `face` lists `vertex_indices` / `vertex_index` of any count and
// index type, polygons triangulated; `tristrips` (-1 restarts a strip;
// stitching triangles with a repeated vertex are dropped); vertex x y z,
// nx ny nz, u v (also s t, texture_u texture_v, texture_s texture_t),
// red green blue [alpha] (integer types scaled by their maximum, so uchar is
// /255; float types taken as is); a face list `texcoord` (MeshLab's per-corner
// uvs, 2 floats per corner) becomes corner uvs when there are no vertex uvs.
// Header counts are checked against the bytes present before allocating.
//
// Writer: `property double x y z`, `float nx ny nz`, `float u v` (we chose
// u v over s t: it is what most readers look for first), `uchar red green
// blue alpha`, faces as `list uchar uint vertex_indices`.
#include <fast_float/fast_float.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string_view>
#include <type_traits>
#include <vector>

#include "internal/formats.h"
#include "internal/line_chunks.h"
#include "internal/number_format.h"
#include "internal/record_encode.h"
#include "internal/text_scanner.h"
#include "internal/triangulate.h"

namespace geom::detail {

namespace {

enum class PlyType : uint8_t { kInvalid, kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

PlyType parse_type(std::string_view s) {
  struct Name {
    const char* a;
    const char* b;
    PlyType t;
  };
  static constexpr Name kNames[] = {
      {"char", "int8", PlyType::kInt8},        {"uchar", "uint8", PlyType::kUint8},
      {"short", "int16", PlyType::kInt16},     {"ushort", "uint16", PlyType::kUint16},
      {"int", "int32", PlyType::kInt32},       {"uint", "uint32", PlyType::kUint32},
      {"float", "float32", PlyType::kFloat32}, {"double", "float64", PlyType::kFloat64},
  };
  for (const Name& n : kNames)
    if (s == n.a || s == n.b) return n.t;
  return PlyType::kInvalid;
}

size_t type_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
    case PlyType::kInvalid: return 0;
  }
  return 0;
}

bool is_float_type(PlyType t) { return t == PlyType::kFloat32 || t == PlyType::kFloat64; }

/// Scale that maps an integer color channel to [0,1] (uchar: 255).
double color_scale(PlyType t) {
  switch (t) {
    case PlyType::kInt8: return 127.0;
    case PlyType::kUint8: return 255.0;
    case PlyType::kInt16: return 32767.0;
    case PlyType::kUint16: return 65535.0;
    case PlyType::kInt32: return 2147483647.0;
    case PlyType::kUint32: return 4294967295.0;
    default: return 1.0;
  }
}

enum class Role : uint8_t { kSkip, kX, kY, kZ, kNx, kNy, kNz, kU, kV, kR, kG, kB, kA, kIndices, kTexcoord };

struct Property {
  std::string name;
  PlyType type = PlyType::kInvalid;  // scalar type, or the item type of a list
  bool is_list = false;
  PlyType count_type = PlyType::kInvalid;
  Role role = Role::kSkip;
};

enum class ElementKind { kOther, kVertex, kFace, kStrips };

struct Element {
  std::string name;
  int64_t count = 0;
  int64_t line = 0;  // header line, for messages
  ElementKind kind = ElementKind::kOther;
  std::vector<Property> props;
};

enum class Encoding { kNone, kAscii, kLittle, kBig };

// Binary body reader: every read checks the bytes left first.
class BinarySource {
 public:
  static constexpr bool kBinary = true;
  BinarySource(std::string_view s, size_t pos, bool swap, const std::string& path)
      : s_(s), pos_(pos), swap_(swap), path_(path) {}

  Status begin_record(const Element&, int64_t) {
    record_ = pos_;
    return Status::ok();
  }
  Status end_record() { return Status::ok(); }

  Status scalar(PlyType t, double& out, const Element& e, int64_t rec) {
    const size_t n = type_size(t);
    if (s_.size() - pos_ < n) return truncated(e, rec);
    unsigned char b[8];
    std::memcpy(b, s_.data() + pos_, n);
    if (swap_) std::reverse(b, b + n);
    pos_ += n;
    switch (t) {
      case PlyType::kInt8: out = static_cast<int8_t>(b[0]); break;
      case PlyType::kUint8: out = b[0]; break;
      case PlyType::kInt16: out = load<int16_t>(b); break;
      case PlyType::kUint16: out = load<uint16_t>(b); break;
      case PlyType::kInt32: out = load<int32_t>(b); break;
      case PlyType::kUint32: out = load<uint32_t>(b); break;
      case PlyType::kFloat32: out = load<float>(b); break;
      case PlyType::kFloat64: out = load<double>(b); break;
      case PlyType::kInvalid: out = 0; break;
    }
    return Status::ok();
  }

  Status skip(PlyType t, uint64_t n, const Element& e, int64_t rec) {
    if (n > (s_.size() - pos_) / type_size(t)) return truncated(e, rec);
    pos_ += n * type_size(t);
    return Status::ok();
  }

  /// Skips `count` records of `size` bytes each (elements of scalars only).
  Status skip_records(uint64_t count, size_t size, const Element& e) {
    if (size && count > (s_.size() - pos_) / size) return truncated(e, static_cast<int64_t>((s_.size() - pos_) / size));
    pos_ += count * size;
    return Status::ok();
  }

  FileLoc record_loc() const { return FileLoc{path_, 0, static_cast<int64_t>(record_)}; }

  // Raw access for the fixed-layout fast paths of read_element.
  const unsigned char* here() const { return reinterpret_cast<const unsigned char*>(s_.data()) + pos_; }
  size_t left() const { return s_.size() - pos_; }
  size_t offset() const { return pos_; }
  void advance(size_t n) { pos_ += n; }
  bool swapped() const { return swap_; }
  FileLoc loc_at(size_t byte) const { return FileLoc{path_, 0, static_cast<int64_t>(byte)}; }
  // One value of type t at p as a double (the file's byte order).
  static double value(PlyType t, const unsigned char* p, bool swap) {
    unsigned char b[8];
    const size_t n = type_size(t);
    std::memcpy(b, p, n);
    if (swap) std::reverse(b, b + n);
    switch (t) {
      case PlyType::kInt8: return static_cast<int8_t>(b[0]);
      case PlyType::kUint8: return b[0];
      case PlyType::kInt16: return load<int16_t>(b);
      case PlyType::kUint16: return load<uint16_t>(b);
      case PlyType::kInt32: return load<int32_t>(b);
      case PlyType::kUint32: return load<uint32_t>(b);
      case PlyType::kFloat32: return load<float>(b);
      case PlyType::kFloat64: return load<double>(b);
      case PlyType::kInvalid: return 0;
    }
    return 0;
  }

 private:
  template <class T>
  static T load(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
  Status truncated(const Element& e, int64_t rec) const {
    return bad_input("unexpected end of file in element '" + e.name + "' record " + std::to_string(rec) + " of " +
                         std::to_string(e.count) + " (the file has " + std::to_string(s_.size()) + " bytes)",
                     FileLoc{path_, 0, static_cast<int64_t>(pos_)});
  }

  std::string_view s_;
  size_t pos_;
  size_t record_ = 0;
  bool swap_;
  const std::string& path_;
};

// Ascii body reader: one record per line.
class AsciiSource {
 public:
  static constexpr bool kBinary = false;
  explicit AsciiSource(TextScanner& sc) : sc_(sc) {}

  Status begin_record(const Element& e, int64_t rec) {
    if (!sc_.next_line(0))
      return sc_.error("unexpected end of file: element '" + e.name + "' has " + std::to_string(rec) + " of " +
                       std::to_string(e.count) + " records");
    return Status::ok();
  }
  Status end_record() {
    if (!sc_.at_line_end()) return sc_.error("more values on the line than the header declares");
    return Status::ok();
  }

  Status scalar(PlyType t, double& out, const Element& e, int64_t) {
    std::string_view tok;
    if (!sc_.next_token(tok)) return sc_.error("fewer values on the line than element '" + e.name + "' declares");
    if (!is_float_type(t)) {
      int64_t i;
      if (TextScanner::to_int64(tok, i)) {
        out = static_cast<double>(i);
        return Status::ok();
      }
      // Some writers print integers as "3.0"; accept integral values.
      if (TextScanner::to_double(tok, out) && std::isfinite(out) && out == std::floor(out)) return Status::ok();
      return sc_.error(quoted(tok) + " is not an integer");
    }
    if (!TextScanner::to_double(tok, out)) return sc_.error(quoted(tok) + " is not a number");
    // A `float` property holds a float: round as a binary file would.
    if (t == PlyType::kFloat32) out = static_cast<double>(static_cast<float>(out));
    return Status::ok();
  }

  Status skip(PlyType t, uint64_t n, const Element& e, int64_t rec) {
    double v;
    for (uint64_t k = 0; k < n; ++k) VISCELL_RETURN_IF_ERROR(scalar(t, v, e, rec));
    return Status::ok();
  }

  FileLoc record_loc() const { return sc_.loc(); }

 private:
  TextScanner& sc_;
};

struct Body {
  std::vector<Vec3d> positions;
  std::vector<Vec3d> normals;
  std::vector<Vec2d> uvs;
  std::vector<Vec4f> colors;
  // Faces as read, before triangulation: corners of face f are
  // corners[start[f] .. start[f+1]). Strip triangles are stored as 3-corner faces.
  std::vector<uint32_t> corners;
  std::vector<size_t> start{0};
  std::vector<Vec2d> corner_uvs;  // aligned with `corners` while tex_ok
  bool tex_ok = true;
  bool any_tex = false;
};

// Stores scalar v of vertex i under the property's role.
inline void store_vertex_value(const Property& p, size_t i, double v, Body& body, bool has_normals, bool has_uvs,
                               bool has_colors, bool has_alpha) {
  switch (p.role) {
    case Role::kX: body.positions[i][0] = v; break;
    case Role::kY: body.positions[i][1] = v; break;
    case Role::kZ: body.positions[i][2] = v; break;
    case Role::kNx:
      if (has_normals) body.normals[i][0] = v;
      break;
    case Role::kNy:
      if (has_normals) body.normals[i][1] = v;
      break;
    case Role::kNz:
      if (has_normals) body.normals[i][2] = v;
      break;
    case Role::kU:
      if (has_uvs) body.uvs[i][0] = v;
      break;
    case Role::kV:
      if (has_uvs) body.uvs[i][1] = v;
      break;
    case Role::kR:
      if (has_colors) body.colors[i][0] = static_cast<float>(v / color_scale(p.type));
      break;
    case Role::kG:
      if (has_colors) body.colors[i][1] = static_cast<float>(v / color_scale(p.type));
      break;
    case Role::kB:
      if (has_colors) body.colors[i][2] = static_cast<float>(v / color_scale(p.type));
      break;
    case Role::kA:
      if (has_colors && has_alpha) body.colors[i][3] = static_cast<float>(v / color_scale(p.type));
      break;
    default: break;
  }
}

// The value at p of C++ type T in the file's byte order (fixed-size loads the compiler inlines).
template <class T>
inline T load_as(const unsigned char* p, bool swap) {
  using U = std::conditional_t<
      sizeof(T) == 1, uint8_t,
      std::conditional_t<sizeof(T) == 2, uint16_t, std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>>;
  U u;
  std::memcpy(&u, p, sizeof u);
  if (swap) {
    if constexpr (sizeof(U) == 2) u = __builtin_bswap16(u);
    if constexpr (sizeof(U) == 4) u = __builtin_bswap32(u);
    if constexpr (sizeof(U) == 8) u = __builtin_bswap64(u);
  }
  return std::bit_cast<T>(u);
}

// Calls f(T{}) with the C++ type of PLY type t; false (f not called) for kInvalid.
template <class F>
bool with_cpp_type(PlyType t, F&& f) {
  switch (t) {
    case PlyType::kInt8: f(int8_t{}); return true;
    case PlyType::kUint8: f(uint8_t{}); return true;
    case PlyType::kInt16: f(int16_t{}); return true;
    case PlyType::kUint16: f(uint16_t{}); return true;
    case PlyType::kInt32: f(int32_t{}); return true;
    case PlyType::kUint32: f(uint32_t{}); return true;
    case PlyType::kFloat32: f(float{}); return true;
    case PlyType::kFloat64: f(double{}); return true;
    case PlyType::kInvalid: return false;
  }
  return false;
}

// Where a vertex property's values go: every `stride`-th double of d, or float of f divided by
// `scale` (colours), as store_vertex_value stores them one at a time.
struct VertexColumn {
  size_t off = 0;
  PlyType type = PlyType::kInvalid;
  double* d = nullptr;
  float* f = nullptr;
  size_t stride = 0;
  double scale = 1;
};

VertexColumn vertex_column(const Property& p, size_t off, Body& body, bool has_normals, bool has_uvs, bool has_colors,
                           bool has_alpha) {
  VertexColumn c;
  c.off = off;
  c.type = p.type;
  auto pos = [&](std::vector<Vec3d>& v, int k) { c.d = v.data()->data() + k, c.stride = 3; };
  auto col = [&](int k) {
    c.f = body.colors.data()->data() + k, c.stride = 4;
    c.scale = color_scale(p.type);
  };
  switch (p.role) {
    case Role::kX: pos(body.positions, 0); break;
    case Role::kY: pos(body.positions, 1); break;
    case Role::kZ: pos(body.positions, 2); break;
    case Role::kNx:
      if (has_normals) pos(body.normals, 0);
      break;
    case Role::kNy:
      if (has_normals) pos(body.normals, 1);
      break;
    case Role::kNz:
      if (has_normals) pos(body.normals, 2);
      break;
    case Role::kU:
      if (has_uvs) c.d = body.uvs.data()->data(), c.stride = 2;
      break;
    case Role::kV:
      if (has_uvs) c.d = body.uvs.data()->data() + 1, c.stride = 2;
      break;
    case Role::kR:
      if (has_colors) col(0);
      break;
    case Role::kG:
      if (has_colors) col(1);
      break;
    case Role::kB:
      if (has_colors) col(2);
      break;
    case Role::kA:
      if (has_colors && has_alpha) col(3);
      break;
    default: break;
  }
  return c;
}

// Faces of one integer-typed index list among scalars (pre / post bytes before and after it), all
// valid: appends them and returns the bytes read; nullopt at the first record that is not plainly
// valid (truncated, a count below 3, an index out of range), which the general loop then reports.
template <class C, class I>
std::optional<size_t> read_faces_typed(const unsigned char* p0, size_t left, int64_t count, size_t pre, size_t post,
                                       bool swap, uint64_t nv, Body& body) {
  const unsigned char* at = p0;
  const unsigned char* end = p0 + left;
  for (int64_t r = 0; r < count; ++r) {
    if (size_t(end - at) < pre + sizeof(C)) return std::nullopt;
    at += pre;
    const C c = load_as<C>(at, swap);
    at += sizeof(C);
    if constexpr (std::is_signed_v<C>)
      if (c < 0) return std::nullopt;
    const uint64_t n = uint64_t(c);
    if (n < 3 || n > size_t(end - at) / sizeof(I)) return std::nullopt;
    for (uint64_t k = 0; k < n; ++k, at += sizeof(I)) {
      const I v = load_as<I>(at, swap);
      if constexpr (std::is_signed_v<I>)
        if (v < 0) return std::nullopt;
      if (uint64_t(v) >= nv) return std::nullopt;
      body.corners.push_back(uint32_t(v));
    }
    body.start.push_back(body.corners.size());
    if (size_t(end - at) < post) return std::nullopt;
    at += post;
  }
  return size_t(at - p0);
}

// Binary elements of a fixed layout without a Status per value: vertices of scalars, and faces of
// one vertex index list among scalars. Returns false (nothing consumed) for any other layout or a
// truncated element, which the general path then reads and reports.
bool read_binary_fast(BinarySource& src, const Element& e, Body& body, bool has_normals, bool has_uvs, bool has_colors,
                      bool has_alpha, Status* status) {
  const bool swap = src.swapped();
  const uint64_t nv = body.positions.size();
  if (e.kind == ElementKind::kVertex) {
    size_t size = 0;
    std::vector<std::pair<size_t, const Property*>> used;
    for (const Property& p : e.props) {
      if (p.is_list) return false;
      if (p.role != Role::kSkip) used.push_back({size, &p});
      size += type_size(p.type);
    }
    if (size == 0 || uint64_t(e.count) > src.left() / size) return false;
    if (uint64_t(e.count) != nv) return false;  // a second vertex element: the general path
    const unsigned char* base = src.here();
    const size_t start = src.offset();
    const size_t n = size_t(e.count);
    // Column by column, property order (a repeated role keeps the last, as one record at a time would).
    for (const auto& [off, p] : used) {
      if (n == 0) break;  // no column to point into
      const VertexColumn c = vertex_column(*p, off, body, has_normals, has_uvs, has_colors, has_alpha);
      if (!c.d && !c.f) continue;
      with_cpp_type(c.type, [&](auto tag) {
        using T = decltype(tag);
        const unsigned char* q = base + c.off;
        if (c.d)
          for (size_t r = 0; r < n; ++r, q += size) c.d[r * c.stride] = static_cast<double>(load_as<T>(q, swap));
        else
          for (size_t r = 0; r < n; ++r, q += size)
            c.f[r * c.stride] = static_cast<float>(static_cast<double>(load_as<T>(q, swap)) / c.scale);
      });
    }
    for (size_t r = 0; r < n; ++r) {
      const Vec3d& q = body.positions[r];
      if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) {
        *status =
            bad_input("vertex " + std::to_string(r) + " has a non-finite coordinate", src.loc_at(start + r * size));
        return true;
      }
    }
    src.advance(n * size);
    return true;
  }
  if (e.kind != ElementKind::kFace) return false;
  const Property* list = nullptr;
  for (const Property& p : e.props)
    if (p.is_list) {
      if (p.role != Role::kIndices || list) return false;  // texture lists and others: general path
      list = &p;
    }
  if (!list) return false;
  if (!is_float_type(list->count_type) && !is_float_type(list->type)) {
    size_t pre = 0, post = 0;
    bool before = true;
    for (const Property& p : e.props)
      if (p.is_list) before = false;
      else (before ? pre : post) += type_size(p.type);
    const size_t corners0 = body.corners.size(), start0 = body.start.size();
    std::optional<size_t> used;
    with_cpp_type(list->count_type, [&](auto ct) {
      with_cpp_type(list->type, [&](auto it) {
        if constexpr (std::is_integral_v<decltype(ct)> && std::is_integral_v<decltype(it)>)
          used =
              read_faces_typed<decltype(ct), decltype(it)>(src.here(), src.left(), e.count, pre, post, swap, nv, body);
      });
    });
    if (used) {
      if (e.count > 0) body.tex_ok = false;  // faces without texcoords clear it, as in the general path
      src.advance(*used);
      return true;
    }
    body.corners.resize(corners0);  // the record-by-record loop below names what is wrong
    body.start.resize(start0);
  }
  const unsigned char* p0 = src.here();
  const unsigned char* end = p0 + src.left();
  const unsigned char* at = p0;
  const size_t start = src.offset();
  const size_t count_size = type_size(list->count_type), item = type_size(list->type);
  for (int64_t r = 0; r < e.count; ++r) {
    const unsigned char* rec = at;
    for (const Property& p : e.props) {
      if (!p.is_list) {
        if (size_t(end - at) < type_size(p.type)) return false;
        at += type_size(p.type);
        continue;
      }
      if (size_t(end - at) < count_size) return false;
      const double cnt = BinarySource::value(p.count_type, at, swap);
      at += count_size;
      // The record's location, built only for a message (a FileLoc holds the path: a string per face otherwise).
      auto loc = [&] { return src.loc_at(start + size_t(rec - p0)); };
      if (cnt < 0) {
        *status = bad_input("negative list count " + std::to_string(static_cast<int64_t>(cnt)) + " in element '" +
                                e.name + "' record " + std::to_string(r),
                            loc());
        return true;
      }
      const uint64_t n = static_cast<uint64_t>(cnt);
      if (n < 3) {
        *status = bad_input("face with " + std::to_string(n) + " vertices (face " + std::to_string(r) + ")", loc());
        return true;
      }
      if (n > size_t(end - at) / item) return false;
      for (uint64_t k = 0; k < n; ++k, at += item) {
        const double v = BinarySource::value(p.type, at, swap);
        if (v < 0 || v >= static_cast<double>(nv)) {
          *status = bad_input("face " + std::to_string(r) + " uses vertex " + std::to_string(static_cast<int64_t>(v)) +
                                  " but there are " + std::to_string(nv) + " vertices",
                              loc());
          return true;
        }
        body.corners.push_back(static_cast<uint32_t>(v));
      }
      body.start.push_back(body.corners.size());
    }
    body.tex_ok = false;  // a face without texcoords clears it, as in the general path
  }
  src.advance(size_t(at - p0));
  return true;
}

template <class Source>
Status read_element(Source& src, const Element& e, Body& body, bool has_normals, bool has_uvs, bool has_colors,
                    bool has_alpha) {
  const uint64_t nv = body.positions.size();
  // Fast path: unknown binary elements of scalars are skipped in one step.
  if constexpr (Source::kBinary) {
    if (e.kind == ElementKind::kOther &&
        std::none_of(e.props.begin(), e.props.end(), [](const Property& p) { return p.is_list; })) {
      size_t size = 0;
      for (const Property& p : e.props) size += type_size(p.type);
      return src.skip_records(static_cast<uint64_t>(e.count), size, e);
    }
    Status st = Status::ok();
    // A truncated element is left to the general path; the lists it may have consumed are undone.
    const size_t corners = body.corners.size(), starts = body.start.size();
    if (read_binary_fast(src, e, body, has_normals, has_uvs, has_colors, has_alpha, &st)) return st;
    body.corners.resize(corners);
    body.start.resize(starts);
  }
  std::vector<double> tc;
  std::vector<int64_t> strip;
  for (int64_t r = 0; r < e.count; ++r) {
    VISCELL_RETURN_IF_ERROR(src.begin_record(e, r));
    tc.clear();
    size_t face_corners = 0;
    bool face_has_tex = false;
    for (const Property& p : e.props) {
      if (!p.is_list) {
        double v = 0;
        if (p.role == Role::kSkip) {
          VISCELL_RETURN_IF_ERROR(src.skip(p.type, 1, e, r));
          continue;
        }
        VISCELL_RETURN_IF_ERROR(src.scalar(p.type, v, e, r));
        store_vertex_value(p, static_cast<size_t>(r), v, body, has_normals, has_uvs, has_colors, has_alpha);
        continue;
      }
      double cnt = 0;
      VISCELL_RETURN_IF_ERROR(src.scalar(p.count_type, cnt, e, r));
      if (cnt < 0)
        return bad_input("negative list count " + std::to_string(static_cast<int64_t>(cnt)) + " in element '" + e.name +
                             "' record " + std::to_string(r),
                         src.record_loc());
      const uint64_t n = static_cast<uint64_t>(cnt);
      if (p.role == Role::kIndices && e.kind == ElementKind::kFace) {
        if (n < 3)
          return bad_input("face with " + std::to_string(n) + " vertices (face " + std::to_string(r) + ")",
                           src.record_loc());
        for (uint64_t k = 0; k < n; ++k) {
          double v;
          VISCELL_RETURN_IF_ERROR(src.scalar(p.type, v, e, r));
          if (v < 0 || v >= static_cast<double>(nv))
            return bad_input("face " + std::to_string(r) + " uses vertex " + std::to_string(static_cast<int64_t>(v)) +
                                 " but there are " + std::to_string(nv) + " vertices",
                             src.record_loc());
          body.corners.push_back(static_cast<uint32_t>(v));
        }
        face_corners = n;
        body.start.push_back(body.corners.size());
      } else if (p.role == Role::kIndices && e.kind == ElementKind::kStrips) {
        strip.clear();
        for (uint64_t k = 0; k < n; ++k) {
          double v;
          VISCELL_RETURN_IF_ERROR(src.scalar(p.type, v, e, r));
          if (v < -1 || v >= static_cast<double>(nv))
            return bad_input("triangle strip " + std::to_string(r) + " uses vertex " +
                                 std::to_string(static_cast<int64_t>(v)) + " but there are " + std::to_string(nv) +
                                 " vertices",
                             src.record_loc());
          strip.push_back(static_cast<int64_t>(v));
        }
        // -1 restarts the strip; odd triangles swap their first two corners
        // so that the whole strip keeps one orientation.
        size_t run = 0;
        for (size_t k = 0; k < strip.size(); ++k) {
          if (strip[k] < 0) {
            run = 0;
            continue;
          }
          if (++run < 3) continue;
          uint32_t a = static_cast<uint32_t>(strip[k - 2]), b = static_cast<uint32_t>(strip[k - 1]),
                   c = static_cast<uint32_t>(strip[k]);
          if ((run - 3) % 2 == 1) std::swap(a, b);
          if (a == b || b == c || a == c) continue;  // stitching triangle, not a face
          body.corners.insert(body.corners.end(), {a, b, c});
          body.start.push_back(body.corners.size());
        }
        body.tex_ok = false;
      } else if (p.role == Role::kTexcoord) {
        if (n > 64 * 1024) return src.skip(p.type, n, e, r);
        for (uint64_t k = 0; k < n; ++k) {
          double v;
          VISCELL_RETURN_IF_ERROR(src.scalar(p.type, v, e, r));
          tc.push_back(v);
        }
        face_has_tex = true;
      } else {
        VISCELL_RETURN_IF_ERROR(src.skip(p.type, n, e, r));
      }
    }
    VISCELL_RETURN_IF_ERROR(src.end_record());
    if (e.kind == ElementKind::kVertex) {
      const Vec3d& q = body.positions[static_cast<size_t>(r)];
      if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2]))
        return bad_input("vertex " + std::to_string(r) + " has a non-finite coordinate", src.record_loc());
    } else if (e.kind == ElementKind::kFace && body.tex_ok) {
      if (face_has_tex && tc.size() == 2 * face_corners) {
        for (size_t k = 0; k < face_corners; ++k) body.corner_uvs.push_back({tc[2 * k], tc[2 * k + 1]});
        body.any_tex = true;
      } else {
        body.tex_ok = false;
      }
    }
  }
  return Status::ok();
}

Role vertex_role(const std::string& n) {
  if (n == "x") return Role::kX;
  if (n == "y") return Role::kY;
  if (n == "z") return Role::kZ;
  if (n == "nx") return Role::kNx;
  if (n == "ny") return Role::kNy;
  if (n == "nz") return Role::kNz;
  if (n == "u" || n == "s" || n == "texture_u" || n == "texture_s") return Role::kU;
  if (n == "v" || n == "t" || n == "texture_v" || n == "texture_t") return Role::kV;
  if (n == "red" || n == "diffuse_red") return Role::kR;
  if (n == "green" || n == "diffuse_green") return Role::kG;
  if (n == "blue" || n == "diffuse_blue") return Role::kB;
  if (n == "alpha" || n == "diffuse_alpha") return Role::kA;
  return Role::kSkip;
}

// ---- the parallel ascii body reader ----

inline bool ascii_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// One token of [p, e) after whitespace: [*tb, *te); false at the line end.
inline bool ascii_token(const char*& p, const char* e, const char** tb) {
  while (p < e && ascii_space(*p)) ++p;
  if (p == e) return false;
  *tb = p;
  while (p < e && !ascii_space(*p)) ++p;
  return true;
}

// A value of type t as AsciiSource::scalar reads it, for the tokens it
// reads the same way: integers as optional '+'/'-' and digits (no "3.0"),
// finite floats by fast_float (float32 rounded). False: leave it to AsciiSource.
inline bool ascii_value(const char* b, const char* e, PlyType t, double& out) {
  if (b < e && *b == '+') ++b;
  if (!is_float_type(t)) {
    bool neg = false;
    if (b < e && *b == '-') {
      neg = true;
      ++b;
    }
    if (b == e || e - b > 18) return false;
    int64_t v = 0;
    for (; b < e; ++b) {
      if (*b < '0' || *b > '9') return false;
      v = v * 10 + (*b - '0');
    }
    out = static_cast<double>(neg ? -v : v);
    return true;
  }
  auto r = fast_float::from_chars(b, e, out);
  // Non-finite values are left to the record reader, which names their line.
  if (r.ec != std::errc() || r.ptr != e || !std::isfinite(out)) return false;
  if (t == PlyType::kFloat32) out = static_cast<double>(static_cast<float>(out));
  return true;
}

struct AsciiChunk {
  const char* begin;
  const char* end;
  int64_t records = 0;  // non-empty lines
  bool ok = true;
  std::vector<uint32_t> corners;  // faces of the chunk, as in Body
  std::vector<uint32_t> counts;
};

// The ascii body on threads: the lines cut into chunks, counted (a record is
// a non-empty line), then each chunk parses its records knowing their
// numbers. Handles vertex elements of scalars (any role), face elements of
// one index list and scalars, other elements of scalars; false (nothing
// kept) for anything else, or for any value, count or index AsciiSource
// would read differently or refuse, which then reads the body itself.
bool read_ascii_fast(std::string_view bytes, size_t body_start, size_t chunk_bytes,
                     const std::vector<Element>& elements, Body& body, bool has_normals, bool has_uvs, bool has_colors,
                     bool has_alpha) {
  std::vector<int64_t> first{0};  // records of element k: [first[k], first[k + 1])
  for (const Element& e : elements) {
    if (e.kind == ElementKind::kStrips) return false;
    int lists = 0;
    for (const Property& p : e.props) {
      if (!p.is_list) continue;
      if (e.kind != ElementKind::kFace || p.role != Role::kIndices || ++lists > 1) return false;
    }
    first.push_back(first.back() + e.count);
  }
  const auto cut = split_at_line_breaks(bytes.data() + body_start, bytes.size() - body_start, chunk_bytes);
  const size_t count = cut.size();
  std::vector<AsciiChunk> chunks(count);
  for (size_t c = 0; c < count; ++c) chunks[c].begin = cut[c].first, chunks[c].end = cut[c].second;
  auto for_lines = [](const AsciiChunk& ch, auto&& f) {
    for (const char* p = ch.begin; p < ch.end;) {
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', size_t(ch.end - p)));
      const char* le = nl ? nl : ch.end;
      const char* q = p;
      while (q < le && ascii_space(*q)) ++q;
      if (q < le && !f(q, le)) return;
      p = nl ? nl + 1 : ch.end;
    }
  };
  tbb::parallel_for(size_t(0), count, [&](size_t c) {
    for_lines(chunks[c], [&](const char*, const char*) {
      ++chunks[c].records;
      return true;
    });
  });
  std::vector<int64_t> rec0(count + 1, 0);
  for (size_t c = 0; c < count; ++c) rec0[c + 1] = rec0[c] + chunks[c].records;
  if (rec0[count] != first.back()) return false;  // AsciiSource says what is missing or left over
  const uint64_t nv = body.positions.size();
  tbb::parallel_for(size_t(0), count, [&](size_t c) {
    AsciiChunk& ch = chunks[c];
    int64_t r = rec0[c];
    size_t k = size_t(std::upper_bound(first.begin(), first.end(), r) - first.begin()) - 1;
    // At most this chunk's records are faces, most of them triangles: no regrowth on the way.
    ch.counts.reserve(size_t(ch.records));
    ch.corners.reserve(3 * size_t(ch.records));
    for_lines(ch, [&](const char* p, const char* le) {
      // More records than the first pass counted (the file changed under the mapping): give up.
      while (k + 1 < first.size() && r >= first[k + 1]) ++k;
      if (k + 1 >= first.size()) {
        ch.ok = false;
        return false;
      }
      const Element& e = elements[k];
      const int64_t rec = r - first[k];
      ++r;
      const char* tb;
      for (const Property& p_ : e.props) {
        double v;
        if (!ascii_token(p, le, &tb) || !ascii_value(tb, p, p_.is_list ? p_.count_type : p_.type, v)) {
          ch.ok = false;
          return false;
        }
        if (!p_.is_list) {
          if (p_.role != Role::kSkip && e.kind == ElementKind::kVertex)
            store_vertex_value(p_, static_cast<size_t>(rec), v, body, has_normals, has_uvs, has_colors, has_alpha);
          continue;
        }
        if (v < 3 || v > 1e6) {
          ch.ok = false;
          return false;
        }
        const uint32_t nc = static_cast<uint32_t>(v);
        for (uint32_t i = 0; i < nc; ++i) {
          double id;
          if (!ascii_token(p, le, &tb) || !ascii_value(tb, p, p_.type, id) || id < 0 || id >= static_cast<double>(nv)) {
            ch.ok = false;
            return false;
          }
          ch.corners.push_back(static_cast<uint32_t>(id));
        }
        ch.counts.push_back(nc);
      }
      if (ascii_token(p, le, &tb)) {  // more values than the header declares
        ch.ok = false;
        return false;
      }
      if (e.kind == ElementKind::kVertex) {  // a float32 overflow: the record reader names the line
        const Vec3d& q = body.positions[static_cast<size_t>(rec)];
        if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) {
          ch.ok = false;
          return false;
        }
      }
      return true;
    });
  });
  for (const AsciiChunk& ch : chunks)
    if (!ch.ok) return false;
  // Joined by prefix sums of the chunks' faces and corners, each chunk copied on its own thread.
  std::vector<size_t> face0(count + 1, 0), corner0(count + 1, 0);
  for (size_t c = 0; c < count; ++c) {
    face0[c + 1] = face0[c] + chunks[c].counts.size();
    corner0[c + 1] = corner0[c] + chunks[c].corners.size();
  }
  const size_t faces_before = body.start.size() - 1, corners_before = body.corners.size();
  body.corners.resize(corners_before + corner0[count]);
  body.start.resize(faces_before + 1 + face0[count]);
  tbb::parallel_for(size_t(0), count, [&](size_t c) {
    const AsciiChunk& ch = chunks[c];
    std::copy(ch.corners.begin(), ch.corners.end(), body.corners.begin() + std::ptrdiff_t(corners_before + corner0[c]));
    size_t at = body.start[faces_before] + corner0[c];
    size_t* out = body.start.data() + faces_before + 1 + face0[c];
    for (uint32_t nc : ch.counts) *out++ = at += nc;
  });
  return true;
}

// ---- writer helpers ----

void put_float(std::string& out, float v) {
  char buf[32];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

template <class T>
void put_le(std::string& out, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

uint8_t to_u8(float c) {
  float k = std::clamp(c, 0.f, 1.f) * 255.f;
  return static_cast<uint8_t>(std::lround(k));
}

}  // namespace

Result<Mesh> parse_ply(std::string_view bytes, const std::string& path, std::vector<Warning>& warnings,
                       size_t ascii_chunk_bytes, bool* read_in_parallel) {
  // CAD exporters write headers whose lines end in CR alone (Mac line ends), binary data after them:
  // read such a header (and an ASCII body) as if its line ends were LF.
  if (bytes.size() > 4 && bytes.compare(0, 4, "ply\r") == 0 && bytes[4] != '\n') {
    const size_t end = bytes.find("end_header\r");
    if (end != std::string::npos) {
      std::string fixed(bytes);
      const bool ascii = fixed.find("format ascii", 0) < end;
      std::replace(fixed.begin(), ascii ? fixed.end() : fixed.begin() + std::ptrdiff_t(end + 11), '\r', '\n');
      warnings.push_back(
          {"ply_cr_line_ends", "the PLY header's lines end in CR alone; read as line ends", FileLoc{path, 1, -1}});
      return parse_ply(fixed, path, warnings);
    }
  }
  auto at_line = [&](int64_t line) { return FileLoc{path, line, -1}; };
  if (bytes.compare(0, 3, "ply") != 0 || (bytes.size() > 3 && bytes[3] != '\n' && bytes[3] != '\r'))
    return bad_input("not a PLY file (the first line is not 'ply')", FileLoc{path, 1, 0});

  TextScanner sc(bytes, path);
  (void)sc.next_line(0);  // "ply"
  Encoding enc = Encoding::kNone;
  std::vector<Element> elements;
  bool ended = false;
  while (!ended) {
    if (!sc.next_line(0)) return bad_input("the PLY header has no end_header", at_line(sc.line_number()));
    std::string_view line = sc.line();
    int64_t bad = first_invalid_utf8(line);
    if (bad >= 0) {
      size_t off = static_cast<size_t>(line.data() - bytes.data() + bad);
      return bad_input("byte " + describe_byte(static_cast<unsigned char>(bytes[off])) +
                           " is not UTF-8 text in the PLY header (is end_header missing?)",
                       FileLoc{path, sc.line_number(), static_cast<int64_t>(off)});
    }
    std::string_view kw;
    (void)sc.next_token(kw);
    if (kw == "comment" || kw == "obj_info") continue;
    if (kw == "end_header") {
      ended = true;
    } else if (kw == "format") {
      std::string_view f, ver;
      if (!sc.next_token(f) || !sc.next_token(ver) || !sc.at_line_end())
        return sc.error("expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      if (enc != Encoding::kNone) return sc.error("a second format line");
      if (f == "ascii") enc = Encoding::kAscii;
      else if (f == "binary_little_endian") enc = Encoding::kLittle;
      else if (f == "binary_big_endian") enc = Encoding::kBig;
      else return sc.error("unknown PLY format '" + std::string(f) + "'");
    } else if (kw == "element") {
      std::string_view name, cnt;
      int64_t c;
      if (!sc.next_token(name) || !sc.next_token(cnt) || !sc.at_line_end())
        return sc.error("expected 'element <name> <count>'");
      if (!TextScanner::to_int64(cnt, c)) return sc.error("element count '" + std::string(cnt) + "' is not an integer");
      if (c < 0) return sc.error("negative element count " + std::to_string(c));
      Element e;
      e.name = std::string(name);
      e.count = c;
      e.line = sc.line_number();
      e.kind = name == "vertex"      ? ElementKind::kVertex
               : name == "face"      ? ElementKind::kFace
               : name == "tristrips" ? ElementKind::kStrips
                                     : ElementKind::kOther;
      for (const Element& o : elements)
        if (o.kind != ElementKind::kOther && o.kind == e.kind) return sc.error("a second '" + e.name + "' element");
      elements.push_back(std::move(e));
    } else if (kw == "property") {
      if (elements.empty()) return sc.error("a property before any element");
      Property p;
      std::string_view t, name;
      if (!sc.next_token(t)) return sc.error("expected a property type");
      if (t == "list") {
        std::string_view ct, it;
        if (!sc.next_token(ct) || !sc.next_token(it) || !sc.next_token(name) || !sc.at_line_end())
          return sc.error("expected 'property list <count type> <item type> <name>'");
        p.is_list = true;
        p.count_type = parse_type(ct);
        p.type = parse_type(it);
        if (p.count_type == PlyType::kInvalid) return sc.error("unknown PLY type '" + std::string(ct) + "'");
        if (p.type == PlyType::kInvalid) return sc.error("unknown PLY type '" + std::string(it) + "'");
        if (is_float_type(p.count_type)) return sc.error("a list count must have an integer type");
      } else {
        if (!sc.next_token(name) || !sc.at_line_end()) return sc.error("expected 'property <type> <name>'");
        p.type = parse_type(t);
        if (p.type == PlyType::kInvalid) return sc.error("unknown PLY type '" + std::string(t) + "'");
      }
      p.name = std::string(name);
      Element& e = elements.back();
      if (e.kind == ElementKind::kVertex && !p.is_list) p.role = vertex_role(p.name);
      if (p.is_list && (e.kind == ElementKind::kFace || e.kind == ElementKind::kStrips) &&
          (p.name == "vertex_indices" || p.name == "vertex_index")) {
        for (const Property& o : e.props)
          if (o.role == Role::kIndices) return sc.error("a second vertex index list");
        if (is_float_type(p.type)) return sc.error("vertex indices must have an integer type");
        p.role = Role::kIndices;
      }
      if (p.is_list && e.kind == ElementKind::kFace && p.name == "texcoord") p.role = Role::kTexcoord;
      if (p.role != Role::kSkip && p.role != Role::kIndices)
        for (const Property& o : e.props)
          if (o.role == p.role) return sc.error("property '" + p.name + "' given twice");
      e.props.push_back(std::move(p));
    } else {
      return sc.error("unknown PLY header line '" + std::string(kw) + "'");
    }
  }
  const int64_t end_line = sc.line_number();
  const size_t body_start = sc.offset();
  if (enc == Encoding::kNone) return bad_input("the PLY header has no format line", at_line(end_line));

  // What the header promises.
  const Element* vertex = nullptr;
  bool roles[16] = {};
  for (const Element& e : elements) {
    if (e.kind == ElementKind::kVertex) {
      vertex = &e;
      for (const Property& p : e.props) roles[static_cast<int>(p.role)] = true;
    }
    if ((e.kind == ElementKind::kFace || e.kind == ElementKind::kStrips) &&
        std::none_of(e.props.begin(), e.props.end(), [](const Property& p) { return p.role == Role::kIndices; }))
      return bad_input("element '" + e.name + "' has no vertex_indices list", at_line(e.line));
  }
  if (!vertex) return bad_input("the PLY header has no vertex element", at_line(end_line));
  if (!roles[int(Role::kX)] || !roles[int(Role::kY)] || !roles[int(Role::kZ)])
    return bad_input("the vertex element lacks one of the properties x, y, z", at_line(vertex->line));
  const bool has_normals = roles[int(Role::kNx)] && roles[int(Role::kNy)] && roles[int(Role::kNz)];
  const bool has_uvs = roles[int(Role::kU)] && roles[int(Role::kV)];
  const bool has_colors = roles[int(Role::kR)] && roles[int(Role::kG)] && roles[int(Role::kB)];
  const bool has_alpha = roles[int(Role::kA)];

  // Every record needs a minimal number of bytes (binary: its scalars and
  // list counts; ascii: one character and one separator per value), so a
  // count that cannot fit in what follows the header is refused here,
  // before anything is allocated.
  const uint64_t left = bytes.size() - body_start;
  uint64_t used = 0;
  for (const Element& e : elements) {
    uint64_t min_size = 0;
    for (const Property& p : e.props)
      min_size += enc == Encoding::kAscii ? 2 : type_size(p.is_list ? p.count_type : p.type);
    if (enc == Encoding::kAscii) min_size = std::max<uint64_t>(min_size, 2);
    const uint64_t avail = left + (enc == Encoding::kAscii ? 1 : 0) - std::min(used, left);
    const uint64_t c = static_cast<uint64_t>(e.count);
    if (min_size && c > avail / min_size)
      return bad_input("element '" + e.name + "' claims " + std::to_string(c) + " records of at least " +
                           std::to_string(min_size) + " bytes each, but only " + std::to_string(avail) +
                           " bytes are left in the file",
                       at_line(e.line));
    used += c * min_size;
  }

  if (enc == Encoding::kAscii)
    VISCELL_RETURN_IF_ERROR(check_utf8_text(bytes, body_start, path, " in an ascii PLY body"));

  Body body;
  const size_t nv = static_cast<size_t>(vertex->count);
  body.positions.assign(nv, Vec3d{0, 0, 0});
  if (has_normals) body.normals.assign(nv, Vec3d{0, 0, 0});
  if (has_uvs) body.uvs.assign(nv, Vec2d{0, 0});
  if (has_colors) body.colors.assign(nv, Vec4f{0, 0, 0, 1});
  for (const Element& e : elements)
    if (e.kind == ElementKind::kFace) {
      body.start.reserve(static_cast<size_t>(e.count) + 1);
      body.corners.reserve(3 * static_cast<size_t>(e.count));
    }

  if (enc == Encoding::kAscii && ascii_chunk_bytes > 0 &&
      read_ascii_fast(bytes, body_start, ascii_chunk_bytes, elements, body, has_normals, has_uvs, has_colors,
                      has_alpha)) {
    if (read_in_parallel) *read_in_parallel = true;
  } else if (enc == Encoding::kAscii) {
    // The fast reader may have stored some values: AsciiSource overwrites every one of them.
    AsciiSource src(sc);
    for (const Element& e : elements)
      VISCELL_RETURN_IF_ERROR(read_element(src, e, body, has_normals, has_uvs, has_colors, has_alpha));
  } else {
    const bool file_big = enc == Encoding::kBig;
    const bool swap = file_big != (std::endian::native == std::endian::big);
    BinarySource src(bytes, body_start, swap, path);
    for (const Element& e : elements)
      VISCELL_RETURN_IF_ERROR(read_element(src, e, body, has_normals, has_uvs, has_colors, has_alpha));
  }

  Mesh m;
  m.positions = std::move(body.positions);
  m.normals = std::move(body.normals);
  m.uvs = std::move(body.uvs);
  m.colors = std::move(body.colors);
  const bool corner_uvs = body.tex_ok && body.any_tex && m.uvs.empty();
  const size_t nf = body.start.size() - 1;
  m.triangles.reserve(nf);
  std::vector<Vec3d> pts;
  std::vector<std::array<uint32_t, 3>> local;
  for (size_t f = 0; f < nf; ++f) {
    const size_t b = body.start[f], n = body.start[f + 1] - b;
    if (n == 3) {
      m.triangles.push_back({body.corners[b], body.corners[b + 1], body.corners[b + 2]});
      if (corner_uvs)
        for (size_t k = 0; k < 3; ++k) m.corner_uvs.push_back(body.corner_uvs[b + k]);
      continue;
    }
    pts.clear();
    local.clear();
    for (size_t k = 0; k < n; ++k) pts.push_back(m.positions[body.corners[b + k]]);
    triangulate_polygon(pts, local);
    for (const auto& t : local) {
      m.triangles.push_back({body.corners[b + t[0]], body.corners[b + t[1]], body.corners[b + t[2]]});
      if (corner_uvs)
        for (size_t k = 0; k < 3; ++k) m.corner_uvs.push_back(body.corner_uvs[b + t[k]]);
    }
  }
  return m;
}

Result<Encoded> encode_ply(const Mesh& input, const WriteOptions& o) {
  // Corner attributes split into vertices; the split copy lives as long as the streamed body.
  auto split = std::make_shared<Mesh>();
  const Mesh& m = per_vertex_view(input, *split);
  const bool bin = o.binary;
  const bool nrm = !m.normals.empty(), uv = !m.uvs.empty(), col = !m.colors.empty();
  std::string out;
  out += "ply\nformat ";
  out += bin ? "binary_little_endian" : "ascii";
  out += " 1.0\ncomment written by viscell\nelement vertex " + std::to_string(m.positions.size()) + "\n";
  out += "property double x\nproperty double y\nproperty double z\n";
  if (nrm) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (uv) out += "property float u\nproperty float v\n";
  if (col) out += "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
  out += "element face " + std::to_string(m.triangles.size()) + "\n";
  out += "property list uchar uint vertex_indices\nend_header\n";

  if (bin) {
    static_assert(std::endian::native == std::endian::little, "binary records are copied as little-endian bytes");
    const size_t vertex_bytes = 24 + (nrm ? 12 : 0) + (uv ? 8 : 0) + (col ? 4 : 0);
    Encoded e = encoded_bytes(std::move(out));
    e.stream_rest = [&m, split, nrm, uv, col, vertex_bytes](AtomicWriter& w) -> Status {
      VISCELL_RETURN_IF_ERROR(stream_records(w, m.positions.size(), vertex_bytes, [&](size_t i, char* d) {
        auto put = [&](auto v) {
          std::memcpy(d, &v, sizeof v);
          d += sizeof v;
        };
        for (double c : m.positions[i]) put(c);
        if (nrm)
          for (double c : m.normals[i]) put(static_cast<float>(c));
        if (uv)
          for (double c : m.uvs[i]) put(static_cast<float>(c));
        if (col)
          for (float c : m.colors[i]) put(to_u8(c));
      }));
      return stream_records(w, m.triangles.size(), 13, [&](size_t t, char* d) {
        d[0] = 3;
        std::memcpy(d + 1, m.triangles[t].data(), 12);
      });
    };
    return e;
  }
  append_records(out, m.positions.size(), [&](size_t i, std::string& s) {
    append_numbers(s, m.positions[i], o.precision);
    if (nrm)
      for (double c : m.normals[i]) {
        s += ' ';
        put_float(s, static_cast<float>(c));
      }
    if (uv)
      for (double c : m.uvs[i]) {
        s += ' ';
        put_float(s, static_cast<float>(c));
      }
    if (col)
      for (float c : m.colors[i]) {
        s += ' ';
        append_uint(s, to_u8(c));
      }
    s += '\n';
  });
  append_triangle_lines(out, m.triangles);
  return encoded_bytes(std::move(out));
}

}  // namespace geom::detail
