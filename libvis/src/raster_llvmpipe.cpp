// Triangle setup of the llvmpipe rules: binary32 window coordinates, Mesa's
// fixed-point snapping, and its binary32 attribute plane (vis/raster.h).
// Based on: thesis ch. 7 §3.2 (rasterization in the grid); the rules were
// measured on Mesa 22.3 llvmpipe with libvis/gl (docs/ACCURACY.md).
#include <cmath>

#include "vis/raster.h"

namespace vis {

SetupResult setup_triangle_llvmpipe(const std::array<geom::Vec3d, 3>& v, TriangleSetup& t, LlvmpipePlane& plane) {
  float x[3], y[3], z[3];
  int64_t X[3], Y[3];
  for (int i = 0; i < 3; ++i) {
    if (!(std::fabs(v[i][0]) <= kLlvmpipeMaxPixelCoordinate) || !(std::fabs(v[i][1]) <= kLlvmpipeMaxPixelCoordinate) ||
        !std::isfinite(v[i][2]))
      return SetupResult::kOutOfRange;
    x[i] = float(v[i][0]);
    y[i] = float(v[i][1]);
    z[i] = float(v[i][2]);
    // (x − 0.5f) · 256 in binary32, rounded to nearest even: pixel centres at multiples of 256.
    X[i] = int64_t(std::nearbyint((x[i] - 0.5f) * 256.0f));
    Y[i] = int64_t(std::nearbyint((y[i] - 0.5f) * 256.0f));
  }
  // Coverage: the same integers shifted by half a pixel are the gpu rules'
  // 16.8 positions (sample points at 256k + 128), given exactly as doubles.
  std::array<geom::Vec3d, 3> fixed;
  for (int i = 0; i < 3; ++i)
    fixed[i] = {double(X[i] + kSubPixelScale / 2) / double(kSubPixelScale),
                double(Y[i] + kSubPixelScale / 2) / double(kSubPixelScale), double(z[i])};
  const SetupResult r = setup_triangle(fixed, t);
  if (r != SetupResult::kOk) return r;
  // Vertex order of llvmpipe's setup: its fixed area positive keeps (v0, v1, v2).
  const int64_t area = (X[0] - X[1]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[0] - Y[1]);
  const int a = area > 0 ? 0 : 1, b = area > 0 ? 1 : 0, c = 2;
  const float dx01 = x[a] - x[b], dy01 = y[a] - y[b];
  const float dx20 = x[c] - x[a], dy20 = y[c] - y[a];
  const float det = dx01 * dy20 - dy01 * dx20;
  const float ooa = 1.0f / det;
  const float dz01 = z[a] - z[b], dz20 = z[c] - z[a];
  plane.dadx = dz01 * (dy20 * ooa) - dz20 * (dy01 * ooa);
  plane.dady = dz20 * (dx01 * ooa) - dz01 * (dx20 * ooa);
  plane.a0 = z[a] - (plane.dadx * (x[a] - 0.5f) + plane.dady * (y[a] - 0.5f));
  return SetupResult::kOk;
}

}  // namespace vis
