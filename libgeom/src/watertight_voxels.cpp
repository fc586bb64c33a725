// The simple CPU parity voxelizer of watertight.h (ray parity per column
// through the voxel centres, exact predicates for every crossing decision).
// Based on: thesis ch. 7 §3.4 (solid voxelization by XOR of the fragments in
// front of a voxel; watertightness as one classification per region).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "geom/predicates.h"
#include "geom/vec.h"
#include "geom/watertight.h"

namespace geom {
namespace {

// Every voxel centre x is classified as the point x + (e, e^2, e^3) for an
// infinitesimal e > 0 (simulation of simplicity), along every axis: the
// perturbed point lies on no triangle, and its rays cross no edge or vertex,
// so the three axes classify the same point and agree exactly for a closed
// surface, even when x itself lies on the surface.

// Is the column centre c, perturbed by (e^(u+1), e^(v+1)), strictly inside
// the counter-clockwise projected triangle (p0, p1, p2)? `u_first`: the u
// perturbation dominates (u < v). Exactly one of two triangles sharing an
// edge, and one of a fan around a shared vertex, contains it.
bool inside_perturbed(const double* p[3], double cu, double cv, bool u_first) {
  for (int e = 0; e < 3; ++e) {
    const double* a = p[e];
    const double* b = p[(e + 1) % 3];
    const int o = orient2d({a[0], a[1]}, {b[0], b[1]}, {cu, cv});
    if (o > 0) continue;
    if (o < 0) return false;
    // orient(a, b, c + (du, dv)) = o + (a.v - b.v) du + (b.u - a.u) dv.
    const double su = a[1] - b[1], sv = b[0] - a[0];
    const double first = u_first ? su : sv, second = u_first ? sv : su;
    if (first != 0) {
      if (first < 0) return false;
    } else if (!(second > 0)) {
      return false;
    }
  }
  return true;
}

}  // namespace

Result<ParityVoxels> parity_voxelize(const Mesh& mesh, int resolution, double shift) {
  if (resolution < 1 || resolution > 1024)
    return Status(Error::kInvalidArgument, "voxel resolution must be in [1, 1024], got " + std::to_string(resolution));
  if (!(std::abs(shift) <= 0.5)) return Status(Error::kInvalidArgument, "voxel grid shift must be in [-0.5, 0.5]");
  if (mesh.triangles.empty()) return Status(Error::kBadInput, "cannot voxelize an empty mesh");
  for (const auto& p : mesh.positions)
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      return Status(Error::kInvalidArgument, "non-finite vertex coordinate");
  for (const auto& t : mesh.triangles)
    for (uint32_t v : t)
      if (v >= mesh.positions.size()) return Status(Error::kInvalidArgument, "triangle index out of range");
  Box3 bb = bounding_box(mesh);
  double ext = 0;
  for (int a = 0; a < 3; ++a) ext = std::max(ext, bb.max[a] - bb.min[a]);
  ParityVoxels g;
  g.h = ext > 0 ? ext / resolution : 1.0;
  int n[3];
  for (int a = 0; a < 3; ++a) {
    n[a] = static_cast<int>(std::ceil((bb.max[a] - bb.min[a]) / g.h)) + 2;  // one voxel of padding each side
    const double centre = 0.5 * (bb.min[a] + bb.max[a]);
    g.origin[a] = centre - 0.5 * n[a] * g.h + shift * g.h;
  }
  g.nx = n[0];
  g.ny = n[1];
  g.nz = n[2];
  const size_t nv = g.size();
  const size_t stride[3] = {1, size_t(n[0]), size_t(n[0]) * n[1]};

  // The three axes are independent (each fills its own inside/winding arrays): one task each.
  tbb::parallel_for(0, 3, [&](int a) {
    const int u = (a + 1) % 3, v = (a + 2) % 3;  // (u, v, a) is right-handed
    // add[col * (n_a + 1) + K] accumulates crossings that lie beyond voxels 0..K-1.
    std::vector<int32_t> add(static_cast<size_t>(n[u]) * n[v] * (n[a] + 1), 0);
    std::vector<uint8_t> flip(add.size(), 0);
    for (const Tri& t : mesh.triangles) {
      const Vec3d* P[3] = {&mesh.positions[t[0]], &mesh.positions[t[1]], &mesh.positions[t[2]]};
      double q[3][2];
      for (int k = 0; k < 3; ++k) {
        q[k][0] = (*P[k])[u];
        q[k][1] = (*P[k])[v];
      }
      const int o = orient2d({q[0][0], q[0][1]}, {q[1][0], q[1][1]}, {q[2][0], q[2][1]});
      if (o == 0) continue;  // parallel to the rays: the perturbed column never lies inside
      // Side of the plane of a centre that lies on it: sign(n . (e, e^2, e^3)),
      // n_d being the orientation of the projection along axis d.
      int tie = 0;
      for (int d = 0; d < 3 && tie == 0; ++d) {
        const int du = (d + 1) % 3, dv = (d + 2) % 3;
        const Vec3d &A0 = mesh.positions[t[0]], &B0 = mesh.positions[t[1]], &C0 = mesh.positions[t[2]];
        tie = orient2d({A0[du], A0[dv]}, {B0[du], B0[dv]}, {C0[du], C0[dv]});
      }
      const double* p[3] = {q[0], o > 0 ? q[1] : q[2], o > 0 ? q[2] : q[1]};
      const double umin = std::min({q[0][0], q[1][0], q[2][0]}), umax = std::max({q[0][0], q[1][0], q[2][0]});
      const double vmin = std::min({q[0][1], q[1][1], q[2][1]}), vmax = std::max({q[0][1], q[1][1], q[2][1]});
      const int iu0 = std::max(0, static_cast<int>(std::floor((umin - g.origin[u]) / g.h - 0.5)));
      const int iu1 = std::min(n[u] - 1, static_cast<int>(std::ceil((umax - g.origin[u]) / g.h - 0.5)));
      const int iv0 = std::max(0, static_cast<int>(std::floor((vmin - g.origin[v]) / g.h - 0.5)));
      const int iv1 = std::min(n[v] - 1, static_cast<int>(std::ceil((vmax - g.origin[v]) / g.h - 0.5)));
      // Plane a-coordinate at (cu, cv), for the first guess of the crossing voxel.
      const Vec3d& A = *P[0];
      const Vec3d& B = *P[1];
      const Vec3d& C = *P[2];
      const Vec3d nrm = geom::cross(geom::sub(B, A), geom::sub(C, A));
      for (int iv = iv0; iv <= iv1; ++iv) {
        const double cv = g.origin[v] + (iv + 0.5) * g.h;
        for (int iu = iu0; iu <= iu1; ++iu) {
          const double cu = g.origin[u] + (iu + 0.5) * g.h;
          if (cu < umin || cu > umax || cv < vmin || cv > vmax) continue;
          if (!inside_perturbed(p, cu, cv, u < v)) continue;
          // Voxel k lies before the crossing when its (perturbed) centre is
          // below the plane along +a.
          auto before = [&](int k) {
            Vec3d x;
            x[u] = cu;
            x[v] = cv;
            x[a] = g.origin[a] + (k + 0.5) * g.h;
            int side = orient3d(A, B, C, x);
            if (side == 0) side = tie;
            return side * o < 0;
          };
          double depth = A[a];
          if (nrm[a] != 0) depth = A[a] - (nrm[u] * (cu - A[u]) + nrm[v] * (cv - A[v])) / nrm[a];
          int K = static_cast<int>(std::clamp(std::floor((depth - g.origin[a]) / g.h + 0.5), 0.0, double(n[a])));
          while (K > 0 && !before(K - 1)) --K;
          while (K < n[a] && before(K)) ++K;
          const size_t idx = (size_t(iv) * n[u] + iu) * (n[a] + 1) + K;
          add[idx] += o;
          flip[idx] ^= 1;
        }
      }
    }
    g.inside[a].assign(nv, 0);
    g.winding[a].assign(nv, 0);
    for (int iv = 0; iv < n[v]; ++iv)
      for (int iu = 0; iu < n[u]; ++iu) {
        const size_t col = (size_t(iv) * n[u] + iu) * (n[a] + 1);
        int32_t w = add[col + n[a]];
        uint8_t par = flip[col + n[a]];
        for (int k = n[a] - 1; k >= 0; --k) {
          const size_t vox = size_t(iu) * stride[u] + size_t(iv) * stride[v] + size_t(k) * stride[a];
          g.inside[a][vox] = par;
          g.winding[a][vox] = static_cast<int16_t>(std::clamp(w, -32768, 32767));
          w += add[col + k];
          par ^= flip[col + k];
        }
      }
  });
  return g;
}

}  // namespace geom
