// Side-by-side renders of a mesh and its billboard cloud (bbc_render.h):
// vis::setup_triangle coverage, attributes from the pixel ray's hit on the
// triangle's plane (perspective-correct), a depth buffer of view depths.
#include "bbc_render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geom/vec.h"
#include "vis/grid.h"
#include "vis/perspective_camera.h"
#include "vis/raster.h"

namespace cli {

RenderView view_of_box(const geom::Vec3d& eye, const geom::Vec3d& lo, const geom::Vec3d& hi, const geom::Vec3d& up,
                       int width, int height) {
  RenderView v;
  v.eye = eye;
  v.target = geom::midpoint(lo, hi);
  v.up = up;
  v.width = width, v.height = height;
  const double r = 0.5 * geom::dist(lo, hi), d = geom::dist(eye, v.target);
  // The sphere fills the shorter side, with a margin.
  const double half = d > r ? std::asin(r / d) * 1.1 : geom::kPi / 4;
  double fov = 2 * half;
  if (width < height) fov = 2 * std::atan(std::tan(half) * double(height) / double(width));
  v.fov_deg = std::clamp(geom::rad_to_deg(fov), 0.01, 120.0);
  return v;
}

vis::PngImage render_mesh(const geom::Mesh& mesh, const geom::BillboardTextureOptions& colour, size_t unlit_below,
                          const RenderView& view) {
  vis::GridSpec g;
  g.perspective = true;
  g.eye = view.eye, g.target = view.target, g.up = view.up, g.fov_deg = view.fov_deg;
  g.res = {view.width, view.height, 1};
  const double d = std::max(geom::dist(view.eye, view.target), 1e-9);
  g.near = d * 1e-6, g.far = d * 1e6;
  const vis::PerspectiveCamera cam(g);
  const size_t np = size_t(view.width) * size_t(view.height);
  std::vector<double> depth(np, std::numeric_limits<double>::infinity());
  vis::PngImage im;
  im.width = view.width, im.height = view.height, im.channels = 3;
  im.pixels.assign(np * 3, 0);
  for (size_t p = 0; p < np; ++p) im.pixels[3 * p] = 0.85f, im.pixels[3 * p + 1] = 0.89f, im.pixels[3 * p + 2] = 0.94f;
  geom::BillboardTextureOptions unlit = colour;
  unlit.light = {0, 0, 0};
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const geom::Tri& t = mesh.triangles[f];
    std::array<geom::Vec3d, 3> c;
    for (int k = 0; k < 3; ++k) c[size_t(k)] = cam.f.to_camera(mesh.positions[t[size_t(k)]]);
    const geom::Vec3d n = geom::cross(geom::sub(c[1], c[0]), geom::sub(c[2], c[0]));
    const double n2 = geom::dot(n, n);
    if (!(n2 > 0)) continue;
    std::array<std::array<geom::Vec3d, 3>, 2> tris;
    const int nt = vis::clip_and_project(cam, c, tris);
    for (int q = 0; q < nt; ++q) {
      vis::TriangleSetup s;
      if (vis::setup_triangle(tris[size_t(q)], s) != vis::SetupResult::kOk) continue;
      vis::for_each_covered_pixel(s, 0, view.width - 1, 0, view.height - 1, [&](int x, int y) {
        // The pixel ray's point on the triangle's plane, and its barycentric coordinates.
        const geom::Vec3d r = cam.ray(x, y);
        const double den = geom::dot(n, r);
        if (den == 0) return;
        const double tt = geom::dot(n, c[0]) / den;
        if (!(tt > 0)) return;
        const size_t p = size_t(y) * size_t(view.width) + size_t(x);
        if (!(tt < depth[p])) return;
        const geom::Vec3d P = geom::scale(r, tt);
        std::array<double, 3> b;
        for (int k = 0; k < 3; ++k)
          b[size_t(k)] =
              geom::dot(n, geom::cross(geom::sub(c[size_t((k + 1) % 3)], P), geom::sub(c[size_t((k + 2) % 3)], P))) /
              n2;
        const auto col = geom::billboard_face_colour(mesh, f, b, f < unlit_below ? unlit : colour);
        if (col[3] < 0.5) return;
        depth[p] = tt;
        for (int k = 0; k < 3; ++k) im.pixels[3 * p + size_t(k)] = float(std::clamp(col[size_t(k)], 0.0, 1.0));
      });
    }
  }
  if (view.mark) {
    const geom::Vec3d m = cam.f.to_camera(view.marker);
    if (m[2] > 0) {
      const geom::Vec3d s = cam.project(m);
      const int cx = int(std::floor(s[0])), cy = int(std::floor(s[1]));
      for (int k = -6; k <= 6; ++k)
        for (int w = -1; w <= 1; ++w)
          for (const auto& [x, y] : {std::pair{cx + k, cy + w}, std::pair{cx + w, cy + k}}) {
            if (x < 0 || y < 0 || x >= view.width || y >= view.height || std::abs(k) < 2) continue;
            const size_t p = size_t(y) * size_t(view.width) + size_t(x);
            im.pixels[3 * p] = 0.9f, im.pixels[3 * p + 1] = 0.05f, im.pixels[3 * p + 2] = 0.05f;
          }
    }
  }
  return im;
}

vis::PngImage side_by_side(const vis::PngImage& a, const vis::PngImage& b) {
  vis::PngImage o;
  o.channels = 3;
  o.width = a.width + 4 + b.width;
  o.height = std::max(a.height, b.height);
  o.pixels.assign(size_t(o.width) * size_t(o.height) * 3, 1.f);
  auto blit = [&](const vis::PngImage& s, int x0) {
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x)
        for (int k = 0; k < 3; ++k)
          o.pixels[(size_t(y) * size_t(o.width) + size_t(x0 + x)) * 3 + size_t(k)] =
              s.pixels[(size_t(y) * size_t(s.width) + size_t(x)) * 3 + size_t(k)];
  };
  blit(a, 0);
  blit(b, a.width + 4);
  return o;
}

}  // namespace cli
