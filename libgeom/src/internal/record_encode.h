#pragma once
// The mesh writers' records (vertices, faces) encoded on threads, in chunks
// joined in order: the same bytes for any thread count, and no per-record
// string growth. Text records go through append_records, fixed-size binary
// records through fill_records.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <future>
#include <string>
#include <vector>

#include "geom/file_util.h"
#include "geom/status.h"

namespace geom::detail {

/// Appends the decimal text of an integer (no allocation, unlike std::to_string).
inline void append_uint(std::string& out, uint64_t v) {
  char buf[24];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}
inline void append_int(std::string& out, int64_t v) {
  char buf[24];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

/// Appends encode(i, s) for i in [0, n) to `out`, chunks of `per_chunk` records on threads.
template <class Encode>
void append_records(std::string& out, size_t n, Encode&& encode, size_t per_chunk = size_t(1) << 15) {
  const size_t chunks = (n + per_chunk - 1) / per_chunk;
  if (chunks <= 1) {
    for (size_t i = 0; i < n; ++i) encode(i, out);
    return;
  }
  // Each chunk reserves what its records take if they are about as long as the first one (a
  // string grown by doubling copies its bytes again).
  std::string first;
  encode(0, first);
  const size_t guess = per_chunk * (first.size() + first.size() / 2 + 8);
  std::vector<std::string> parts(chunks);
  tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
    std::string& s = parts[c];
    s.reserve(guess);
    const size_t end = std::min(n, (c + 1) * per_chunk);
    for (size_t i = c * per_chunk; i < end; ++i) encode(i, s);
  });
  size_t total = out.size();
  for (const std::string& p : parts) total += p.size();
  out.reserve(total);
  for (const std::string& p : parts) out += p;
}

/// Appends n records of `record_bytes` each, record i written by encode(i, dst) at its place.
template <class Encode>
void fill_records(std::string& out, size_t n, size_t record_bytes, Encode&& encode) {
  const size_t at = out.size();
  out.resize(at + n * record_bytes);
  char* base = out.data() + at;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, size_t(1) << 14), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) encode(i, base + i * record_bytes);
  });
}

/// Appends the triangles as OFF and ascii PLY write their faces: "3 a b c" lines.
template <class Triangles>
void append_triangle_lines(std::string& out, const Triangles& tris) {
  append_records(out, tris.size(), [&](size_t t, std::string& s) {
    s += '3';
    for (uint32_t v : tris[t]) {
      s += ' ';
      append_uint(s, v);
    }
    s += '\n';
  });
}

/// Writes n fixed-size records to `w`: chunks of about 4 MiB encoded on threads while the previous
/// chunk is written (two buffers reused, instead of one buffer the size of the file).
template <class Encode>
Status stream_records(AtomicWriter& w, size_t n, size_t record_bytes, Encode&& encode) {
  const size_t per_chunk = std::max<size_t>(1, (size_t(4) << 20) / std::max<size_t>(record_bytes, 1));
  std::string buffers[2];
  std::future<Status> pending;  // declared after the buffers: joined before they go
  int current = 0;
  for (size_t first = 0; first < n; first += per_chunk) {
    const size_t count = std::min(n - first, per_chunk);
    std::string& out = buffers[current];
    out.clear();
    fill_records(out, count, record_bytes, [&](size_t i, char* d) { encode(first + i, d); });
    if (pending.valid()) VISCELL_RETURN_IF_ERROR(pending.get());
    pending = std::async(std::launch::async, [&w, &out] { return w.write(out); });
    current ^= 1;
  }
  return pending.valid() ? pending.get() : Status::ok();
}

}  // namespace geom::detail
