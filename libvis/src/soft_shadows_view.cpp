// View samples of the soft-shadow pipeline: the first surface hit of every
// pixel's centre ray, by a depth buffer over the triangles with exact
// coverage (orient3d of the ray's line against each edge).
// Based on: thesis ch. 13 §2 ("the scene is rendered from the eye into a view
// texture to find points (view-samples) for which shadow computations are
// needed"); SPEC.md "Shadows seen from a camera".
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "geom/predicates.h"
#include "geom/vec.h"
#include "vis/grid.h"
#include "vis/perspective_camera.h"
#include "vis/soft_shadows.h"

namespace vis {
namespace {

constexpr int kBandRows = 8;  // rows per parallel band (results do not depend on it)

GridSpec camera_grid(const ShadowCamera& c) {
  GridSpec g;
  g.perspective = true;
  g.eye = c.eye;
  g.target = c.target;
  g.up = c.up;
  g.fov_deg = c.fov_deg;
  g.res = {c.width, c.height, 1};
  g.near = 1;
  g.far = 2;
  return g;
}

}  // namespace

size_t ViewSamples::hits() const {
  return size_t(std::count_if(triangle.begin(), triangle.end(), [](uint32_t t) { return t != kNoHit; }));
}

geom::Status validate_camera(const ShadowCamera& c) {
  if (c.width < 1 || c.height < 1 || c.width > (1 << 15) || c.height > (1 << 15))
    return geom::Status(geom::Error::kInvalidArgument, "camera resolution must be in [1, 32768] x [1, 32768], got " +
                                                           std::to_string(c.width) + " x " + std::to_string(c.height));
  return validate_grid(camera_grid(c));
}

geom::Result<ViewSamples> compute_view_samples(const geom::Mesh& mesh, const ShadowCamera& camera,
                                               const geom::Progress* progress, ViewSampleStats* stats) {
  VISCELL_RETURN_IF_ERROR(validate_camera(camera));
  const size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
  for (const geom::Vec3d& p : mesh.positions)
    if (!geom::is_finite(p)) return geom::Status(geom::Error::kInvalidArgument, "a vertex is not finite");
  for (const auto& t : mesh.triangles)
    for (uint32_t v : t)
      if (v >= nv) return geom::Status(geom::Error::kInvalidArgument, "a triangle index is out of range");
  if (nt >= size_t(kNoHit)) return geom::Status(geom::Error::kInvalidArgument, "too many triangles");

  const GridSpec grid = camera_grid(camera);
  const PerspectiveCamera cam(grid);
  const PerspectiveFrame& f = cam.f;
  const int W = camera.width, H = camera.height;
  const geom::Vec3d eye = camera.eye;

  // Per triangle: its pixel box (inclusive; empty when x0 > x1), or culled.
  struct Box {
    int x0 = 1, x1 = 0, y0 = 1, y1 = 0;
  };
  std::vector<Box> boxes(nt);
  std::vector<uint8_t> kind(nt, 0);  // 0 culled outside, 1 degenerate/edge-on, 2 box, 3 crossing the eye plane
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nt), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t t = r.begin(); t != r.end(); ++t) {
      const auto& tri = mesh.triangles[t];
      const geom::Vec3d &a = mesh.positions[tri[0]], &b = mesh.positions[tri[1]], &c = mesh.positions[tri[2]];
      if (geom::collinear(a, b, c) || geom::orient3d(a, b, c, eye) == 0) {
        kind[t] = 1;
        continue;
      }
      const geom::Vec3d cc[3] = {f.to_camera(a), f.to_camera(b), f.to_camera(c)};
      if (cc[0][2] <= 0 && cc[1][2] <= 0 && cc[2][2] <= 0) continue;  // behind the eye (the ray needs t > 0)
      Box bx;
      if (cc[0][2] <= 0 || cc[1][2] <= 0 || cc[2][2] <= 0) {
        bx = {0, W - 1, 0, H - 1};
        kind[t] = 3;
      } else {
        double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
        for (const geom::Vec3d& v : cc) {
          const geom::Vec3d q = cam.project(v);
          x0 = std::min(x0, q[0]), x1 = std::max(x1, q[0]), y0 = std::min(y0, q[1]), y1 = std::max(y1, q[1]);
        }
        // Pixel x's centre is at x + 0.5; one pixel of margin above the rounding.
        auto lo = [](double v, int n) { return int(std::clamp(std::floor(v - 1.5), -1.0, double(n))); };
        auto hi = [](double v, int n) { return int(std::clamp(std::ceil(v + 0.5), -1.0, double(n))); };
        bx = {std::max(0, lo(x0, W)), std::min(W - 1, hi(x1, W)), std::max(0, lo(y0, H)), std::min(H - 1, hi(y1, H))};
        kind[t] = bx.x0 <= bx.x1 && bx.y0 <= bx.y1 ? 2 : 0;
      }
      boxes[t] = bx;
    }
  });
  // Bin the triangles by band of rows (in triangle order within a band).
  const int bands = (H + kBandRows - 1) / kBandRows;
  std::vector<std::vector<uint32_t>> band_tris(static_cast<size_t>(bands));
  ViewSampleStats st;
  st.triangles = nt;
  for (size_t t = 0; t < nt; ++t) {
    if (kind[t] == 1) ++st.culled_degenerate;
    if (kind[t] == 0) ++st.culled_outside;
    if (kind[t] == 3) ++st.crossing_eye_plane;
    if (kind[t] < 2) continue;
    for (int b = boxes[t].y0 / kBandRows; b <= boxes[t].y1 / kBandRows; ++b)
      band_tris[size_t(b)].push_back(uint32_t(t));
  }

  ViewSamples out;
  out.width = W;
  out.height = H;
  out.eye = eye;
  out.triangle.assign(size_t(W) * size_t(H), kNoHit);
  out.point.assign(size_t(W) * size_t(H), geom::Vec3d{0, 0, 0});
  std::vector<double> depth(size_t(W) * size_t(H), INFINITY);
  std::vector<uint64_t> band_tests(size_t(bands), 0);
  // Directions and second points of the pixel rays, computed once.
  tbb::parallel_for(0, bands, [&](int b) {
    if (progress && progress->cancelled()) return;
    const int y0 = b * kBandRows, y1 = std::min(H, y0 + kBandRows) - 1;
    uint64_t tests = 0;
    std::vector<geom::Vec3d> dir(size_t(W) * size_t(y1 - y0 + 1)), e1(dir.size());
    for (int y = y0; y <= y1; ++y)
      for (int x = 0; x < W; ++x) {
        const geom::Vec3d q = cam.ray(x, y);
        const size_t k = size_t(y - y0) * size_t(W) + size_t(x);
        dir[k] = f.to_world_dir(q[0], q[1], q[2]);
        e1[k] = geom::add(eye, dir[k]);
      }
    for (uint32_t t : band_tris[size_t(b)]) {
      const auto& tri = mesh.triangles[t];
      const geom::Vec3d &A = mesh.positions[tri[0]], &B = mesh.positions[tri[1]], &C = mesh.positions[tri[2]];
      const geom::Vec3d n = geom::cross(geom::sub(B, A), geom::sub(C, A));
      const double num = geom::dot(n, geom::sub(A, eye));
      const Box& bx = boxes[t];
      for (int y = std::max(y0, bx.y0); y <= std::min(y1, bx.y1); ++y)
        for (int x = bx.x0; x <= bx.x1; ++x) {
          const size_t k = size_t(y - y0) * size_t(W) + size_t(x);
          ++tests;
          // The line through eye and e1 meets the closed triangle iff the three
          // orientations are not of both strict signs (all zero cannot happen:
          // the eye is not in the triangle's plane).
          const int s0 = geom::orient3d(eye, e1[k], A, B);
          const int s1 = geom::orient3d(eye, e1[k], B, C);
          if (s0 * s1 < 0) continue;
          const int s2 = geom::orient3d(eye, e1[k], C, A);
          if (s0 * s2 < 0 || s1 * s2 < 0) continue;
          const double den = geom::dot(n, dir[k]);
          if (den == 0) continue;
          const double tt = num / den;
          if (!(tt > 0)) continue;
          const size_t pix = size_t(y) * size_t(W) + size_t(x);
          if (tt < depth[pix] || (tt == depth[pix] && t < out.triangle[pix])) {
            depth[pix] = tt;
            out.triangle[pix] = t;
          }
        }
    }
    for (int y = y0; y <= y1; ++y)
      for (int x = 0; x < W; ++x) {
        const size_t pix = size_t(y) * size_t(W) + size_t(x);
        if (out.triangle[pix] == kNoHit) continue;
        const size_t k = size_t(y - y0) * size_t(W) + size_t(x);
        out.point[pix] = geom::axpy(eye, depth[pix], dir[k]);
      }
    band_tests[size_t(b)] = tests;
  });
  if (progress && progress->cancelled()) return geom::Status(geom::Error::kCancelled, "view samples cancelled");
  for (uint64_t v : band_tests) st.pixel_tests += v;
  st.hits = out.hits();
  if (stats) *stats = st;
  return out;
}

}  // namespace vis
