// Polygon triangulation for face-list formats (OBJ, PLY, OFF).
#include "internal/triangulate.h"

#include <cmath>

namespace geom::detail {

namespace {
using P2 = std::array<double, 2>;
double cross2(const P2& a, const P2& b, const P2& c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}
bool in_triangle(const P2& p, const P2& a, const P2& b, const P2& c) {
  return cross2(a, b, p) >= 0 && cross2(b, c, p) >= 0 && cross2(c, a, p) >= 0;
}
void fan(size_t n, std::vector<std::array<uint32_t, 3>>& out) {
  for (uint32_t k = 1; k + 1 < n; ++k) out.push_back({0, k, k + 1});
}
}  // namespace

void triangulate_polygon(const std::vector<Vec3d>& pts, std::vector<std::array<uint32_t, 3>>& out) {
  const size_t n = pts.size();
  if (n < 3) return;
  if (n == 3) {
    out.push_back({0, 1, 2});
    return;
  }
  // Newell normal, then project onto the plane of its dominant axis.
  double nx = 0, ny = 0, nz = 0;
  for (size_t i = 0; i < n; ++i) {
    const Vec3d& a = pts[i];
    const Vec3d& b = pts[(i + 1) % n];
    nx += (a[1] - b[1]) * (a[2] + b[2]);
    ny += (a[2] - b[2]) * (a[0] + b[0]);
    nz += (a[0] - b[0]) * (a[1] + b[1]);
  }
  int ax = 2;
  if (std::fabs(nx) >= std::fabs(ny) && std::fabs(nx) >= std::fabs(nz)) ax = 0;
  else if (std::fabs(ny) >= std::fabs(nz)) ax = 1;
  const double sign = (ax == 0 ? nx : ax == 1 ? ny : nz) >= 0 ? 1.0 : -1.0;
  const int u = (ax + 1) % 3, v = (ax + 2) % 3;
  std::vector<P2> q(n);
  for (size_t i = 0; i < n; ++i) q[i] = {pts[i][u], sign * pts[i][v]};  // counter-clockwise in (u, v)

  bool convex = true;
  for (size_t i = 0; i < n && convex; ++i)
    if (cross2(q[i], q[(i + 1) % n], q[(i + 2) % n]) <= 0) convex = false;
  if (convex) {
    fan(n, out);
    return;
  }

  // Ear clipping, O(n^2) per polygon.
  std::vector<uint32_t> idx(n);
  for (uint32_t i = 0; i < n; ++i) idx[i] = i;
  std::vector<std::array<uint32_t, 3>> tris;
  size_t guard = 0;
  while (idx.size() > 3 && guard < 2 * n * n) {
    bool clipped = false;
    const size_t m = idx.size();
    for (size_t i = 0; i < m; ++i, ++guard) {
      uint32_t a = idx[(i + m - 1) % m], b = idx[i], c = idx[(i + 1) % m];
      if (cross2(q[a], q[b], q[c]) <= 0) continue;  // reflex or flat
      bool empty = true;
      for (uint32_t k : idx)
        if (k != a && k != b && k != c && in_triangle(q[k], q[a], q[b], q[c])) {
          empty = false;
          break;
        }
      if (!empty) continue;
      tris.push_back({a, b, c});
      idx.erase(idx.begin() + long(i));
      clipped = true;
      break;
    }
    if (!clipped) break;
  }
  if (idx.size() != 3) {
    fan(n, out);  // self-intersecting or degenerate outline
    return;
  }
  tris.push_back({idx[0], idx[1], idx[2]});
  out.insert(out.end(), tris.begin(), tris.end());
}

}  // namespace geom::detail
