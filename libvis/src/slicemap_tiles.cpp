// The tile runner of the slicemap voxelization: a tile's scratch columns, the
// pass of its rules, the solid fill by suffix XOR, the conservative merge,
// the set-bit count and the write-out of the touched columns.
// Based on: thesis ch. 7 §3.4, §3.5 (solid voxelization by XOR, conservative
// solid and interior).
#include <cstring>

#include "slicemap_internal.h"

namespace vis::detail::slicemap {
namespace {

// In place: bit s becomes the XOR of bits s..end of the column.
inline void suffix_xor(uint64_t* col, int words) {
  uint64_t carry = 0;
  for (int w = words - 1; w >= 0; --w) {
    uint64_t x = col[w];
    if (x == 0) {  // most words hold no toggle: the suffix parity passes through
      col[w] = carry;
      continue;
    }
    x ^= x >> 1;
    x ^= x >> 2;
    x ^= x >> 4;
    x ^= x >> 8;
    x ^= x >> 16;
    x ^= x >> 32;
    x ^= carry;
    col[w] = x;
    carry = (x & 1) ? ~uint64_t(0) : 0;
  }
}

}  // namespace

void run_tile(const Job& job, Tile& tile, const uint32_t* ids, size_t count, Slicemap& out, TileCounts& tc) {
  const VoxelMode mode = job.opt.mode;
  const bool solid = needs_solid(mode);
  const bool cons_separate = separate_conservative(mode);
  const size_t ncols = size_t(tile.tw) * (tile.y1 - tile.y0 + 1);
  const uint64_t occupied_before = tc.occupied;
  tile.touched.assign(ncols, 0);
  // The scratch columns are all zero between tiles (each tile clears what it
  // dirtied), so only a larger tile pays a full clear.
  if (tile.scratch.size() < ncols * job.words) tile.scratch.assign(ncols * job.words, 0);
  if (cons_separate && tile.cons.size() < ncols * job.words) tile.cons.assign(ncols * job.words, 0);

  if (job.opt.rules != RasterRules::kExact) {
    rasterize_gpu(job, tile, ids, count, out, tc);
  } else {
    // One pass after the other: they write different bits (the conservative
    // ones to Tile::cons) or only one runs, so their order changes nothing.
    if (mode == VoxelMode::kSurface || solid) rasterize_exact(job, tile, ids, count, tc);
    if (is_conservative(mode)) rasterize_exact_conservative(job, tile, ids, count, tc);
  }

  for (int y = tile.y0; y <= tile.y1; ++y)
    for (int x = tile.x0; x <= tile.x1; ++x) {
      const size_t c = tile.local(x, y);
      if (!tile.touched[c]) continue;
      ++tc.occupied;
      uint64_t* col = tile.col(x, y);
      if (solid) suffix_xor(col, job.words);
      if (cons_separate) {
        const uint64_t* cb = tile.cons.data() + c * job.words;
        if (mode == VoxelMode::kConservativeSolid)
          for (int w = 0; w < job.words; ++w) col[w] |= cb[w];
        else
          for (int w = 0; w < job.words; ++w) col[w] &= ~cb[w];
      }
      for (int w = 0; w < job.words; ++w) tc.set += popcount64(col[w]);
    }
  if (tc.occupied == occupied_before) return;
  // Write out the touched columns (runs of them per row) and clear them in the scratch.
  const size_t wb = size_t(job.words) * sizeof(uint64_t);
  for (int y = tile.y0; y <= tile.y1; ++y)
    for (int x = tile.x0; x <= tile.x1;) {
      if (!tile.touched[tile.local(x, y)]) {
        ++x;
        continue;
      }
      int e = x;
      while (e <= tile.x1 && tile.touched[tile.local(e, y)]) ++e;
      std::memcpy(tile.bits + (uint64_t(y) * job.W + x) * job.words, tile.col(x, y), size_t(e - x) * wb);
      std::memset(tile.col(x, y), 0, size_t(e - x) * wb);
      if (cons_separate) std::memset(tile.cons.data() + tile.local(x, y) * job.words, 0, size_t(e - x) * wb);
      x = e;
    }
}

}  // namespace vis::detail::slicemap
