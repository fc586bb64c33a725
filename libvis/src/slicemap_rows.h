// Bit rows of a slicemap in any world-axis order, straight from its 64-bit
// column words: what the file writers stream (npy: k fastest; binvox: y
// fastest), without a byte per voxel in between.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "vis/slicemap.h"

namespace vis::detail {

/// In-place transpose of a 64×64 bit matrix: bit b of a[t] moves to bit t of a[b].
void transpose_bits64(uint64_t a[64]);

/// Rows of 64 consecutive slow indices at a time. `order` = {slow, mid, fast}
/// world axes (a permutation of 0, 1, 2). Row (x, y) holds the voxels
/// (slow = x, mid = y, fast = 0..n_fast-1) as words: bit b of word w is fast
/// index 64w + b; bits past n_fast are 0. Filling is parallel and gives the
/// same bits for any thread count.
class RowSlab {
 public:
  static constexpr int kHeight = 64;
  RowSlab(const Slicemap& s, std::array<int, 3> order);

  /// Rows of slow indices [x0, min(x0 + 64, n_slow)); x0 a multiple of 64.
  void fill(int x0);
  const uint64_t* row(int x_in_slab, int y) const {
    return rows_.data() + (size_t(x_in_slab) * n_mid_ + size_t(y)) * words_;
  }
  int words_per_row() const { return words_; }
  int n_slow() const { return n_slow_; }
  int n_mid() const { return n_mid_; }
  int n_fast() const { return n_fast_; }

 private:
  const uint64_t* column_at(int slow, int mid, int fast) const;

  const Slicemap& s_;
  std::array<int, 3> order_;
  int n_slow_, n_mid_, n_fast_, words_;
  int x0_ = 0;
  std::vector<uint64_t> rows_;
};

}  // namespace vis::detail
