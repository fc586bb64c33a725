// Occlusion textures (thesis ch. 11 §1.1, §1.4-1.5): the light's frame, the
// slicing (orthographic or perspective, projection on the successor), the
// kernels of eq. 11.4 and the shading loop; the filters and fusion rules are
// in occlusion_textures_filters.cpp. Definitions: vis/occlusion_textures.h.
#include "vis/occlusion_textures.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

#include "geom/stopwatch.h"
#include "geom/vec.h"

namespace vis {

namespace {

using geom::Vec3d;

struct Abd {
  double a, b, d;
};

// Clips a convex polygon to d >= bound (keep_above) or d <= bound.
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

// Sets the texels whose centre lies in the convex polygon (texel coordinates in a, b).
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

// The light's frame: (a, b, d) of a world point, and the kernel of eq. 11.4.
struct LightFrame {
  bool sun = false;
  Vec3d corner{0, 0, 0}, c{0, 0, 0}, U{0, 0, 0}, V{0, 0, 0}, n{0, 0, 0}, e1{0, 0, 0}, e2{0, 0, 0};
  double uu = 0, uv = 0, vv = 0, det = 1;
  double spread = 0;  // sun: 2·tan(α/2), the kernel side per unit of depth

  Abd to_abd(const Vec3d& x) const {
    if (sun) return {geom::dot(e1, x), geom::dot(e2, x), geom::dot(n, x)};
    const Vec3d w = geom::sub(x, c);
    const double pu = geom::dot(U, w), pv = geom::dot(V, w);
    return {(vv * pu - uv * pv) / det, (uu * pv - uv * pu) / det, geom::dot(n, w)};
  }
  // The fraction of the light on the eye's side of the plane through P with normal m (m·(eye − P) > 0): the
  // part of the light's parameter square [0, 1]² where the affine f = f0 + s·fu + t·fv is ≥ 0.
  double front_fraction(const Vec3d& P, const Vec3d& m) const {
    double f0, fu, fv;
    if (sun) {  // towards the light: −n + x·e1 + y·e2, x, y ∈ [−spread/2, spread/2]
      const double mn = geom::dot(m, n), m1 = geom::dot(m, e1), m2 = geom::dot(m, e2);
      f0 = -mn - spread / 2 * (m1 + m2), fu = spread * m1, fv = spread * m2;
    } else {  // the point corner + s·U + t·V of the light
      f0 = geom::dot(m, geom::sub(corner, P)), fu = geom::dot(m, U), fv = geom::dot(m, V);
    }
    return square_fraction(f0, fu, fv);
  }
  static double square_fraction(double f0, double fu, double fv) {
    const double sx[4] = {0, 1, 1, 0}, sy[4] = {0, 0, 1, 1};
    double px[8], py[8];
    int np = 0;
    for (int i = 0; i < 4; ++i) {
      const int j = (i + 1) % 4;
      const double a = f0 + sx[i] * fu + sy[i] * fv, b = f0 + sx[j] * fu + sy[j] * fv;
      if (a >= 0) px[np] = sx[i], py[np++] = sy[i];
      if ((a >= 0) != (b >= 0)) {
        const double t = a / (a - b);
        px[np] = sx[i] + t * (sx[j] - sx[i]), py[np++] = sy[i] + t * (sy[j] - sy[i]);
      }
    }
    double area2 = 0;
    for (int i = 0; i < np; ++i) area2 += px[i] * py[(i + 1) % np] - px[(i + 1) % np] * py[i];
    return std::clamp(area2 / 2, 0.0, 1.0);
  }
  // The square where the rays from P to the light cross the plane at depth z < P.d: centre (a, b), side.
  void kernel(const Abd& P, double z, double& ca, double& cb, double& side) const {
    if (sun) {
      ca = P.a, cb = P.b, side = (P.d - z) * spread;
    } else {
      const double t = z / P.d;
      ca = t * P.a, cb = t * P.b, side = (P.d - z) / P.d;  // eq. 11.4, size(S) = 1 in (a, b) units
    }
  }
};

LightFrame rect_frame(const geom::Mesh& mesh, const ShadowLight& light) {
  LightFrame f;
  f.corner = light.origin, f.U = light.axes[0], f.V = light.axes[1], f.c = light_center(light);
  f.n = geom::normalized(geom::cross(f.U, f.V));
  if (!mesh.positions.empty()) {
    Vec3d g{0, 0, 0};
    for (const Vec3d& p : mesh.positions) g = geom::add(g, p);
    g = geom::scale(g, 1.0 / double(mesh.positions.size()));
    if (geom::dot(f.n, geom::sub(g, f.c)) < 0) f.n = geom::scale(f.n, -1);
  }
  f.uu = geom::dot(f.U, f.U), f.uv = geom::dot(f.U, f.V), f.vv = geom::dot(f.V, f.V);
  f.det = f.uu * f.vv - f.uv * f.uv;
  return f;
}

LightFrame sun_frame(const OcclusionSun& sun) {
  LightFrame f;
  f.sun = true;
  f.n = geom::normalized(sun.direction);
  f.e1 = geom::normalized(geom::any_perpendicular(f.n));
  f.e2 = geom::cross(f.n, f.e1);
  f.spread = 2 * std::tan(sun.angle_rad / 2);
  return f;
}

geom::Status check_common(const geom::Mesh& mesh, const ViewSamples& views, const OcclusionTextureOptions& o) {
  if (o.slices < 1 || o.slices > 64)
    return geom::Status(geom::Error::kInvalidArgument, "slices: " + std::to_string(o.slices) + " is not in [1, 64]");
  if (o.tex_res < 16 || o.tex_res > 4096)
    return geom::Status(geom::Error::kInvalidArgument,
                        "tex_res: " + std::to_string(o.tex_res) + " is not in [16, 4096]");
  const size_t npix = size_t(views.width) * size_t(views.height);
  if (views.triangle.size() != npix || views.point.size() != npix)
    return geom::Status(geom::Error::kInvalidArgument, "view samples: wrong size");
  for (const uint32_t t : views.triangle)
    if (t != kNoHit && t >= mesh.triangles.size())
      return geom::Status(geom::Error::kInvalidArgument, "view samples: not from this mesh (triangle out of range)");
  for (const geom::Tri& t : mesh.triangles)
    for (uint32_t v : t)
      if (v >= mesh.positions.size()) return geom::Status(geom::Error::kInvalidArgument, "triangle index out of range");
  return geom::Status::ok();
}

geom::Result<std::vector<float>> shade(const geom::Mesh& mesh, const ViewSamples& views, const LightFrame& frame,
                                       const OcclusionTextureOptions& options, OcclusionTextureStats* stats) {
  const geom::Progress* progress = options.progress;
  auto cancelled = [&] { return progress && progress->cancelled(); };
  const int K = options.slices, R = options.tex_res;
  OcclusionTextureStats st;
  st.slices = K, st.tex_res = R;

  std::vector<Abd> vx(mesh.positions.size());
  double z0 = 1e300, z1 = -1e300;
  for (size_t i = 0; i < vx.size(); ++i) {
    vx[i] = frame.to_abd(mesh.positions[i]);
    z0 = std::min(z0, vx[i].d), z1 = std::max(z1, vx[i].d);
  }
  if (vx.empty()) z0 = 0, z1 = 1;
  if (!frame.sun) z0 = std::max(z0, 0.0);  // nothing behind the light's plane casts
  if (!(z1 > z0)) z1 = z0 + 1e-9 * (1 + std::abs(z0));
  const double h = (z1 - z0) / K;
  auto plane = [&](int k) { return k == K ? z1 : z0 + k * h; };

  // Perspective: the COP at D behind the light, the frustum through the light window holding the vertices.
  double D = 0;
  if (options.projection == OcclusionProjection::kPerspective) {
    const double scale = std::max({z1, std::sqrt(frame.uu), std::sqrt(frame.vv)});
    D = 1e3 * scale;
    for (const Abd& p : vx) {
      const double m = std::max(std::abs(p.a), std::abs(p.b));
      if (p.d >= z0 && m > 0.5) D = std::min(D, p.d / (2 * m - 1));
    }
    D = std::max(D, 1e-3 * scale);
  }
  auto proj = [&](double d) { return D > 0 ? D / (D + d) : 1.0; };  // (a, b) -> (u, v) at depth d

  // Texture domain: square texels over the bounding box of the projected pieces in [z0, z1].
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  {
    std::vector<Abd> poly, tmp;
    for (const geom::Tri& tri : mesh.triangles) {
      poly = {vx[tri[0]], vx[tri[1]], vx[tri[2]]};
      clip(poly, z0, true, tmp);
      if (!poly.empty()) clip(poly, z1, false, tmp);
      for (const Abd& p : poly) {
        const double g = proj(p.d);
        u0 = std::min(u0, p.a * g), u1 = std::max(u1, p.a * g), v0 = std::min(v0, p.b * g), v1 = std::max(v1, p.b * g);
      }
    }
  }
  if (!(u1 >= u0)) u0 = v0 = 0, u1 = v1 = 1;
  const double side = std::max(u1 - u0, v1 - v0), pad = 1e-9 * (1 + side);
  u0 -= pad, v0 -= pad;
  const double texel = (side + 2 * pad) / R;
  st.depth_min = z0, st.depth_max = z1, st.texel = texel, st.cop_distance = D;
  const double max_kernel = (frame.sun ? (z1 - z0) * frame.spread : 1.0) / texel;
  const int levels = options.filter == OcclusionFilter::kSat ? 0 : box_filter_levels(R, max_kernel);
  st.levels = levels;

  // Slices: clip to the slab, project on its far plane, fill (texel coordinates).
  geom::Stopwatch clock;
  std::vector<uint8_t> tex(size_t(K) * R * R, 0);
  // Triangles per slab (a slab range grown by one on each side; the test below decides), in triangle order.
  std::vector<uint32_t> first(size_t(K) + 1, 0), list;
  {
    auto range = [&](const geom::Tri& tri, int& ka, int& kb) {
      const double dmin = std::min({vx[tri[0]].d, vx[tri[1]].d, vx[tri[2]].d});
      const double dmax = std::max({vx[tri[0]].d, vx[tri[1]].d, vx[tri[2]].d});
      ka = int(std::clamp(std::floor((dmin - z0) / h) - 1, 0.0, double(K - 1)));
      kb = int(std::clamp(std::floor((dmax - z0) / h) + 1, 0.0, double(K - 1)));
    };
    int ka, kb;
    for (const geom::Tri& tri : mesh.triangles) {
      range(tri, ka, kb);
      for (int k = ka; k <= kb; ++k) ++first[size_t(k) + 1];
    }
    for (int k = 0; k < K; ++k) first[size_t(k) + 1] += first[size_t(k)];
    list.resize(first[size_t(K)]);
    std::vector<uint32_t> at(first.begin(), first.end() - 1);
    for (uint32_t i = 0; i < mesh.triangles.size(); ++i) {
      range(mesh.triangles[i], ka, kb);
      for (int k = ka; k <= kb; ++k) list[at[size_t(k)]++] = i;
    }
  }
  std::atomic<uint64_t> pieces{0};
  tbb::parallel_for(0, K, [&](int k) {
    if (cancelled()) return;
    const double lo = plane(k), hi = plane(k + 1);
    std::vector<Abd> poly, tmp;
    uint64_t np = 0;
    uint8_t* t = tex.data() + size_t(k) * R * R;
    for (uint32_t e = first[size_t(k)]; e < first[size_t(k) + 1]; ++e) {
      const geom::Tri& tri = mesh.triangles[list[e]];
      const Abd &p = vx[tri[0]], &q = vx[tri[1]], &r = vx[tri[2]];
      const double dmin = std::min({p.d, q.d, r.d}), dmax = std::max({p.d, q.d, r.d});
      if (dmax < lo || dmin > hi || (k + 1 < K && dmin >= hi)) continue;
      poly = {p, q, r};
      if (dmin < lo) clip(poly, lo, true, tmp);
      if (dmax > hi) clip(poly, hi, false, tmp);
      if (poly.size() < 3) continue;
      for (Abd& v : poly) {
        const double g = proj(v.d);
        v.a = (v.a * g - u0) / texel, v.b = (v.b * g - v0) / texel;
      }
      ++np;
      fill(poly, R, t);
    }
    pieces += np;
  });
  if (cancelled()) return geom::Status(geom::Error::kCancelled, "occlusion textures cancelled");
  if (options.successor_projection)  // §1.4, fig. 11.7: slab k also on slab k+1's far plane (downwards: originals)
    for (int k = K - 1; k >= 1; --k) {
      uint8_t* t = tex.data() + size_t(k) * R * R;
      const uint8_t* s = tex.data() + size_t(k - 1) * R * R;
      for (size_t i = 0; i < size_t(R) * R; ++i) t[i] |= s[i];
    }
  // Per slab the bounding box of its covered texels [x0, x1) × [y0, y1): a kernel outside it sees o = 0.
  std::vector<std::array<int, 4>> cover(static_cast<size_t>(K));
  std::atomic<uint64_t> covered{0};
  tbb::parallel_for(0, K, [&](int k) {
    const uint8_t* t = tex.data() + size_t(k) * R * R;
    std::array<int, 4> bb{R, 0, R, 0};
    uint64_t nc = 0;
    for (int y = 0; y < R; ++y)
      for (int x = 0; x < R; ++x)
        if (t[size_t(y) * R + x]) {
          ++nc;
          bb = {std::min(bb[0], x), std::max(bb[1], x + 1), std::min(bb[2], y), std::max(bb[3], y + 1)};
        }
    cover[size_t(k)] = bb;
    covered += nc;
  });
  st.clipped_polygons = pieces, st.covered_texels = covered;
  st.ms_slices = clock.ms();
  if (progress) progress->report(0.3, "occlusion_textures");

  // Filters (§1.2), one per slab.
  clock = geom::Stopwatch();
  std::vector<BoxFilterTexture> filters(static_cast<size_t>(K));
  std::atomic<bool> failed{false};
  tbb::parallel_for(0, K, [&](int k) {
    auto f = build_box_filter(options.filter, R,
                              std::span<const uint8_t>(tex.data() + size_t(k) * R * R, size_t(R) * R), levels);
    if (!f) {
      failed = true;
      return;
    }
    filters[size_t(k)] = std::move(*f);
  });
  if (failed) return geom::Status(geom::Error::kInvalidArgument, "occlusion textures: filter build failed");
  st.bytes = tex.size();
  for (const BoxFilterTexture& f : filters) st.bytes += f.bytes();
  st.ms_filter = clock.ms();
  if (progress) progress->report(0.4, "occlusion_textures");

  // Per view sample: kernels (eq. 11.4), box filters, the self-shadowing fade, fusion. Slab by slab (one table
  // in cache at a time), each pixel's accumulator updated in slab order: the rule of fuse_occlusion, bit for bit.
  clock = geom::Stopwatch();
  const size_t npix = size_t(views.width) * size_t(views.height);
  const double eps = 1e-9 * (1 + std::abs(z0) + std::abs(z1));
  std::vector<Abd> pts(npix);
  std::vector<uint8_t> used(npix, 0);  // slabs whose far plane lies strictly between the light and P
  std::vector<double> acc(npix, options.fusion == OcclusionFusion::kProbabilistic ? 1.0 : 0.0);
  auto rows_of = [&](auto&& body) {
    tbb::parallel_for(tbb::blocked_range<int>(0, views.height), [&](const tbb::blocked_range<int>& rows) {
      if (cancelled()) return;
      for (int y = rows.begin(); y < rows.end(); ++y)
        for (size_t j = size_t(y) * views.width, e = j + size_t(views.width); j < e; ++j)
          if (views.triangle[j] != kNoHit) body(j);
    });
  };
  rows_of([&](size_t j) {
    pts[j] = frame.to_abd(views.point[j]);
    int n = 0;
    while (n < K && plane(n + 1) < pts[j].d - eps) ++n;
    used[j] = uint8_t(n);
  });
  std::atomic<uint64_t> lookups{0}, skipped{0};
  for (int k = 0; k < K && !cancelled(); ++k) {
    const double z = plane(k + 1), g = proj(z);
    const BoxFilterTexture& filter = filters[size_t(k)];
    const uint8_t* base = tex.data() + size_t(k) * R * R;
    const std::array<int, 4>& bb = cover[size_t(k)];
    std::atomic<uint64_t> nl{0}, ns{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, views.height), [&](const tbb::blocked_range<int>& rows) {
      uint64_t l = 0, sk = 0;
      for (int y = rows.begin(); y < rows.end(); ++y)
        for (size_t j = size_t(y) * views.width, e = j + size_t(views.width); j < e; ++j) {
          if (views.triangle[j] == kNoHit || used[j] <= k) continue;
          const Abd& P = pts[j];
          double ca, cb, s;
          frame.kernel(P, z, ca, cb, s);
          const double cx = (ca * g - u0) / texel, cy = (cb * g - v0) / texel, w = s * g / texel;
          // Outside the slab's covered box, grown by the filters' reach (mipmap: 3 kernels, 1.5 texels), o is 0.
          const double reach = 3 * w + 2;
          double o = 0;
          if (cx + reach <= bb[0] || cx - reach >= bb[1] || cy + reach <= bb[2] || cy - reach >= bb[3]) ++sk;
          else o = box_filter_mean(filter, base, cx, cy, w);
          ++l;
          if (k == used[j] - 1) o *= std::clamp((P.d - z) / h, 0.0, 1.0);  // fade the nearest slab in
          switch (options.fusion) {
            case OcclusionFusion::kProbabilistic: acc[j] *= 1 - o; break;  // eq. 11.5
            case OcclusionFusion::kSum: acc[j] += o; break;
            case OcclusionFusion::kMax: acc[j] = std::max(acc[j], o); break;
          }
        }
      nl += l, ns += sk;
    });
    lookups += nl, skipped += ns;
  }
  std::vector<float> out(npix, std::numeric_limits<float>::quiet_NaN());
  rows_of([&](size_t j) {
    double vis = options.fusion == OcclusionFusion::kProbabilistic ? acc[j]
                 : options.fusion == OcclusionFusion::kSum         ? std::max(0.0, 1 - acc[j])
                                                                   : 1 - acc[j];
    if (options.receiver_plane) {  // SPEC's rule: light behind the receiver's plane, away from the eye, is hidden
      const geom::Tri& t = mesh.triangles[views.triangle[j]];
      const Vec3d &p0 = mesh.positions[t[0]], &p1 = mesh.positions[t[1]], &p2 = mesh.positions[t[2]];
      Vec3d m = geom::cross(geom::sub(p1, p0), geom::sub(p2, p0));
      if (geom::dot(m, geom::sub(views.eye, p0)) < 0) m = geom::scale(m, -1);
      vis *= frame.front_fraction(views.point[j], m);
    }
    out[j] = float(vis);
  });
  if (cancelled()) return geom::Status(geom::Error::kCancelled, "occlusion textures cancelled");
  st.lookups = lookups, st.empty_lookups = skipped;
  st.ms_shade = clock.ms();
  if (progress) progress->report(1.0, "occlusion_textures");
  if (stats) *stats = st;
  return out;
}

}  // namespace

geom::Result<std::vector<float>> occlusion_texture_visibility(const geom::Mesh& mesh, const ViewSamples& views,
                                                              const ShadowLight& light,
                                                              const OcclusionTextureOptions& options,
                                                              OcclusionTextureStats* stats) {
  if (light.kind != ShadowLightKind::kRect)
    return geom::Status(geom::Error::kInvalidArgument,
                        std::string("occlusion textures need a rect light, not a ") + to_string(light.kind) + " light");
  VISCELL_RETURN_IF_ERROR(validate_shadow_light(light));
  VISCELL_RETURN_IF_ERROR(check_common(mesh, views, options));
  return shade(mesh, views, rect_frame(mesh, light), options, stats);
}

geom::Result<std::vector<float>> occlusion_texture_visibility(const geom::Mesh& mesh, const ViewSamples& views,
                                                              const OcclusionSun& sun,
                                                              const OcclusionTextureOptions& options,
                                                              OcclusionTextureStats* stats) {
  const Vec3d& d = sun.direction;
  if (!(std::isfinite(d[0]) && std::isfinite(d[1]) && std::isfinite(d[2])) || !(geom::dot(d, d) > 0))
    return geom::Status(geom::Error::kInvalidArgument, "sun direction must be finite and non-zero");
  if (!(sun.angle_rad > 0 && sun.angle_rad < geom::kPi / 2))
    return geom::Status(geom::Error::kInvalidArgument, "sun angle must be in (0, 90) degrees");
  if (options.projection != OcclusionProjection::kOrthographic)
    return geom::Status(geom::Error::kInvalidArgument,
                        "a distant light has no centre of projection: its slicing is orthographic");
  VISCELL_RETURN_IF_ERROR(check_common(mesh, views, options));
  return shade(mesh, views, sun_frame(sun), options, stats);
}

}  // namespace vis
