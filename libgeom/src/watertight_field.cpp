// Field-based fallbacks of geom::repair_watertight: marching tetrahedra over
// the voxel-centre lattice, and the generalized winding number
// (Jacobson, Kavan and Sorkine-Hornung 2013) for the winding fallback.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <unordered_map>
#include <vector>

#include "geom/vec.h"
#include "internal/repair_field.h"

namespace geom::detail {

using geom::cross;
using geom::dot;
using geom::norm;
using geom::sub;

Soup marching_tetrahedra(const ParityVoxels& g, const std::vector<float>& f) {
  Soup out;
  const int nx = g.nx, ny = g.ny, nz = g.nz;
  auto id = [&](int i, int j, int k) { return uint32_t(i + size_t(nx) * (j + size_t(ny) * k)); };
  auto pos = [&](uint32_t v) { return voxel_centre(g, v); };
  std::unordered_map<uint64_t, uint32_t> edge_vertex;
  auto crossing = [&](uint32_t a, uint32_t b) {  // a inside (f > 0), b outside
    const uint64_t key = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
    auto it = edge_vertex.find(key);
    if (it != edge_vertex.end()) return it->second;
    double t = f[a] / (double(f[a]) - f[b]);
    t = std::clamp(t, 0.02, 0.98);
    const Vec3d pa = pos(a), pb = pos(b);
    out.points.push_back(geom::lerp(pa, pb, t));
    const uint32_t nid = uint32_t(out.points.size() - 1);
    edge_vertex.emplace(key, nid);
    return nid;
  };
  // Emits triangle (x, y, z) with its normal pointing along `away`.
  auto emit = [&](uint32_t x, uint32_t y, uint32_t z, const Vec3d& away) {
    const Vec3d n = cross(sub(out.points[y], out.points[x]), sub(out.points[z], out.points[x]));
    if (dot(n, away) >= 0) out.tris.push_back({x, y, z});
    else out.tris.push_back({x, z, y});
  };
  // Kuhn split: the 6 paths from corner 000 to 111 through the axis permutations.
  static const int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        bool any_in = false, any_out = false;
        for (int c = 0; c < 8; ++c) {
          const bool in = f[id(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2))] > 0;
          any_in |= in;
          any_out |= !in;
        }
        if (!any_in || !any_out) continue;
        for (const auto& perm : kPerm) {
          int c[3] = {i, j, k};
          uint32_t tv[4];
          tv[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[perm[s]];
            tv[s + 1] = id(c[0], c[1], c[2]);
          }
          uint32_t ins[4], outs[4];
          int ni = 0, no = 0;
          for (uint32_t v : tv) (f[v] > 0 ? ins[ni++] : outs[no++]) = v;
          if (ni == 0 || no == 0) continue;
          Vec3d ci{0, 0, 0}, co{0, 0, 0};
          for (int s = 0; s < ni; ++s) {
            const Vec3d p = pos(ins[s]);
            for (int d = 0; d < 3; ++d) ci[d] += p[d] / ni;
          }
          for (int s = 0; s < no; ++s) {
            const Vec3d p = pos(outs[s]);
            for (int d = 0; d < 3; ++d) co[d] += p[d] / no;
          }
          const Vec3d away = sub(co, ci);
          if (ni == 1) {
            emit(crossing(ins[0], outs[0]), crossing(ins[0], outs[1]), crossing(ins[0], outs[2]), away);
          } else if (no == 1) {
            emit(crossing(ins[0], outs[0]), crossing(ins[1], outs[0]), crossing(ins[2], outs[0]), away);
          } else {
            // Quad in cyclic order around the tet: (i0,o0) (i0,o1) (i1,o1) (i1,o0).
            const uint32_t q0 = crossing(ins[0], outs[0]), q1 = crossing(ins[0], outs[1]);
            const uint32_t q2 = crossing(ins[1], outs[1]), q3 = crossing(ins[1], outs[0]);
            emit(q0, q1, q2, away);
            emit(q0, q2, q3, away);
          }
        }
      }
  return out;
}

double generalized_winding_number(const Soup& soup, const Vec3d& q) {
  double sum = 0;
  for (const Tri& t : soup.tris) {
    const Vec3d a = sub(soup.points[t[0]], q), b = sub(soup.points[t[1]], q), c = sub(soup.points[t[2]], q);
    const double la = norm(a), lb = norm(b), lc = norm(c);
    const double num = dot(a, cross(b, c));
    const double den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
    sum += 2 * std::atan2(num, den);
  }
  return sum / (4 * kPi);
}

}  // namespace geom::detail

namespace geom {
double generalized_winding_number(const Mesh& mesh, const Vec3d& q) {
  return detail::generalized_winding_number(detail::Soup{mesh.positions, mesh.triangles}, q);
}
}  // namespace geom
