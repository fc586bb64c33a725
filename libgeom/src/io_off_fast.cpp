// The parallel OFF body reader: chunks cut at line breaks, parsed on threads
// with fast_float, records numbered by prefix sums of each chunk's count. It
// takes plain bodies only (no comment, every face a triangle, every value
// well formed); anything else sends the file back to the line-by-line reader
// (io_off.cpp), which then names the offending line. Both give the same mesh.
#include <fast_float/fast_float.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>

#include "internal/formats.h"
#include "internal/line_chunks.h"

namespace geom::detail {

namespace {

// The whitespace of TextScanner.
inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

struct Chunk {
  const char* begin = nullptr;
  const char* end = nullptr;
  int64_t records = 0;
};

// Calls f(first, line_end) for each line of [begin, end) that holds a value.
template <class F>
bool for_records(const char* begin, const char* end, F&& f) {
  for (const char* p = begin; p < end;) {
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', size_t(end - p)));
    const char* le = nl ? nl : end;
    const char* q = p;
    while (q < le && is_space(*q)) ++q;
    if (q < le && !f(q, le)) return false;
    p = nl ? nl + 1 : end;
  }
  return true;
}

// The next whitespace-separated token of [p, e) as a double (TextScanner::to_double: one optional
// '+', then the whole token).
bool next_double(const char*& p, const char* e, double& v) {
  while (p < e && is_space(*p)) ++p;
  if (p < e && *p == '+') ++p;
  const auto r = fast_float::from_chars(p, e, v);
  if (r.ec != std::errc() || (r.ptr < e && !is_space(*r.ptr))) return false;
  p = r.ptr;
  return true;
}

// The next token as a non-negative integer below `limit` (optional '+', digits only).
bool next_index(const char*& p, const char* e, int64_t limit, int64_t& v) {
  while (p < e && is_space(*p)) ++p;
  if (p < e && *p == '+') ++p;
  const char* b = p;
  v = 0;
  while (p < e && *p >= '0' && *p <= '9' && p - b < 18) v = v * 10 + (*p++ - '0');
  return p > b && (p == e || is_space(*p)) && v < limit;
}

}  // namespace

bool parse_off_body_fast(std::string_view bytes, size_t body, int64_t nv, int64_t nf, Mesh& m, size_t chunk_bytes) {
  const char* data = bytes.data() + body;
  const size_t n = bytes.size() - body;
  if (std::memchr(data, '#', n)) return false;  // comments: the line reader
  const auto cut = split_at_line_breaks(data, n, chunk_bytes);
  const size_t count = cut.size();
  std::vector<Chunk> chunks(count);
  for (size_t c = 0; c < count; ++c) chunks[c].begin = cut[c].first, chunks[c].end = cut[c].second;
  tbb::parallel_for(size_t(0), count, [&](size_t c) {
    for_records(chunks[c].begin, chunks[c].end, [&](const char*, const char*) {
      ++chunks[c].records;
      return true;
    });
  });
  std::vector<int64_t> first(count + 1, 0);
  for (size_t c = 0; c < count; ++c) first[c + 1] = first[c] + chunks[c].records;
  if (first[count] < nv + nf) return false;  // the line reader says what is missing
  m.positions.resize(size_t(nv));
  m.triangles.resize(size_t(nf));
  std::atomic<bool> ok{true};
  tbb::parallel_for(size_t(0), count, [&](size_t c) {
    int64_t r = first[c];
    const bool done = for_records(chunks[c].begin, chunks[c].end, [&](const char* p, const char* le) {
      if (r >= nv + nf) return false;  // trailing lines are the line reader's too (it ignores them)
      if (r < nv) {
        // x y z, then anything (ignored, as the line reader does).
        Vec3d q;
        for (double& x : q)
          if (!next_double(p, le, x) || !std::isfinite(x)) return false;
        m.positions[size_t(r)] = q;
      } else {
        // "3 i j k", then the face's colour (ignored); polygons go to the line reader.
        int64_t k, id[3];
        if (!next_index(p, le, 4, k) || k != 3) return false;
        for (int64_t& i : id)
          if (!next_index(p, le, nv, i)) return false;
        m.triangles[size_t(r - nv)] = {uint32_t(id[0]), uint32_t(id[1]), uint32_t(id[2])};
      }
      ++r;
      return true;
    });
    if (!done && r < nv + nf) ok = false;
  });
  if (!ok) {
    m.positions.clear();
    m.triangles.clear();
  }
  return ok;
}

}  // namespace geom::detail
