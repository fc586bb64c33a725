// Triangle setup of the gpu rules: 16.8 snapping, orientation, edge
// functions with the top-left bias, and the canonical depth plane.
// Based on: thesis ch. 7 §3.2 (rasterization in the grid), D3D10/11 rules.
#include "vis/raster.h"

#include <cmath>

namespace vis {

SetupResult setup_triangle(const std::array<geom::Vec3d, 3>& v, TriangleSetup& t) {
  for (const auto& p : v)
    if (!(std::fabs(p[0]) <= kMaxPixelCoordinate) || !(std::fabs(p[1]) <= kMaxPixelCoordinate) || !std::isfinite(p[2]))
      return SetupResult::kOutOfRange;
  std::array<int64_t, 3> X, Y;
  std::array<double, 3> Z;
  for (int i = 0; i < 3; ++i) {
    X[i] = snap_to_fixed(v[i][0]);
    Y[i] = snap_to_fixed(v[i][1]);
    Z[i] = v[i][2];
  }
  t.plane.zmin = std::min({Z[0], Z[1], Z[2]});
  t.plane.zmax = std::max({Z[0], Z[1], Z[2]});
  constexpr int64_t kNarrow = int64_t(1) << 29;
  bool narrow = true;
  for (int i = 0; i < 3; ++i) narrow = narrow && std::abs(X[i]) <= kNarrow && std::abs(Y[i]) <= kNarrow;
  // Narrow coordinates: differences below 2^30, products below 2^60 — int64 suffices.
  const Int128 area = narrow ? Int128((X[1] - X[0]) * (Y[2] - Y[0]) - (Y[1] - Y[0]) * (X[2] - X[0]))
                             : Int128(X[1] - X[0]) * (Y[2] - Y[0]) - Int128(Y[1] - Y[0]) * (X[2] - X[0]);
  t.front_facing = false;
  t.wide = !narrow;
  if (area == 0) {
    t.X = X;
    t.Y = Y;
    t.area2 = 0;
    return SetupResult::kZeroArea;
  }
  t.front_facing = area < 0;
  if (area < 0) {
    std::swap(X[1], X[2]);
    std::swap(Y[1], Y[2]);
    std::swap(Z[1], Z[2]);
  }
  // Canonical rotation: vertex 0 has the smallest (X, Y); orientation is kept.
  int r = 0;
  for (int i = 1; i < 3; ++i)
    if (X[i] < X[r] || (X[i] == X[r] && Y[i] < Y[r])) r = i;
  std::array<double, 3> Zr;
  for (int i = 0; i < 3; ++i) {
    t.X[i] = X[(i + r) % 3];
    t.Y[i] = Y[(i + r) % 3];
    Zr[i] = Z[(i + r) % 3];
  }
  Z = Zr;
  t.area2 = area < 0 ? -area : area;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    if (narrow) {
      const int64_t a = -(t.Y[j] - t.Y[i]), b = t.X[j] - t.X[i];
      t.a[i] = a;
      t.b[i] = b;
      t.c[i] = -(a * t.X[i] + b * t.Y[i]);  // |c| < 2^61
    } else {
      t.a[i] = -(Int128(t.Y[j]) - t.Y[i]);
      t.b[i] = Int128(t.X[j]) - t.X[i];
      t.c[i] = -(t.a[i] * t.X[i] + t.b[i] * t.Y[i]);
    }
    t.bias[i] = is_top_left(t.a[i], t.b[i]) ? 0 : -1;
  }
  // Edge i runs from vertex i to i+1; its function is positive on the side of vertex i+2.
  const double s = 1.0 / double(kSubPixelScale);
  const double x0 = double(t.X[0]) * s, y0 = double(t.Y[0]) * s;
  const double dx1 = double(t.X[1] - t.X[0]) * s, dy1 = double(t.Y[1] - t.Y[0]) * s;
  const double dx2 = double(t.X[2] - t.X[0]) * s, dy2 = double(t.Y[2] - t.Y[0]) * s;
  const double dz1 = Z[1] - Z[0], dz2 = Z[2] - Z[0];
  const double D = dx1 * dy2 - dx2 * dy1;
  t.plane.x0 = x0;
  t.plane.y0 = y0;
  t.plane.z0 = Z[0];
  t.plane.gx = (dz1 * dy2 - dz2 * dy1) / D;
  t.plane.gy = (dx1 * dz2 - dx2 * dz1) / D;
  const int64_t xmin = std::min({t.X[0], t.X[1], t.X[2]}), xmax = std::max({t.X[0], t.X[1], t.X[2]});
  const int64_t ymin = std::min({t.Y[0], t.Y[1], t.Y[2]}), ymax = std::max({t.Y[0], t.Y[1], t.Y[2]});
  // Sample 256x + 128 lies in [xmin, xmax] iff x in [ceil((xmin-128)/256), floor((xmax-128)/256)].
  t.px_min = detail::ceil_div(xmin - kSubPixelScale / 2, kSubPixelScale);
  t.px_max = detail::floor_div(xmax - kSubPixelScale / 2, kSubPixelScale);
  t.py_min = detail::ceil_div(ymin - kSubPixelScale / 2, kSubPixelScale);
  t.py_max = detail::floor_div(ymax - kSubPixelScale / 2, kSubPixelScale);
  return SetupResult::kOk;
}

}  // namespace vis
