#pragma once
// The cut of a text body for the parallel readers (OBJ, ascii PLY, OFF): chunks of about
// `chunk_bytes` (at least one, at most 4096), each ending just after a line break (the last at
// the end), so that no line is split between two threads.

#include <algorithm>
#include <cstring>
#include <utility>
#include <vector>

namespace geom::detail {

inline std::vector<std::pair<const char*, const char*>> split_at_line_breaks(const char* data, size_t n,
                                                                             size_t chunk_bytes) {
  const size_t count = std::max<size_t>(1, std::min<size_t>(4096, n / std::max<size_t>(chunk_bytes, 1)));
  std::vector<std::pair<const char*, const char*>> out(count);
  size_t at = 0;
  for (size_t c = 0; c < count; ++c) {
    size_t end = c + 1 == count ? n : std::max(at, n * (c + 1) / count);
    if (c + 1 < count) {
      const void* nl = end < n ? std::memchr(data + end, '\n', n - end) : nullptr;
      end = nl ? size_t(static_cast<const char*>(nl) - data) + 1 : n;
    }
    out[c] = {data + at, data + end};
    at = end;
  }
  return out;
}

}  // namespace geom::detail
