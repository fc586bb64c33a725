// Restricted computations of vis::compute_shadows: the view samples outside
// every silhouette edge's influence region see the light wholly lit or wholly
// hidden, and one exact test from the light's centre decides them; only the
// others ("penumbra" samples) get the per-light-sample test.
// Based on: thesis ch. 13 §3.3.2 ("penumbræ can only be cast from silhouette
// edges. Here, silhouette means that there is a point on the light for which
// the edge is a silhouette ... The edges' influence region is then rendered
// into the stencil of the SM. This blocks unnecessary computations in the
// umbra/lit region, where a hard shadow from any sample point is enough"),
// §2.2-2.3 (the hard-shadow test of a point light through the same lists).
//
// Why one test suffices (the argument the code follows; vis/soft_shadows.h
// states the result). Fix a view sample p and let K be the convex hull of
// the light samples and the light's centre c: K lies in the light's shape
// (its influence regions contain K's) and in the ball B of the samples.
// H(s) = "s hidden from p" for s in K (rule (a) and (b) of the header) is the
// union of closed sets C_T = {s : [s, p] meets T}; along a segment of K from
// one sample to another H can only change at an s on the boundary of some
// C_T, that is where [s, p]
//  (1) passes through a point of an edge e of T other than p, or
//  (2) ends on T (s on T), or
//  (3) s crosses the plane of p's own triangle (rule (a)), or — with culling —
//      the plane of T while p lies on T.
// (2) cannot happen when no triangle meets B (checked; else no restriction).
// (3) cannot when the own plane misses B (else p is a penumbra sample), and
// the culling case is marked explicitly (p in the plane of a triangle whose
// plane meets B). In (1), if e is not a silhouette edge — exactly two
// non-degenerate triangles T1, T2, consistently oriented, both planes
// missing B with B on the same side of both (then no point of B sees e as a
// contour, and T1 and T2 count for culling alike) — and not an edge of p's
// own triangle (which never blocks), the plane through p and e holds s, so
// p sees T1 and T2 on either side of it: the segments near [s, p] meet
// T1 ∪ T2 and H does not change. Through a vertex whose edges are all
// non-silhouette, the fans around it cover a neighbourhood likewise. So H
// is constant on K unless the ball meets the wedge of some silhouette edge
// e or edge of p's own triangle seen from p (the points s with [s, p]
// meeting e away from p: ball_may_cross, conservative), tested for the view
// samples in the texels of e's rasterized influence region only. For the others,
// H(c) is every sample's bit. The argument holds for any convex part of K: per
// cluster of light samples (the hull of its samples, inside K and inside the
// cluster's ball), a cluster whose ball meets none of the wedges, own planes
// or edges of a penumbra sample is decided by one of its samples.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "geom/predicates.h"
#include "geom/vec.h"
#include "soft_shadows_internal.h"

namespace vis::detail {
namespace {

const Vec3d& vertex(const geom::Mesh& m, size_t t, int k) { return m.positions[m.triangles[t][size_t(k)]]; }

// Squared distance from q to the closed triangle (a, b, c) (Ericson, Real-Time
// Collision Detection §5.1.5), double.
double squared_distance_to_triangle(const Vec3d& q, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  using geom::dot;
  using geom::sub;
  const Vec3d ab = sub(b, a), ac = sub(c, a), ap = sub(q, a);
  auto d2 = [&](const Vec3d& x) { return geom::dot(sub(q, x), sub(q, x)); };
  const double d1 = dot(ab, ap), d2v = dot(ac, ap);
  if (d1 <= 0 && d2v <= 0) return d2(a);
  const Vec3d bp = sub(q, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return d2(b);
  const double vc = d1 * d4 - d3 * d2v;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return d2(geom::axpy(a, d1 / (d1 - d3), ab));
  const Vec3d cp = sub(q, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return d2(c);
  const double vb = d5 * d2v - d1 * d6;
  if (vb <= 0 && d2v >= 0 && d6 <= 0) return d2(geom::axpy(a, d2v / (d2v - d6), ac));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return d2(geom::axpy(b, (d4 - d3) / ((d4 - d3) + (d5 - d6)), sub(c, b)));
  const double den = 1 / (va + vb + vc);
  return d2(geom::add(a, geom::add(geom::scale(ab, vb * den), geom::scale(ac, vc * den))));
}

// Whether a segment [s, p] with s in the ball may meet the segment [a, b] at a point other than p: s would lie
// in the planar wedge W = {p + λ(x − p) : x ∈ [a, b], λ ≥ 1}, so the ball must meet the plane Π through p, a, b
// in a disc that reaches the three half-planes bounding W in Π (beyond the line ab, and inside the angle apb).
// Conservative: true unless one of those is missed by more than a bound far above the rounding (1e-9 relative,
// times the angle's conditioning); true when p is (nearly) on the line ab.
bool ball_may_cross(const Vec3d& p, const Vec3d& a, const Vec3d& b, const LightBall& ball) {
  using geom::cross;
  using geom::dot;
  using geom::norm;
  using geom::sub;
  const Vec3d pa = sub(a, p), pb = sub(b, p), pc = sub(ball.c, p);
  const Vec3d n = cross(pa, pb);
  const double ln = norm(n), la = norm(pa), lb = norm(pb);
  if (!(ln > 0) || !std::isfinite(ln)) return true;
  const double cond = la * lb / ln;  // 1 / sin of the angle apb
  const double err = 1e-9 * cond * (norm(pc) + la + lb + ball.r);
  if (!std::isfinite(err) || cond > 1e6) return true;
  const double delta = dot(pc, n) / ln;  // the ball's centre above Π
  if (std::fabs(delta) > ball.r + err) return false;
  const double rr = std::sqrt(std::max(0.0, ball.r * ball.r - delta * delta)) + err;  // the disc's radius, grown
  const Vec3d ma = cross(n, pa), mb = cross(pb, n), me = cross(sub(b, a), n);         // in Π, towards W
  const double da = dot(pc, ma) / norm(ma), db = dot(pc, mb) / norm(mb), de = dot(sub(ball.c, a), me) / norm(me);
  return da >= -rr && db >= -rr && de >= -rr;
}

// The rows of a polygon (or every row when `poly` is null): false when none.
bool region_rows(const LightGrid& g, const std::vector<Vec2d>* poly, int& j0, int& j1) {
  if (!poly) {
    j0 = 0, j1 = g.gh - 1;
    return g.gh > 0;
  }
  double ya = INFINITY, yb = -INFINITY;
  for (const Vec2d& v : *poly) ya = std::min(ya, v[1]), yb = std::max(yb, v[1]);
  return !poly->empty() && g.rows(ya, yb, j0, j1);
}

// The texel columns of row j covered by the polygon (every column when null).
bool region_cols(const LightGrid& g, const std::vector<Vec2d>* poly, int j, int& i0, int& i1) {
  if (!poly) {
    i0 = 0, i1 = g.gw - 1;
    return g.gw > 0;
  }
  double lo, hi, xa, xb;
  g.slab(j, lo, hi);
  return polygon_slab_range(*poly, lo, hi, xa, xb) && g.cols(xa, xb, i0, i1);
}

// Regions binned into bands of kBandRows grid rows: kind 0 none, 1 every
// texel, 2 the polygon; bands hold region indices in increasing order.
struct BinnedRegions {
  std::vector<uint8_t> kind;
  std::vector<std::vector<Vec2d>> poly;
  std::vector<int> row0, row1;
  std::vector<std::vector<uint32_t>> bands;
  void bin(const LightGrid& g) {
    const int nb = (g.gh + kBandRows - 1) / kBandRows;
    bands.assign(size_t(std::max(nb, 0)), {});
    for (size_t r = 0; r < kind.size(); ++r) {
      if (kind[r] == 0) continue;
      for (int b = row0[r] / kBandRows; b <= row1[r] / kBandRows && b < nb; ++b)
        bands[size_t(b)].push_back(uint32_t(r));
    }
  }
  void resize(size_t n) {
    kind.assign(n, 0);
    poly.assign(n, {});
    row0.assign(n, 0);
    row1.assign(n, -1);
  }
  // Region r from a polygon (nullptr: unbounded); kind 0 when it covers no row.
  void set(const LightGrid& g, size_t r, std::vector<Vec2d>* polygon) {
    int j0, j1;
    if (!region_rows(g, polygon, j0, j1)) return;
    kind[r] = polygon ? 2 : 1;
    row0[r] = j0, row1[r] = j1;
    if (polygon) poly[r] = std::move(*polygon);
  }
  // Calls f(texel) for every texel of region r in the rows [j0, j1] of a band.
  template <class F>
  uint64_t for_each_texel(const LightGrid& g, uint32_t r, int j0, int j1, F&& f) const {
    uint64_t texels = 0;
    const std::vector<Vec2d>* pg = kind[r] == 2 ? &poly[r] : nullptr;
    for (int j = std::max(j0, row0[r]); j <= std::min(j1, row1[r]); ++j) {
      int i0, i1;
      if (!region_cols(g, pg, j, i0, i1)) continue;
      texels += uint64_t(i1 - i0 + 1);
      for (int i = i0; i <= i1; ++i) f(size_t(j) * size_t(g.gw) + size_t(i));
    }
    return texels;
  }
};

}  // namespace

SampleClusters make_sample_clusters(std::span<const Vec3d> samples, int max_clusters) {
  std::vector<std::vector<uint32_t>> cl(1);
  for (uint32_t i = 0; i < samples.size(); ++i) cl[0].push_back(i);
  while (int(cl.size()) < max_clusters) {
    size_t big = 0;
    for (size_t c = 1; c < cl.size(); ++c)
      if (cl[c].size() > cl[big].size()) big = c;
    if (cl[big].size() < 2) break;
    std::vector<uint32_t>& v = cl[big];
    Vec3d lo = samples[v[0]], hi = lo;
    for (uint32_t i : v)
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], samples[i][k]), hi[k] = std::max(hi[k], samples[i][k]);
    int ax = 0;
    for (int k = 1; k < 3; ++k)
      if (hi[k] - lo[k] > hi[ax] - lo[ax]) ax = k;
    std::sort(v.begin(), v.end(), [&](uint32_t a, uint32_t b) {
      return samples[a][ax] != samples[b][ax] ? samples[a][ax] < samples[b][ax] : a < b;
    });
    std::vector<uint32_t> upper(v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    v.resize(v.size() / 2);
    std::sort(v.begin(), v.end());
    std::sort(upper.begin(), upper.end());
    cl.push_back(std::move(upper));
  }
  SampleClusters out;
  out.count = int(cl.size());
  out.words = int((samples.size() + 63) / 64);
  out.bits.assign(size_t(out.count) * size_t(out.words), 0);
  for (int c = 0; c < out.count; ++c) {
    Vec3d m{0, 0, 0};
    for (uint32_t i : cl[size_t(c)]) m = geom::add(m, samples[i]);
    m = geom::scale(m, 1.0 / double(cl[size_t(c)].size()));
    double r = 0;
    for (uint32_t i : cl[size_t(c)]) {
      r = std::max(r, geom::dist(m, samples[i]));
      out.bits[size_t(c) * size_t(out.words) + i / 64] |= uint64_t(1) << (i % 64);
    }
    out.ball.push_back({m, r * (1 + 1e-9) + 1e-300});
    out.rep.push_back(cl[size_t(c)][0]);
  }
  return out;
}

std::vector<int8_t> plane_ball_sides(const geom::Mesh& mesh, std::span<const uint8_t> degenerate,
                                     const LightBall& ball) {
  std::vector<int8_t> side(mesh.triangles.size(), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, side.size()), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t t = r.begin(); t != r.end(); ++t) {
      if (degenerate[t]) continue;
      PlaneFilter f;
      f.set(vertex(mesh, t, 0), vertex(mesh, t, 1), vertex(mesh, t, 2));
      side[t] = int8_t(ball_side(f, ball));
    }
  });
  return side;
}

bool ball_touches_mesh(const geom::Mesh& mesh, std::span<const uint8_t> degenerate, std::span<const int8_t> side,
                       const LightBall& ball, double margin) {
  const double reach = ball.r * (1 + 1e-6) + margin;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (degenerate[t] || side[t] != 0) continue;  // a plane that misses the ball: so does the triangle
    if (squared_distance_to_triangle(ball.c, vertex(mesh, t, 0), vertex(mesh, t, 1), vertex(mesh, t, 2)) <=
        reach * reach)
      return true;
  }
  return false;
}

SilhouetteEdges silhouette_edges(const geom::Mesh& mesh, std::span<const uint8_t> degenerate,
                                 std::span<const int8_t> side) {
  // Vertices welded by equal coordinates: a seam that splits positions is no boundary.
  const size_t nv = mesh.positions.size();
  std::vector<uint32_t> order(nv), canon(nv);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    return mesh.positions[a] != mesh.positions[b] ? mesh.positions[a] < mesh.positions[b] : a < b;
  });
  for (size_t k = 0; k < nv; ++k)
    canon[order[k]] =
        k > 0 && mesh.positions[order[k]] == mesh.positions[order[k - 1]] ? canon[order[k - 1]] : order[k];
  // Half-edges (lo, hi, forward, triangle) of the non-degenerate triangles.
  struct Half {
    uint32_t lo, hi, tri;
    uint8_t forward, k;
  };
  std::vector<Half> h;
  h.reserve(mesh.triangles.size() * 3);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (degenerate[t]) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = canon[mesh.triangles[t][size_t(k)]], v = canon[mesh.triangles[t][size_t((k + 1) % 3)]];
      h.push_back({std::min(u, v), std::max(u, v), uint32_t(t), uint8_t(u < v), uint8_t(k)});
    }
  }
  std::sort(h.begin(), h.end(), [](const Half& a, const Half& b) {
    return a.lo != b.lo ? a.lo < b.lo : a.hi != b.hi ? a.hi < b.hi : a.tri != b.tri ? a.tri < b.tri : a.k < b.k;
  });
  SilhouetteEdges out;
  for (size_t i = 0; i < h.size();) {
    size_t j = i;
    while (j < h.size() && h[j].lo == h[i].lo && h[j].hi == h[i].hi) ++j;
    ++out.edges_total;
    bool sil = true;
    if (j - i == 1) {
      ++out.boundary;
    } else if (j - i > 2) {
      ++out.non_manifold;
    } else if (h[i].forward == h[i + 1].forward) {
      ++out.inconsistent;
    } else {
      // Both planes miss the ball with it on the same side: no point of it sees a contour.
      const int s1 = side[h[i].tri], s2 = side[h[i + 1].tri];
      sil = s1 == 0 || s2 == 0 || s1 != s2;
      out.contour += sil;
    }
    if (sil) out.edges.push_back({h[i].tri, uint32_t(h[i].k)});
    i = j;
  }
  return out;
}

uint64_t mark_penumbra_samples(const RestrictInput& in, const SilhouetteEdges& sil, std::vector<uint8_t>& uniform,
                               uint64_t& region_texels, const SampleClusters* clusters,
                               std::vector<uint64_t>* cluster_marks) {
  const int nc = clusters && cluster_marks ? clusters->count : 0;
  const uint64_t all_clusters = nc == 64 ? ~uint64_t(0) : (uint64_t(1) << nc) - 1;
  // The clusters whose ball the wedge of (a, b) seen from p may meet (called where the whole ball's test failed).
  auto wedge_clusters = [&](const Vec3d& p, const Vec3d& a, const Vec3d& b, uint64_t have) {
    for (int c = 0; c < nc; ++c)
      if (!(have >> c & 1) && ball_may_cross(p, a, b, clusters->ball[size_t(c)])) have |= uint64_t(1) << c;
    return have;
  };
  const geom::Mesh& mesh = in.mesh;
  const LightGrid& g = in.grid;
  auto depth = [&](const Vec3d& x) { return geom::dot(in.axis, geom::sub(x, g.c)); };
  // The own triangle: the planes through p and its edges must miss the ball too (it never blocks, so its
  // neighbours' coverage does not continue across its edges), and so must its own plane (rule (a)).
  tbb::parallel_for(tbb::blocked_range<size_t>(0, uniform.size()), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t pix = r.begin(); pix != r.end(); ++pix) {
      if (!uniform[pix]) continue;
      const uint32_t t = in.views.triangle[pix];
      const Vec3d& p = in.views.point[pix];
      bool ok = in.side[t] != 0;
      uint64_t cm = 0;
      if (!ok && nc > 0) {  // the own plane meets the ball: the clusters it meets
        PlaneFilter f;
        f.set(vertex(mesh, t, 0), vertex(mesh, t, 1), vertex(mesh, t, 2));
        for (int c = 0; c < nc; ++c)
          if (ball_side(f, clusters->ball[size_t(c)]) == 0) cm |= uint64_t(1) << c;
      }
      for (int k = 0; k < 3; ++k) {
        const Vec3d &a = vertex(mesh, t, k), &b = vertex(mesh, t, (k + 1) % 3);
        if (!ball_may_cross(p, a, b, in.ball)) continue;
        ok = false;
        cm = wedge_clusters(p, a, b, cm);
      }
      if (nc > 0) (*cluster_marks)[pix] = cm;
      if (!ok) uniform[pix] = 0;
    }
  });
  // Influence regions of the silhouette edges (the degenerate triangle (a, b, b)) and, with culling, of
  // the triangles whose plane meets the ball (a view sample in such a plane is marked).
  std::vector<uint32_t> crossing;
  if (in.culling)
    for (size_t t = 0; t < mesh.triangles.size(); ++t)
      if (!in.degenerate[t] && in.side[t] == 0) crossing.push_back(uint32_t(t));
  const size_t ne = sil.edges.size(), nr = ne + crossing.size();
  BinnedRegions reg;
  reg.resize(nr);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nr), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t e = r.begin(); e != r.end(); ++e) {
      std::array<Vec3d, 3> tri;
      if (e < ne) {
        const auto [t, k] = sil.edges[e];
        tri = {vertex(mesh, t, int(k)), vertex(mesh, t, int(k + 1) % 3), vertex(mesh, t, int(k + 1) % 3)};
      } else {
        const uint32_t t = crossing[e - ne];
        tri = {vertex(mesh, t, 0), vertex(mesh, t, 1), vertex(mesh, t, 2)};
      }
      const double d0 = depth(tri[0]), d1 = depth(tri[1]), d2 = depth(tri[2]);
      if (std::min({d0, d1, d2}) <= in.near_depth) {
        reg.set(g, e, nullptr);  // reaches the light's depth range: every list
        continue;
      }
      if (d0 > in.far_depth && d1 > in.far_depth && d2 > in.far_depth) continue;  // beyond every view sample
      std::optional<geom::PenumbraRegion> pr = geom::penumbra_region(tri, in.shape, g.frame, in.penumbra);
      if (!pr) continue;
      if (pr->unbounded) reg.set(g, e, nullptr);
      else reg.set(g, e, &pr->polygon2);
    }
  });
  reg.bin(g);
  std::vector<uint64_t> band_texels(reg.bands.size(), 0), band_marked(reg.bands.size(), 0);
  tbb::parallel_for(size_t(0), reg.bands.size(), [&](size_t b) {
    const int j0 = int(b) * kBandRows, j1 = std::min(g.gh, j0 + kBandRows) - 1;
    for (uint32_t e : reg.bands[b]) {
      const bool edge = e < ne;
      Vec3d a, bb;
      uint32_t t = 0;
      if (edge) {
        const auto [tt, k] = sil.edges[e];
        a = vertex(mesh, tt, int(k)), bb = vertex(mesh, tt, int(k + 1) % 3);
      } else {
        t = crossing[e - ne];
      }
      band_texels[b] += reg.for_each_texel(g, e, j0, j1, [&](size_t tex) {
        for (uint32_t pix : in.lists.list(tex)) {
          if (!uniform[pix] && (nc == 0 || (*cluster_marks)[pix] == all_clusters)) continue;
          const Vec3d& p = in.views.point[pix];
          bool mark;
          if (edge) {
            mark = ball_may_cross(p, a, bb, in.ball);
            if (mark && nc > 0) (*cluster_marks)[pix] = wedge_clusters(p, a, bb, (*cluster_marks)[pix]);
          } else {
            mark = geom::orient3d(vertex(mesh, t, 0), vertex(mesh, t, 1), vertex(mesh, t, 2), p) == 0;
            if (mark && nc > 0) (*cluster_marks)[pix] = all_clusters;
          }
          if (mark && uniform[pix]) uniform[pix] = 0, ++band_marked[b];
        }
      });
    }
  });
  region_texels = std::accumulate(band_texels.begin(), band_texels.end(), uint64_t(0));
  return std::accumulate(band_marked.begin(), band_marked.end(), uint64_t(0));
}

void hard_shadows_from_center(const RestrictInput& in, const TexelLists& uniform_lists, bool early_out,
                              std::vector<uint64_t>& hidden, Counters& total) {
  const geom::Mesh& mesh = in.mesh;
  const LightGrid& g = in.grid;
  const Vec3d c = g.c;
  auto depth = [&](const Vec3d& x) { return geom::dot(in.axis, geom::sub(x, c)); };
  const size_t nt = mesh.triangles.size();
  // Per triangle: c's side of its plane (the one-sample side masks) and its projection from c.
  std::vector<uint64_t> behind(nt, 0), front(nt, 0);
  BinnedRegions reg;
  reg.resize(nt);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nt), [&](const tbb::blocked_range<size_t>& r) {
    uint64_t fb = 0;
    for (size_t t = r.begin(); t != r.end(); ++t) {
      if (in.degenerate[t]) continue;
      const std::array<Vec3d, 3> tri{vertex(mesh, t, 0), vertex(mesh, t, 1), vertex(mesh, t, 2)};
      PlaneFilter f;
      f.set(tri[0], tri[1], tri[2]);
      const int sc = f.sign(c, fb);
      behind[t] = sc<0, front[t] = sc> 0;
      if (in.culling && sc >= 0) continue;  // c does not see it from behind: it does not count
      const double d0 = depth(tri[0]), d1 = depth(tri[1]), d2 = depth(tri[2]);
      if (d0 > in.far_depth && d1 > in.far_depth && d2 > in.far_depth) continue;
      if (std::min({d0, d1, d2}) <= in.near_depth) {
        reg.set(g, t, nullptr);
        continue;
      }
      std::vector<Vec2d> pg{g.project(tri[0]), g.project(tri[1]), g.project(tri[2])};
      reg.set(g, t, &pg);
    }
  });
  reg.bin(g);
  std::vector<Counters> band_counts(reg.bands.size());
  const LightBall point{c, 0};
  const uint64_t zero = 0;
  tbb::parallel_for(size_t(0), reg.bands.size(), [&](size_t b) {
    Counters& k = band_counts[b];
    const int j0 = int(b) * kBandRows, j1 = std::min(g.gh, j0 + kBandRows) - 1;
    for (uint32_t t : reg.bands[b]) {
      k.region_texels += reg.for_each_texel(g, t, j0, j1, [&](size_t tex) {
        for (uint32_t pix : uniform_lists.list(tex)) {
          uint64_t* mk = &hidden[pix];
          if (early_out && *mk) {
            ++k.early_outs;
            continue;
          }
          if (in.views.triangle[pix] == t) continue;  // the receiver's own triangle: rule (a)
          ++k.fragments;
          shadow_fragment(in.views.point[pix], vertex(mesh, t, 0), vertex(mesh, t, 1), vertex(mesh, t, 2),
                          SideMasks{&behind[t], &front[t]}, std::span<const Vec3d>(&c, 1), point, 1, 1, in.culling,
                          nullptr, &zero, mk, k);
        }
      });
    }
  });
  for (const Counters& k : band_counts) total.add(k);
}

}  // namespace vis::detail
