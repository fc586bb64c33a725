// STL reader and writer (ascii and binary).
//
// Binary or ascii: a file is binary when 84 + 50·count == its size (many
// binary headers start with "solid", so that word decides nothing alone);
// otherwise it is ascii when it starts with "solid" and its first 84 bytes
// hold no NUL (a binary count below 2^24 has one), and else a binary file whose size disagrees with its count (an error
// naming both numbers).
//
// STL has no indices: vertices are welded by exact position equality (-0 and
// +0 are equal), numbered in first-seen order. Facet normals in the file are
// ignored on read (they are often wrong or zero; the orientation is the
// vertex order); the writer computes each facet's normal from its vertices.
// An ascii facet with more than 3 vertices is triangulated.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <optional>
#include <string_view>
#include <vector>

#include "internal/formats.h"
#include "internal/number_format.h"
#include "internal/record_encode.h"
#include "internal/text_scanner.h"
#include "internal/triangulate.h"

namespace geom::detail {

namespace {

/// Assigns one index per distinct position, in first-seen order: an open-addressing table of
/// indices into the positions (linear probing; ±0 compare and hash equal), about 15× faster than
/// a node-based map on a dragon-sized STL.
class Welder {
 public:
  explicit Welder(size_t expected) { rehash(std::bit_ceil(std::max<size_t>(expected * 2, 64))); }
  uint32_t add(const Vec3d& p, std::vector<Vec3d>& out) {
    if (2 * (out.size() + 1) > slots_.size()) rehash(slots_.size() * 2, &out);
    for (size_t i = hash(p) & mask_;; i = (i + 1) & mask_) {
      const uint32_t id = slots_[i];
      if (id == kEmpty) {
        slots_[i] = static_cast<uint32_t>(out.size());
        out.push_back(p);
        return slots_[i];
      }
      const Vec3d& q = out[id];
      if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) return id;
    }
  }

 private:
  static constexpr uint32_t kEmpty = 0xFFFFFFFFu;
  static uint64_t hash(const Vec3d& p) {
    uint64_t h = 0x9E3779B97F4A7C15ull;
    for (int a = 0; a < 3; ++a) {
      h ^= std::bit_cast<uint64_t>(p[a] == 0 ? 0.0 : p[a]);  // -0 == +0
      h *= 0xBF58476D1CE4E5B9ull;
      h ^= h >> 29;
    }
    return h;
  }
  void rehash(size_t capacity, const std::vector<Vec3d>* out = nullptr) {
    slots_.assign(capacity, kEmpty);
    mask_ = capacity - 1;
    if (!out) return;
    for (uint32_t id = 0; id < out->size(); ++id) {
      size_t i = hash((*out)[id]) & mask_;
      while (slots_[i] != kEmpty) i = (i + 1) & mask_;
      slots_[i] = id;
    }
  }
  std::vector<uint32_t> slots_;
  size_t mask_ = 0;
};

uint32_t load_u32_le(const char* p) {
  unsigned char b[4];
  std::memcpy(b, p, 4);
  return uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
}

float load_f32_le(const char* p) { return std::bit_cast<float>(load_u32_le(p)); }

void put_u32_le(std::string& out, uint32_t v) {
  const char b[4] = {char(v & 0xFF), char((v >> 8) & 0xFF), char((v >> 16) & 0xFF), char((v >> 24) & 0xFF)};
  out.append(b, 4);
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = char(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = char(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

bool starts_with_solid(std::string_view s) {
  size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r' || s[i] == '\n')) ++i;
  return s.size() - i >= 5 && iequals(std::string_view(s).substr(i, 5), "solid") &&
         (s.size() - i == 5 || std::string_view(" \t\r\n").find(s[i + 5]) != std::string_view::npos);
}

// The 16-bit attribute of a facet as a colour, by the two conventions in use: VisCAM/SolidView
// (bit 15 set: valid; red in bits 10-14, green 5-9, blue 0-4) and Materialise Magics, announced by
// "COLOR=" in the header (bit 15 clear: valid; red in bits 0-4, blue in 10-14).
std::optional<Vec4f> facet_color(uint16_t a, bool materialise) {
  const bool valid = materialise ? !(a & 0x8000) : (a & 0x8000);
  if (!valid) return std::nullopt;
  const float hi = float((a >> 10) & 31) / 31.f, mid = float((a >> 5) & 31) / 31.f, lo = float(a & 31) / 31.f;
  return materialise ? Vec4f{lo, mid, hi, 1.f} : Vec4f{hi, mid, lo, 1.f};
}

// Welds the corners of a binary STL's facets: ids in first-seen order, exactly what Welder gives
// fed corner by corner, but on threads and in cache: corners are bucketed by the top bits of their
// hash (a stable scatter), each bucket welded in its own small table, and the ids handed out in one
// pass in corner order (a corner's first equal corner comes before it). Returns the first corner
// with a non-finite coordinate (3 · count when none); m.positions and m.triangles are then unset.
size_t weld_binary_facets(std::string_view bytes, uint32_t count, Mesh& m) {
  struct Key {
    float x, y, z;
  };
  const size_t nc = 3 * size_t(count);
  auto key_at = [&](size_t c) {
    Key k;
    std::memcpy(&k, bytes.data() + 84 + 50 * (c / 3) + 12 + 12 * (c % 3), 12);
    if constexpr (std::endian::native != std::endian::little) {
      k.x = load_f32_le(reinterpret_cast<const char*>(&k.x));
      k.y = load_f32_le(reinterpret_cast<const char*>(&k.y));
      k.z = load_f32_le(reinterpret_cast<const char*>(&k.z));
    }
    return k;
  };
  auto hash = [](const Key& k) {
    uint64_t h = 0x9E3779B97F4A7C15ull;
    for (float f : {k.x, k.y, k.z}) {
      h ^= std::bit_cast<uint32_t>(f == 0 ? 0.f : f);  // -0 == +0
      h *= 0xBF58476D1CE4E5B9ull;
      h ^= h >> 29;
    }
    return uint32_t(h >> 32);
  };
  // Buckets of about 8k corners: a bucket's table (16 bytes a slot, half full) stays in L2.
  const int bits = nc > 8192 ? std::min(12, int(std::bit_width((nc - 1) / 8192))) : 0;
  const size_t nb = size_t(1) << bits;
  auto bucket_of = [&](uint32_t h) { return bits ? size_t(h >> (32 - bits)) : size_t(0); };
  std::vector<uint32_t> hashes(nc);
  const size_t blocks = std::min<size_t>(64, std::max<size_t>(1, nc / 65536));
  const size_t per_block = (nc + blocks - 1) / blocks;
  std::vector<size_t> bad(blocks, nc), counts(blocks * nb, 0);
  tbb::parallel_for(size_t(0), blocks, [&](size_t b) {
    const size_t end = std::min(nc, (b + 1) * per_block);
    for (size_t c = b * per_block; c < end; ++c) {
      const Key k = key_at(c);
      if (!std::isfinite(k.x) || !std::isfinite(k.y) || !std::isfinite(k.z)) {
        bad[b] = c;
        return;
      }
      hashes[c] = hash(k);
      ++counts[b * nb + bucket_of(hashes[c])];
    }
  });
  for (size_t b : bad)
    if (b < nc) return b;
  // Stable scatter: bucket by bucket, corners in increasing order.
  std::vector<size_t> start(nb + 1, 0);
  for (size_t q = 0; q < nb; ++q) {
    size_t at = start[q];
    for (size_t b = 0; b < blocks; ++b) std::swap(at, counts[b * nb + q]), at += counts[b * nb + q];
    start[q + 1] = at;
  }
  std::vector<uint32_t> order(nc);
  std::vector<Key> keys(nc);
  tbb::parallel_for(size_t(0), blocks, [&](size_t b) {
    size_t* next = counts.data() + b * nb;
    const size_t end = std::min(nc, (b + 1) * per_block);
    for (size_t c = b * per_block; c < end; ++c) {
      const size_t at = next[bucket_of(hashes[c])]++;
      order[at] = uint32_t(c);
      keys[at] = key_at(c);
    }
  });
  // first[c]: the first corner equal to corner c.
  std::vector<uint32_t> first(nc);
  tbb::parallel_for(size_t(0), nb, [&](size_t q) {
    const size_t b0 = start[q], b1 = start[q + 1];
    if (b0 == b1) return;
    struct Slot {
      Key k;
      uint32_t corner;
    };
    const size_t cap = std::bit_ceil(std::max<size_t>(2 * (b1 - b0), 16)), mask = cap - 1;
    std::vector<Slot> table(cap, Slot{{0, 0, 0}, UINT32_MAX});
    for (size_t i = b0; i < b1; ++i) {
      const Key& k = keys[i];
      for (size_t at = hashes[order[i]] & mask;; at = (at + 1) & mask) {
        Slot& sl = table[at];
        if (sl.corner == UINT32_MAX) {
          sl = {k, order[i]};
          first[order[i]] = order[i];
          break;
        }
        if (sl.k.x == k.x && sl.k.y == k.y && sl.k.z == k.z) {
          first[order[i]] = sl.corner;
          break;
        }
      }
    }
  });
  std::vector<uint32_t>().swap(order);
  std::vector<Key>().swap(keys);
  std::vector<uint32_t>().swap(hashes);
  // Ids in corner order; `first` is overwritten with the ids as it goes (first[c] <= c).
  m.triangles.resize(count);
  uint32_t next_id = 0;
  for (size_t c = 0; c < nc; ++c) {
    const uint32_t f = first[c];
    if (f == c) {
      const Key k = key_at(c);
      m.positions.push_back({double(k.x), double(k.y), double(k.z)});
      first[c] = next_id++;
    } else {
      first[c] = first[f];
    }
    m.triangles[c / 3][c % 3] = first[c];
  }
  return nc;
}

Result<Mesh> parse_binary(std::string_view bytes, const std::string& path, uint32_t count,
                          std::vector<Warning>& warnings) {
  Mesh m;
  const bool materialise = std::string_view(bytes).substr(0, 80).find("COLOR=") != std::string_view::npos;
  std::vector<Vec4f> color_sum;
  std::vector<uint32_t> color_count;
  size_t colored = 0;
  if (const size_t bad = weld_binary_facets(bytes, count, m); bad < 3 * size_t(count)) {
    const size_t t = bad / 3, k = bad % 3;
    const size_t corner = 84 + 50 * t + 12 + 12 * k;
    size_t off = corner;  // the first bad coordinate (the corner's start if none is bad any more)
    while (off < corner + 12 && std::isfinite(load_f32_le(bytes.data() + off))) off += 4;
    if (off == corner + 12) off = corner;
    return bad_input("triangle " + std::to_string(t) + " vertex " + std::to_string(k) + " has a non-finite coordinate",
                     FileLoc{path, 0, static_cast<int64_t>(off)});
  }
  for (uint32_t t = 0; t < count; ++t) {
    const size_t rec = 84 + size_t(50) * t;
    const uint16_t attr = uint16_t(uint8_t(bytes[rec + 48]) | (uint16_t(uint8_t(bytes[rec + 49])) << 8));
    if (const auto c = facet_color(attr, materialise)) {
      ++colored;
      color_sum.resize(m.positions.size(), {0, 0, 0, 0});
      color_count.resize(m.positions.size(), 0);
      for (uint32_t v : m.triangles[t]) {
        for (int i = 0; i < 4; ++i) color_sum[v][size_t(i)] += (*c)[size_t(i)];
        ++color_count[v];
      }
    }
  }
  if (colored > 0) {
    // Facet colours become vertex colours: the mean over the coloured facets at each vertex.
    color_sum.resize(m.positions.size(), {0, 0, 0, 0});
    color_count.resize(m.positions.size(), 0);
    m.colors.assign(m.positions.size(), {1.f, 1.f, 1.f, 1.f});
    for (size_t v = 0; v < m.positions.size(); ++v)
      if (color_count[v])
        for (int i = 0; i < 4; ++i) m.colors[v][size_t(i)] = color_sum[v][size_t(i)] / float(color_count[v]);
    warnings.push_back({"stl_facet_colors",
                        std::to_string(colored) + " of " + std::to_string(count) + " facets carry a " +
                            (materialise ? "Materialise" : "VisCAM/SolidView") +
                            " colour in their attribute bytes: read as vertex colours (mean of the facets at each "
                            "vertex)",
                        FileLoc{path, 0, 84}});
  }
  return m;
}

Result<Mesh> parse_ascii(std::string_view bytes, const std::string& path) {
  VISCELL_RETURN_IF_ERROR(check_utf8_text(bytes, 0, path, " in an ascii STL file"));
  TextScanner sc(bytes, path);
  std::string_view tok;
  // Tokens run across lines; STL has no comments.
  auto next = [&](std::string_view& t) {
    while (!sc.next_token(t))
      if (!sc.next_line(0)) return false;
    return true;
  };
  auto expect = [&](const char* word) -> Status {
    if (!next(tok)) return sc.error(std::string("unexpected end of file: expected '") + word + "'");
    if (!iequals(tok, word)) return sc.error(std::string("expected '") + word + "', found " + quoted(tok));
    return Status::ok();
  };
  auto number = [&](double& v, const char* what) -> Status {
    if (!next(tok)) return sc.error(std::string("unexpected end of file: expected ") + what);
    if (!TextScanner::to_double(tok, v)) return sc.error(quoted(tok) + " is not a number (" + what + ")");
    return Status::ok();
  };

  Mesh m;
  Welder weld(bytes.size() / 200 + 16);
  std::vector<Vec3d> pts;
  std::vector<uint32_t> ids;
  std::vector<std::array<uint32_t, 3>> local;
  int64_t facet = 0;
  VISCELL_RETURN_IF_ERROR(expect("solid"));
  sc.next_line(0);  // the rest of the "solid" line is the name
  for (;;) {
    // Inside a solid: facets until endsolid.
    if (!next(tok)) return sc.error("unexpected end of file: expected 'endsolid'");
    if (iequals(tok, "endsolid")) {
      // Another solid may follow; anything else is an error.
      if (!sc.next_line(0)) break;
      (void)sc.next_token(tok);
      if (!iequals(tok, "solid"))
        return sc.error("expected 'solid' or the end of the file after 'endsolid', found " + quoted(tok));
      sc.next_line(0);
      continue;
    }
    if (!iequals(tok, "facet")) return sc.error("expected 'facet' or 'endsolid', found " + quoted(tok));
    VISCELL_RETURN_IF_ERROR(expect("normal"));
    double n;
    for (int a = 0; a < 3; ++a) VISCELL_RETURN_IF_ERROR(number(n, "a normal coordinate"));
    VISCELL_RETURN_IF_ERROR(expect("outer"));
    VISCELL_RETURN_IF_ERROR(expect("loop"));
    pts.clear();
    for (;;) {
      if (!next(tok)) return sc.error("unexpected end of file: expected 'vertex' or 'endloop'");
      if (iequals(tok, "endloop")) break;
      if (!iequals(tok, "vertex")) return sc.error("expected 'vertex' or 'endloop', found " + quoted(tok));
      Vec3d p;
      for (int a = 0; a < 3; ++a) VISCELL_RETURN_IF_ERROR(number(p[a], "a vertex coordinate"));
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
        return sc.error("facet " + std::to_string(facet) + " vertex " + std::to_string(pts.size()) +
                        " has a non-finite coordinate");
      pts.push_back(p);
    }
    if (pts.size() < 3)
      return sc.error("facet with " + std::to_string(pts.size()) + " vertices (facet " + std::to_string(facet) + ")");
    VISCELL_RETURN_IF_ERROR(expect("endfacet"));
    ids.clear();
    for (const Vec3d& p : pts) ids.push_back(weld.add(p, m.positions));
    if (pts.size() == 3) {
      m.triangles.push_back({ids[0], ids[1], ids[2]});
    } else {
      local.clear();
      triangulate_polygon(pts, local);
      for (const auto& t : local) m.triangles.push_back({ids[t[0]], ids[t[1]], ids[t[2]]});
    }
    ++facet;
  }
  return m;
}

Vec3d facet_normal(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  Vec3d n{uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx};
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(len > 0) || !std::isfinite(len)) return {0, 0, 0};
  return {n[0] / len, n[1] / len, n[2] / len};
}

}  // namespace

Result<Mesh> parse_stl(std::string_view bytes, const std::string& path, std::vector<Warning>& warnings) {
  const uint64_t size = bytes.size();
  if (size >= 84) {
    const uint32_t count = load_u32_le(bytes.data() + 80);
    const uint64_t expected = 84 + 50 * uint64_t(count);
    // A binary count below 2^24 has a NUL byte; ascii text has none.
    const bool text_start = std::string_view(bytes).substr(0, 84).find('\0') == std::string_view::npos;
    const bool solid = starts_with_solid(bytes);
    // Some exporters append a few bytes (a newline, padding): fewer than a facet leave the count right.
    const bool trailing = size > expected && size - expected < 50 && !(solid && text_start);
    if (size == expected || trailing) {
      if (trailing)
        warnings.push_back({"stl_trailing_bytes",
                            std::to_string(size - expected) + " bytes after the " + std::to_string(count) +
                                " facets the header announces: ignored",
                            FileLoc{path, 0, int64_t(expected)}});
      if (solid)
        warnings.push_back({"stl_binary_solid_header",
                            "a binary STL whose header starts with 'solid' (the size decides: binary)",
                            FileLoc{path, 0, 0}});
      return parse_binary(bytes, path, count, warnings);
    }
    if (solid && text_start) return parse_ascii(bytes, path);
    return bad_input("binary STL: the header says " + std::to_string(count) + " triangles, which need 84 + 50 x " +
                         std::to_string(count) + " = " + std::to_string(84 + 50 * uint64_t(count)) +
                         " bytes, but the file has " + std::to_string(size) + " bytes",
                     FileLoc{path, 0, 80});
  }
  if (starts_with_solid(bytes)) return parse_ascii(bytes, path);
  return bad_input("not an STL file: " + std::to_string(size) +
                       " bytes, too short for a binary STL (84 bytes at least) and not starting with 'solid'",
                   FileLoc{path, 0, 0});
}

Result<Encoded> encode_stl(const Mesh& m, const WriteOptions& o) {
  std::string out;
  if (o.binary) {
    if (m.triangles.size() > 0xFFFFFFFFull)
      return Status(Error::kInvalidArgument, "binary STL holds at most 2^32 - 1 triangles");
    // The header must not start with "solid", or readers may take it for ascii.
    std::string header = "binary STL written by viscell";
    header.resize(80, ' ');
    out += header;
    put_u32_le(out, static_cast<uint32_t>(m.triangles.size()));
    static_assert(std::endian::native == std::endian::little, "binary records are copied as little-endian bytes");
    Encoded e = encoded_bytes(std::move(out));
    e.stream_rest = [&m](AtomicWriter& w) {
      return stream_records(w, m.triangles.size(), 50, [&](size_t i, char* d) {
        const Tri& t = m.triangles[i];
        const Vec3d& a = m.positions[t[0]];
        const Vec3d& b = m.positions[t[1]];
        const Vec3d& c = m.positions[t[2]];
        const Vec3d n = facet_normal(a, b, c);
        float f[12];
        for (int k = 0; k < 3; ++k) {
          f[k] = static_cast<float>(n[size_t(k)]);
          f[3 + k] = static_cast<float>(a[size_t(k)]);
          f[6 + k] = static_cast<float>(b[size_t(k)]);
          f[9 + k] = static_cast<float>(c[size_t(k)]);
        }
        std::memcpy(d, f, 48);
        d[48] = d[49] = 0;
      });
    };
    return e;
  }
  out += "solid viscell\n";
  append_records(out, m.triangles.size(), [&](size_t i, std::string& s) {
    const Tri& t = m.triangles[i];
    const Vec3d& a = m.positions[t[0]];
    const Vec3d& b = m.positions[t[1]];
    const Vec3d& c = m.positions[t[2]];
    const Vec3d n = facet_normal(a, b, c);
    s += "  facet normal ";
    append_numbers(s, n, 9);
    s += "\n    outer loop\n";
    for (const Vec3d* p : {&a, &b, &c}) {
      s += "      vertex ";
      append_numbers(s, *p, o.precision);
      s += '\n';
    }
    s += "    endloop\n  endfacet\n";
  });
  out += "endsolid viscell\n";
  return encoded_bytes(std::move(out));
}

}  // namespace geom::detail
