// Erosion and dilation of a slicemap by a box kernel: one separable pass per
// axis, each an AND / OR over a window of 2r+1 cells computed by doubling on
// a zero-padded copy (outside the grid is empty: the absorbing element of
// AND, the neutral one of OR, so the padding gives both semantics).
// Based on: thesis ch. 8 §6 (separable AND / OR, shifts carrying bits from
// the adjacent words).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <vector>

#include "vis/slicemap_ops.h"

namespace vis {
namespace {

// dst bit s = src bit s + k of a `words`-word column (k ≥ 0), zero past the end.
void shift_down(const uint64_t* src, uint64_t* dst, int words, int k) {
  const int q = k >> 6, r = k & 63;
  for (int w = 0; w < words; ++w) {
    const uint64_t lo = w + q < words ? src[w + q] : 0;
    const uint64_t hi = w + q + 1 < words ? src[w + q + 1] : 0;
    dst[w] = r == 0 ? lo : (lo >> r) | (hi << (64 - r));
  }
}

// dst bit s = src bit s − k (k ≥ 0), zero below 0; `src_words` may be more than `words`.
void shift_up(const uint64_t* src, int src_words, uint64_t* dst, int words, int k) {
  const int q = k >> 6, r = k & 63;
  for (int w = 0; w < words; ++w) {
    const int a = w - q, b = w - q - 1;
    const uint64_t cur = a >= 0 && a < src_words ? src[a] : 0;
    const uint64_t prev = b >= 0 && b < src_words ? src[b] : 0;
    dst[w] = r == 0 ? cur : (cur << r) | (prev >> (64 - r));
  }
}

inline uint64_t apply(MorphOp op, uint64_t a, uint64_t b) { return op == MorphOp::kErode ? a & b : a | b; }

// Window op along a column of `depth` bits: padded column of depth + 2r bits
// (r zero bits before), doubling, then the two overlapping windows.
struct ColumnWindow {
  int depth, r, words, padded_words, p = 1;
  std::vector<uint64_t> a, t;
  ColumnWindow(int depth_, int r_) : depth(depth_), r(r_) {
    words = (depth + 63) / 64;
    padded_words = (depth + 2 * r + 63) / 64 + 1;
    a.resize(padded_words);
    t.resize(padded_words);
    while (2 * p <= 2 * r + 1) p *= 2;
  }
  void run(MorphOp op, const uint64_t* src, uint64_t* dst) {
    shift_up(src, words, a.data(), padded_words, r);  // padded bit s + r = cell s
    for (int len = 1; len < p; len *= 2) {            // a(s) covers [s, s + 2len − 1]
      shift_down(a.data(), t.data(), padded_words, len);
      for (int w = 0; w < padded_words; ++w) a[w] = apply(op, a[w], t[w]);
    }
    // Cell s: padded [s, s + p − 1] ∪ [s + 2r − p + 1, s + 2r] = cells [s − r, s + r].
    shift_down(a.data(), t.data(), padded_words, 2 * r - p + 1);
    for (int w = 0; w < words; ++w) dst[w] = apply(op, a[w], t[w]);
    if (depth & 63) dst[words - 1] &= (uint64_t(1) << (depth & 63)) - 1;
  }
};

// Window op across columns: n columns (column x at base + x·stride words),
// padded with r empty columns on each side, doubling over whole columns.
struct RowWindow {
  int n, r, words, p = 1;
  std::vector<uint64_t> a;  // (n + 2r) columns
  RowWindow(int n_, int r_, int words_) : n(n_), r(r_), words(words_) {
    a.resize(size_t(n + 2 * r) * words);
    while (2 * p <= 2 * r + 1) p *= 2;
  }
  void run(MorphOp op, const uint64_t* src, size_t stride, uint64_t* dst) {
    const int m = n + 2 * r;
    std::fill(a.begin(), a.end(), 0);
    for (int x = 0; x < n; ++x) std::copy_n(src + x * stride, words, &a[size_t(x + r) * words]);
    for (int len = 1; len < p; len *= 2)  // increasing y reads y + len before it is overwritten
      for (int y = 0; y + len < m; ++y) {
        uint64_t* ay = &a[size_t(y) * words];
        const uint64_t* az = &a[size_t(y + len) * words];
        for (int w = 0; w < words; ++w) ay[w] = apply(op, ay[w], az[w]);
      }
    // For AND, a(y) with y + len beyond the padding must become 0; the loop
    // above left the last `len` entries unchanged, which only the OR allows.
    if (op == MorphOp::kErode)
      for (int y = std::max(0, m - p + 1); y < m; ++y) std::fill_n(&a[size_t(y) * words], words, 0);
    for (int x = 0; x < n; ++x) {
      const uint64_t* lo = &a[size_t(x) * words];
      const uint64_t* hi = &a[size_t(x + 2 * r - p + 1) * words];
      uint64_t* o = dst + x * stride;
      for (int w = 0; w < words; ++w) o[w] = apply(op, lo[w], hi[w]);
    }
  }
};

}  // namespace

geom::Result<Slicemap> morphology(const Slicemap& s, MorphOp op, std::array<int, 3> radius) {
  if (s.slicing() != Slicing::kUniform)
    return geom::Status(geom::Error::kUnsupported, "morphology needs uniform slicing");
  for (int a = 0; a < 3; ++a)
    if (radius[a] < 0) return geom::Status(geom::Error::kInvalidArgument, "morphology: kernel radii must be ≥ 0");
  const GridSpec& g = s.grid();
  const int W = s.width(), H = s.height(), D = s.depth(), words = s.words_per_column();
  // A radius beyond the grid acts as the grid's size (every window then holds all or outside cells).
  const int ru = std::min(radius[g.u_axis()], W), rv = std::min(radius[g.v_axis()], H),
            rs = std::min(radius[g.axis], D);
  Slicemap cur(g, Slicing::kUniform);
  std::copy_n(s.data(), s.word_count(), cur.data());
  if (rs > 0) {
    Slicemap next(g, Slicing::kUniform);
    tbb::parallel_for(0, H, [&](int v) {
      ColumnWindow win(D, rs);
      for (int u = 0; u < W; ++u) win.run(op, cur.column(u, v), next.column(u, v));
    });
    cur = std::move(next);
  }
  if (ru > 0) {
    Slicemap next(g, Slicing::kUniform);
    tbb::parallel_for(0, H, [&](int v) {
      RowWindow win(W, ru, words);
      win.run(op, cur.column(0, v), size_t(words), next.column(0, v));
    });
    cur = std::move(next);
  }
  if (rv > 0) {
    Slicemap next(g, Slicing::kUniform);
    tbb::parallel_for(0, W, [&](int u) {
      RowWindow win(H, rv, words);
      win.run(op, cur.column(u, 0), size_t(W) * words, next.column(u, 0));
    });
    cur = std::move(next);
  }
  return cur;
}

}  // namespace vis
