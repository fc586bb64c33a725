// Soft shadows from view-sample lists: the light grid fitted to the projected
// view samples, the lists (count pass, prefix sum, one index array), the
// influence regions rasterized conservatively into the grid, and the exact
// per-light-sample test of every listed view sample against each triangle.
// Based on: thesis ch. 13 §2.1 (lists), §2.2 (conservative rasterization),
// §2.3 (closed casters: light-back-facing triangles only), §3.1 (influence
// regions on a far plane), §3.2 (bitmask per view sample, OR over
// triangles), §3.3.1 (parametrization), §3.3.2 (empty lists skipped), §5
// (early-out on full masks).
#include "vis/soft_shadows.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <numeric>
#include <optional>
#include <variant>

#include "geom/predicates.h"
#include "geom/stopwatch.h"
#include "geom/vec.h"
#include "soft_shadows_internal.h"

namespace vis {
namespace detail {

void shadow_fragment(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c, SideMasks side,
                     std::span<const Vec3d> samples, const LightBall& ball, int words, uint64_t last_mask, bool culling,
                     const ShadowLut* lut, const uint64_t* zeros, uint64_t* mask, Counters& k,
                     const uint64_t* allowed) {
  const int sp = geom::orient3d(a, b, c, p);
  if (culling && sp < 0) return;  // p and every caster sample behind the plane: same side
  PlaneFilter e[3];
  bool planes = false;
  int ball_class = 0;  // 1 umbra (all inside), -1 lit (none inside), 0 test each sample
  if (sp != 0) {
    e[0].set(p, a, b), e[1].set(p, b, c), e[2].set(p, c, a);
    planes = true;
    const double sigma = -double(sp);
    const Vec3d d = geom::sub(ball.c, p);
    const double dn = std::fabs(d[0]) + std::fabs(d[1]) + std::fabs(d[2]);
    int inside = 0;
    for (int j = 0; j < 3 && ball_class == 0; ++j) {
      const double len = std::sqrt(e[j].cx * e[j].cx + e[j].cy * e[j].cy + e[j].cz * e[j].cz);
      if (!(len > 0) || !std::isfinite(len)) break;
      const double dist = sigma * (d[0] * e[j].cx + d[1] * e[j].cy + d[2] * e[j].cz) / len;
      const double err = 1e-10 * ((e[j].px + e[j].py + e[j].pz) * dn / len + dn + ball.r);
      if (dist < -(ball.r + err)) ball_class = -1;
      else if (dist > ball.r + err) ++inside;
    }
    if (ball_class == 0 && inside == 3) ball_class = 1;
  }
  if (ball_class == -1) {
    ++k.lit;
    return;
  }
  if (ball_class == 1) ++k.umbra;
  if (lut && ball_class == 0 && sp != 0) {
    detail::LutRef r[3];
    int found = 1;
    const double sigma = -double(sp);
    for (int j = 0; j < 3 && found == 1; ++j) {
      found = detail::lut_find(*lut, {sigma * e[j].cx, sigma * e[j].cy, sigma * e[j].cz}, p, zeros, r[j]);
      ++k.lookups;
    }
    if (found == 0) return;  // no light sample in front of one edge plane
    if (found == 1) {
      if (culling) detail::lut_or_words(mask, side.behind, 0, r, words, last_mask);
      else if (sp > 0) detail::lut_or_words(mask, side.front, ~uint64_t(0), r, words, last_mask);
      else detail::lut_or_words(mask, side.behind, ~uint64_t(0), r, words, last_mask);
      return;
    }
  }
  for (int w = 0; w < words; ++w) {
    const uint64_t valid = w == words - 1 ? last_mask : ~uint64_t(0);
    uint64_t cand;
    if (culling) cand = side.behind[w];
    else if (sp > 0) cand = ~side.front[w] & valid;  // behind or on the plane
    else if (sp < 0) cand = ~side.behind[w] & valid;
    else cand = valid;
    cand &= ~mask[w];
    if (allowed) cand &= allowed[w];  // the samples left to test; the others are broadcast afterwards
    if (!cand) continue;
    if (ball_class == 1) {
      mask[w] |= cand;
      continue;
    }
    k.sample_tests += uint64_t(std::popcount(cand));
    if (sp == 0) {  // p in the triangle's plane: the general predicate
      for (; cand; cand &= cand - 1) {
        const int i = w * 64 + std::countr_zero(cand);
        ++k.fallbacks;
        if (geom::segment_meets_triangle(samples[size_t(i)], p, a, b, c)) mask[w] |= uint64_t(1) << (i & 63);
      }
      continue;
    }
    if (!planes) {
      e[0].set(p, a, b), e[1].set(p, b, c), e[2].set(p, c, a);
      planes = true;
    }
    const int sigma = -sp;  // orient3d(p, a, b, c): the side of each edge plane the triangle is on
    for (; cand; cand &= cand - 1) {
      const int bit = std::countr_zero(cand);
      const Vec3d& s = samples[size_t(w * 64 + bit)];
      bool in = true;
      for (int j = 0; j < 3 && in; ++j) {
        const int g = e[j].sign(s, k.fallbacks);
        in = g == 0 || g == sigma;
      }
      if (in) mask[w] |= uint64_t(1) << bit;
    }
  }
}

bool polygon_slab_range(const std::vector<Vec2d>& poly, double lo, double hi, double& xa, double& xb) {
  xa = INFINITY, xb = -INFINITY;
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2d& p = poly[i];
    if (p[1] >= lo && p[1] <= hi) xa = std::min(xa, p[0]), xb = std::max(xb, p[0]);
    if (n < 2) continue;
    const Vec2d& q = poly[(i + 1) % n];
    for (double y : {lo, hi}) {
      if ((p[1] < y && q[1] > y) || (p[1] > y && q[1] < y)) {
        const double x = p[0] + (q[0] - p[0]) * ((y - p[1]) / (q[1] - p[1]));
        xa = std::min(xa, x), xb = std::max(xb, x);
      }
    }
  }
  return xa <= xb;
}

}  // namespace detail

using namespace detail;

bool behind_receiver_plane(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& eye, const Vec3d& s) {
  const int se = geom::orient3d(a, b, c, eye), ss = geom::orient3d(a, b, c, s);
  return se != 0 && ss == -se;
}

uint64_t estimate_shadow_bytes(const ViewSamples& views, size_t light_samples, size_t triangles, int lut_res) {
  const uint64_t words = (light_samples + 63) / 64, pixels = uint64_t(views.width) * uint64_t(views.height);
  return pixels * (words * 8 + 16 + 24 + 8 + 24) + uint64_t(triangles) * (words * 16 + 200 + 250) + light_samples * 24 +
         (lut_res > 0 ? estimate_lut_bytes(light_samples, lut_res) : 0);
}

std::vector<float> visible_fraction(const HiddenMap& map, const ViewSamples& views) {
  std::vector<float> v = shadow_from_hidden(map);
  for (size_t i = 0; i < v.size() && i < views.triangle.size(); ++i)
    if (views.triangle[i] == kNoHit) v[i] = std::numeric_limits<float>::quiet_NaN();
  return v;
}

geom::Result<HiddenMap> compute_shadows(const geom::Mesh& mesh, const ViewSamples& views, const ShadowLight& light,
                                        std::span<const Vec3d> samples, const ShadowOptions& options,
                                        ShadowStats* stats_out) {
  auto bad = [](const std::string& m) { return geom::Status(geom::Error::kInvalidArgument, m); };
  VISCELL_RETURN_IF_ERROR(validate_shadow_light(light));
  if (samples.empty() || samples.size() > (size_t(1) << 20))
    return bad("the number of light samples must be in [1, 2^20]");
  for (const Vec3d& s : samples)
    if (!geom::is_finite(s)) return bad("a light sample is not finite");
  if (options.light_grid < 0 || options.light_grid > 16384)
    return bad("the light grid must be in [0, 16384] (0 = auto)");
  if (options.method == ShadowMethod::kLut && (options.lut_res < 16 || options.lut_res > 512 || options.lut_res % 2))
    return bad("the lookup table's resolution must be even, in [16, 512]");
  const size_t npix = size_t(views.width) * size_t(views.height);
  if (views.triangle.size() != npix || views.point.size() != npix) return bad("the view samples are inconsistent");
  const size_t nt = mesh.triangles.size(), nv = mesh.positions.size();
  for (const auto& t : mesh.triangles)
    for (uint32_t v : t)
      if (v >= nv) return bad("a triangle index is out of range");
  for (uint32_t t : views.triangle)
    if (t != kNoHit && t >= nt) return bad("a view sample's triangle is not in the mesh");
  const geom::Progress* progress = options.progress;
  auto cancelled = [&] { return progress && progress->cancelled(); };

  const size_t N = samples.size();
  const int words = int((N + 63) / 64);
  const uint64_t last_mask = N % 64 == 0 ? ~uint64_t(0) : (uint64_t(1) << (N % 64)) - 1;
  HiddenMap map;
  map.width = views.width, map.height = views.height, map.words = words, map.num_samples = int(N);
  map.bits.assign(npix * size_t(words), 0);
  ShadowStats st;
  st.triangles = nt;
  const bool culling = options.backface_culling;
  auto P = [&](uint32_t t, int k) -> const Vec3d& { return mesh.positions[mesh.triangles[t][size_t(k)]]; };

  geom::Stopwatch clock;
  // --- The light grid's frame: axis from the light's centre towards the view samples.
  const Vec3d c = light_center(light);
  Vec3d axis{0, 0, 0};
  double far_extent = 0;
  for (size_t i = 0; i < npix; ++i) {
    if (views.triangle[i] == kNoHit) continue;
    const Vec3d d = geom::sub(views.point[i], c);
    const double l = geom::norm(d);
    if (l > 0) axis = geom::axpy(axis, 1 / l, d);
    far_extent = std::max(far_extent, l);
  }
  if (!(geom::norm(axis) > 0)) axis = {0, 0, -1};
  axis = geom::normalized(axis);
  const std::optional<geom::Light> shape = light_region_shape(light);
  // The light's largest depth along the axis (its shape and its samples).
  double lmax = 0;
  auto depth = [&](const Vec3d& x) { return geom::dot(axis, geom::sub(x, c)); };
  for (const Vec3d& s : samples) lmax = std::max(lmax, depth(s));
  if (shape) {
    if (const auto* pl = std::get_if<geom::PolygonLight>(&*shape))
      for (const Vec3d& v : pl->vertices) lmax = std::max(lmax, depth(v));
    if (std::holds_alternative<geom::SphereLight>(*shape)) lmax = std::max(lmax, light.radius);
    if (std::holds_alternative<geom::EllipsoidLight>(*shape)) {
      double q = 0;
      for (const Vec3d& a : light.axes) q += geom::dot(axis, a) * geom::dot(axis, a);
      lmax = std::max(lmax, std::sqrt(q));
    }
  }
  double scale = far_extent + lmax;
  for (int k = 0; k < 3; ++k) scale = std::max(scale, std::fabs(c[k]));
  const double m = 1e-7 * scale;  // margin above every rounding of depths and projections
  LightBall ball{c, 0};
  for (const Vec3d& sm : samples) ball.r = std::max(ball.r, geom::dist(sm, c));
  ball.r = ball.r * (1 + 1e-9) + 1e-300;
  const double near_depth = lmax + m;

  // --- Rule (a): each hit triangle's side masks; the view samples' starting masks.
  // Side masks for the hit triangles and, later, the processed ones (slot per triangle, -1 = none).
  std::vector<int64_t> slot(nt, -1);
  for (uint32_t t : views.triangle)
    if (t != kNoHit) slot[t] = 0;
  std::vector<uint8_t> degenerate(nt, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nt), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t t = r.begin(); t != r.end(); ++t)
      degenerate[t] = geom::collinear(P(uint32_t(t), 0), P(uint32_t(t), 1), P(uint32_t(t), 2));
  });
  for (size_t t = 0; t < nt; ++t) st.culled_degenerate += degenerate[t];

  // --- Lists: project the view samples that have work left.
  std::vector<uint8_t> state(npix, 0);  // 0 no hit / done, 1 listed, 2 near
  std::vector<Vec2d> q(npix);
  double maxd = 0;
  for (size_t i = 0; i < npix; ++i)
    if (views.triangle[i] != kNoHit) maxd = std::max(maxd, depth(views.point[i]));
  LightGrid g;
  g.c = c;
  const double D = maxd * (1 + 1e-6) + m;
  const bool have_grid = maxd > near_depth;
  if (have_grid) {
    g.frame = geom::receiver_frame(geom::ReceiverPlane{geom::axpy(c, D, axis), geom::scale(axis, -1.0)});
    g.hc = g.frame.height(c);
  }

  std::vector<uint64_t> side_store;  // filled below: [slot][2][words]
  std::atomic<uint64_t> ball_sides{0};
  auto side_of = [&](uint32_t t) {
    const uint64_t* base = side_store.data() + size_t(slot[t]) * 2 * size_t(words);
    return SideMasks{base, base + words};
  };
  auto fill_side_masks = [&]() {
    int64_t n = 0;
    for (size_t t = 0; t < nt; ++t)
      if (slot[t] >= 0) slot[t] = n++;
    side_store.assign(size_t(n) * 2 * size_t(words), 0);
    std::vector<uint32_t> which;
    which.reserve(size_t(n));
    for (size_t t = 0; t < nt; ++t)
      if (slot[t] >= 0) which.push_back(uint32_t(t));
    tbb::parallel_for(tbb::blocked_range<size_t>(0, which.size()), [&](const tbb::blocked_range<size_t>& r) {
      uint64_t fb = 0;
      for (size_t k = r.begin(); k != r.end(); ++k) {
        const uint32_t t = which[k];
        PlaneFilter f;
        f.set(P(t, 0), P(t, 1), P(t, 2));
        uint64_t* behind = side_store.data() + size_t(slot[t]) * 2 * size_t(words);
        uint64_t* front = behind + words;
        if (const int bs = ball_side(f, ball); bs != 0) {  // the plane misses the ball: one side for all
          uint64_t* all = bs > 0 ? front : behind;
          for (int w = 0; w < words; ++w) all[w] = w == words - 1 ? last_mask : ~uint64_t(0);
          ball_sides.fetch_add(1, std::memory_order_relaxed);
          continue;
        }
        for (size_t i = 0; i < N; ++i) {
          const int s = f.sign(samples[i], fb);
          if (s < 0) behind[i / 64] |= uint64_t(1) << (i % 64);
          if (s > 0) front[i / 64] |= uint64_t(1) << (i % 64);
        }
      }
    });
  };

  // Starting masks need the hit triangles' side masks: computed with the
  // processed triangles' below; first the regions decide which those are.
  // The grid's box comes from every hit sample not fully hidden by rule (a),
  // which needs those masks too: compute the hit ones now (kept in the store).
  fill_side_masks();
  for (size_t i = 0; i < npix; ++i) {
    const uint32_t t = views.triangle[i];
    if (t == kNoHit) continue;
    ++st.view_samples;
    const int se = geom::orient3d(P(t, 0), P(t, 1), P(t, 2), views.eye);
    const SideMasks sm = side_of(t);
    uint64_t* mk = map.texel(int(i % size_t(views.width)), int(i / size_t(views.width)));
    for (int w = 0; w < words; ++w) mk[w] = se > 0 ? sm.behind[w] : se < 0 ? sm.front[w] : 0;
    if (mask_full(mk, words, last_mask)) {
      ++st.light_backfacing_samples;
      continue;
    }
    if (have_grid && depth(views.point[i]) > near_depth) {
      state[i] = 1;
      q[i] = g.project(views.point[i]);
    } else {
      state[i] = 2;
      ++st.near_samples;
    }
  }
  // Fit the grid to the listed samples (§3.3.1).
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (size_t i = 0; i < npix; ++i)
    if (state[i] == 1)
      x0 = std::min(x0, q[i][0]), x1 = std::max(x1, q[i][0]), y0 = std::min(y0, q[i][1]), y1 = std::max(y1, q[i][1]);
  uint64_t listed = 0;
  for (uint8_t s : state) listed += s == 1;
  st.listed_samples = listed;
  if (listed > 0) {
    const double ext = std::max({x1 - x0, y1 - y0, 1e-9 * scale});
    double ex = std::max(x1 - x0, 1e-3 * ext), ey = std::max(y1 - y0, 1e-3 * ext);
    int longer;
    if (options.light_grid > 0) longer = options.light_grid;
    else
      longer = int(std::clamp(std::ceil(std::sqrt(double(listed) * std::max(ex, ey) / std::min(ex, ey))), 1.0, 4096.0));
    if (ex >= ey) g.gw = longer, g.gh = std::max(1, int(std::lround(longer * ey / ex)));
    else g.gh = longer, g.gw = std::max(1, int(std::lround(longer * ex / ey)));
    g.x0 = x0, g.y0 = y0, g.sx = g.gw / ex, g.sy = g.gh / ey;
    g.margin = 1e-7 * (ext + scale);
  } else {
    g.gw = g.gh = 0;
  }
  st.grid_width = g.gw, st.grid_height = g.gh;
  // Count pass, prefix sum, index array (pixel order within each list).
  const size_t ntex = size_t(g.gw) * size_t(g.gh);
  std::vector<uint32_t> texel_of(npix, 0);
  for (size_t i = 0; i < npix; ++i)
    if (state[i] == 1) texel_of[i] = uint32_t(size_t(g.row(q[i][1])) * size_t(g.gw) + size_t(g.col(q[i][0])));
  TexelLists lists;
  lists.build(ntex, state, 1, texel_of);
  std::vector<uint32_t> near_list;
  for (size_t i = 0; i < npix; ++i)
    if (state[i] == 2) near_list.push_back(uint32_t(i));
  for (size_t k = 0; k < ntex; ++k) {
    st.nonempty_lists += lists.count[k] > 0;
    st.max_list = std::max<uint64_t>(st.max_list, lists.count[k]);
  }
  st.ms_lists = clock.ms();
  if (cancelled()) return geom::Status(geom::Error::kCancelled, "shadows cancelled");

  // --- Restricted computations (§3.3.2, soft_shadows_restrict.cpp): the listed view samples outside every
  // silhouette edge's influence region (state 3) are decided by one exact test from the light's centre.
  geom::PenumbraOptions popt;
  popt.bound = options.bound.bound;
  popt.kgon_sides = options.bound.kgon_sides;
  const double far_depth = D + m;
  std::vector<uint64_t> centre_hidden;
  Counters centre_counts;
  SampleClusters clusters;
  std::vector<uint64_t> cluster_marks;
  if (!options.silhouette_marks) {
    st.restriction = "off";
  } else if (!shape || N < 2) {
    st.restriction = "off: a point light (one sample)";
  } else if (listed == 0) {
    st.restriction = "off: no listed view sample";
  } else {
    clock = geom::Stopwatch();
    const std::vector<int8_t> plane_side = plane_ball_sides(mesh, degenerate, ball);
    if (ball_touches_mesh(mesh, degenerate, plane_side, ball, m)) {
      st.restriction = "off: a triangle comes near the ball of the light samples";
    } else {
      st.restriction = "silhouettes";
      const RestrictInput in{mesh, views, degenerate, plane_side, g,         lists,  *shape,
                             popt, ball,  axis,       near_depth, far_depth, culling};
      const SilhouetteEdges sil = silhouette_edges(mesh, degenerate, plane_side);
      st.silhouette_edges = sil.edges.size();
      st.edges_total = sil.edges_total;
      std::vector<uint8_t> uniform(npix, 0);
      for (size_t i = 0; i < npix; ++i) uniform[i] = state[i] == 1;
      // Per cluster of light samples likewise (32 clusters, N >= 128: at least four samples each; the exact method
      // only, as a looked-up representative bit would carry the table's error to its whole cluster).
      if (N >= 128 && options.method == ShadowMethod::kExact) {
        clusters = make_sample_clusters(samples, 32);
        cluster_marks.assign(npix, 0);
      }
      mark_penumbra_samples(in, sil, uniform, st.silhouette_region_texels, clusters.count ? &clusters : nullptr,
                            &cluster_marks);
      for (size_t i = 0; i < npix; ++i)
        if (uniform[i]) state[i] = 3, ++st.uniform_samples;
      st.ms_silhouettes = clock.ms();
      clock = geom::Stopwatch();
      TexelLists uniform_lists;
      uniform_lists.build(ntex, state, 3, texel_of);
      centre_hidden.assign(npix, 0);
      hard_shadows_from_center(in, uniform_lists, options.early_out, centre_hidden, centre_counts);
      st.hard_fragments = centre_counts.fragments;
      lists.build(ntex, state, 1, texel_of);  // the penumbra samples' lists for the per-sample pass
      st.ms_uniform = clock.ms();
    }
    if (cancelled()) return geom::Status(geom::Error::kCancelled, "shadows cancelled");
  }
  const uint64_t penumbra_listed = listed - st.uniform_samples;
  st.penumbra_samples = penumbra_listed;
  // The penumbra samples' light samples left to test: the marked clusters' and each other cluster's representative.
  std::vector<uint64_t> allowed;
  std::vector<uint8_t> has_allowed;
  const uint64_t all_clusters = clusters.count == 64 ? ~uint64_t(0) : (uint64_t(1) << clusters.count) - 1;
  if (clusters.count > 0) {
    allowed.assign(npix * size_t(words), 0);
    has_allowed.assign(npix, 0);
    for (size_t i = 0; i < npix; ++i) {
      if (state[i] != 1 || cluster_marks[i] == all_clusters) continue;
      has_allowed[i] = 1;
      uint64_t* al = allowed.data() + i * size_t(words);
      for (int c = 0; c < clusters.count; ++c) {
        if (cluster_marks[i] >> c & 1) {
          for (int w = 0; w < words; ++w) al[w] |= clusters.mask(c)[w];
        } else {
          al[clusters.rep[size_t(c)] / 64] |= uint64_t(1) << (clusters.rep[size_t(c)] % 64);
          ++st.cluster_broadcasts;
        }
      }
    }
  }
  const std::vector<uint32_t>& count = lists.count;

  // --- Regions (§3.1): per triangle, unbounded (0), culled (1), or a polygon in the frame (2).
  clock = geom::Stopwatch();
  std::vector<uint8_t> rkind(nt, 1);
  std::vector<uint8_t> rnear(nt, 0);
  std::vector<std::vector<Vec2d>> poly(nt);
  std::vector<int> row0(nt, 0), row1(nt, -1);
  std::vector<uint8_t> why(nt, 0);  // 1 degenerate, 2 backface, 3 empty region, 4 no list
  std::vector<Counters> tri_counts(nt);
  const bool any_work = penumbra_listed > 0 || !near_list.empty();
  const bool box_first =
      shape && popt.bound != geom::PenumbraBound::kAabb &&
      (std::holds_alternative<geom::SphereLight>(*shape) || std::holds_alternative<geom::EllipsoidLight>(*shape));
  geom::PenumbraOptions box_opt = popt;
  box_opt.bound = geom::PenumbraBound::kAabb;
  std::vector<uint8_t> box_dropped(nt, 0);
  // Whether a polygon's conservative texels hold a non-empty list.
  auto covers_a_list = [&](const std::vector<Vec2d>& pg) {
    double ya = INFINITY, yb = -INFINITY;
    for (const Vec2d& v : pg) ya = std::min(ya, v[1]), yb = std::max(yb, v[1]);
    int j0, j1;
    if (pg.empty() || !g.rows(ya, yb, j0, j1)) return false;
    for (int j = j0; j <= j1; ++j) {
      double lo, hi, xa, xb;
      g.slab(j, lo, hi);
      int i0, i1;
      if (!polygon_slab_range(pg, lo, hi, xa, xb) || !g.cols(xa, xb, i0, i1)) continue;
      for (int i = i0; i <= i1; ++i)
        if (count[size_t(j) * size_t(g.gw) + size_t(i)] > 0) return true;
    }
    return false;
  };
  // With culling, a triangle that no sample sees from behind hides nothing: its side masks decide.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nt), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t t = r.begin(); t != r.end(); ++t) {
      if (degenerate[t]) {
        why[t] = 1;
        continue;
      }
      if (!any_work) {
        why[t] = 4;
        continue;
      }
      const uint32_t ti = uint32_t(t);
      const std::array<Vec3d, 3> tri{P(ti, 0), P(ti, 1), P(ti, 2)};
      if (culling) {
        PlaneFilter f;
        f.set(tri[0], tri[1], tri[2]);
        uint64_t fb = 0;
        const int bs = ball_side(f, ball);
        bool any = bs < 0;
        for (size_t i = 0; i < N && !any && bs == 0; ++i) any = f.sign(samples[i], fb) < 0;
        if (!any) {
          why[t] = 2;
          continue;
        }
      }
      const double dmin = std::min({depth(tri[0]), depth(tri[1]), depth(tri[2])});
      if (dmin <= near_depth) {  // reaches the light's depth range: every list and the near list
        rkind[t] = 0;
        rnear[t] = 1;
        continue;
      }
      if (penumbra_listed == 0) {
        why[t] = 3;
        continue;
      }
      std::vector<Vec2d> pg;
      if (!shape) {
        if (depth(tri[0]) > D + m && depth(tri[1]) > D + m && depth(tri[2]) > D + m) {
          why[t] = 3;  // wholly beyond the farthest view sample
          continue;
        }
        for (const Vec3d& v : tri) pg.push_back(g.project(v));
      } else {
        // Spheres and ellipsoids: the box bound first (cheap, it contains every other bound); a triangle whose
        // box covers no list is dropped before the dearer region (the same fragments, the same bits).
        if (box_first) {
          std::optional<geom::PenumbraRegion> box = geom::penumbra_region(tri, *shape, g.frame, box_opt);
          if (!box) {
            why[t] = 3;
            continue;
          }
          if (!box->unbounded && !covers_a_list(box->polygon2)) {
            why[t] = 4;
            box_dropped[t] = 1;
            continue;
          }
        }
        std::optional<geom::PenumbraRegion> reg = geom::penumbra_region(tri, *shape, g.frame, popt);
        if (!reg) {
          why[t] = 3;
          continue;
        }
        if (reg->unbounded) {
          rkind[t] = 0;
          continue;
        }
        pg = std::move(reg->polygon2);
      }
      double ya = INFINITY, yb = -INFINITY;
      for (const Vec2d& v : pg) ya = std::min(ya, v[1]), yb = std::max(yb, v[1]);
      int j0, j1;
      if (pg.empty() || !g.rows(ya, yb, j0, j1)) {
        why[t] = 4;
        continue;
      }
      // Does the region cover a non-empty list? (Counts its texels.)
      Counters& kc = tri_counts[t];
      bool covers = false;
      for (int j = j0; j <= j1; ++j) {
        double lo, hi, xa, xb;
        g.slab(j, lo, hi);
        int i0, i1;
        if (!polygon_slab_range(pg, lo, hi, xa, xb) || !g.cols(xa, xb, i0, i1)) continue;
        kc.region_texels += uint64_t(i1 - i0 + 1);
        for (int i = i0; i <= i1; ++i) {
          const bool full = count[size_t(j) * size_t(g.gw) + size_t(i)] > 0;
          covers = covers || full;
          kc.empty += !full;
        }
      }
      if (!covers) {
        why[t] = 4;
        continue;
      }
      rkind[t] = 2;
      row0[t] = j0, row1[t] = j1;
      poly[t] = std::move(pg);
    }
  });
  for (size_t t = 0; t < nt; ++t) {
    st.culled_backface += why[t] == 2;
    st.culled_empty_region += why[t] == 3;
    st.culled_no_list += why[t] == 4;
    st.box_dropped_regions += box_dropped[t];
    st.unbounded_regions += rkind[t] == 0;
    st.region_texels += tri_counts[t].region_texels;
    st.empty_lists_skipped += tri_counts[t].empty;
  }
  st.ms_regions = clock.ms();
  if (cancelled()) return geom::Status(geom::Error::kCancelled, "shadows cancelled");

  // --- The lut method's table (§3.2); a point light has one sample: the exact test.
  std::optional<ShadowLut> lut;
  if (options.method == ShadowMethod::kLut && light.kind != ShadowLightKind::kPoint && any_work) {
    clock = geom::Stopwatch();
    auto built = build_shadow_lut(light, samples, options.lut_res);
    if (!built) return built.status();
    lut = std::move(*built);
    st.lut_res = lut->res;
    st.lut_bytes = lut->bytes();
    st.ms_lut = clock.ms();
    if (cancelled()) return geom::Status(geom::Error::kCancelled, "shadows cancelled");
  }
  const ShadowLut* lut_ptr = lut ? &*lut : nullptr;

  // --- Shadow pass: bands of grid rows in parallel; the near list as one more band.
  clock = geom::Stopwatch();
  for (size_t t = 0; t < nt; ++t)
    if (rkind[t] == 0 || rkind[t] == 2) slot[t] = 0;
  fill_side_masks();
  const int bands = (g.gh + kBandRows - 1) / kBandRows;
  std::vector<std::vector<uint32_t>> band_tris(size_t(bands) + 1);
  for (size_t t = 0; t < nt; ++t) {
    if (rkind[t] == 1) continue;
    ++st.processed_triangles;
    if (rkind[t] == 0) {
      for (int b = 0; b < bands; ++b) band_tris[size_t(b)].push_back(uint32_t(t));
      if (rnear[t]) band_tris[size_t(bands)].push_back(uint32_t(t));
    } else {
      for (int b = row0[t] / kBandRows; b <= row1[t] / kBandRows; ++b) band_tris[size_t(b)].push_back(uint32_t(t));
    }
  }
  // The near list in chunks of kNearChunk view samples, each one more task after the bands.
  constexpr size_t kNearChunk = 64;
  const int near_chunks = int((near_list.size() + kNearChunk - 1) / kNearChunk);
  std::vector<Counters> band_counts(size_t(bands) + size_t(near_chunks));
  const bool early_out = options.early_out;
  const std::vector<uint64_t> zeros(size_t(words), 0);
  auto test_sample = [&](uint32_t pix, uint32_t t, Counters& k) {
    uint64_t* mk = map.bits.data() + size_t(pix) * size_t(words);
    const uint64_t* al =
        !has_allowed.empty() && has_allowed[pix] ? allowed.data() + size_t(pix) * size_t(words) : nullptr;
    if (early_out && (al ? mask_covers(mk, al, words) : mask_full(mk, words, last_mask))) {
      ++k.early_outs;
      return;
    }
    if (views.triangle[pix] == t) return;  // the receiver's own triangle: rule (a)
    ++k.fragments;
    shadow_fragment(views.point[pix], P(t, 0), P(t, 1), P(t, 2), side_of(t), samples, ball, words, last_mask, culling,
                    lut_ptr, zeros.data(), mk, k, al);
  };
  tbb::parallel_for(0, bands + near_chunks, [&](int b) {
    if (cancelled()) return;
    Counters& k = band_counts[size_t(b)];
    if (b >= bands) {
      const size_t e0 = size_t(b - bands) * kNearChunk, e1 = std::min(near_list.size(), e0 + kNearChunk);
      for (uint32_t t : band_tris[size_t(bands)])
        for (size_t e = e0; e < e1; ++e) test_sample(near_list[e], t, k);
      return;
    }
    const int j0 = b * kBandRows, j1 = std::min(g.gh, j0 + kBandRows) - 1;
    for (uint32_t t : band_tris[size_t(b)]) {
      for (int j = std::max(j0, row0[t]); j <= (rkind[t] == 0 ? j1 : std::min(j1, row1[t])); ++j) {
        int i0 = 0, i1 = g.gw - 1;
        if (rkind[t] == 2) {
          double lo, hi, xa, xb;
          g.slab(j, lo, hi);
          if (!polygon_slab_range(poly[t], lo, hi, xa, xb) || !g.cols(xa, xb, i0, i1)) continue;
        }
        for (int i = i0; i <= i1; ++i) {
          const size_t tex = size_t(j) * size_t(g.gw) + size_t(i);
          for (uint32_t pix : lists.list(tex)) test_sample(pix, t, k);
        }
      }
    }
  });
  if (cancelled()) return geom::Status(geom::Error::kCancelled, "shadows cancelled");
  Counters total;
  for (const Counters& k : band_counts) total.add(k);
  st.fragments = total.fragments;
  st.early_outs = total.early_outs;
  st.sample_tests = total.sample_tests;
  st.exact_fallbacks = total.fallbacks;
  st.umbra_fragments = total.umbra;
  st.lit_fragments = total.lit;
  st.lut_lookups = total.lookups;
  st.side_ball_masks = ball_sides.load();
  st.exact_fallbacks += centre_counts.fallbacks;
  // The unmarked clusters of the penumbra samples: their representative's bit for every sample of the cluster.
  for (size_t i = 0; i < npix && !has_allowed.empty(); ++i) {
    if (!has_allowed[i]) continue;
    uint64_t* mk = map.bits.data() + i * size_t(words);
    for (int c = 0; c < clusters.count; ++c) {
      if (cluster_marks[i] >> c & 1) continue;
      const uint32_t r = clusters.rep[size_t(c)];
      const bool hid = mk[r / 64] >> (r % 64) & 1;
      for (int w = 0; w < words; ++w) mk[w] = hid ? mk[w] | clusters.mask(c)[w] : mk[w] & ~clusters.mask(c)[w];
    }
  }
  // The uniform view samples: the centre's bit for every sample (their masks are empty so far: rule (a) hides
  // none of them, since their own plane misses the ball on the eye's side).
  for (size_t i = 0; i < npix && !centre_hidden.empty(); ++i) {
    if (state[i] != 3 || !centre_hidden[i]) continue;
    ++st.uniform_hidden;
    uint64_t* mk = map.bits.data() + i * size_t(words);
    for (int w = 0; w < words; ++w) mk[w] = w == words - 1 ? last_mask : ~uint64_t(0);
  }
  for (uint64_t w : map.bits) st.hidden_bits += uint64_t(std::popcount(w));
  st.ms_shadows = clock.ms();
  if (stats_out) *stats_out = st;
  return map;
}

}  // namespace vis
