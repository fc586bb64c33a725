#pragma once
/// A GL-free triangle rasterizer that follows hardware rules exactly.
///
/// Pixel space. The viewport is `width × height` pixels; pixel (x, y) is the
/// square [x, x+1] × [y, y+1] and its sample point (its "centre") is
/// (x + 0.5, y + 0.5). y plays the role of the screen's downward axis of
/// D3D: "top" means small y. Depth z is any double the caller chooses (the
/// slicemap passes depth in slice units); the rasterizer never clips in z
/// (depth clamp: no near/far clipping) and never clips in x, y either: every
/// sample point inside the viewport that a triangle covers is produced,
/// whatever lies outside.
///
/// `gpu` rules (RasterRules::kGpu), the D3D10/11 rules:
///  - Vertex x and y are snapped to 16.8 fixed point: X = round(x · 256) with
///    round-to-nearest-even (8 sub-pixel bits, 1/256 pixel). Magnitudes up to
///    2^52 pixels are accepted (beyond: the triangle is refused, see
///    `setup_triangle`). z is not snapped.
///  - Edge functions are evaluated in integers: E_ij(P) = (Xj − Xi)(Py − Yi)
///    − (Yj − Yi)(Px − Xi) at P = (256x + 128, 256y + 128), in 64-bit
///    integers when every |X|, |Y| ≤ 2^29 (pixel coordinates within ±2^21),
///    in 128-bit integers otherwise: no overflow, the same decisions.
///  - The snapped doubled area A2 = E_01(V2) decides: A2 = 0 → the triangle
///    produces nothing; A2 < 0 → front facing (its normal (p1−p0)×(p2−p0)
///    points to −z, toward the viewer at the near plane, for a right-handed
///    (x, y, z) frame); A2 > 0 → back facing. Vertices are reordered so that
///    the area is positive before traversal.
///  - Top-left fill rule: a sample with all E > 0 is covered; one with some
///    E = 0 is covered iff each such edge is a "top" or "left" edge. With the
///    edge's inward gradient (a, b) = (−(Yj−Yi), Xj−Xi): top-left iff a > 0,
///    or a = 0 and b > 0 (left edges have the interior to their right, top
///    edges are horizontal with the interior below). This equals sampling at
///    (x + 0.5 + ε, y + 0.5 + ε²) for an infinitesimal ε, so of two triangles
///    sharing an edge exactly one covers a sample on it, and of a closed fan
///    around a vertex exactly one covers a sample at the vertex.
///  - Depth plane (documented, canonical): the vertices are rotated so that
///    vertex 0 is the one with the smallest snapped (X, Y) (lexicographic)
///    and ordered counter-clockwise in the positive-area sense; then, with
///    x_i = X_i / 256, y_i = Y_i / 256 (exact doubles), dx_i = x_i − x_0, dy_i
///    = y_i − y_0, dz_i = z_i − z_0 and D = dx1·dy2 − dx2·dy1:
///      gx = (dz1·dy2 − dz2·dy1) / D,  gy = (dx1·dz2 − dx2·dz1) / D,
///      z(px, py) = z0 + gx·(px − x0) + gy·(py − y0),
///    each operation one IEEE double operation in this order (the project
///    compiles with -ffp-contract=off: no FMA). The result is independent of
///    the order in which the triangle's vertices are given.
///
/// `exact` rules (RasterRules::kExact): the same decisions (coverage with the
/// same top-left tie break, facing, zero area) taken with exact predicates
/// (CGAL interval filter, then exact rationals) on the unsnapped world
/// coordinates, the sample points being the exact rational cell centres of
/// the grid. They live with the grid, in vis/slicemap.h (`voxelize` with
/// RasterRules::kExact); this header holds the gpu rules.
///
/// `llvmpipe` rules (RasterRules::kLlvmpipe), Mesa's llvmpipe as measured
/// with the GL harness of libvis/gl (docs/ACCURACY.md has the measurements):
/// the driver receives binary32 window coordinates and interpolates in
/// binary32; `setup_triangle_llvmpipe` documents each step.
///
/// Conservative rasterization: a pixel is produced iff its closed square
/// meets the closed (snapped) triangle; a zero-area triangle is treated as
/// the segment or point it degenerates to (so grazing triangles parallel to
/// the columns are caught). With each pixel comes a depth interval that
/// contains the depths of the triangle over that square: the plane's values
/// at the square's corners, intersected with the triangle's [min z, max z]
/// (for a zero-area triangle: [min z, max z]).
///
/// Threads: these functions are pure; the slicemap runs them in tiles with
/// TBB and its results are bit-identical for any thread count.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "geom/enum_names.h"
#include "geom/mesh.h"

namespace vis {

/// 128-bit signed integer (GCC/Clang extension; `__extension__` keeps -Wpedantic quiet).
__extension__ typedef __int128 Int128;

enum class RasterRules {
  kGpu,       ///< D3D10/11 hardware rules (16.8 snapping, integer edge functions, top-left)
  kExact,     ///< the same rules decided exactly on the unsnapped input coordinates
  kLlvmpipe,  ///< Mesa llvmpipe as measured (see `setup_triangle_llvmpipe`)
};
inline constexpr geom::EnumName<RasterRules> kRasterRulesNames[] = {
    {RasterRules::kGpu, "gpu"}, {RasterRules::kExact, "exact"}, {RasterRules::kLlvmpipe, "llvmpipe"}};
inline geom::Result<RasterRules> parse_raster_rules(std::string_view name) {
  return geom::parse_enum(kRasterRulesNames, name, "raster rules");
}
inline const char* to_string(RasterRules r) { return geom::enum_name(kRasterRulesNames, r); }

/// Sub-pixel bits of the fixed-point format (16.8: 256 steps per pixel).
inline constexpr int kSubPixelBits = 8;
inline constexpr int64_t kSubPixelScale = int64_t(1) << kSubPixelBits;
/// Largest viewport side accepted by the rasterizer (sample points fit 2^28 sub-pixels).
inline constexpr int kMaxViewportSide = 1 << 20;
/// Largest |pixel coordinate| of a vertex accepted by `setup_triangle`.
inline constexpr double kMaxPixelCoordinate = 4503599627370496.0;  // 2^52

/// Snaps a pixel coordinate to 16.8 fixed point with round-to-nearest-even.
/// Precondition: |v| ≤ kMaxPixelCoordinate (VISCELL_DCHECK in setup).
inline int64_t snap_to_fixed(double v) {
  // v * 256 is exact (a power of two); nearbyint rounds to nearest even in
  // the default rounding mode.
  return static_cast<int64_t>(std::nearbyint(v * double(kSubPixelScale)));
}

/// The canonical depth plane (see the header comment).
struct DepthPlane {
  double x0 = 0, y0 = 0, z0 = 0;  ///< base vertex (snapped x, y; unsnapped z)
  double gx = 0, gy = 0;          ///< depth gradient per pixel
  double zmin = 0, zmax = 0;      ///< the triangle's depth range
  /// Depth at pixel-space point (px, py).
  double at(double px, double py) const { return z0 + gx * (px - x0) + gy * (py - y0); }
};

/// A triangle after `gpu` setup: snapped, oriented to positive area, with its
/// edge functions E_i(P) = a[i]·Px + b[i]·Py + c[i] (P in sub-pixels) and
/// top-left biases (0 for a top-left edge, −1 otherwise: covered iff E + bias ≥ 0).
/// Filled by `setup_triangle` (members are left uninitialized before: the
/// rasterizer sets up millions of them).
struct TriangleSetup {
  std::array<int64_t, 3> X, Y;  ///< snapped vertices, positive orientation
  Int128 area2;                 ///< > 0 after setup (the snapped doubled area's magnitude)
  bool front_facing;            ///< snapped A2 < 0 in the input order
  bool wide;                    ///< some |X|, |Y| > 2^29: edge functions need 128 bits
  std::array<Int128, 3> a, b, c;
  std::array<int64_t, 3> bias;
  DepthPlane plane;
  /// Pixel bounds of the snapped triangle (inclusive; may lie outside the viewport).
  int64_t px_min, px_max, py_min, py_max;
};

/// Result of `setup_triangle`.
enum class SetupResult {
  kOk,         ///< rasterize it
  kZeroArea,   ///< snapped area is zero: nothing is produced (conservative: a segment or a point)
  kOutOfRange  ///< a coordinate is not finite or beyond ±kMaxPixelCoordinate: refused
};

/// Snaps and sets up one triangle (x, y in pixels, z in depth units).
/// On kZeroArea the snapped vertices are still stored in `out.X`, `out.Y`
/// (input order) and out.plane.zmin/zmax, for conservative rasterization.
SetupResult setup_triangle(const std::array<geom::Vec3d, 3>& v, TriangleSetup& out);

/// Largest |pixel coordinate| of a vertex under the llvmpipe rules
/// (llvmpipe's 32-bit fixed point, and the GL harness's viewport).
inline constexpr double kLlvmpipeMaxPixelCoordinate = 8192.0;

/// The attribute plane of llvmpipe in binary32: value at pixel (x, y) is
/// fma(dady, y, fma(dadx, x, a0)) (integer x, y: a0 holds the ½ offset).
struct LlvmpipePlane {
  float a0 = 0, dadx = 0, dady = 0;
  float at(int x, int y) const { return std::fma(dady, float(y), std::fma(dadx, float(x), a0)); }
};

/// Triangle setup of the llvmpipe rules (x, y in pixels, z the attribute
/// interpolated, e.g. the slice coordinate), in this order:
///  1. x, y, z are rounded to binary32 (what the harness uploads; its vertex
///     shader and viewport transform are exact powers of two).
///  2. Fixed point: X = nearbyint((x − 0.5f) · 256.0f) in binary32
///     (round to nearest even, as SSE's cvtps2dq), likewise Y; the pixel
///     centres are then the multiples of 256. Coverage uses these integers
///     with the gpu rules' integer edge functions and top-left rule, y being
///     GL's window y (framebuffer row): in GL terms left and bottom edges are
///     inclusive, right and top edges exclusive. Zero fixed area: nothing.
///  3. Plane, in binary32, with the vertices (a, b, c) = (v0, v1, v2) when
///     the fixed area (X0−X1)(Y2−Y0) − (X2−X0)(Y0−Y1) is positive (clockwise
///     in GL window coordinates) and (v1, v0, v2) otherwise:
///     dx01 = xa − xb, dy01 = ya − yb, dx20 = xc − xa, dy20 = yc − ya,
///     ooa = 1 / (dx01·dy20 − dy01·dx20), dz01 = za − zb, dz20 = zc − za,
///     dadx = dz01·(dy20·ooa) − dz20·(dy01·ooa),
///     dady = dz20·(dx01·ooa) − dz01·(dx20·ooa),
///     a0 = za − (dadx·(xa − ½) + dady·(ya − ½)), every operation rounded
///     (no fusion); evaluated as LlvmpipePlane::at.
/// Returns kOutOfRange for a non-finite coordinate or |x|, |y| beyond
/// kLlvmpipeMaxPixelCoordinate. `out.plane` is left as setup_triangle
/// makes it (the canonical double plane) and is not used by these rules.
SetupResult setup_triangle_llvmpipe(const std::array<geom::Vec3d, 3>& v, TriangleSetup& out, LlvmpipePlane& plane);

/// The top-left predicate for an edge with inward gradient (a, b).
inline bool is_top_left(Int128 a, Int128 b) { return a > 0 || (a == 0 && b > 0); }

namespace detail {
template <class I>
inline void for_each_sample_impl(const TriangleSetup& t, int64_t x0, int64_t x1, int64_t y0, int64_t y1, auto&& fn) {
  const I a0 = I(t.a[0]), a1 = I(t.a[1]), a2 = I(t.a[2]);
  const I b0 = I(t.b[0]), b1 = I(t.b[1]), b2 = I(t.b[2]);
  const I s0 = a0 * kSubPixelScale, s1 = a1 * kSubPixelScale, s2 = a2 * kSubPixelScale;
  const I px = I(x0) * kSubPixelScale + kSubPixelScale / 2;
  for (int64_t y = y0; y <= y1; ++y) {
    const I py = I(y) * kSubPixelScale + kSubPixelScale / 2;
    I e0 = a0 * px + b0 * py + I(t.c[0]) + t.bias[0];
    I e1 = a1 * px + b1 * py + I(t.c[1]) + t.bias[1];
    I e2 = a2 * px + b2 * py + I(t.c[2]) + t.bias[2];
    for (int64_t x = x0; x <= x1; ++x) {
      if ((e0 | e1 | e2) >= 0) fn(int(x), int(y));
      e0 += s0;
      e1 += s1;
      e2 += s2;
    }
  }
}
}  // namespace detail

/// Calls fn(x, y) for every sample point the set-up triangle covers, within
/// the pixel rectangle [x0, x1] × [y0, y1] (inclusive; clip it to the
/// viewport), row by row, x increasing. Integer decisions only.
template <class Fn>
inline void for_each_covered_pixel(const TriangleSetup& t, int64_t x0, int64_t x1, int64_t y0, int64_t y1, Fn&& fn) {
  x0 = std::max(x0, t.px_min);
  x1 = std::min(x1, t.px_max);
  y0 = std::max(y0, t.py_min);
  y1 = std::min(y1, t.py_max);
  if (x0 > x1 || y0 > y1) return;
  if (t.wide) detail::for_each_sample_impl<Int128>(t, x0, x1, y0, y1, fn);
  else detail::for_each_sample_impl<int64_t>(t, x0, x1, y0, y1, fn);
}

/// Depth at the centre of pixel (x, y) on the canonical plane.
inline double depth_at_pixel(const TriangleSetup& t, int x, int y) {
  return t.plane.at(double(x) + 0.5, double(y) + 0.5);
}

namespace detail {
inline int64_t floor_div(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
inline int64_t ceil_div(int64_t a, int64_t b) { return -floor_div(-a, b); }
}  // namespace detail

/// Conservative rasterization of the triangle `v` (x, y in pixels, z in depth
/// units), snapped like the gpu rules: calls fn(x, y, zlo, zhi) for every
/// pixel in [x0, x1] × [y0, y1] whose closed square meets the closed snapped
/// triangle (or the segment / point a zero-area triangle snaps to), with the
/// depth interval described at the top. Returns false (and produces nothing)
/// for a coordinate out of range. Exact integer decisions; depths in double.
template <class Fn>
bool conservative_rasterize(const std::array<geom::Vec3d, 3>& v, int64_t x0, int64_t x1, int64_t y0, int64_t y1,
                            Fn&& fn) {
  TriangleSetup t;
  const SetupResult r = setup_triangle(v, t);
  if (r == SetupResult::kOutOfRange) return false;
  const int64_t xmin = std::min({t.X[0], t.X[1], t.X[2]}), xmax = std::max({t.X[0], t.X[1], t.X[2]});
  const int64_t ymin = std::min({t.Y[0], t.Y[1], t.Y[2]}), ymax = std::max({t.Y[0], t.Y[1], t.Y[2]});
  // Pixel x's closed square [256x, 256x + 256] meets [xmin, xmax].
  x0 = std::max(x0, detail::ceil_div(xmin, kSubPixelScale) - 1);
  x1 = std::min(x1, detail::floor_div(xmax, kSubPixelScale));
  y0 = std::max(y0, detail::ceil_div(ymin, kSubPixelScale) - 1);
  y1 = std::min(y1, detail::floor_div(ymax, kSubPixelScale));
  if (x0 > x1 || y0 > y1) return true;
  const double zmin = t.plane.zmin, zmax = t.plane.zmax;
  if (r == SetupResult::kOk) {
    for (int64_t y = y0; y <= y1; ++y) {
      for (int64_t x = x0; x <= x1; ++x) {
        bool inside = true;
        for (int e = 0; e < 3 && inside; ++e) {
          // The corner where the edge function is largest.
          const Int128 cx = Int128(t.a[e] > 0 ? x + 1 : x) * kSubPixelScale;
          const Int128 cy = Int128(t.b[e] > 0 ? y + 1 : y) * kSubPixelScale;
          inside = t.a[e] * cx + t.b[e] * cy + t.c[e] >= 0;
        }
        if (!inside) continue;
        const double fx = double(x), fy = double(y);
        const double z00 = t.plane.at(fx, fy), z10 = t.plane.at(fx + 1, fy);
        const double z01 = t.plane.at(fx, fy + 1), z11 = t.plane.at(fx + 1, fy + 1);
        const double lo = std::max(zmin, std::min({z00, z10, z01, z11}));
        const double hi = std::min(zmax, std::max({z00, z10, z01, z11}));
        fn(int(x), int(y), std::min(lo, hi), std::max(lo, hi));
      }
    }
    return true;
  }
  // Zero area: the segment between the two farthest snapped points (or a point).
  int s = 0, e = 1;
  Int128 best = -1;
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      const Int128 dx = t.X[j] - t.X[i], dy = t.Y[j] - t.Y[i];
      const Int128 d = dx * dx + dy * dy;
      if (d > best) best = d, s = i, e = j;
    }
  const Int128 lx = t.X[e] - t.X[s], ly = t.Y[e] - t.Y[s];
  for (int64_t y = y0; y <= y1; ++y)
    for (int64_t x = x0; x <= x1; ++x) {
      if (best > 0) {
        Int128 lo = 0, hi = 0;
        for (int k = 0; k < 4; ++k) {
          const Int128 cx = Int128(x + (k & 1)) * kSubPixelScale - t.X[s];
          const Int128 cy = Int128(y + (k >> 1)) * kSubPixelScale - t.Y[s];
          const Int128 l = lx * cy - ly * cx;
          if (k == 0 || l < lo) lo = l;
          if (k == 0 || l > hi) hi = l;
        }
        if (lo > 0 || hi < 0) continue;
      }
      fn(int(x), int(y), zmin, zmax);
    }
  return true;
}

}  // namespace vis
