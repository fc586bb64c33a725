#pragma once
// What the scalar Hough row kernel (bitmask_hough.cpp) and its AVX2 form
// (bitmask_hough_avx2.cpp) share: the edge functions of a slab fragment, a
// fragment's table texels in flight, and the per-fragment pieces the AVX2
// kernel hands back to scalar code (clipped fragments, θ walks).
#include <cstddef>
#include <cstdint>

#include "bitmask_internal.h"

namespace vis::detail {

/// The edge functions of the slab fast path at a texel point R: for edge k,
/// a_k·u + b_k·v + g_k = n_k·(C + uU + vV − R) with n_k = (V_k − R)×(V_k+1 − R),
/// and the orientation of the triangle seen from R. All are affine in R.
struct EdgeLines {
  double a[3], b[3], g[3], orient, hr;
  double qr;  ///< (R − C)·wv
};

/// A slab fragment whose table texels are known and prefetched; its OR into
/// the map is done a few fragments later, when they have arrived.
struct Lookup {
  uint64_t* out = nullptr;
  size_t at[3] = {0, 0, 0};      // texel offsets within a word plane
  uint64_t free[3] = {0, 0, 0};  // all ones for edges that constrain nothing
  int w0 = 0, w1 = -1;
};

inline void finish(const Context& c, const Lookup& q) {
  for (int w = q.w0; w <= q.w1; ++w) {
    const uint64_t* t = c.table->word_plane(w);
    q.out[w] |= (t[q.at[0]] | q.free[0]) & (t[q.at[1]] | q.free[1]) & (t[q.at[2]] | q.free[2]);
  }
}

/// A row on a planar receiver: the edge functions at xa (L0) and their step
/// per texel (dL), normalized; with t_row (h_R constant along the row) the
/// projection factors t of the vertices.
struct RowSteps {
  EdgeLines L0{}, dL{};
  bool t_row = false;
  double t[3] = {0, 0, 0};
};

/// The clipped (non-slab) fragment of texel (x, y): ORs its lines' masks into out.
void general_fragment(const Context& c, const Job& j, int x, int y, uint64_t* out);

/// Whether hough_row may take the AVX2 kernel: the CPU has AVX2 and
/// vis::set_hough_kernel has not asked for the scalar one.
bool hough_avx2_enabled();
/// The stepped row with 4 texels per AVX2 operation: the same operations
/// in the same order as the scalar kernel on each lane (IEEE add, mul, div,
/// sqrt, no FMA), so the same bits.
void hough_row_avx2(const Context& c, const Job& j, int y, int xa, int xb, const RowSteps& rs, HiddenMap& map,
                    BandStats& st);

}  // namespace vis::detail
