// Occlusion textures (thesis ch. 11): see vis/occlusion_textures.h.
#include "vis/occlusion_textures.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

#include "geom/stopwatch.h"
#include "geom/vec.h"

namespace vis {

namespace {

struct Abd {
  double a, b, d;
};

// Clips a convex polygon to d >= lo (keep_above) or d <= hi.
void clip(std::vector<Abd>& poly, double bound, bool keep_above, std::vector<Abd>& tmp) {
  tmp.clear();
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Abd& p = poly[i];
    const Abd& q = poly[(i + 1) % n];
    const double fp = keep_above ? p.d - bound : bound - p.d;
    const double fq = keep_above ? q.d - bound : bound - q.d;
    if (fp >= 0) tmp.push_back(p);
    if ((fp >= 0) != (fq >= 0)) {
      const double t = fp / (fp - fq);
      tmp.push_back({p.a + t * (q.a - p.a), p.b + t * (q.b - p.b), bound});
    }
  }
  poly.swap(tmp);
}

// Sets the texels whose centre lies in the convex polygon (texel coordinates).
uint64_t fill(const std::vector<Abd>& poly, int R, uint8_t* tex) {
  if (poly.size() < 3) return 0;
  double area2 = 0, x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Abd& p = poly[i];
    const Abd& q = poly[(i + 1) % poly.size()];
    area2 += p.a * q.b - q.a * p.b;
    x0 = std::min(x0, p.a), x1 = std::max(x1, p.a), y0 = std::min(y0, p.b), y1 = std::max(y1, p.b);
  }
  if (area2 == 0) return 0;
  const double sg = area2 > 0 ? 1 : -1;
  const int ix0 = std::max(0, int(std::ceil(x0 - 0.5))), ix1 = std::min(R - 1, int(std::floor(x1 - 0.5)));
  const int iy0 = std::max(0, int(std::ceil(y0 - 0.5))), iy1 = std::min(R - 1, int(std::floor(y1 - 0.5)));
  uint64_t set = 0;
  for (int y = iy0; y <= iy1; ++y)
    for (int x = ix0; x <= ix1; ++x) {
      const double px = x + 0.5, py = y + 0.5;
      bool in = true;
      for (size_t i = 0; i < poly.size() && in; ++i) {
        const Abd& p = poly[i];
        const Abd& q = poly[(i + 1) % poly.size()];
        in = sg * ((q.a - p.a) * (py - p.b) - (q.b - p.b) * (px - p.a)) >= 0;
      }
      if (in && !tex[size_t(y) * R + x]) tex[size_t(y) * R + x] = 1, ++set;
    }
  return set;
}

// S at continuous texel coordinates (bilinear inside a texel: exact).
double sat_at(const uint32_t* S, int R, double x, double y) {
  x = std::clamp(x, 0.0, double(R)), y = std::clamp(y, 0.0, double(R));
  const int i = std::min(R - 1, int(x)), j = std::min(R - 1, int(y));
  const double fx = x - i, fy = y - j;
  const size_t w = size_t(R) + 1;
  const double s00 = S[j * w + i], s10 = S[j * w + i + 1], s01 = S[(j + 1) * w + i], s11 = S[(j + 1) * w + i + 1];
  return (1 - fy) * ((1 - fx) * s00 + fx * s10) + fy * ((1 - fx) * s01 + fx * s11);
}

}  // namespace

uint64_t estimate_occlusion_texture_bytes(int slices, int tex_res) {
  const uint64_t r = uint64_t(std::max(tex_res, 0));
  return uint64_t(std::max(slices, 0)) * (r * r + (r + 1) * (r + 1) * 4);
}

geom::Result<std::vector<float>> occlusion_texture_visibility(const geom::Mesh& mesh, const ViewSamples& views,
                                                              const ShadowLight& light,
                                                              const OcclusionTextureOptions& options,
                                                              OcclusionTextureStats* stats) {
  using geom::Vec3d;
  if (light.kind != ShadowLightKind::kRect)
    return geom::Status(geom::Error::kInvalidArgument,
                        std::string("occlusion textures need a rect light, not a ") + to_string(light.kind) + " light");
  if (geom::Status s = validate_shadow_light(light); !s) return s;
  const int K = options.slices, R = options.tex_res;
  if (K < 1 || K > 64)
    return geom::Status(geom::Error::kInvalidArgument, "slices: " + std::to_string(K) + " is not in [1, 64]");
  if (R < 16 || R > 4096)
    return geom::Status(geom::Error::kInvalidArgument, "tex_res: " + std::to_string(R) + " is not in [16, 4096]");
  const size_t npix = size_t(views.width) * size_t(views.height);
  if (views.triangle.size() != npix || views.point.size() != npix)
    return geom::Status(geom::Error::kInvalidArgument, "view samples: wrong size");
  for (const geom::Tri& t : mesh.triangles)
    for (uint32_t v : t)
      if (v >= mesh.positions.size()) return geom::Status(geom::Error::kInvalidArgument, "triangle index out of range");
  const geom::Progress* progress = options.progress;
  auto cancelled = [&] { return progress && progress->cancelled(); };
  OcclusionTextureStats st;
  st.slices = K, st.tex_res = R;

  // Frame: x − c = a·U + b·V + d·n.
  const Vec3d U = light.axes[0], V = light.axes[1], c = light_center(light);
  Vec3d n = geom::normalized(geom::cross(U, V));
  if (!mesh.positions.empty()) {
    Vec3d g{0, 0, 0};
    for (const Vec3d& p : mesh.positions) g = geom::add(g, p);
    g = geom::scale(g, 1.0 / double(mesh.positions.size()));
    if (geom::dot(n, geom::sub(g, c)) < 0) n = geom::scale(n, -1);
  }
  const double uu = geom::dot(U, U), uv = geom::dot(U, V), vv = geom::dot(V, V), det = uu * vv - uv * uv;
  auto to_abd = [&](const Vec3d& x) {
    const Vec3d w = geom::sub(x, c);
    const double pu = geom::dot(U, w), pv = geom::dot(V, w);
    return Abd{(vv * pu - uv * pv) / det, (uu * pv - uv * pu) / det, geom::dot(n, w)};
  };
  std::vector<Abd> vx(mesh.positions.size());
  double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300, z0 = 1e300, z1 = -1e300;
  for (size_t i = 0; i < vx.size(); ++i) {
    vx[i] = to_abd(mesh.positions[i]);
    a0 = std::min(a0, vx[i].a), a1 = std::max(a1, vx[i].a), b0 = std::min(b0, vx[i].b), b1 = std::max(b1, vx[i].b);
    z0 = std::min(z0, vx[i].d), z1 = std::max(z1, vx[i].d);
  }
  if (vx.empty()) a0 = b0 = z0 = 0, a1 = b1 = z1 = 1;
  z0 = std::max(z0, 0.0);
  if (!(z1 > z0)) z1 = z0 + 1e-9 * (1 + std::abs(z0));
  const double pad_a = 1e-9 * (1 + a1 - a0), pad_b = 1e-9 * (1 + b1 - b0);
  a0 -= pad_a, a1 += pad_a, b0 -= pad_b, b1 += pad_b;
  const double da = (a1 - a0) / R, db = (b1 - b0) / R, h = (z1 - z0) / K;
  auto plane = [&](int k) { return k == K ? z1 : z0 + k * h; };
  st.depth_min = z0, st.depth_max = z1, st.texel_a = da, st.texel_b = db;
  st.bytes = estimate_occlusion_texture_bytes(K, R);

  // Slices: clip, project along n, fill (texel coordinates).
  geom::Stopwatch clock;
  std::vector<uint8_t> tex(size_t(K) * R * R, 0);
  std::atomic<uint64_t> pieces{0}, covered{0};
  tbb::parallel_for(0, K, [&](int k) {
    if (cancelled()) return;
    const double lo = plane(k), hi = plane(k + 1);
    std::vector<Abd> poly, tmp;
    uint64_t np = 0, nc = 0;
    uint8_t* t = tex.data() + size_t(k) * R * R;
    for (const geom::Tri& tri : mesh.triangles) {
      const Abd &p = vx[tri[0]], &q = vx[tri[1]], &r = vx[tri[2]];
      const double dmin = std::min({p.d, q.d, r.d}), dmax = std::max({p.d, q.d, r.d});
      if (dmax < lo || dmin > hi || (k + 1 < K && dmin >= hi)) continue;
      poly = {p, q, r};
      if (dmin < lo) clip(poly, lo, true, tmp);
      if (dmax > hi) clip(poly, hi, false, tmp);
      if (poly.size() < 3) continue;
      for (Abd& v : poly) v.a = (v.a - a0) / da, v.b = (v.b - b0) / db;
      ++np;
      nc += fill(poly, R, t);
    }
    pieces += np, covered += nc;
  });
  if (cancelled()) return geom::Status(geom::Error::kCancelled, "occlusion textures cancelled");
  st.clipped_polygons = pieces, st.covered_texels = covered;
  st.ms_slices = clock.ms();
  if (progress) progress->report(0.3, "occlusion_textures");

  // Summed-area tables.
  clock = geom::Stopwatch();
  const size_t w = size_t(R) + 1;
  std::vector<uint32_t> sat(size_t(K) * w * w, 0);
  tbb::parallel_for(0, K, [&](int k) {
    const uint8_t* t = tex.data() + size_t(k) * R * R;
    uint32_t* S = sat.data() + size_t(k) * w * w;
    for (int y = 0; y < R; ++y) {
      uint32_t row = 0;
      for (int x = 0; x < R; ++x) {
        row += t[size_t(y) * R + x];
        S[(y + 1) * w + x + 1] = S[y * w + x + 1] + row;
      }
    }
  });
  st.ms_sat = clock.ms();
  if (progress) progress->report(0.4, "occlusion_textures");

  // Per view sample: kernels (eq. 11.4), box filters, fusion (eq. 11.5).
  clock = geom::Stopwatch();
  std::vector<float> out(npix, std::numeric_limits<float>::quiet_NaN());
  const double eps = 1e-9 * (1 + std::abs(z1));
  std::atomic<uint64_t> lookups{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, views.height), [&](const tbb::blocked_range<int>& rows) {
    if (cancelled()) return;
    uint64_t nl = 0;
    for (int y = rows.begin(); y < rows.end(); ++y)
      for (int x = 0; x < views.width; ++x) {
        const size_t j = size_t(y) * views.width + x;
        if (views.triangle[j] == kNoHit) continue;
        const Abd P = to_abd(views.point[j]);
        double vis = 1;
        for (int k = 0; k < K; ++k) {
          const double z = plane(k + 1);
          if (!(z < P.d - eps)) break;
          const double s = (P.d - z) / P.d;  // eq. 11.4, size(S) = 1 in (a, b) units
          const double ca = (z / P.d) * P.a, cb = (z / P.d) * P.b;
          const double x0 = (ca - s / 2 - a0) / da, x1 = (ca + s / 2 - a0) / da;
          const double y0 = (cb - s / 2 - b0) / db, y1 = (cb + s / 2 - b0) / db;
          const uint32_t* S = sat.data() + size_t(k) * w * w;
          const double area = (x1 - x0) * (y1 - y0);
          double o;
          if (area < 1e-12) {
            const double xm = (x0 + x1) / 2, ym = (y0 + y1) / 2;
            const int ix = int(std::floor(xm)), iy = int(std::floor(ym));
            o = ix >= 0 && iy >= 0 && ix < R && iy < R ? tex[(size_t(k) * R + iy) * R + ix] : 0;
          } else {
            o = (sat_at(S, R, x1, y1) - sat_at(S, R, x0, y1) - sat_at(S, R, x1, y0) + sat_at(S, R, x0, y0)) / area;
            o = std::clamp(o, 0.0, 1.0);
          }
          vis *= 1 - o;  // eq. 11.5
          ++nl;
        }
        out[j] = float(vis);
      }
    lookups += nl;
  });
  if (cancelled()) return geom::Status(geom::Error::kCancelled, "occlusion textures cancelled");
  st.lookups = lookups;
  st.ms_shade = clock.ms();
  if (progress) progress->report(1.0, "occlusion_textures");
  if (stats) *stats = st;
  return out;
}

}  // namespace vis
