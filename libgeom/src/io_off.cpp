// OFF reader and writer (Geomview's [ST][C][N][4][n]OFF family, ascii).
//
// Reader: the header keyword may carry the counts on its own line
// ("OFF 8 6 12"); '#' starts a comment anywhere (CGAL writes a block of them
// before the keyword). One vertex per line: x y z [w for 4OFF] [nx ny nz for
// N] [r g b [a] for C] [s t for ST]. Vertex colors are 0-255 when every
// channel is written as an integer and 0-1 otherwise (MeshLab, CGAL and
// trimesh write integers, Geomview floats). Extra numbers on a vertex line of
// a plain OFF are ignored. Face lines are "n i1 .. in [color]"; face colors
// are ignored and polygons triangulated. "OFF BINARY" is not supported.
//
// Writer: the keyword names what is written ("CNOFF" for colors and
// normals, ...): x y z with WriteOptions::precision significant digits (17,
// the default, round-trips doubles exactly), normals and uvs likewise, colors
// as integers 0-255 (what most readers expect).
#include <algorithm>
#include <cmath>
#include <string_view>
#include <vector>

#include "internal/formats.h"
#include "internal/number_format.h"
#include "internal/record_encode.h"
#include "internal/text_scanner.h"
#include "internal/triangulate.h"

namespace geom::detail {

namespace {

bool is_integer_token(std::string_view t) {
  return t.find_first_of(".eEnNiI") == std::string_view::npos;  // no point, exponent, nan or inf
}

struct Keyword {
  bool st = false, c = false, n = false, four = false, ndim = false;
};

/// Parses "[ST][C][N][4][n]OFF"; the prefixes are accepted in any order.
bool parse_keyword(std::string_view k, Keyword& kw) {
  if (k.size() < 3 || k.substr(k.size() - 3) != "OFF") return false;
  k.remove_suffix(3);
  while (!k.empty()) {
    if (k.substr(0, 2) == "ST" && !kw.st) {
      kw.st = true;
      k.remove_prefix(2);
      continue;
    }
    const char ch = k.front();
    bool* flag = ch == 'C' ? &kw.c : ch == 'N' ? &kw.n : ch == '4' ? &kw.four : ch == 'n' ? &kw.ndim : nullptr;
    if (!flag || *flag) return false;
    *flag = true;
    k.remove_prefix(1);
  }
  return true;
}

}  // namespace

Result<Mesh> parse_off(std::string_view bytes, const std::string& path, size_t chunk_bytes, bool* read_in_parallel) {
  if (read_in_parallel) *read_in_parallel = false;
  VISCELL_RETURN_IF_ERROR(check_utf8_text(bytes, 0, path, ""));
  const size_t bom = bytes.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  TextScanner sc(bytes, path, bom);
  if (!sc.next_line()) return bad_input("empty file: no OFF header", FileLoc{path, 1, 0});
  std::string_view tok;
  (void)sc.next_token(tok);
  Keyword kw;
  if (!parse_keyword(tok, kw))
    return sc.error("not an OFF file (expected a keyword such as OFF, COFF or NOFF, found " + quoted(tok) + ")");
  // The remaining header values (dimension for nOFF, then the counts) may
  // follow on the keyword's line or on the next lines.
  auto header_int = [&](const char* what, int64_t& v) -> Status {
    while (!sc.next_token(tok))
      if (!sc.next_line()) return sc.error(std::string("unexpected end of file: expected the ") + what);
    if (tok == "BINARY") return Status(Error::kUnsupported, "binary OFF is not supported", sc.loc());
    if (!TextScanner::to_int64(tok, v))
      return sc.error(std::string("the ") + what + " '" + std::string(tok) + "' is not an integer");
    if (v < 0) return sc.error(std::string("negative ") + what + " " + std::to_string(v));
    return Status::ok();
  };
  if (kw.ndim) {
    int64_t dim = 0;
    VISCELL_RETURN_IF_ERROR(header_int("dimension", dim));
    if (dim != 3)
      return sc.error("only 3-dimensional nOFF files are supported, this one has dimension " + std::to_string(dim));
  }
  int64_t nv = 0, nf = 0, ne = 0;
  VISCELL_RETURN_IF_ERROR(header_int("vertex count", nv));
  VISCELL_RETURN_IF_ERROR(header_int("face count", nf));
  // The edge count is optional (and ignored) on the line of the face count.
  if (sc.next_token(tok)) {
    if (!TextScanner::to_int64(tok, ne) || ne < 0)
      return sc.error("the edge count '" + std::string(tok) + "' is not a non-negative integer");
    if (!sc.at_line_end()) return sc.error("unexpected values after the vertex, face and edge counts");
  }

  const int fixed = (kw.four ? 4 : 3) + (kw.n ? 3 : 0) + (kw.st ? 2 : 0) + (kw.c ? 3 : 0);
  // Each value takes a character and a separator, so a vertex line needs at
  // least 2·`fixed` bytes and any face line 2: refuse counts the file cannot
  // hold before allocating anything.
  const uint64_t left = bytes.size() - sc.offset() + 1;
  const uint64_t per_v = 2 * uint64_t(fixed);
  if (static_cast<uint64_t>(nv) > left / per_v || static_cast<uint64_t>(nf) > (left - nv * per_v) / 2)
    return sc.error("the header claims " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                    " faces, more than the " + std::to_string(left - 1) + " bytes left in the file can hold");

  Mesh m;
  const bool plain = !kw.four && !kw.n && !kw.st && !kw.c;
  if (plain && chunk_bytes > 0 && parse_off_body_fast(bytes, sc.offset(), nv, nf, m, chunk_bytes)) {
    if (read_in_parallel) *read_in_parallel = true;
    return m;
  }
  m.positions.resize(static_cast<size_t>(nv));
  if (kw.n) m.normals.resize(static_cast<size_t>(nv));
  if (kw.c) m.colors.resize(static_cast<size_t>(nv));
  if (kw.st) m.uvs.resize(static_cast<size_t>(nv));
  const int fixed_no_color = fixed - (kw.c ? 3 : 0);
  std::vector<std::string_view> toks;
  for (int64_t i = 0; i < nv; ++i) {
    if (!sc.next_line())
      return sc.error("unexpected end of file: the header claims " + std::to_string(nv) + " vertices, found " +
                      std::to_string(i));
    toks.clear();
    while (sc.next_token(tok)) toks.push_back(tok);
    const int have = static_cast<int>(toks.size());
    int ncol = 0;
    if (kw.c) {
      ncol = have - fixed_no_color;
      if (ncol != 3 && ncol != 4)
        return sc.error("vertex " + std::to_string(i) + " has " + std::to_string(have) + " values, expected " +
                        std::to_string(fixed_no_color + 3) + " or " + std::to_string(fixed_no_color + 4));
    } else if (have < fixed) {
      return sc.error("vertex " + std::to_string(i) + " has " + std::to_string(have) + " values, expected " +
                      std::to_string(fixed));
    }
    const int used = fixed_no_color + ncol;
    double v[16];
    for (int k = 0; k < used; ++k)
      if (!TextScanner::to_double(toks[k], v[k]))
        return sc.error(quoted(toks[k]) + " is not a number (vertex " + std::to_string(i) + ")");
    int at = 0;
    Vec3d p{v[0], v[1], v[2]};
    at = 3;
    if (kw.four) {
      const double w = v[at++];
      if (w == 0) return sc.error("vertex " + std::to_string(i) + " has the homogeneous coordinate 0");
      for (double& c : p) c /= w;
    }
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      return sc.error("vertex " + std::to_string(i) + " has a non-finite coordinate");
    m.positions[static_cast<size_t>(i)] = p;
    if (kw.n) {
      m.normals[static_cast<size_t>(i)] = {v[at], v[at + 1], v[at + 2]};
      at += 3;
    }
    if (kw.c) {
      bool ints = true;
      for (int k = 0; k < ncol; ++k) ints = ints && is_integer_token(toks[at + k]);
      Vec4f c{0, 0, 0, 1};
      for (int k = 0; k < ncol; ++k) {
        const double x = ints ? v[at + k] / 255.0 : v[at + k];
        if (!std::isfinite(x)) return sc.error("vertex " + std::to_string(i) + " has a non-finite color");
        c[k] = static_cast<float>(std::clamp(x, 0.0, 1.0));
      }
      m.colors[static_cast<size_t>(i)] = c;
      at += ncol;
    }
    if (kw.st) m.uvs[static_cast<size_t>(i)] = {v[at], v[at + 1]};
  }

  m.triangles.reserve(static_cast<size_t>(nf));
  std::vector<uint32_t> ids;
  std::vector<Vec3d> pts;
  std::vector<std::array<uint32_t, 3>> local;
  for (int64_t f = 0; f < nf; ++f) {
    if (!sc.next_line())
      return sc.error("unexpected end of file: the header claims " + std::to_string(nf) + " faces, found " +
                      std::to_string(f));
    int64_t n = 0;
    (void)sc.next_token(tok);
    if (!TextScanner::to_int64(tok, n))
      return sc.error("face " + std::to_string(f) + ": the vertex count '" + std::string(tok) + "' is not an integer");
    if (n < 0) return sc.error("face " + std::to_string(f) + " has a negative vertex count " + std::to_string(n));
    if (n < 3) return sc.error("face with " + std::to_string(n) + " vertices (face " + std::to_string(f) + ")");
    ids.clear();
    for (int64_t k = 0; k < n; ++k) {
      int64_t id;
      if (!sc.next_token(tok))
        return sc.error("face " + std::to_string(f) + " declares " + std::to_string(n) + " vertices but lists " +
                        std::to_string(k));
      if (!TextScanner::to_int64(tok, id))
        return sc.error("face " + std::to_string(f) + ": the index '" + std::string(tok) + "' is not an integer");
      if (id < 0 || id >= nv)
        return sc.error("face " + std::to_string(f) + " uses vertex " + std::to_string(id) + " but there are " +
                        std::to_string(nv) + " vertices");
      ids.push_back(static_cast<uint32_t>(id));
    }
    // Anything after the indices is the face's color: ignored.
    if (n == 3) {
      m.triangles.push_back({ids[0], ids[1], ids[2]});
      continue;
    }
    pts.clear();
    local.clear();
    for (uint32_t id : ids) pts.push_back(m.positions[id]);
    triangulate_polygon(pts, local);
    for (const auto& t : local) m.triangles.push_back({ids[t[0]], ids[t[1]], ids[t[2]]});
  }
  return m;
}

Result<Encoded> encode_off(const Mesh& input, const WriteOptions& o) {
  Mesh split;
  const Mesh& m = per_vertex_view(input, split);
  const bool nrm = !m.normals.empty(), uv = !m.uvs.empty(), col = !m.colors.empty();
  std::string out;
  if (uv) out += "ST";
  if (col) out += "C";
  if (nrm) out += "N";
  out += "OFF\n" + std::to_string(m.positions.size()) + ' ' + std::to_string(m.triangles.size()) + " 0\n";
  append_records(out, m.positions.size(), [&](size_t i, std::string& s) {
    append_numbers(s, m.positions[i], o.precision);
    if (nrm) {
      s += ' ';
      append_numbers(s, m.normals[i], o.precision);
    }
    if (col)
      for (float c : m.colors[i]) {
        s += ' ';
        append_int(s, std::lround(std::clamp(c, 0.f, 1.f) * 255.f));  // signed: NaN gives LONG_MIN, as before
      }
    if (uv) {
      s += ' ';
      append_numbers(s, m.uvs[i], o.precision);
    }
    s += '\n';
  });
  append_triangle_lines(out, m.triangles);
  return encoded_bytes(std::move(out));
}

}  // namespace geom::detail
