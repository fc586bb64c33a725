// Slicemap storage: the column words (calloc, or mmap with 2 MiB pages for
// large grids; shared with the density map), voxel lookup, the set-bit count, dense and GPU-channel exports.
// Based on: thesis ch. 7 §3.1 (grid encoding), §3.6 (the 32nd-bit variant).
#include <sys/mman.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <cstdlib>
#include <limits>
#include <new>

#include "slicemap_internal.h"
#include "vis/slicemap.h"

namespace vis {

using detail::slicemap::popcount64;

void detail::BitsDeleter::operator()(uint64_t* p) const {
  if (length > 0) munmap(base, length);
  else std::free(p);
}

detail::Words detail::allocate_zeroed_words(uint64_t count) {
  const size_t bytes = size_t(std::max<uint64_t>(count, 1)) * sizeof(uint64_t);
  constexpr size_t kHuge = size_t(2) << 20;
  if (bytes >= 2 * kHuge) {
    const size_t len = bytes + kHuge;
    void* base = mmap(nullptr, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (base == MAP_FAILED) throw std::bad_alloc();
    const uintptr_t aligned = (reinterpret_cast<uintptr_t>(base) + kHuge - 1) & ~uintptr_t(kHuge - 1);
    madvise(reinterpret_cast<void*>(aligned), bytes, MADV_HUGEPAGE);
    return Words(reinterpret_cast<uint64_t*>(aligned), BitsDeleter{base, len});
  }
  Words w(static_cast<uint64_t*>(std::calloc(bytes / sizeof(uint64_t), sizeof(uint64_t))));
  if (!w) throw std::bad_alloc();
  return w;
}

Slicemap::Slicemap(const GridSpec& grid, Slicing slicing)
    : grid_(grid), slicing_(slicing), width_(grid.width()), height_(grid.height()), depth_(grid.depth()) {
  words_ = (depth_ + 63) / 64;
  bits_ = detail::allocate_zeroed_words(word_count());
  if (slicing == Slicing::kLocal) {
    near_.assign(uint64_t(width_) * height_, std::numeric_limits<double>::quiet_NaN());
    far_.assign(uint64_t(width_) * height_, std::numeric_limits<double>::quiet_NaN());
  }
}

bool Slicemap::voxel(int i, int j, int k) const {
  auto im = grid_.to_image(i, j, k);
  return cell(im[0], im[1], im[2]);
}

uint64_t Slicemap::count_set() const {
  const uint64_t n = word_count();
  const uint64_t* b = bits_.get();
  return tbb::parallel_reduce(
      tbb::blocked_range<uint64_t>(0, n, 1 << 16), uint64_t(0),
      [&](const tbb::blocked_range<uint64_t>& r, uint64_t acc) {
        for (uint64_t i = r.begin(); i < r.end(); ++i) acc += popcount64(b[i]);
        return acc;
      },
      [](uint64_t a, uint64_t b2) { return a + b2; });
}

std::vector<uint8_t> Slicemap::to_dense() const {
  const std::array<int, 3> res = grid_.res;
  std::vector<uint8_t> out(static_cast<size_t>(res[0]) * res[1] * res[2]);
  tbb::parallel_for(0, res[0], [&](int i) {
    for (int j = 0; j < res[1]; ++j)
      for (int k = 0; k < res[2]; ++k) out[(size_t(i) * res[1] + j) * res[2] + k] = voxel(i, j, k) ? 1 : 0;
  });
  return out;
}

std::vector<std::vector<uint32_t>> Slicemap::gpu_channels(bool skip_32nd_bit) const {
  const int per = skip_32nd_bit ? 31 : 32;
  const int nch = (depth_ + per - 1) / per;
  const size_t npix = size_t(width_) * height_;
  std::vector<std::vector<uint32_t>> ch(nch, std::vector<uint32_t>(npix, 0));
  tbb::parallel_for(size_t(0), npix, [&](size_t p) {
    const uint64_t* col = bits_.get() + p * words_;
    if (!skip_32nd_bit) {
      for (int c = 0; c < nch; ++c) ch[c][p] = uint32_t(col[c >> 1] >> (32 * (c & 1)));
      return;
    }
    for (int s = 0; s < depth_; ++s)
      if ((col[s >> 6] >> (s & 63)) & 1) ch[s / 31][p] |= uint32_t(1) << (s % 31);
  });
  return ch;
}

}  // namespace vis
