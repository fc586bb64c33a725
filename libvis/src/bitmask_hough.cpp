// The Hough method of the bitmask visibility sampling: the texture of
// bitmasks over Hough space (θ, r), its lookup, and the per-fragment
// backprojection whose three (or, clipped, up to five) edges are looked up
// and ANDed. Slab fragments (triangle well inside the slab between the source
// plane and R) take the edge lines straight from the planes through R and
// each edge; others clip the triangle to the slab first.
// Based on: thesis ch. 12 §3.3-3.4 (Fig. 12.4), after [KLA04].
#include <algorithm>
#include <cmath>
#include <numbers>

#include "bitmask_hough_row.h"
#include "bitmask_internal.h"
#include "geom/vec.h"

namespace vis {

HoughTable::HoughTable(std::span<const SourceSample> samples, int theta_res, int r_res)
    : t_(theta_res), r_(r_res), words_(int((samples.size() + 63) / 64)) {
  masks_.assign(size_t(t_) * r_ * words_, 0);
  const double rmax = std::numbers::sqrt2 / 2;
  // Per θ the masks grow with r: sort the samples by their projection and
  // sweep r, adding each sample once (O(T·(N log N + R·N/64)), not O(T·R·N)).
  std::vector<std::pair<double, uint32_t>> proj(samples.size());
  std::vector<uint64_t> run(static_cast<size_t>(words_));
  for (int i = 0; i < t_; ++i) {
    const double th = -geom::kPi + (i + 0.5) * 2 * geom::kPi / t_;
    const double c = std::cos(th), s = std::sin(th);
    for (size_t j = 0; j < samples.size(); ++j)
      proj[j] = {(samples[j][0] - 0.5) * c + (samples[j][1] - 0.5) * s, uint32_t(j)};
    std::sort(proj.begin(), proj.end());
    std::fill(run.begin(), run.end(), 0);
    size_t next = 0;
    for (int k = 0; k < r_; ++k) {
      const double r = -rmax + (k + 0.5) * 2 * rmax / r_;
      for (; next < proj.size() && proj[next].first <= r; ++next)
        run[proj[next].second >> 6] |= uint64_t(1) << (proj[next].second & 63);
      for (int w = 0; w < words_; ++w) masks_[(size_t(w) * t_ + size_t(i)) * r_ + size_t(k)] = run[size_t(w)];
    }
  }
  bx_.resize(size_t(t_) + 1), by_.resize(size_t(t_) + 1);
  for (int i = 0; i < t_; ++i) {
    const double phi = -geom::kPi + i * 2 * geom::kPi / t_;
    bx_[size_t(i)] = std::cos(phi), by_[size_t(i)] = std::sin(phi);
  }
  bx_[size_t(t_)] = bx_[0], by_[size_t(t_)] = by_[0];
}

std::vector<uint64_t> HoughTable::lookup(double theta, double r) const {
  std::vector<uint64_t> m(static_cast<size_t>(words_), ~uint64_t(0));
  and_line(std::cos(theta), std::sin(theta), r, m.data(), 0, words_ - 1);
  return m;
}

void HoughTable::and_line(double nx, double ny, double c, uint64_t* mask, int w0, int w1) const {
  const int i = theta_bin(nx, ny), k = r_bin(nx, ny, c);
  for (int w = w0; w <= w1; ++w) mask[w] &= word(i, k, w);
}

namespace {
// atan2 without branches on the operands' signs (they are unpredictable).
inline double fast_angle(double y, double x) {
  const double ax = std::fabs(x), ay = std::fabs(y);
  const double mx = std::max(ax, ay), mn = std::min(ax, ay);
  const double t = mx > 0 ? mn / mx : 0;  // in [0, 1]
  // Odd least-squares fit of atan on [0, 1] (degree 19), max error 9.8e-10.
  const double t2 = t * t;
  double p = -0.0015164540495979928;
  for (double c :
       {0.00960658345070571, -0.028581931502924096, 0.05514476855874313, -0.08222729238211453, 0.10882237728787417,
        -0.14248418599284485, 0.19996626041671015, -0.333331947387065, 0.999999984127783})
    p = p * t2 + c;
  double a = p * t;
  const double swap = ay > ax, neg_x = x < 0;
  a += swap * (geom::kPi / 2 - 2 * a);
  a += neg_x * (geom::kPi - 2 * a);
  return std::copysign(a, y);
}
}  // namespace

double HoughTable::angle(double y, double x) { return fast_angle(y, x); }

int HoughTable::theta_guess(double nx, double ny) const {
  const int i = int((fast_angle(ny, nx) + geom::kPi) * (t_ / (2 * geom::kPi)));
  return std::clamp(i, 0, t_ - 1);
}

namespace detail {
namespace {

// The edge functions (EdgeLines) at texel point R.
EdgeLines edge_lines(const Context& c, const Job& j, const Vec3d& R) {
  EdgeLines L;
  const Vec3d CR = sub(c.source.corner, R);
  Vec3d n0;
  for (int k = 0; k < 3; ++k) {
    const Vec3d n = cross(sub(j.v[size_t(k)], R), sub(j.v[size_t((k + 1) % 3)], R));
    if (k == 0) n0 = n;
    L.a[k] = dot(n, c.source.u), L.b[k] = dot(n, c.source.v), L.g[k] = dot(n, CR);
  }
  L.orient = dot(n0, sub(j.v[2], R));
  L.hr = c.height(R);
  L.qr = dot(sub(R, c.source.corner), c.wv);
  return L;
}

// The θ and r texels of the previous fragment of the row, per edge: the
// lines move little from texel to texel, so the texel walks are short.
struct Hints {
  int theta[3] = {-1, -1, -1}, r[3] = {0, 0, 0};
  double sigma = 0;
  bool t_row = false;  // h_R is constant along the row: the projection factors t are too
  double t[3] = {0, 0, 0};
};

// Slab fragment from its edge functions; false when the backprojection is
// degenerate (R in the triangle's plane). Fills q (w0 > w1: nothing to OR)
// and prefetches its table words.
// With `lines`, each constraining edge's line is recorded there too (their count in *nlines).
[[gnu::always_inline]] inline bool hough_slab(const Context& c, const Job& j, const EdgeLines& L,
                                              const std::array<double, 2>& off, Hints& h, uint64_t* out, Lookup& q,
                                              FragmentLine* lines = nullptr, int* nlines = nullptr) {
  q.out = out, q.w0 = 0, q.w1 = -1;
  if (nlines) *nlines = 0;
  if (!(L.orient != 0)) return false;
  // The words of the samples whose v may lie in the backprojection (the
  // triangle of the vertices' projections, widened above their rounding):
  // the exact answer has no samples elsewhere, so the others are left alone.
  double v0 = 1e300, v1 = -1e300;
  for (int k = 0; k < 3; ++k) {
    const double t = h.t_row ? h.t[k] : L.hr / (L.hr - j.hv[size_t(k)]);
    const double v = L.qr + t * (j.qv[size_t(k)] - L.qr);
    v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  const double mg = 1e-6 * (1 + std::max(std::fabs(v0), std::fabs(v1)));
  v0 -= mg + off[1], v1 += mg - off[1];
  if (v1 < 0 || v0 > 1) return true;
  // Clamped before the conversion (the same band for every finite value; no overflow).
  const int b0 = int(std::clamp(v0 * Context::kBands, 0.0, double(Context::kBands - 1)));
  const int b1 = int(std::clamp(v1 * Context::kBands, 0.0, double(Context::kBands - 1)));
  int w0 = c.words, w1 = -1;
  for (int b = b0; b <= b1; ++b) w0 = std::min(w0, c.band_wlo[size_t(b)]), w1 = std::max(w1, c.band_whi[size_t(b)]);
  if (w0 > w1) return true;
  const double sigma = L.orient > 0 ? 1 : -1;
  if (sigma != h.sigma) {  // the directions flipped
    for (int k = 0; k < 3; ++k) h.theta[k] = -1;
    h.sigma = sigma;
  }
  const double hu = 0.5 + off[0], hv = 0.5 + off[1];
  for (int k = 0; k < 3; ++k) {
    // Inside: a·u + b·v + g ≥ 0 at u = p_x + ½ + du, v = p_y + ½ + dv.
    const double a = sigma * L.a[k], b = sigma * L.b[k], g = sigma * L.g[k];
    if (a == 0 && b == 0) {
      if (g < 0) return true;
      q.free[k] = ~uint64_t(0), q.at[k] = 0;
      continue;
    }
    const double cc = a * hu + b * hv + g;
    h.theta[k] = c.table->theta_bin(-a, -b, h.theta[k]);
    h.r[k] = c.table->r_bin(-a, -b, cc);
    if (lines) lines[(*nlines)++] = {-a, -b, cc, h.theta[k], h.r[k]};
    q.free[k] = 0;
    q.at[k] = size_t(h.theta[k]) * size_t(c.table->r_res()) + size_t(h.r[k]);
  }
  q.w0 = w0, q.w1 = w1;
  for (int w = w0; w <= w1; ++w)
    for (int k = 0; k < 3; ++k) __builtin_prefetch(c.table->word_plane(w) + q.at[k]);
  return true;
}

// General fragment: clip to the slab 0 ≤ h ≤ h(R), backproject, and the
// lines of the edges (counter-clockwise, outward normals), their count; −1
// when nothing is hidden (R on the source's side, a degenerate backprojection).
int general_lines(const Context& c, const Job& j, const Vec3d& R, const std::array<double, 2>& off,
                  FragmentLine* lines) {
  const double hr = c.height(R);
  if (!(hr > 0)) return -1;
  const double hcap = hr * (1 - 1e-9);
  std::array<Vec3d, 5> poly;
  std::array<double, 5> hp;
  int np = 0;
  {
    std::array<Vec3d, 4> tmp;
    std::array<double, 4> ht;
    int nt = 0;
    for (int k = 0; k < 3; ++k) {  // clip h ≥ 0
      const Vec3d& a = j.v[size_t(k)];
      const Vec3d& b = j.v[size_t((k + 1) % 3)];
      const double ha = j.hv[size_t(k)], hb = j.hv[size_t((k + 1) % 3)];
      if (ha >= 0) tmp[size_t(nt)] = a, ht[size_t(nt++)] = ha;
      if ((ha >= 0) != (hb >= 0)) {
        const double t = ha / (ha - hb);
        tmp[size_t(nt)] = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
        ht[size_t(nt++)] = 0;
      }
    }
    for (int k = 0; k < nt; ++k) {  // clip h ≤ hcap
      const Vec3d& a = tmp[size_t(k)];
      const Vec3d& b = tmp[size_t((k + 1) % nt)];
      const double ha = ht[size_t(k)], hb = ht[size_t((k + 1) % nt)];
      if (ha <= hcap) poly[size_t(np)] = a, hp[size_t(np++)] = ha;
      if ((ha <= hcap) != (hb <= hcap) && np < 5) {
        const double t = (ha - hcap) / (ha - hb);
        poly[size_t(np)] = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
        hp[size_t(np++)] = hcap;
      }
    }
  }
  if (np < 3) return -1;
  std::array<std::array<double, 2>, 5> q;
  for (int k = 0; k < np; ++k) {
    const double t = hr / (hr - hp[size_t(k)]);
    const Vec3d& X = poly[size_t(k)];
    const Vec3d d =
        sub({R[0] + t * (X[0] - R[0]), R[1] + t * (X[1] - R[1]), R[2] + t * (X[2] - R[2])}, c.source.corner);
    q[size_t(k)] = {dot(cross(d, c.source.v), c.ns) / c.nss - 0.5 - off[0],
                    dot(cross(c.source.u, d), c.ns) / c.nss - 0.5 - off[1]};
  }
  double area = 0;
  for (int k = 0; k < np; ++k) {
    const auto& a = q[size_t(k)];
    const auto& b = q[size_t((k + 1) % np)];
    area += a[0] * b[1] - a[1] * b[0];
  }
  if (!(std::fabs(area) > 0)) return -1;
  if (area < 0) std::reverse(q.begin(), q.begin() + np);  // counter-clockwise first
  int n = 0;
  for (int k = 0; k < np; ++k) {
    const auto& a = q[size_t(k)];
    const auto& b = q[size_t((k + 1) % np)];
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    if (dx == 0 && dy == 0) continue;
    // Outward normal (dy, −dx) of a CCW edge: inside where it is ≤ its value at a.
    const double cc = dy * a[0] - dx * a[1];
    lines[n++] = {dy, -dx, cc, c.table->theta_bin(dy, -dx), c.table->r_bin(dy, -dx, cc)};
  }
  return n;
}

// The AND of the lines' masks over words [w0, w1], ORed into out.
void or_lines(const Context& c, const FragmentLine* lines, int n, int w0, int w1, uint64_t* out) {
  for (int w = w0; w <= w1; ++w) {
    const uint64_t* t = c.table->word_plane(w);
    uint64_t m = c.full[size_t(w)];
    for (int k = 0; k < n; ++k) m &= t[size_t(lines[k].theta) * size_t(c.table->r_res()) + size_t(lines[k].r)];
    out[w] |= m;
  }
}

// Scales edge k's coefficients by a power of two (exact) so that their
// squares in r_bin neither overflow nor underflow.
void normalize(EdgeLines& L, EdgeLines* d) {
  for (int k = 0; k < 3; ++k) {
    const double m = std::max(std::fabs(L.a[k]), std::fabs(L.b[k]));
    if (!(m > 0) || !std::isfinite(m)) continue;
    const double f = std::ldexp(1.0, -std::ilogb(m));
    L.a[k] *= f, L.b[k] *= f, L.g[k] *= f;
    if (d) d->a[k] *= f, d->b[k] *= f, d->g[k] *= f;
  }
}

}  // namespace

void general_fragment(const Context& c, const Job& j, int x, int y, uint64_t* out) {
  FragmentLine lines[5];
  const int n = general_lines(c, j, c.points->texel(x, y), c.offset(x, y), lines);
  if (n >= 0) or_lines(c, lines, n, 0, c.words - 1, out);
}

HoughFragment hough_fragment(const Context& c, const Job& j, int x, int y) {
  HoughFragment f;
  const Vec3d R = c.points->texel(x, y);
  const std::array<double, 2> off = c.offset(x, y);
  EdgeLines L = edge_lines(c, j, R);
  normalize(L, nullptr);
  Hints hints;
  Lookup q;
  if (c.in_slab(j, L.hr) && hough_slab(c, j, L, off, hints, nullptr, q, f.line.data(), &f.lines)) {
    f.slab = true, f.w0 = q.w0, f.w1 = q.w1;
    return f;
  }
  f.lines = general_lines(c, j, R, off, f.line.data());
  if (f.lines >= 0) f.w0 = 0, f.w1 = c.words - 1;
  else f.lines = 0;
  return f;
}

void apply_fragment(const Context& c, const HoughFragment& f, uint64_t* out) {
  or_lines(c, f.line.data(), f.lines, f.w0, f.w1, out);
}

void hough_row(const Context& c, const Job& j, int y, int xa, int xb, HiddenMap& map, BandStats& st) {
  // On a planar receiver the edge functions are affine along the row: take
  // them at xa and xa + 1 and step (one multiply-add per coefficient).
  const bool affine = c.options->stepped_rows && c.options->receiver_heights.empty() && xb > xa;
  RowSteps rs;
  EdgeLines &L0 = rs.L0, &dL = rs.dL;
  if (affine) {
    L0 = edge_lines(c, j, c.points->texel(xa, y));
    const EdgeLines L1 = edge_lines(c, j, c.points->texel(xa + 1, y));
    for (int k = 0; k < 3; ++k) dL.a[k] = L1.a[k] - L0.a[k], dL.b[k] = L1.b[k] - L0.b[k], dL.g[k] = L1.g[k] - L0.g[k];
    dL.orient = L1.orient - L0.orient, dL.hr = L1.hr - L0.hr, dL.qr = L1.qr - L0.qr;
    normalize(L0, &dL);
    if (dL.hr == 0) {  // source and receiver parallel (or this row is)
      rs.t_row = true;
      for (int k = 0; k < 3; ++k) rs.t[k] = L0.hr / (L0.hr - j.hv[size_t(k)]);
    }
    if (hough_avx2_enabled()) return hough_row_avx2(c, j, y, xa, xb, rs, map, st);
  }
  Hints hints;
  // A ring of slab fragments in flight: each is ORed kDepth fragments after its
  // texels were prefetched (texels of one row are distinct, so order is free).
  constexpr int kDepth = 4;
  Lookup ring[kDepth];
  int pending = 0;
  hints.t_row = rs.t_row;
  for (int k = 0; k < 3; ++k) hints.t[k] = rs.t[k];
  for (int x = xa; x <= xb; ++x) {
    uint64_t* out = map.texel(x, y);
    if (!take_fragment(c, out, st)) continue;
    const std::array<double, 2> off = c.offset(x, y);
    EdgeLines L;
    if (!affine) {  // the fragment shader's arithmetic (hough_fragment)
      const HoughFragment f = hough_fragment(c, j, x, y);
      st.fast_fragments += f.slab ? 1 : 0;
      apply_fragment(c, f, out);
      continue;
    }
    const double s = x - xa;
    for (int k = 0; k < 3; ++k)
      L.a[k] = L0.a[k] + s * dL.a[k], L.b[k] = L0.b[k] + s * dL.b[k], L.g[k] = L0.g[k] + s * dL.g[k];
    L.orient = L0.orient + s * dL.orient, L.hr = L0.hr + s * dL.hr, L.qr = L0.qr + s * dL.qr;
    Lookup& slot = ring[pending % kDepth];
    if (pending >= kDepth) finish(c, slot);
    if (c.in_slab(j, L.hr) && hough_slab(c, j, L, off, hints, out, slot)) {
      ++st.fast_fragments;
      ++pending;
      continue;
    }
    slot.w0 = 0, slot.w1 = -1;  // finished above; nothing in flight here
    ++pending;
    general_fragment(c, j, x, y, out);
  }
  for (int q = std::max(0, pending - kDepth); q < pending; ++q) finish(c, ring[q % kDepth]);
}

}  // namespace detail
}  // namespace vis
