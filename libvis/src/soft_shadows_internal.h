#pragma once
// Machinery shared by the soft-shadow sources (not installed): the filtered
// plane sides, the ball of the light samples, the light grid and its texel
// lists, the per-fragment kernel, the lookup of one plane in the lut
// method's table and the word kernel that ANDs three looked-up masks.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "geom/penumbra.h"
#include "geom/predicates.h"
#include "geom/vec.h"
#include "vis/soft_shadows.h"

namespace vis::detail {

using geom::Vec2d;
using geom::Vec3d;

// orient3d(base, a, b, s) for many s: the double value with a static error
// bound, geom::orient3d when the bound cannot decide (or the magnitudes risk
// underflow). The bound, 1e-14 times the permanent, is about 12 times
// Shewchuk's orient3d bound (7 + 56ε)ε for the same three-term expansion.
struct PlaneFilter {
  Vec3d base, a, b;
  double cx, cy, cz, px, py, pz;
  void set(const Vec3d& base_, const Vec3d& a_, const Vec3d& b_) {
    base = base_, a = a_, b = b_;
    const double adx = a[0] - base[0], ady = a[1] - base[1], adz = a[2] - base[2];
    const double bdx = b[0] - base[0], bdy = b[1] - base[1], bdz = b[2] - base[2];
    const double t1 = ady * bdz, t2 = adz * bdy, t3 = adz * bdx, t4 = adx * bdz, t5 = adx * bdy, t6 = ady * bdx;
    cx = t1 - t2, cy = t3 - t4, cz = t5 - t6;
    px = std::fabs(t1) + std::fabs(t2), py = std::fabs(t3) + std::fabs(t4), pz = std::fabs(t5) + std::fabs(t6);
  }
  int sign(const Vec3d& s, uint64_t& fallbacks) const {
    const double sx = s[0] - base[0], sy = s[1] - base[1], sz = s[2] - base[2];
    const double det = sx * cx + sy * cy + sz * cz;
    const double perm = std::fabs(sx) * px + std::fabs(sy) * py + std::fabs(sz) * pz;
    if (perm > 1e-250 && perm < 1e250) {
      const double eb = 1e-14 * perm;
      if (det > eb) return 1;
      if (det < -eb) return -1;
    }
    ++fallbacks;
    return geom::orient3d(base, a, b, s);
  }
};

struct Counters {
  uint64_t fragments = 0, early_outs = 0, sample_tests = 0, fallbacks = 0, region_texels = 0, empty = 0;
  uint64_t umbra = 0, lit = 0, lookups = 0;
  void add(const Counters& o) {
    fragments += o.fragments, early_outs += o.early_outs, sample_tests += o.sample_tests, fallbacks += o.fallbacks;
    region_texels += o.region_texels, empty += o.empty, umbra += o.umbra, lit += o.lit, lookups += o.lookups;
  }
};

// A ball containing every light sample (centre, radius).
struct LightBall {
  Vec3d c;
  double r;
};

// The side of the plane of `f` (through f.base, f.a, f.b) every light sample
// lies on strictly: 1 (orient3d > 0 for all), -1 (< 0 for all), 0 (the
// plane may meet the ball: test each sample). The signed distance of the
// ball's centre with the error bound of shadow_fragment's cone test.
inline int ball_side(const PlaneFilter& f, const LightBall& ball) {
  const Vec3d d = geom::sub(ball.c, f.base);
  const double len = std::sqrt(f.cx * f.cx + f.cy * f.cy + f.cz * f.cz);
  if (!(len > 0) || !std::isfinite(len)) return 0;
  const double dn = std::fabs(d[0]) + std::fabs(d[1]) + std::fabs(d[2]);
  const double dist = (d[0] * f.cx + d[1] * f.cy + d[2] * f.cz) / len;
  const double err = 1e-10 * ((f.px + f.py + f.pz) * dn / len + dn + ball.r);
  if (dist > ball.r + err) return 1;
  if (dist < -(ball.r + err)) return -1;
  return 0;
}

// The masks of one triangle: the samples strictly behind its plane (B) and
// strictly in front (F), `words` words each.
struct SideMasks {
  const uint64_t* behind;
  const uint64_t* front;
};

// One (view sample, triangle) fragment: ORs into `mask` the light samples s
// whose closed segment [s, p] meets the closed triangle (a, b, c).
//
// Before any sample, the ball of the light samples against the three edge
// planes through p (§3.3.2, umbra and lit parts): the signed distance of its
// centre to each plane, with an error bound well above the rounding of the
// normal and the dot product; all three inside by more than the radius: every
// candidate is in the closed cone (umbra), one outside: none is (lit).
//
// With `lut` (the lut method), a fragment the ball test leaves open ANDs the
// three looked-up edge-plane masks with the caster-plane side mask instead of
// testing each sample (detail::lut_or_words); a plane the table cannot take
// (zero normal) falls back to the exact samples.
void shadow_fragment(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c, SideMasks side,
                     std::span<const Vec3d> samples, const LightBall& ball, int words, uint64_t last_mask, bool culling,
                     const ShadowLut* lut, const uint64_t* zeros, uint64_t* mask, Counters& k,
                     const uint64_t* allowed = nullptr);

// Whether every bit of `allowed` is set in m.
inline bool mask_covers(const uint64_t* m, const uint64_t* allowed, int words) {
  for (int w = 0; w < words; ++w)
    if ((m[w] & allowed[w]) != allowed[w]) return false;
  return true;
}

inline bool mask_full(const uint64_t* m, int words, uint64_t last_mask) {
  for (int w = 0; w + 1 < words; ++w)
    if (m[w] != ~uint64_t(0)) return false;
  return m[words - 1] == last_mask;
}

// The light grid: the far plane's frame, the box of the projected view
// samples and the texel mapping floor((q − lo)·scale), clamped.
struct LightGrid {
  geom::PlaneFrame frame;
  Vec3d c;
  double hc = 0;  // height of c above the far plane
  double x0 = 0, y0 = 0, sx = 1, sy = 1, margin = 0;
  int gw = 1, gh = 1;
  Vec2d project(const Vec3d& p) const {
    const double k = hc / (hc - frame.height(p));
    return frame.to_2d(geom::axpy(c, k, geom::sub(p, c)));
  }
  int col(double x) const { return std::clamp(int(std::floor((x - x0) * sx)), 0, gw - 1); }
  int row(double y) const { return std::clamp(int(std::floor((y - y0) * sy)), 0, gh - 1); }
  // The texel range [lo, hi] that contains every point within `margin` of [a, b]; false when empty.
  bool cols(double a, double b, int& lo, int& hi) const { return range(a, b, x0, sx, gw, lo, hi); }
  bool rows(double a, double b, int& lo, int& hi) const { return range(a, b, y0, sy, gh, lo, hi); }
  bool range(double a, double b, double o, double s, int n, int& lo, int& hi) const {
    const double fa = (a - margin - o) * s, fb = (b + margin - o) * s;
    if (!(fb >= 0) || !(fa <= double(n))) return false;
    lo = std::max(0, int(std::floor(std::max(fa, 0.0))));
    hi = std::min(n - 1, int(std::floor(std::min(fb, double(n)))));
    return lo <= hi;
  }
  // The y slab of row j (grown by the margin).
  void slab(int j, double& lo, double& hi) const {
    lo = y0 + double(j) / sy - margin;
    hi = y0 + double(j + 1) / sy + margin;
  }
};

// x-range of the convex polygon `poly` within the slab lo <= y <= hi.
bool polygon_slab_range(const std::vector<Vec2d>& poly, double lo, double hi, double& xa, double& xb);

// Per-texel lists of view samples (§2.1): count pass, prefix sum, one index
// array; within a list the pixels are in increasing order.
struct TexelLists {
  std::vector<uint32_t> count, offset, index;  // count and offset per texel (offset has one more entry)
  // The pixels with state[i] == which, texel texel_of[i], over `texels` texels.
  void build(size_t texels, std::span<const uint8_t> state, uint8_t which, std::span<const uint32_t> texel_of) {
    count.assign(texels + 1, 0);
    offset.assign(texels + 1, 0);
    for (size_t i = 0; i < state.size(); ++i)
      if (state[i] == which) ++count[texel_of[i]];
    for (size_t k = 0; k < texels; ++k) offset[k + 1] = offset[k] + count[k];
    index.assign(offset[texels], 0);
    std::vector<uint32_t> fill(offset.begin(), offset.end() - 1);
    for (size_t i = 0; i < state.size(); ++i)
      if (state[i] == which) index[fill[texel_of[i]]++] = uint32_t(i);
  }
  std::span<const uint32_t> list(size_t texel) const {
    return {index.data() + offset[texel], index.data() + offset[texel + 1]};
  }
};

constexpr int kBandRows = 4;  // grid rows per parallel band of the shadow pass (results do not depend on it)

/// Restricted computations (soft_shadows_restrict.cpp, thesis ch. 13 §3.3.2).

/// Per triangle, the side of its plane the whole ball lies on (ball_side:
/// 1, -1, or 0 when the plane may meet it; 0 for degenerate triangles).
std::vector<int8_t> plane_ball_sides(const geom::Mesh& mesh, std::span<const uint8_t> degenerate,
                                     const LightBall& ball);

/// Whether some non-degenerate triangle may come within `margin` of the ball.
bool ball_touches_mesh(const geom::Mesh& mesh, std::span<const uint8_t> degenerate, std::span<const int8_t> side,
                       const LightBall& ball, double margin);

/// The edges that can bound a penumbra: boundary, non-manifold and
/// inconsistently oriented edges (vertices welded by equal coordinates,
/// degenerate triangles left out), and the manifold edges that some point of
/// the ball sees as a contour (an adjacent plane meets the ball, or the ball
/// lies on different sides of the two).
struct SilhouetteEdges {
  std::vector<std::array<uint32_t, 2>> edges;  ///< (triangle, k): its edge from vertex k to k + 1
  uint64_t edges_total = 0, boundary = 0, non_manifold = 0, inconsistent = 0, contour = 0;
};
SilhouetteEdges silhouette_edges(const geom::Mesh& mesh, std::span<const uint8_t> degenerate,
                                 std::span<const int8_t> side);

/// The light samples split into at most 64 spatial clusters (longest-axis
/// median splits of the largest cluster, deterministic), each with a ball
/// holding its samples, a representative (its first sample) and its bits.
struct SampleClusters {
  int count = 0, words = 0;
  std::vector<LightBall> ball;
  std::vector<uint32_t> rep;
  std::vector<uint64_t> bits;  ///< count × words
  const uint64_t* mask(int c) const { return bits.data() + size_t(c) * size_t(words); }
};
SampleClusters make_sample_clusters(std::span<const Vec3d> samples, int max_clusters);

struct RestrictInput {
  const geom::Mesh& mesh;
  const ViewSamples& views;
  std::span<const uint8_t> degenerate;
  std::span<const int8_t> side;  ///< plane_ball_sides
  const LightGrid& grid;
  const TexelLists& lists;  ///< every listed view sample
  const geom::Light& shape;
  geom::PenumbraOptions penumbra;
  LightBall ball;
  Vec3d axis;  ///< the grid's depth axis from the light's centre grid.c
  double near_depth = 0, far_depth = 0;
  bool culling = false;
};

/// Clears uniform[pix] (1 on entry for the listed candidates) for every view
/// sample that may see the light partly hidden: its own plane or the plane
/// through it and an edge of its own triangle meets the ball, it lies in a
/// silhouette edge's influence region with the plane through it and the edge
/// meeting the ball, or (culling) it lies in the plane of a triangle whose
/// plane meets the ball. Returns how many of the candidates were cleared by
/// the regions; `region_texels` the texels the regions covered.
/// With `clusters` (count > 0), also per listed view sample the clusters of
/// light samples that may be partly hidden (cluster_marks[pix], bit c): the
/// same tests against each cluster's ball where the whole ball's test fails.
uint64_t mark_penumbra_samples(const RestrictInput& in, const SilhouetteEdges& sil, std::vector<uint8_t>& uniform,
                               uint64_t& region_texels, const SampleClusters* clusters = nullptr,
                               std::vector<uint64_t>* cluster_marks = nullptr);

/// Bit 0 of hidden[pix] for every view sample in `uniform_lists`: whether the
/// light's centre grid.c is hidden from it (rule (b), exact, by
/// shadow_fragment with the one sample c); counters into `total`.
void hard_shadows_from_center(const RestrictInput& in, const TexelLists& uniform_lists, bool early_out,
                              std::vector<uint64_t>& hidden, Counters& total);

/// One looked-up plane: the words `w` XOR `x` (x = ~0 complements).
struct LutRef {
  const uint64_t* w = nullptr;
  uint64_t x = 0;
};

/// -1: n unusable (zero or not finite after the scaling); 0: no sample in
/// front of the plane; 1: `out` holds the mask. `zeros`: lut.words zero words
/// (the "every sample" answer is zeros XOR ~0).
int lut_find(const ShadowLut& lut, const geom::Vec3d& n, const geom::Vec3d& p, const uint64_t* zeros, LutRef& out);

/// mask[w] |= (side[w] ^ side_x) & r0 & r1 & r2 for w < words, then the bits
/// at or above `num_samples` cleared. AVX2 where detail::use_avx2_shadow_lut
/// allows (the default: when the CPU has it); the same bits either way.
void lut_or_words(uint64_t* mask, const uint64_t* side, uint64_t side_x, const LutRef r[3], int words,
                  uint64_t last_mask);

}  // namespace vis::detail
