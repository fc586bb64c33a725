// Textures of a billboard cloud: texel sizes from the viewcell, charts
// rasterized from the faces projected on each billboard, shelf packing into
// atlas pages (see geom/billboard_texture.h).
// Based on: thesis ch. 5 §4 (texture resolution from the same analysis) and
// §5.1; Décoret, Durand, Sillion, Dorsey 2003 §5 (textures of the planes).

#include "geom/billboard_texture.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "geom/stopwatch.h"
#include "internal/convex_distance.h"

namespace geom {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The polygon distances of the texel rule (internal/convex_distance.h, shared with the simplification proof).
double point_polygon_distance(const Vec3d& p, const std::vector<Vec3d>& poly) {
  return detail::point_polygon_distance(p, poly, detail::newell_normal(poly));
}

double polygon_polygon_distance(const std::vector<Vec3d>& a, const std::vector<Vec3d>& b) {
  return detail::polygon_distance(a, detail::newell_normal(a), b, detail::newell_normal(b));
}

// A viewpoint of the viewcell near `c` (the side a billboard is seen from): the nearest point, the
// foot of c on the nearest plane, or the nearest polygon centroid.
bool reference_viewpoint(const Viewcell3& cell, const Vec3d& c, Vec3d& ref) {
  double best = kInf;
  auto offer = [&](const Vec3d& v) {
    const double d = dist(v, c);
    if (d < best) best = d, ref = v;
  };
  for (const Vec3d& p : cell.points) offer(p);
  for (const auto& pl : cell.planes) {
    const double l = norm(pl.normal);
    if (!(l > 0)) continue;
    const Vec3d u = scale(pl.normal, 1 / l);
    offer(axpy(c, -dot(sub(c, pl.point), u), u));
  }
  for (const auto& poly : cell.polygons) {
    Vec3d m{0, 0, 0};
    for (const Vec3d& v : poly) m = axpy(m, 1.0 / double(poly.size()), v);
    offer(m);
  }
  return best < kInf;
}

// Bilinear sample (repeat) of `img` at uv (bottom-left origin), RGBA in [0, 1].
std::array<double, 4> sample_bilinear(const RgbaImage& img, const Vec2d& uv) {
  const double x = uv[0] * img.width - 0.5, y = (1 - uv[1]) * img.height - 0.5;
  if (!std::isfinite(x) || !std::isfinite(y)) return {1, 1, 1, 1};
  const double fx = std::floor(x), fy = std::floor(y);
  const double ax = x - fx, ay = y - fy;
  auto wrap = [](double v, int n) {
    const double m = std::fmod(v, double(n));
    return int(m < 0 ? m + n : m) % n;
  };
  const int x0 = wrap(fx, img.width), x1 = (x0 + 1) % img.width;
  const int y0 = wrap(fy, img.height), y1 = (y0 + 1) % img.height;
  std::array<double, 4> out{};
  for (int k = 0; k < 4; ++k) {
    auto at = [&](int px, int py) { return img.rgba[4 * (size_t(py) * size_t(img.width) + size_t(px)) + size_t(k)]; };
    const double top = (1 - ax) * at(x0, y0) + ax * at(x1, y0);
    const double bot = (1 - ax) * at(x0, y1) + ax * at(x1, y1);
    out[size_t(k)] = ((1 - ay) * top + ay * bot) / 255.0;
  }
  return out;
}

uint8_t to_byte(double v) { return uint8_t(std::floor(std::clamp(v, 0.0, 1.0) * 255.0 + 0.5)); }

// One chart before packing: its texels with a gutter border, and its frame.
struct ChartImage {
  int w = 0, h = 0, g = 0;    // inner size and gutter
  std::vector<uint8_t> rgba;  // (w + 2g) × (h + 2g), row 0 at the top
};

}  // namespace

double distance_to_viewcell(const std::vector<Vec3d>& poly, const Viewcell3& cell) {
  double best = kInf;
  for (const Vec3d& p : cell.points) best = std::min(best, point_polygon_distance(p, poly));
  for (const auto& pl : cell.planes) {
    const double l = norm(pl.normal);
    if (!(l > 0)) continue;
    double lo = kInf, hi = -kInf;
    for (const Vec3d& v : poly) {
      const double s = dot(sub(v, pl.point), pl.normal) / l;
      lo = std::min(lo, s), hi = std::max(hi, s);
    }
    // A half-space holds the side its normal points to; a convex polygon outside is nearest at a vertex.
    const double d =
        pl.halfspace ? std::max(0.0, -hi) : (lo <= 0 && hi >= 0 ? 0.0 : std::min(std::fabs(lo), std::fabs(hi)));
    best = std::min(best, d);
  }
  for (const auto& vp : cell.polygons) best = std::min(best, polygon_polygon_distance(poly, vp));
  return best;
}

std::array<double, 4> billboard_face_colour(const Mesh& mesh, size_t f, const std::array<double, 3>& b,
                                            const BillboardTextureOptions& o) {
  const Tri& t = mesh.triangles[f];
  std::array<double, 4> c{1, 1, 1, 1};
  const int32_t mat = mesh.triangle_materials.empty() ? -1 : mesh.triangle_materials[f];
  if (mat >= 0 && size_t(mat) < mesh.materials.size())
    for (int k = 0; k < 4; ++k) c[size_t(k)] = mesh.materials[size_t(mat)].base_color[size_t(k)];
  if (mesh.colors.size() == mesh.positions.size())
    for (int k = 0; k < 4; ++k) {
      double s = 0;
      for (int v = 0; v < 3; ++v) s += b[size_t(v)] * mesh.colors[t[size_t(v)]][size_t(k)];
      c[size_t(k)] *= s;
    }
  if (mat >= 0 && size_t(mat) < o.material_textures.size() && o.material_textures[size_t(mat)] &&
      o.material_textures[size_t(mat)]->width > 0 && o.material_textures[size_t(mat)]->height > 0) {
    const bool corner = mesh.corner_uvs.size() == 3 * mesh.triangles.size();
    if (corner || mesh.uvs.size() == mesh.positions.size()) {
      Vec2d uv{0, 0};
      for (int v = 0; v < 3; ++v) {
        const Vec2d& x = corner ? mesh.corner_uvs[3 * f + size_t(v)] : mesh.uvs[t[size_t(v)]];
        uv = add(uv, scale(x, b[size_t(v)]));
      }
      const auto s = sample_bilinear(*o.material_textures[size_t(mat)], uv);
      for (int k = 0; k < 4; ++k) c[size_t(k)] *= s[size_t(k)];
    }
  }
  if (norm(o.light) > 0) {
    Vec3d n{0, 0, 0};
    const bool corner = mesh.corner_normals.size() == 3 * mesh.triangles.size();
    if (corner || mesh.normals.size() == mesh.positions.size())
      for (int v = 0; v < 3; ++v)
        n = axpy(n, b[size_t(v)], corner ? mesh.corner_normals[3 * f + size_t(v)] : mesh.normals[t[size_t(v)]]);
    if (!(norm(n) > 0))
      n = cross(sub(mesh.positions[t[1]], mesh.positions[t[0]]), sub(mesh.positions[t[2]], mesh.positions[t[0]]));
    const double ln = norm(n) > 0 ? std::fabs(dot(normalized(n), normalized(o.light))) : 1.0;
    const double shade = o.ambient + (1 - o.ambient) * ln;
    for (int k = 0; k < 3; ++k) c[size_t(k)] *= shade;
  }
  return c;
}

Result<BillboardAtlas> billboard_atlas(const Mesh& mesh, const BillboardCloud& cloud, const Viewcell3& cell,
                                       const BillboardTextureOptions& o, BillboardTextureStats* stats) {
  BillboardTextureStats local;
  BillboardTextureStats& st = stats ? *stats : local;
  st = {};
  if (!(o.texel_size >= 0 && std::isfinite(o.texel_size)))
    return Status(Error::kInvalidArgument, "the texel size must be >= 0");
  if (!(o.texel_angle > 0 && o.texel_angle < kPi / 2))
    return Status(Error::kInvalidArgument, "the texel angle must lie in (0°, 90°)");
  if (o.max_page_side < 16 || o.max_page_side > 16384)
    return Status(Error::kInvalidArgument, "the page side must lie in [16, 16384]");
  if (o.gutter < 0 || o.gutter > 16) return Status(Error::kInvalidArgument, "the gutter must lie in [0, 16]");
  if (o.max_texels < 256) return Status(Error::kInvalidArgument, "the texel cap must be at least 256");
  if (!(o.ambient >= 0 && o.ambient <= 1)) return Status(Error::kInvalidArgument, "ambient must lie in [0, 1]");
  if (cloud.face_billboard.size() != mesh.triangles.size())
    return Status(Error::kInvalidArgument, "the billboard cloud was not made from this mesh");
  Stopwatch clock;
  const size_t nb = cloud.billboards.size();
  const int g = o.gutter, side = o.max_page_side - 2 * g;
  BillboardAtlas atlas;
  atlas.charts.resize(nb);

  // Texel sizes: the requested one per billboard, then at least what fits a page, then the cap.
  std::vector<double> want(nb), len_u(nb), len_v(nb);
  for (size_t i = 0; i < nb; ++i) {
    const Billboard& b = cloud.billboards[i];
    BillboardChart& ch = atlas.charts[i];
    len_u[i] = dist(b.quad[1], b.quad[0]);
    len_v[i] = dist(b.quad[3], b.quad[0]);
    const std::vector<Vec3d> quad(b.quad.begin(), b.quad.end());
    ch.view_distance = cell.empty() ? kInf : distance_to_viewcell(quad, cell);
    if (o.texel_size > 0) want[i] = o.texel_size;
    else if (!cell.empty()) want[i] = 2 * ch.view_distance * std::tan(o.texel_angle / 2);
    else want[i] = o.epsilon_abs / 2;
    want[i] = std::max(want[i], std::max(len_u[i], len_v[i]) / side);
    // The side it is seen from: toward a viewpoint near it, else the faces' own normal.
    ch.view_normal = b.normal;
    Vec3d c{0, 0, 0}, ref{0, 0, 0};
    for (const Vec3d& q : b.quad) c = axpy(c, 0.25, q);
    if (!cell.empty() && reference_viewpoint(cell, c, ref)) {
      const double s = dot(sub(ref, c), b.normal);
      if (std::fabs(s) > 1e-12 * (1 + norm(sub(ref, c)))) ch.view_normal = scale(b.normal, s < 0 ? -1 : 1);
    }
  }
  auto chart_size = [&](size_t i, double t, int& w, int& h) {
    w = t > 0 ? std::max(1, int(std::ceil(len_u[i] / t - 1e-9))) : 1;
    h = t > 0 ? std::max(1, int(std::ceil(len_v[i] / t - 1e-9))) : 1;
    w = std::min(w, side), h = std::min(h, side);
  };
  auto total_at = [&](double s) {
    uint64_t sum = 0;
    for (size_t i = 0; i < nb; ++i) {
      int w, h;
      chart_size(i, want[i] * s, w, h);
      sum += uint64_t(w) * uint64_t(h);
    }
    return sum;
  };
  // Every chart keeps at least one texel: below that the cap cannot be met at any scale.
  if (uint64_t(nb) > o.max_texels)
    return Status(Error::kResourceLimit, std::to_string(nb) + " billboards need at least " + std::to_string(nb) +
                                             " texels; the texel cap (--max-texels) is " +
                                             std::to_string(o.max_texels));
  double s = 1;
  if (uint64_t t = total_at(1); t > o.max_texels) {
    s = std::sqrt(double(t) / double(o.max_texels));
    while (total_at(s) > o.max_texels) s *= 1.02;
    st.texel_scale = s;
  }
  st.texel_min = kInf;
  for (size_t i = 0; i < nb; ++i) {
    BillboardChart& ch = atlas.charts[i];
    chart_size(i, want[i] * s, ch.width, ch.height);
    // A degenerate rectangle (its faces project to a segment or a point) keeps a unit texel: no division by 0.
    ch.texel_u = len_u[i] > 0 ? len_u[i] / ch.width : 1.0;
    ch.texel_v = len_v[i] > 0 ? len_v[i] / ch.height : 1.0;
    st.chart_texels += uint64_t(ch.width) * uint64_t(ch.height);
    st.texel_min = std::min(st.texel_min, std::max(ch.texel_u, ch.texel_v));
    st.texel_max = std::max(st.texel_max, std::max(ch.texel_u, ch.texel_v));
  }
  if (nb == 0) st.texel_min = 0;

  // Rasterize each chart (one task per billboard: the result does not depend on threads).
  std::vector<ChartImage> images(nb);
  std::vector<size_t> textured(nb, 0);
  tbb::parallel_for(size_t(0), nb, [&](size_t i) {
    if (o.progress && o.progress->cancelled()) return;
    const Billboard& b = cloud.billboards[i];
    const BillboardChart& ch = atlas.charts[i];
    ChartImage& im = images[i];
    im.w = ch.width, im.h = ch.height, im.g = g;
    const int W = im.w + 2 * g, H = im.h + 2 * g;
    im.rgba.assign(size_t(W) * size_t(H) * 4, 0);
    const Vec3d eu = sub(b.quad[1], b.quad[0]), ev = sub(b.quad[3], b.quad[0]);
    const Vec3d uu = len_u[i] > 0 ? scale(eu, 1 / len_u[i]) : any_perpendicular(b.normal);
    const Vec3d vv = len_v[i] > 0 ? scale(ev, 1 / len_v[i]) : cross(b.normal, uu);
    std::vector<double> depth(size_t(im.w) * size_t(im.h), -kInf);
    std::vector<std::array<double, 4>> colour(depth.size(), std::array<double, 4>{0, 0, 0, 0});
    for (uint32_t f : b.faces) {
      const Tri& t = mesh.triangles[f];
      const int32_t mat = mesh.triangle_materials.empty() ? -1 : mesh.triangle_materials[f];
      const bool has_texture = mat >= 0 && size_t(mat) < o.material_textures.size() && o.material_textures[size_t(mat)];
      // Texel-index coordinates of the projected vertices: texel (i, j)'s centre is at (i, j).
      std::array<Vec2d, 3> a;
      std::array<double, 3> h;
      for (int k = 0; k < 3; ++k) {
        const Vec3d& x = mesh.positions[t[size_t(k)]];
        const Vec3d p = sub(project_on_billboard(b, x), b.quad[0]);
        a[size_t(k)] = {dot(p, uu) / ch.texel_u - 0.5, dot(p, vv) / ch.texel_v - 0.5};
        h[size_t(k)] = dot(x, ch.view_normal);
      }
      const double area = cross(sub(a[1], a[0]), sub(a[2], a[0]));
      if (!(std::fabs(area) > 0)) continue;  // seen edge-on: covers no texel
      const double sg = area > 0 ? 1 : -1;
      const int i0 = std::max(0, int(std::ceil(std::min({a[0][0], a[1][0], a[2][0]}))));
      const int i1 = std::min(im.w - 1, int(std::floor(std::max({a[0][0], a[1][0], a[2][0]}))));
      const int j0 = std::max(0, int(std::ceil(std::min({a[0][1], a[1][1], a[2][1]}))));
      const int j1 = std::min(im.h - 1, int(std::floor(std::max({a[0][1], a[1][1], a[2][1]}))));
      bool sampled = false;
      for (int j = j0; j <= j1; ++j)
        for (int ii = i0; ii <= i1; ++ii) {
          const Vec2d q{double(ii), double(j)};
          const double w0 = sg * cross(sub(a[2], a[1]), sub(q, a[1]));
          const double w1 = sg * cross(sub(a[0], a[2]), sub(q, a[2]));
          const double w2 = sg * cross(sub(a[1], a[0]), sub(q, a[0]));
          if (w0 < 0 || w1 < 0 || w2 < 0) continue;
          const double sum = w0 + w1 + w2;
          const std::array<double, 3> bary{w0 / sum, w1 / sum, w2 / sum};
          const double d = bary[0] * h[0] + bary[1] * h[1] + bary[2] * h[2];
          const size_t q_idx = size_t(j) * size_t(im.w) + size_t(ii);
          if (!(d > depth[q_idx])) continue;  // ties: the first face in the billboard's order
          const auto c = billboard_face_colour(mesh, f, bary, o);
          sampled = true;
          if (c[3] < 0.5) continue;  // the texture's alpha test: what lies behind shows
          depth[q_idx] = d;
          colour[q_idx] = c;
        }
      if (sampled && has_texture) ++textured[i];
    }
    // Covered texels into the image (row 0 at the top: texel row j sits at image row g + h − 1 − j),
    // then the dilation of their colours into the uncovered texels and the gutter (alpha stays 0).
    std::vector<char> filled(size_t(W) * size_t(H), 0);
    for (int j = 0; j < im.h; ++j)
      for (int ii = 0; ii < im.w; ++ii) {
        const size_t q = size_t(j) * size_t(im.w) + size_t(ii);
        if (depth[q] == -kInf) continue;
        const size_t p = size_t(g + im.h - 1 - j) * size_t(W) + size_t(g + ii);
        for (int k = 0; k < 3; ++k) im.rgba[4 * p + size_t(k)] = to_byte(colour[q][size_t(k)]);
        im.rgba[4 * p + 3] = 255;
        filled[p] = 1;
      }
    for (int round = 0; round < std::max(1, g); ++round) {
      std::vector<char> next = filled;
      std::vector<uint8_t> px = im.rgba;
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
          const size_t p = size_t(y) * size_t(W) + size_t(x);
          if (filled[p]) continue;
          int sum[3] = {0, 0, 0}, n = 0;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const int X = x + dx, Y = y + dy;
              if (X < 0 || Y < 0 || X >= W || Y >= H) continue;
              const size_t r = size_t(Y) * size_t(W) + size_t(X);
              if (!filled[r]) continue;
              for (int k = 0; k < 3; ++k) sum[k] += im.rgba[4 * r + size_t(k)];
              ++n;
            }
          if (!n) continue;
          for (int k = 0; k < 3; ++k) px[4 * p + size_t(k)] = uint8_t((sum[k] + n / 2) / n);
          next[p] = 1;
        }
      im.rgba = std::move(px);
      filled = std::move(next);
    }
    atlas.charts[i].covered = uint64_t(std::count_if(depth.begin(), depth.end(), [](double d) { return d != -kInf; }));
  });
  if (o.progress && o.progress->cancelled()) return Status(Error::kCancelled, "billboard textures cancelled");

  // Shelf packing: by decreasing height (then index), rows of pages max_page_side wide.
  std::vector<size_t> order(nb);
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return atlas.charts[a].height > atlas.charts[b].height; });
  std::vector<int> page_height;
  int page = 0, x = 0, y = 0, shelf = 0;
  page_height.push_back(0);
  for (size_t i : order) {
    BillboardChart& ch = atlas.charts[i];
    const int w = ch.width + 2 * g, h = ch.height + 2 * g;
    if (x + w > o.max_page_side) x = 0, y += shelf, shelf = 0;
    if (y + h > o.max_page_side) ++page, x = 0, y = 0, shelf = 0, page_height.push_back(0);
    ch.page = page, ch.x = x + g, ch.y = y + g;
    x += w;
    shelf = std::max(shelf, h);
    page_height[size_t(page)] = std::max(page_height[size_t(page)], y + h);
  }
  atlas.pages.resize(page_height.size());
  for (size_t p = 0; p < atlas.pages.size(); ++p) {
    RgbaImage& im = atlas.pages[p];
    int wmax = 0;
    for (const BillboardChart& ch : atlas.charts)
      if (size_t(ch.page) == p) wmax = std::max(wmax, ch.x + ch.width + g);
    im.width = std::max(4, std::min(o.max_page_side, (wmax + 3) / 4 * 4));
    im.height = std::max(4, (page_height[p] + 3) / 4 * 4);
    im.rgba.assign(size_t(im.width) * size_t(im.height) * 4, 0);
    st.page_texels += uint64_t(im.width) * uint64_t(im.height);
  }
  for (size_t i = 0; i < nb; ++i) {
    const BillboardChart& ch = atlas.charts[i];
    const ChartImage& ci = images[i];
    RgbaImage& im = atlas.pages[size_t(ch.page)];
    const int W = ci.w + 2 * g;
    for (int r = 0; r < ci.h + 2 * g; ++r)
      std::copy_n(&ci.rgba[size_t(r) * size_t(W) * 4], size_t(W) * 4,
                  &im.rgba[4 * (size_t(ch.y - g + r) * size_t(im.width) + size_t(ch.x - g))]);
    st.covered_texels += ch.covered;
    st.textured_faces += textured[i];
  }
  st.bytes = 4 * st.page_texels;
  st.raster_ms = clock.ms();
  return atlas;
}

}  // namespace geom
