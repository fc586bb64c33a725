// Bit rows of a slicemap in a world-axis order (slicemap_rows.h). Three cases,
// by where the column axis falls in the order: fast (rows are column words),
// mid or slow (64×64 bit transposes of the words of 64 neighbouring columns).
#include "slicemap_rows.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>

namespace vis::detail {

void transpose_bits64(uint64_t a[64]) {
  // Empty space and solid insides are most of a grid: all-zero and all-one blocks are their own
  // transposes.
  uint64_t any = 0, all = ~uint64_t(0);
  for (int k = 0; k < 64; ++k) any |= a[k], all &= a[k];
  if (any == 0 || all == ~uint64_t(0)) return;
  // Swap the off-diagonal blocks of halves, quarters, ... (Hacker's Delight 7-3, bit 0 first).
  uint64_t m = 0x00000000FFFFFFFFull;
  for (int j = 32; j != 0; j >>= 1, m ^= (m << j))
    for (int k = 0; k < 64; k = ((k | j) + 1) & ~j) {
      const uint64_t t = ((a[k] >> j) ^ a[k | j]) & m;
      a[k] ^= t << j;
      a[k | j] ^= t;
    }
}

RowSlab::RowSlab(const Slicemap& s, std::array<int, 3> order) : s_(s), order_(order) {
  const auto& res = s.grid().res;
  n_slow_ = res[size_t(order[0])];
  n_mid_ = res[size_t(order[1])];
  n_fast_ = res[size_t(order[2])];
  words_ = (n_fast_ + 63) / 64;
  rows_.assign(size_t(kHeight) * size_t(n_mid_) * size_t(words_), 0);
}

const uint64_t* RowSlab::column_at(int slow, int mid, int fast) const {
  std::array<int, 3> idx{};
  idx[size_t(order_[0])] = slow;
  idx[size_t(order_[1])] = mid;
  idx[size_t(order_[2])] = fast;
  const GridSpec& g = s_.grid();
  return s_.column(idx[size_t(g.u_axis())], idx[size_t(g.v_axis())]);
}

void RowSlab::fill(int x0) {
  x0_ = x0;
  const int height = std::min(kHeight, n_slow_ - x0);
  const int axis = s_.grid().axis;
  const uint64_t last_mask = (n_fast_ % 64) ? (uint64_t(1) << (n_fast_ % 64)) - 1 : ~uint64_t(0);
  uint64_t* rows = rows_.data();
  const size_t W = size_t(words_);
  if (axis == order_[2]) {
    // Rows are the column words.
    tbb::parallel_for(0, n_mid_, [&](int y) {
      for (int xl = 0; xl < height; ++xl) {
        uint64_t* r = rows + (size_t(xl) * n_mid_ + size_t(y)) * W;
        std::memcpy(r, column_at(x0 + xl, y, 0), W * sizeof(uint64_t));
        r[W - 1] &= last_mask;
      }
    });
    return;
  }
  if (axis == order_[1]) {
    // 64 columns along fast, their words transposed, one (fast word, slow index) pair per task.
    // The 64 columns' words are gathered 16 at a time into a block that stays in L1 (a buffer per
    // task of the whole slab cost fresh zeroed pages on every call).
    const int mid_words = std::min((n_mid_ + 63) / 64, s_.words_per_column());
    constexpr int kChunk = 16;
    tbb::parallel_for(0, int(W) * height, [&](int task) {
      const size_t fb = size_t(task / height);
      const int xl = task % height;
      const uint64_t* cols[64];
      for (int t = 0; t < 64; ++t) {
        const int f = int(fb) * 64 + t;
        cols[t] = f < n_fast_ ? column_at(x0 + xl, 0, f) : nullptr;
      }
      uint64_t gathered[64][kChunk];
      uint64_t block[64];
      for (int mw0 = 0; mw0 < mid_words; mw0 += kChunk) {
        const int n = std::min(kChunk, mid_words - mw0);
        for (int t = 0; t < 64; ++t) {
          if (cols[t]) std::memcpy(gathered[t], cols[t] + mw0, size_t(n) * sizeof(uint64_t));
          else std::memset(gathered[t], 0, size_t(n) * sizeof(uint64_t));
        }
        for (int m = 0; m < n; ++m) {
          for (int t = 0; t < 64; ++t) block[t] = gathered[t][m];
          transpose_bits64(block);
          const int mw = mw0 + m;
          for (int b = 0; b < 64 && mw * 64 + b < n_mid_; ++b)
            rows[(size_t(xl) * n_mid_ + size_t(mw * 64 + b)) * W + fb] = block[b];
        }
      }
    });
    return;
  }
  // The column axis is the slow one: for each mid index, 64 columns along fast, transposed.
  const int sw = x0 / 64;
  tbb::parallel_for(0, n_mid_, [&](int y) {
    uint64_t g[64];
    for (size_t fb = 0; fb < W; ++fb) {
      for (int t = 0; t < 64; ++t) {
        const int f = int(fb) * 64 + t;
        g[t] = f < n_fast_ ? column_at(0, y, f)[sw] : 0;
      }
      transpose_bits64(g);
      for (int b = 0; b < height; ++b) rows[(size_t(b) * n_mid_ + size_t(y)) * W + fb] = g[b];
    }
  });
}

}  // namespace vis::detail
