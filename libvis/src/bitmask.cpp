// Bitmask visibility sampling, the per-triangle pipeline: culling, influence
// region, per-texel samples inside the backprojection (exact orientation
// predicates or the Hough lookup), OR-accumulation; shadow by popcount.
// Based on: thesis ch. 12 §3.1-3.5 (eqs. 12.1-12.5), §3.7 (back faces).
#include <tbb/parallel_for.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>

#include "bitmask_internal.h"

namespace vis {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using geom::Vec3d;
using Words = std::vector<uint64_t>;

Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
K::Point_3 kp(const Vec3d& p) { return {p[0], p[1], p[2]}; }

// Shewchuk's orient3d bound is (7 + 56ε)ε times the permanent; 12ε covers it.
constexpr double kErr = 12 * std::numeric_limits<double>::epsilon() / 2;

// The oriented plane through p, q, r for the filtered sign of
// ((q−p)×(r−p))·(s−p) = CGAL::orientation(p, q, r, s).
struct FilteredPlane {
  Vec3d p, q, r, n;
  std::array<double, 3> perm;  // |a_i b_j| + |a_j b_i| per component of n
  void set(const Vec3d& p_, const Vec3d& q_, const Vec3d& r_) {
    p = p_, q = q_, r = r_;
    const Vec3d a = sub(q, p), b = sub(r, p);
    n = cross(a, b);
    perm = {std::fabs(a[1] * b[2]) + std::fabs(a[2] * b[1]), std::fabs(a[2] * b[0]) + std::fabs(a[0] * b[2]),
            std::fabs(a[0] * b[1]) + std::fabs(a[1] * b[0])};
  }
  // Error bound for points s with |s_k − p_k| ≤ cmax_k (computed in double).
  double bound(const std::array<double, 3>& cmax) const {
    return kErr * (perm[0] * cmax[0] + perm[1] * cmax[1] + perm[2] * cmax[2]);
  }
  // Sign, exact: filtered value, else CGAL.
  int sign(const Vec3d& s, double bnd, uint64_t& fallbacks) const {
    const double d = n[0] * (s[0] - p[0]) + n[1] * (s[1] - p[1]) + n[2] * (s[2] - p[2]);
    if (d > bnd) return 1;
    if (d < -bnd) return -1;
    ++fallbacks;
    return int(CGAL::orientation(kp(p), kp(q), kp(r), kp(s)));
  }
};

// One triangle after culling.
struct Job {
  std::array<Vec3d, 3> v;
  detail::Region region;
  FilteredPlane plane;
  int uniform_side = 0;  // the sign of every sample w.r.t. the plane, 0 = mixed (see masks)
  Words pos, neg, zero;  // per-sample sides when mixed
};

void set_bit(uint64_t* m, size_t i) { m[i >> 6] |= uint64_t(1) << (i & 63); }

}  // namespace

bool segment_meets_triangle_exact(const Vec3d& s, const Vec3d& r, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const K::Point_3 S = kp(s), R = kp(r), A = kp(a), B = kp(b), C = kp(c);
  const bool seg_degenerate = S == R;
  if (CGAL::collinear(A, B, C)) {
    // The triangle is a segment or a point.
    K::Point_3 lo = A, hi = A;
    for (const K::Point_3& p : {B, C}) {
      if (p < lo) lo = p;
      if (hi < p) hi = p;
    }
    if (seg_degenerate) return lo == hi ? S == lo : K::Segment_3(lo, hi).has_on(S);
    if (lo == hi) return K::Segment_3(S, R).has_on(lo);
    return CGAL::do_intersect(K::Segment_3(S, R), K::Segment_3(lo, hi));
  }
  const K::Triangle_3 T(A, B, C);
  if (seg_degenerate) return T.has_on(S);
  return CGAL::do_intersect(K::Segment_3(S, R), T);
}

std::vector<float> shadow_from_hidden(const HiddenMap& map) {
  std::vector<float> out(static_cast<size_t>(map.width) * map.height);
  for (size_t t = 0; t < out.size(); ++t) {
    int c = 0;
    for (int w = 0; w < map.words; ++w) c += std::popcount(map.bits[t * map.words + w]);
    out[t] = float(double(map.num_samples - c) / map.num_samples);
  }
  return out;
}

geom::Result<HiddenMap> compute_hidden_samples(const geom::Mesh& mesh, const Patch& source,
                                               std::span<const SourceSample> samples, const Patch& receiver,
                                               int width, int height, const VisibilityOptions& options,
                                               VisibilityStats* stats_out) {
  using geom::Error;
  using geom::Status;
  const size_t N = samples.size();
  if (N < 1 || N > (size_t(1) << 20)) return Status(Error::kInvalidArgument, "1 to 2^20 source samples are needed");
  for (const SourceSample& s : samples)
    if (!(s[0] >= 0 && s[0] <= 1 && s[1] >= 0 && s[1] <= 1))
      return Status(Error::kInvalidArgument, "source samples must lie in [0, 1]^2");
  if (width < 1 || height < 1 || width > (1 << 15) || height > (1 << 15))
    return Status(Error::kInvalidArgument, "receiver resolution must be in [1, 32768]");
  for (const Patch* p : {&source, &receiver}) {
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(p->corner[k]) || !std::isfinite(p->u[k]) || !std::isfinite(p->v[k]))
        return Status(Error::kInvalidArgument, "patch coordinates must be finite");
    const Vec3d n = cross(p->u, p->v);
    if (!(dot(n, n) > 0)) return Status(Error::kInvalidArgument, "a patch's edge vectors are parallel or zero");
  }
  if (options.method == BitmaskMethod::kHough &&
      (options.hough_theta < 4 || options.hough_r < 4 || options.hough_theta > 8192 || options.hough_r > 8192))
    return Status(Error::kInvalidArgument, "--hough-res must be in [4, 8192]");
  for (const geom::Vec3d& p : mesh.positions)
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      return Status(Error::kInvalidArgument, "mesh positions must be finite");
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (size_t(t[k]) >= mesh.positions.size())
        return Status(Error::kInvalidArgument, "triangle index out of range");

  VisibilityStats st;
  st.triangles = mesh.num_triangles();
  HiddenMap map;
  map.width = width, map.height = height, map.num_samples = int(N), map.words = int((N + 63) / 64);
  map.bits.assign(size_t(width) * height * map.words, 0);
  const int words = map.words;

  std::vector<Vec3d> S(N);
  std::array<double, 3> smin{1e300, 1e300, 1e300}, smax{-1e300, -1e300, -1e300};
  for (size_t i = 0; i < N; ++i) {
    S[i] = source.at(samples[i][0], samples[i][1]);
    for (int k = 0; k < 3; ++k) smin[k] = std::min(smin[k], S[i][k]), smax[k] = std::max(smax[k], S[i][k]);
  }
  auto cmax_from = [&](const Vec3d& p) {
    return std::array<double, 3>{std::max(std::fabs(smin[0] - p[0]), std::fabs(smax[0] - p[0])),
                                 std::max(std::fabs(smin[1] - p[1]), std::fabs(smax[1] - p[1])),
                                 std::max(std::fabs(smin[2] - p[2]), std::fabs(smax[2] - p[2]))};
  };
  Words full(static_cast<size_t>(words), ~uint64_t(0));
  if (N % 64) full.back() = (uint64_t(1) << (N % 64)) - 1;

  // Per-triangle setup (sequential: cheap next to the fragments).
  const detail::Shaft shaft = detail::make_shaft(source, receiver);
  const double scale = std::max(detail::patch_scale(source, receiver), 1e-300);
  std::vector<Job> jobs;
  uint64_t setup_fallbacks = 0;
  for (const auto& t : mesh.triangles) {
    Job j;
    j.v = {mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]};
    if (CGAL::collinear(kp(j.v[0]), kp(j.v[1]), kp(j.v[2]))) {
      ++st.culled_degenerate;
      continue;
    }
    if (options.shaft_culling && detail::outside_shaft(shaft, j.v)) {
      ++st.culled_shaft;
      continue;
    }
    if (options.backface_culling && detail::front_facing_for_source(source, j.v, 1e-9 * scale)) {
      ++st.culled_backface;
      continue;
    }
    j.region = detail::influence_region(source, receiver, width, height, j.v);
    if (j.region.empty) {
      ++st.culled_shaft;  // the region misses the receiver: outside the shaft too
      continue;
    }
    if (j.region.unbounded) ++st.unbounded_regions;
    j.plane.set(j.v[0], j.v[1], j.v[2]);
    if (options.method == BitmaskMethod::kExact) {
      const double bnd = j.plane.bound(cmax_from(j.v[0]));
      int side = 2;
      for (size_t i = 0; i < N && side != 0; ++i) {
        const double d = dot(j.plane.n, sub(S[i], j.v[0]));
        const int s = d > bnd ? 1 : d < -bnd ? -1 : 0;
        side = side == 2 ? s : side == s ? s : 0;
      }
      j.uniform_side = side;
      if (side == 0) {  // mixed or uncertain: exact side per sample
        j.pos.assign(size_t(words), 0), j.neg.assign(size_t(words), 0), j.zero.assign(size_t(words), 0);
        for (size_t i = 0; i < N; ++i) {
          const int s = j.plane.sign(S[i], bnd, setup_fallbacks);
          set_bit((s > 0 ? j.pos : s < 0 ? j.neg : j.zero).data(), i);
        }
      }
    }
    jobs.push_back(std::move(j));
  }
  st.processed = jobs.size();

  std::unique_ptr<HoughTable> table;
  if (options.method == BitmaskMethod::kHough)
    table = std::make_unique<HoughTable>(samples, options.hough_theta, options.hough_r);
  // Source frame for the Hough backprojection.
  const Vec3d ns = cross(source.u, source.v);
  const double nss = dot(ns, ns);

  // Sample buckets over [0, 1]² (cell of sample i: floor(u·G), clamped), for the exact method.
  const int G = options.method == BitmaskMethod::kExact ? std::clamp(int(std::sqrt(double(N)) / 2), 1, 32) : 1;
  Words buckets(static_cast<size_t>(G) * G * size_t(words), 0);
  for (size_t i = 0; i < N; ++i) {
    const int cu = std::min(G - 1, int(samples[i][0] * G)), cv = std::min(G - 1, int(samples[i][1] * G));
    set_bit(buckets.data() + (size_t(cv) * G + cu) * size_t(words), i);
  }

  const int band = std::max(1, options.band_rows);
  const int nbands = (height + band - 1) / band;
  std::vector<VisibilityStats> bstats(static_cast<size_t>(nbands));
  tbb::parallel_for(0, nbands, [&](int bi) {
    VisibilityStats& bs = bstats[size_t(bi)];
    const int y0 = bi * band, y1 = std::min(height, y0 + band);
    Words cand(static_cast<size_t>(words)), mask(static_cast<size_t>(words));
    for (const Job& j : jobs) {
      if (j.region.ymax < y0 + 0.5 - 1 || j.region.ymin > y1 - 0.5 + 1) continue;
      for (int y = y0; y < y1; ++y) {
        int xa, xb;
        detail::region_row(j.region, options.bound, y, width, xa, xb);
        for (int x = xa; x <= xb; ++x) {
          ++bs.region_texels;
          uint64_t* out = map.texel(x, y);
          if (options.early_out) {
            bool is_full = true;
            for (int w = 0; w < words && is_full; ++w) is_full = out[w] == full[size_t(w)];
            if (is_full) {
              ++bs.early_out;
              continue;
            }
          }
          ++bs.fragments;
          const Vec3d R = receiver.at((x + 0.5) / width, (y + 0.5) / height);
          if (options.method == BitmaskMethod::kExact) {
            const std::array<double, 3> cm = cmax_from(R);
            const int s2 = j.plane.sign(
                R, j.plane.bound({std::fabs(R[0] - j.v[0][0]), std::fabs(R[1] - j.v[0][1]), std::fabs(R[2] - j.v[0][2])}),
                bs.exact_fallbacks);
            // Candidates: samples not strictly on R's side of the triangle's plane.
            bool any = false;
            for (int w = 0; w < words; ++w) {
              uint64_t c;
              if (j.uniform_side != 0) c = (s2 != 0 && s2 == j.uniform_side) ? 0 : full[size_t(w)];
              else c = s2 > 0 ? (j.neg[size_t(w)] | j.zero[size_t(w)])
                       : s2 < 0 ? (j.pos[size_t(w)] | j.zero[size_t(w)]) : full[size_t(w)];
              cand[size_t(w)] = c & ~out[w];  // already hidden samples need no test
              any = any || cand[size_t(w)];
            }
            if (!any) continue;
            // Keep only the samples in buckets meeting the backprojection's bounding box,
            // when the triangle lies well inside the slab between the source plane and R
            // (then the backprojection is the triangle of the projected vertices).
            if (G > 1) {
              double hr = dot(ns, sub(R, source.corner));
              const double sgn = hr < 0 ? -1 : 1;
              hr *= sgn;
              bool ok = hr > 1e-3 * scale * std::sqrt(nss);
              double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
              for (int k = 0; k < 3 && ok; ++k) {
                const Vec3d& X = j.v[size_t(k)];
                const double hx = sgn * dot(ns, sub(X, source.corner));
                ok = hx > 1e-3 * hr && hx < (1 - 1e-3) * hr;
                const double t = hr / (hr - hx);
                const Vec3d d = sub({R[0] + t * (X[0] - R[0]), R[1] + t * (X[1] - R[1]), R[2] + t * (X[2] - R[2])},
                                    source.corner);
                const double pu = dot(cross(d, source.v), ns) / nss, pv = dot(cross(source.u, d), ns) / nss;
                u0 = std::min(u0, pu), u1 = std::max(u1, pu), v0 = std::min(v0, pv), v1 = std::max(v1, pv);
              }
              if (ok) {
                const double mg = 1e-6 * (1 + std::max({std::fabs(u0), std::fabs(u1), std::fabs(v0), std::fabs(v1)}));
                u0 -= mg, u1 += mg, v0 -= mg, v1 += mg;
                if (u1 < 0 || v1 < 0 || u0 > 1 || v0 > 1) {
                  ++bs.bucket_rejects;
                  continue;
                }
                const int cu0 = std::max(0, int(u0 * G)), cu1 = std::min(G - 1, int(u1 * G));
                const int cv0 = std::max(0, int(v0 * G)), cv1 = std::min(G - 1, int(v1 * G));
                std::fill(mask.begin(), mask.end(), 0);
                for (int cv = cv0; cv <= cv1; ++cv)
                  for (int cu = cu0; cu <= cu1; ++cu) {
                    const uint64_t* bm = buckets.data() + (size_t(cv) * G + cu) * size_t(words);
                    for (int w = 0; w < words; ++w) mask[size_t(w)] |= bm[w];
                  }
                any = false;
                for (int w = 0; w < words; ++w) any = (cand[size_t(w)] &= mask[size_t(w)]) || any;
                if (!any) continue;
              }
            }
            FilteredPlane e[3];
            double eb[3];
            for (int k = 0; k < 3; ++k) {
              e[k].set(R, j.v[size_t(k)], j.v[size_t((k + 1) % 3)]);
              eb[k] = e[k].bound(cm);
            }
            for (int w = 0; w < words; ++w) {
              uint64_t c = cand[size_t(w)];
              while (c) {
                const int b = std::countr_zero(c);
                c &= c - 1;
                const size_t i = size_t(w) * 64 + size_t(b);
                const Vec3d& s = S[i];
                bool hit;
                if (s2 == 0 && (j.uniform_side == 0 ? (j.zero[size_t(w)] >> b) & 1 : 0)) {
                  hit = segment_meets_triangle_exact(s, R, j.v[0], j.v[1], j.v[2]);  // segment in the plane
                } else {
                  int sg[3];
                  for (int k = 0; k < 3; ++k) sg[k] = e[k].sign(s, eb[k], bs.exact_fallbacks);
                  hit = (sg[0] >= 0 && sg[1] >= 0 && sg[2] >= 0) || (sg[0] <= 0 && sg[1] <= 0 && sg[2] <= 0);
                }
                if (hit) out[w] |= uint64_t(1) << b;
              }
            }
          } else {
            // Hough: clip to the slab 0 ≤ h ≤ h(R) (h: height above the source plane), backproject.
            auto h = [&](const Vec3d& p) { return dot(ns, sub(p, source.corner)); };
            double hr = h(R);
            const double sg = hr < 0 ? -1 : 1;
            hr *= sg;
            if (!(hr > 0)) continue;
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
                const double ha = sg * h(a), hb = sg * h(b);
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
            if (np < 3) continue;
            std::array<std::array<double, 2>, 5> q;
            for (int k = 0; k < np; ++k) {
              const double t = hr / (hr - hp[size_t(k)]);
              const Vec3d& X = poly[size_t(k)];
              const Vec3d d = sub({R[0] + t * (X[0] - R[0]), R[1] + t * (X[1] - R[1]), R[2] + t * (X[2] - R[2])},
                                  source.corner);
              q[size_t(k)] = {dot(cross(d, source.v), ns) / nss - 0.5, dot(cross(source.u, d), ns) / nss - 0.5};
            }
            double area = 0;
            for (int k = 0; k < np; ++k) {
              const auto& a = q[size_t(k)];
              const auto& b = q[size_t((k + 1) % np)];
              area += a[0] * b[1] - a[1] * b[0];
            }
            if (!(std::fabs(area) > 0)) continue;
            if (area < 0) std::reverse(q.begin(), q.begin() + np);  // counter-clockwise first
            std::copy(full.begin(), full.end(), mask.begin());
            for (int k = 0; k < np; ++k) {
              const auto& a = q[size_t(k)];
              const auto& b = q[size_t((k + 1) % np)];
              const double dx = b[0] - a[0], dy = b[1] - a[1], len = std::hypot(dx, dy);
              if (!(len > 0)) continue;
              const double nx = dy / len, ny = -dx / len;  // outward normal of a CCW edge
              const uint64_t* m = table->lookup(std::atan2(ny, nx), nx * a[0] + ny * a[1]);
              for (int w = 0; w < words; ++w) mask[size_t(w)] &= m[w];
            }
            for (int w = 0; w < words; ++w) out[w] |= mask[size_t(w)];
          }
        }
      }
    }
  });
  st.exact_fallbacks = setup_fallbacks;
  for (const VisibilityStats& b : bstats) {
    st.region_texels += b.region_texels;
    st.early_out += b.early_out;
    st.fragments += b.fragments;
    st.exact_fallbacks += b.exact_fallbacks;
    st.bucket_rejects += b.bucket_rejects;
  }
  for (uint64_t w : map.bits) st.hidden_bits += uint64_t(std::popcount(w));
  if (stats_out) *stats_out = st;
  return map;
}

}  // namespace vis
