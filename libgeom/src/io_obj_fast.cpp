// The parallel OBJ reader: chunks cut at line breaks, parsed on threads with
// fast_float, joined by prefix sums of the element counts. Anything out of
// its way sends the file to the line-by-line reader (io_obj.cpp), which then
// reports what is wrong with its line; both give identical parts.
#include <fast_float/fast_float.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include "internal/line_chunks.h"
#include "internal/obj_parts.h"
#include "internal/text_scanner.h"
#include "internal/triangulate.h"

namespace geom::detail {

namespace {

constexpr int64_t kAbsent = std::numeric_limits<int64_t>::min();

// The whitespace of TextScanner.
inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// A face left for the join: relative indices, texture or normal indices, or
// more than three corners (triangulated against positions of any chunk).
struct Fixup {
  uint32_t tri;                // its first triangle slot in the chunk
  uint32_t first, count;       // corners [first, first + count) of the chunk
  uint32_t n_pos, n_vt, n_vn;  // elements of this chunk defined before the face
};

struct MaterialEvent {
  size_t tri;  // the first triangle of the chunk it applies to
  std::string name;
};

// One chunk's elements. Plain triangles (three absolute indices) go
// straight to `tris` (their texture / normal indices, if any, to `attr_*`); other faces hold placeholder slots and a
// Fixup, their indices as written: k > 0 becomes k − 1 (absolute), k < 0 stays (relative to the counts at the face),
// kAbsent.
struct Chunk {
  const char* begin = nullptr;
  const char* end = nullptr;
  bool ok = true;
  std::vector<Vec3d> pos;
  std::vector<Vec4f> col;  // empty until the chunk's first coloured vertex
  std::vector<Vec2d> vt;
  std::vector<Vec3d> vn;
  std::vector<std::array<uint32_t, 3>> tris;
  std::vector<ObjCorner> corners;
  std::vector<Fixup> fixups;
  std::vector<MaterialEvent> materials;
  std::vector<std::string> mtllibs;
  bool any_color = false, any_vt = false, any_vn = false;
  int64_t lines = 0, points = 0, first_skipped_line = 0;  // local line number (1-based), 0 = none
  int64_t line_count = 0;                                 // physical lines in the chunk
  std::vector<uint32_t> attr_tris;                        // plain triangles with texture or normal indices
  std::vector<ObjCorner> attr_corners;                    // their corners, 3 each (absolute; −1 = absent)
  std::vector<ObjCorner> fixup_corners;                   // after the join: 3 per fixup triangle, in order
};

// Parses numbers separated by whitespace in [p, e) (TextScanner::to_double:
// one optional '+', then the whole token); false when a token is not one or
// there are more than `max`.
bool parse_numbers(const char* p, const char* e, double* out, int max, int& got) {
  got = 0;
  for (;;) {
    while (p < e && is_space(*p)) ++p;
    if (p == e) return true;
    if (got == max) return false;
    if (*p == '+') ++p;
    auto r = fast_float::from_chars(p, e, out[got]);
    if (r.ec != std::errc() || (r.ptr < e && !is_space(*r.ptr))) return false;
    p = r.ptr;
    ++got;
  }
}

// One index field of a face corner (TextScanner::to_int64: optional '+', then
// an optional '-' and digits, all of the field); 0 is refused.
bool parse_index(const char* p, const char* e, int64_t& k) {
  if (p < e && *p == '+') ++p;
  bool neg = false;
  if (p < e && *p == '-') {
    neg = true;
    ++p;
  }
  if (p == e || e - p > 18) return false;
  int64_t v = 0;
  for (; p < e; ++p) {
    if (*p < '0' || *p > '9') return false;
    v = v * 10 + (*p - '0');
  }
  if (v == 0) return false;
  k = neg ? -v : v;
  return true;
}

bool parse_corner(const char* p, const char* e, ObjCorner& c) {
  int64_t out[3] = {kAbsent, kAbsent, kAbsent};
  int field = 0;
  const char* b = p;
  for (const char* q = p;; ++q) {
    if (q < e && *q != '/') continue;
    if (field > 2) return false;
    if (q == b) {
      if (field == 0) return false;
    } else {
      int64_t k;
      if (!parse_index(b, q, k)) return false;
      out[field] = k > 0 ? k - 1 : k;
    }
    ++field;
    if (q == e) break;
    b = q + 1;
  }
  c = {out[0], out[1], out[2]};
  return true;
}

void parse_chunk(Chunk& ch) {
  if (first_invalid_utf8(std::string_view(ch.begin, size_t(ch.end - ch.begin))) >= 0) {
    ch.ok = false;
    return;
  }
  const char* p = ch.begin;
  // Untouched reserved memory costs address space only: room for the shortest lines.
  const size_t bytes = size_t(ch.end - ch.begin);
  ch.pos.reserve(bytes / 24);
  ch.tris.reserve(bytes / 16);
  double v[8];
  while (p < ch.end) {
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', size_t(ch.end - p)));
    const char* le = nl ? nl : ch.end;
    const char* next = nl ? nl + 1 : ch.end;
    ++ch.line_count;
    // A continuation (a backslash before the break, '\r' aside) is left to the line reader.
    const char* t = le;
    while (t > p && t[-1] == '\r') --t;
    if (t > p && t[-1] == '\\') {
      ch.ok = false;
      return;
    }
    if (const void* hash = std::memchr(p, '#', size_t(le - p))) le = static_cast<const char*>(hash);
    while (le > p && is_space(le[-1])) --le;
    while (p < le && is_space(*p)) ++p;
    if (p == le) {
      p = next;
      continue;
    }
    const char* ke = p;
    while (ke < le && !is_space(*ke)) ++ke;
    const std::string_view key(p, size_t(ke - p));
    int got = 0;
    if (key == "v") {
      if (!parse_numbers(ke, le, v, 7, got) || got < 3 || got == 5 || !std::isfinite(v[0]) || !std::isfinite(v[1]) ||
          !std::isfinite(v[2])) {
        ch.ok = false;
        return;
      }
      if (got >= 6 && !ch.any_color) {
        ch.col.assign(ch.pos.size(), Vec4f{1.f, 1.f, 1.f, 1.f});
        ch.any_color = true;
      }
      ch.pos.push_back({v[0], v[1], v[2]});
      if (ch.any_color)
        ch.col.push_back(got >= 6 ? Vec4f{float(v[3]), float(v[4]), float(v[5]), 1.f} : Vec4f{1.f, 1.f, 1.f, 1.f});
    } else if (key == "vt") {
      if (!parse_numbers(ke, le, v, 3, got) || got < 1) {
        ch.ok = false;
        return;
      }
      ch.vt.push_back({v[0], got > 1 ? v[1] : 0.0});
    } else if (key == "vn") {
      if (!parse_numbers(ke, le, v, 3, got) || got < 3) {
        ch.ok = false;
        return;
      }
      ch.vn.push_back({v[0], v[1], v[2]});
    } else if (key == "f") {
      const uint32_t first = uint32_t(ch.corners.size());
      const char* q = ke;
      bool plain = true;       // absolute indices only
      bool with_attr = false;  // a texture or normal index among them
      for (;;) {
        while (q < le && is_space(*q)) ++q;
        if (q == le) break;
        const char* te = q;
        while (te < le && !is_space(*te)) ++te;
        ObjCorner c;
        if (!parse_corner(q, te, c)) {
          ch.ok = false;
          return;
        }
        ch.any_vt |= c.vt != kAbsent;
        ch.any_vn |= c.vn != kAbsent;
        plain &= c.v >= 0 && c.v <= int64_t(std::numeric_limits<uint32_t>::max()) && (c.vt == kAbsent || c.vt >= 0) &&
                 (c.vn == kAbsent || c.vn >= 0);
        with_attr |= c.vt != kAbsent || c.vn != kAbsent;
        ch.corners.push_back(c);
        q = te;
      }
      const uint32_t count = uint32_t(ch.corners.size()) - first;
      if (count < 3) {
        ch.ok = false;
        return;
      }
      if (plain && count == 3) {
        if (with_attr) {  // its corners kept for the attributes (absent ones as −1)
          ch.attr_tris.push_back(uint32_t(ch.tris.size()));
          for (uint32_t k = 0; k < 3; ++k) {
            ObjCorner c = ch.corners[first + k];
            if (c.vt == kAbsent) c.vt = -1;
            if (c.vn == kAbsent) c.vn = -1;
            ch.attr_corners.push_back(c);
          }
        }
        ch.tris.push_back(
            {uint32_t(ch.corners[first].v), uint32_t(ch.corners[first + 1].v), uint32_t(ch.corners[first + 2].v)});
        ch.corners.resize(first);
      } else {
        ch.fixups.push_back({uint32_t(ch.tris.size()), first, count, uint32_t(ch.pos.size()), uint32_t(ch.vt.size()),
                             uint32_t(ch.vn.size())});
        ch.tris.resize(ch.tris.size() + count - 2);
      }
    } else if (key == "usemtl" || key == "mtllib") {
      // statement_name: the rest of the line, leading spaces and tabs removed.
      const char* n = ke;
      while (n < le && (*n == ' ' || *n == '\t')) ++n;
      std::string name(n, size_t(le - n));
      if (key == "usemtl") ch.materials.push_back({ch.tris.size(), std::move(name)});
      else ch.mtllibs.push_back(std::move(name));
    } else if (key == "l" || key == "p") {
      (key == "l" ? ch.lines : ch.points) += 1;
      if (!ch.first_skipped_line) ch.first_skipped_line = ch.line_count;
    }
    p = next;
  }
}

// Resolves one index: absolute, or relative to `before` (the elements defined
// before the face); false when it falls outside [0, total).
inline bool resolve(int64_t& k, int64_t before, int64_t total) {
  if (k == kAbsent) {
    k = -1;
    return true;
  }
  if (k < 0) k += before;
  return k >= 0 && k < total;
}

}  // namespace

std::optional<ObjParts> parse_obj_fast(std::string_view bytes, size_t chunk_bytes) {
  // Chunks of about chunk_bytes (at least one, at most 4096), each ending after a line break.
  const auto cut = split_at_line_breaks(bytes.data(), bytes.size(), chunk_bytes);
  const size_t count = cut.size();
  std::vector<Chunk> chunks(count);
  for (size_t c = 0; c < count; ++c) chunks[c].begin = cut[c].first, chunks[c].end = cut[c].second;
  tbb::parallel_for(size_t(0), count, [&](size_t c) { parse_chunk(chunks[c]); });

  // Prefix sums of the element counts.
  std::vector<int64_t> pos0(count + 1, 0), vt0(count + 1, 0), vn0(count + 1, 0), line0(count + 1, 0);
  bool any_vt = false, any_vn = false, any_color = false;
  for (size_t c = 0; c < count; ++c) {
    if (!chunks[c].ok) return std::nullopt;
    pos0[c + 1] = pos0[c] + int64_t(chunks[c].pos.size());
    vt0[c + 1] = vt0[c] + int64_t(chunks[c].vt.size());
    vn0[c + 1] = vn0[c] + int64_t(chunks[c].vn.size());
    line0[c + 1] = line0[c] + chunks[c].line_count;
    any_vt |= chunks[c].any_vt;
    any_vn |= chunks[c].any_vn;
    any_color |= chunks[c].any_color;
  }
  const int64_t npos = pos0[count], nvt = vt0[count], nvn = vn0[count];
  if (npos > int64_t(std::numeric_limits<uint32_t>::max())) return std::nullopt;

  ObjParts out;
  // Materials, numbered in order of first use; the material in force at each chunk's start.
  std::map<std::string, int32_t> ids;
  std::vector<int32_t> start_mat(count, -1);
  std::vector<std::vector<int32_t>> event_ids(count);
  int32_t cur = -1;
  for (size_t c = 0; c < count; ++c) {
    start_mat[c] = cur;
    for (const MaterialEvent& e : chunks[c].materials) {
      auto [it, fresh] = ids.try_emplace(e.name, int32_t(out.m.materials.size()));
      if (fresh) {
        Material mat;
        mat.name = e.name;
        out.m.materials.push_back(mat);
      }
      cur = it->second;
      event_ids[c].push_back(cur);
      out.any_material = true;
    }
    for (std::string& lib : chunks[c].mtllibs) out.mtllibs.push_back(std::move(lib));
    out.lines += chunks[c].lines;
    out.points += chunks[c].points;
    if (!out.first_skipped && chunks[c].first_skipped_line) out.first_skipped = line0[c] + chunks[c].first_skipped_line;
  }

  out.m.positions.resize(size_t(npos));
  if (any_color) out.vcolors.resize(size_t(npos));
  const bool corners_needed = any_vt || any_vn;
  std::vector<uint8_t> ok(count, 1);
  tbb::parallel_for(size_t(0), count, [&](size_t c) {
    Chunk& ch = chunks[c];
    std::copy(ch.pos.begin(), ch.pos.end(), out.m.positions.begin() + pos0[c]);
    if (any_color) {
      if (ch.any_color) std::copy(ch.col.begin(), ch.col.end(), out.vcolors.begin() + pos0[c]);
      else std::fill(out.vcolors.begin() + pos0[c], out.vcolors.begin() + pos0[c + 1], Vec4f{1.f, 1.f, 1.f, 1.f});
    }
  });
  // Then (every position in place) the faces left for the join, and every index against the final counts.
  tbb::parallel_for(size_t(0), count, [&](size_t c) {
    Chunk& ch = chunks[c];
    std::vector<Vec3d> pts;
    std::vector<std::array<uint32_t, 3>> local;
    for (const Fixup& f : ch.fixups) {
      ObjCorner* poly = ch.corners.data() + f.first;
      const int64_t pos_before = pos0[c] + f.n_pos;
      bool in_range = true;  // every corner defined before the face (else the line reader fans it)
      for (uint32_t k = 0; k < f.count; ++k) {
        if (!resolve(poly[k].v, pos_before, npos) || !resolve(poly[k].vt, vt0[c] + f.n_vt, nvt) ||
            !resolve(poly[k].vn, vn0[c] + f.n_vn, nvn)) {
          ok[c] = 0;
          return;
        }
        in_range &= poly[k].v < pos_before;
      }
      local.clear();
      if (f.count == 3) {
        local.push_back({0, 1, 2});
      } else if (in_range) {
        pts.clear();
        for (uint32_t k = 0; k < f.count; ++k) pts.push_back(out.m.positions[size_t(poly[k].v)]);
        triangulate_polygon(pts, local);
      } else {
        for (uint32_t k = 1; k + 1 < f.count; ++k) local.push_back({0, k, k + 1});
      }
      for (size_t t = 0; t < local.size(); ++t) {
        ch.tris[f.tri + t] = {uint32_t(poly[local[t][0]].v), uint32_t(poly[local[t][1]].v),
                              uint32_t(poly[local[t][2]].v)};
        if (corners_needed)
          for (uint32_t k : local[t]) ch.fixup_corners.push_back(poly[k]);
      }
    }
    uint32_t top = 0;  // the plain triangles' indices (fixups are in range already)
    for (const auto& t : ch.tris) top = std::max({top, t[0], t[1], t[2]});
    if (!ch.tris.empty() && int64_t(top) >= npos) ok[c] = 0;
    for (const ObjCorner& k : ch.attr_corners)
      if (k.vt >= nvt || k.vn >= nvn) ok[c] = 0;
  });
  for (uint8_t o : ok)
    if (!o) return std::nullopt;

  std::vector<size_t> tri0(count + 1, 0);
  for (size_t c = 0; c < count; ++c) tri0[c + 1] = tri0[c] + chunks[c].tris.size();
  out.m.triangles.resize(tri0[count]);
  if (out.any_material) out.m.triangle_materials.resize(tri0[count]);
  if (corners_needed) out.corners.resize(3 * tri0[count]);
  out.vts.resize(size_t(nvt));
  out.vns.resize(size_t(nvn));
  tbb::parallel_for(size_t(0), count, [&](size_t c) {
    Chunk& ch = chunks[c];
    std::copy(ch.tris.begin(), ch.tris.end(), out.m.triangles.begin() + std::ptrdiff_t(tri0[c]));
    if (out.any_material) {
      int32_t mat = start_mat[c];
      size_t from = 0;
      for (size_t e = 0; e <= ch.materials.size(); ++e) {
        const size_t to = e < ch.materials.size() ? ch.materials[e].tri : ch.tris.size();
        std::fill(out.m.triangle_materials.begin() + std::ptrdiff_t(tri0[c] + from),
                  out.m.triangle_materials.begin() + std::ptrdiff_t(tri0[c] + to), mat);
        if (e < ch.materials.size()) mat = event_ids[c][e];
        from = to;
      }
    }
    if (corners_needed) {
      // Plain triangles: their kept corners, or vertex indices only; fixup triangles their resolved corners.
      size_t next_fix = 0, fc = 0, next_attr = 0;
      for (size_t t = 0; t < ch.tris.size(); ++t) {
        ObjCorner* dst = out.corners.data() + 3 * (tri0[c] + t);
        if (next_fix < ch.fixups.size() && t == ch.fixups[next_fix].tri) {
          const size_t n = ch.fixups[next_fix].count - 2;
          for (size_t k = 0; k < 3 * n; ++k) dst[k] = ch.fixup_corners[fc++];
          t += n - 1;
          ++next_fix;
          continue;
        }
        if (next_attr < ch.attr_tris.size() && t == ch.attr_tris[next_attr]) {
          for (size_t k = 0; k < 3; ++k) dst[k] = ch.attr_corners[3 * next_attr + k];
          ++next_attr;
          continue;
        }
        for (int k = 0; k < 3; ++k) dst[k] = {int64_t(ch.tris[t][size_t(k)]), -1, -1};
      }
    }
    std::copy(ch.vt.begin(), ch.vt.end(), out.vts.begin() + vt0[c]);
    std::copy(ch.vn.begin(), ch.vn.end(), out.vns.begin() + vn0[c]);
  });
  out.any_color = any_color;
  out.has_vt = any_vt;
  out.has_vn = any_vn;
  return out;
}

}  // namespace geom::detail
