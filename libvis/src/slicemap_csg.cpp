// Boolean operations of two slicemaps word by word, and the volume and
// surface-area estimates of a slicemap's set voxels.
// Based on: thesis ch. 8 §4 (CSG by blending solid slicemaps with a Boolean
// operation; the intersection's volume from the counts).
#include <tbb/parallel_for.h>

#include <cmath>
#include <vector>

#include "slicemap_internal.h"
#include "vis/slicemap_ops.h"

namespace vis {

using detail::slicemap::popcount64;

namespace {

bool same_grid(const GridSpec& a, const GridSpec& b) {
  if (a.res != b.res || a.axis != b.axis || a.perspective != b.perspective) return false;
  if (!a.perspective) return a.min == b.min && a.max == b.max;
  return a.eye == b.eye && a.target == b.target && a.up == b.up && a.fov_deg == b.fov_deg && a.near == b.near &&
         a.far == b.far;
}

// Σ of per-row values in row order: the same double for any thread count.
template <class RowFn>
double sum_rows(int rows, RowFn&& fn) {
  std::vector<double> part(rows, 0.0);
  tbb::parallel_for(0, rows, [&](int v) { part[v] = fn(v); });
  double total = 0;
  for (double x : part) total += x;
  return total;
}

}  // namespace

geom::Result<Slicemap> combine(const Slicemap& a, const Slicemap& b, CsgOp op) {
  if (a.slicing() != Slicing::kUniform || b.slicing() != Slicing::kUniform)
    return geom::Status(geom::Error::kUnsupported, "CSG needs uniform slicing on both slicemaps");
  if (!same_grid(a.grid(), b.grid()))
    return geom::Status(geom::Error::kInvalidArgument, "CSG needs both slicemaps on the same grid");
  Slicemap out(a.grid(), Slicing::kUniform);
  const uint64_t n = a.word_count();
  const uint64_t *x = a.data(), *y = b.data();
  uint64_t* z = out.data();
  tbb::parallel_for(tbb::blocked_range<uint64_t>(0, n, 1 << 16), [&](const tbb::blocked_range<uint64_t>& r) {
    for (uint64_t i = r.begin(); i < r.end(); ++i) {
      switch (op) {
        case CsgOp::kUnion: z[i] = x[i] | y[i]; break;
        case CsgOp::kIntersection: z[i] = x[i] & y[i]; break;
        case CsgOp::kDifference: z[i] = x[i] & ~y[i]; break;
        case CsgOp::kXor: z[i] = x[i] ^ y[i]; break;
      }
    }
  });
  return out;
}

double slicemap_volume(const Slicemap& s) {
  const GridSpec& g = s.grid();
  if (!g.perspective) return double(s.count_set()) * g.cell_size(0) * g.cell_size(1) * g.cell_size(2);
  // Frustum cells: the volume of slice k's cell is (2sx/W)(2sy/H) ∫ z² dz over [z0, z1].
  const PerspectiveFrame f = g.frame();
  const int D = s.depth(), words = s.words_per_column();
  std::vector<uint64_t> per_slice(D, 0);
  std::vector<std::vector<uint64_t>> rows(s.height(), std::vector<uint64_t>());
  tbb::parallel_for(0, s.height(), [&](int v) {
    std::vector<uint64_t> c(D, 0);
    for (int u = 0; u < s.width(); ++u) {
      const uint64_t* col = s.column(u, v);
      for (int w = 0; w < words; ++w)
        for (uint64_t x = col[w]; x; x &= x - 1) ++c[w * 64 + __builtin_ctzll(x)];
    }
    rows[v] = std::move(c);
  });
  for (const auto& r : rows)
    for (int k = 0; k < D; ++k) per_slice[k] += r[k];
  const double pixel = (2 * f.sx / g.res[0]) * (2 * f.sy / g.res[1]), dz = (g.far - g.near) / D;
  double vol = 0;
  for (int k = 0; k < D; ++k) {
    const double z0 = g.near + k * dz, z1 = g.near + (k + 1) * dz;
    vol += double(per_slice[k]) * pixel * (z1 * z1 * z1 - z0 * z0 * z0) / 3;
  }
  return vol;
}

geom::Result<double> slicemap_surface_area(const Slicemap& s) {
  const GridSpec& g = s.grid();
  if (g.perspective || s.slicing() != Slicing::kUniform)
    return geom::Status(geom::Error::kUnsupported,
                        "the surface-area estimate needs an orthographic grid with uniform slicing");
  const int W = s.width(), H = s.height(), D = s.depth(), words = s.words_per_column();
  const int axes[3] = {g.u_axis(), g.v_axis(), g.axis};  // image axis → world axis
  double face_area[3], cell[3];                          // per image axis: face area, cell size
  for (int c = 0; c < 3; ++c) {
    cell[c] = g.cell_size(axes[c]);
    face_area[c] = g.cell_size(axes[(c + 1) % 3]) * g.cell_size(axes[(c + 2) % 3]);
  }
  auto set = [&](int u, int v, int sl) {
    return u >= 0 && v >= 0 && sl >= 0 && u < W && v < H && sl < D && s.cell(u, v, sl);
  };
  // Weight of a face of voxel (u, v, s): 1 / ‖n‖₁ of the outward normal −Σ o·v(p + o) over its 26
  // neighbours (in world units; 1 where that sum is zero).
  auto weight = [&](int u, int v, int sl, int axis) {
    double n[3] = {0, 0, 0};
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int c = -1; c <= 1; ++c)
          if (set(u + a, v + b, sl + c)) {
            n[0] -= a / cell[0];
            n[1] -= b / cell[1];
            n[2] -= c / cell[2];
          }
    const double l2 = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    return l2 > 0 ? std::fabs(n[axis]) / l2 : 1.0;
  };
  const double total = sum_rows(H, [&](int v) {
    std::vector<uint64_t> zero(words, 0), up(words), down(words);
    double acc = 0;
    auto add_faces = [&](const uint64_t* mask, int u, int image_axis) {
      for (int w = 0; w < words; ++w)
        for (uint64_t x = mask[w]; x; x &= x - 1)
          acc += face_area[image_axis] * weight(u, v, w * 64 + __builtin_ctzll(x), image_axis);
    };
    std::vector<uint64_t> m(words);
    for (int u = 0; u < W; ++u) {
      const uint64_t* c = s.column(u, v);
      // Along the column: cells whose next (previous) cell is empty or outside.
      for (int w = 0; w < words; ++w) {
        const uint64_t next = (c[w] >> 1) | (w + 1 < words ? c[w + 1] << 63 : 0);
        const uint64_t prev = (c[w] << 1) | (w > 0 ? c[w - 1] >> 63 : 0);
        up[w] = c[w] & ~next;
        down[w] = c[w] & ~prev;
      }
      add_faces(up.data(), u, 2);
      add_faces(down.data(), u, 2);
      const uint64_t* nb[4] = {u + 1 < W ? s.column(u + 1, v) : zero.data(), u > 0 ? s.column(u - 1, v) : zero.data(),
                               v + 1 < H ? s.column(u, v + 1) : zero.data(), v > 0 ? s.column(u, v - 1) : zero.data()};
      for (int k = 0; k < 4; ++k) {
        for (int w = 0; w < words; ++w) m[w] = c[w] & ~nb[k][w];
        add_faces(m.data(), u, k / 2);
      }
    }
    return acc;
  });
  return total;
}

}  // namespace vis
