#pragma once
/// Perspective grids for the rasterizer (vis/grid.h): projection of camera
/// coordinates to pixel coordinates and the depth attribute q = 1/c_z, the
/// slice coordinate of q, and clipping against the tiny plane at the eye.
/// Shared by the voxelizer and the check that compares it with Embree.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "vis/exact_grid.h"
#include "vis/grid.h"

namespace vis {

struct PerspectiveCamera {
  PerspectiveFrame f;
  int W = 1, H = 1, N = 1;
  double near = 1, far = 2;
  double kx = 1, ky = 1;       // pixels per unit of c_x / c_z, c_y / c_z
  double inv_slice = 1;        // slices per unit of view depth
  double clip_z = 1.0 / 1024;  // the plane triangles are clipped against

  explicit PerspectiveCamera(const GridSpec& g = GridSpec()) : f(g.frame()) {
    W = g.res[0];
    H = g.res[1];
    N = g.res[2];
    near = g.near;
    far = g.far;
    kx = double(W) / (2 * f.sx);
    ky = double(H) / (2 * f.sy);
    inv_slice = double(N) / (far - near);
    clip_z = near / 1024;
  }
  /// (px, py, q) of a camera-space point with c_z > 0.
  geom::Vec3d project(const geom::Vec3d& c) const {
    return {c[0] / c[2] * kx + 0.5 * W, c[1] / c[2] * ky + 0.5 * H, 1.0 / c[2]};
  }
  /// Slice coordinate of the depth attribute q (q <= 0: beyond every slice).
  double slice_of(double q) const {
    if (!(q > 0)) return q == q ? std::numeric_limits<double>::infinity() : q;
    return (1.0 / q - near) * inv_slice;
  }
  /// The same in binary32, as libvis/gl's shader computes it from a binary32
  /// q (the llvmpipe rules): (1/q − near) · (N/(far − near)), each operation
  /// rounded to binary32, near and N/(far − near) rounded first.
  double slice_of_binary32(float q) const {
    if (!(q > 0)) return q == q ? std::numeric_limits<double>::infinity() : double(q);
    return double((1.0f / q - float(near)) * float(inv_slice));
  }
  /// The exact-predicate view of the same camera.
  ExactCamera exact() const {
    ExactCamera e;
    e.eye = f.eye;
    e.row[0] = f.right;
    e.row[1] = f.down;
    e.row[2] = f.forward;
    e.x = ExactAxis{-f.sx, f.sx, W};
    e.y = ExactAxis{-f.sy, f.sy, H};
    e.d = ExactAxis{near, far, N};
    return e;
  }
  /// Ray direction Q of the centre of pixel (x, y) (camera coordinates, approximate).
  geom::Vec3d ray(int x, int y) const {
    return {-f.sx + double(2 * int64_t(x) + 1) * (f.sx / double(W)),
            -f.sy + double(2 * int64_t(y) + 1) * (f.sy / double(H)), 1.0};
  }
};

/// Clips a camera-space triangle against c_z >= clip_z and projects it:
/// writes 0, 1 or 2 triangles of (px, py, q) to `out` and returns how many.
/// A clipped edge's new point is computed from its endpoints in a canonical
/// (lexicographic) order, so two triangles sharing the edge get the same
/// point and stay watertight; the fan keeps the input orientation.
inline int clip_and_project(const PerspectiveCamera& cam, const std::array<geom::Vec3d, 3>& c,
                            std::array<std::array<geom::Vec3d, 3>, 2>& out) {
  const double zc = cam.clip_z;
  geom::Vec3d poly[4];
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const geom::Vec3d& a = c[i];
    const geom::Vec3d& b = c[(i + 1) % 3];
    const bool ain = a[2] >= zc, bin = b[2] >= zc;
    if (ain) poly[n++] = a;
    if (ain != bin) {
      const bool swap = b < a;
      const geom::Vec3d& p = swap ? b : a;
      const geom::Vec3d& q = swap ? a : b;
      const double s = (zc - p[2]) / (q[2] - p[2]);
      poly[n++] = {p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1]), zc};
    }
  }
  if (n < 3) return 0;
  geom::Vec3d g[4];
  for (int i = 0; i < n; ++i) g[i] = cam.project(poly[i]);
  out[0] = {g[0], g[1], g[2]};
  if (n == 3) return 1;
  out[1] = {g[0], g[2], g[3]};
  return 2;
}

}  // namespace vis
