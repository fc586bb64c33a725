// The voxel-by-voxel comparison of a slicemap with column rays: per column
// parity or hit cells of the reference, and an exact classification of every
// disagreeing voxel (exact predicates at grid samples on the input coordinates).
// Based on: thesis ch. 7 §3.4 (parity along a view ray), SPEC.md solid semantics.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "check/voxelize_check.h"
#include "geom/predicates.h"
#include "vis/exact_grid.h"
#include "vis/perspective_camera.h"

namespace check {
namespace {

using geom::Vec3d;
using vis::ExactAxis;
using vis::ExactCamera;
using vis::GridSpec;
using vis::PerspectiveCamera;
using vis::RasterRules;
using vis::Slicemap;
using vis::Slicing;
using vis::VoxelMode;

// Distance from (px, py) to the segment a-b (2D).
double seg_dist(double px, double py, const Vec3d& a, const Vec3d& b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1], L2 = dx * dx + dy * dy;
  double s = L2 > 0 ? ((px - a[0]) * dx + (py - a[1]) * dy) / L2 : 0;
  s = std::clamp(s, 0.0, 1.0);
  return std::hypot(px - a[0] - s * dx, py - a[1] - s * dy);
}

struct Candidate {
  std::array<Vec3d, 3> p;  // world (u, v, w), positive orientation
  std::array<Vec3d, 3> g;  // grid space, same order
  bool covers = false;     // exact rules cover the column centre
  double edge_dist = 0;    // grid-space distance of the column centre to the projected boundary
  double depth = 0;        // approximate crossing depth (slice units), when the plane is defined
  double grad = 0;         // |gx| + |gy| (slice units per pixel)
  bool plane_ok = false;
};

}  // namespace

geom::Result<VoxelCheckCounts> check_voxelization(const geom::Mesh& mesh, const Slicemap& ours, VoxelMode mode,
                                                  RasterRules rules, const ColumnRayFn& rays,
                                                  const VoxelCheckOptions& options) {
  if (mode != VoxelMode::kSolid && mode != VoxelMode::kSurface)
    return geom::Status(geom::Error::kInvalidArgument,
                        std::string("check voxelize compares the modes solid and surface, not ") + to_string(mode));
  if (ours.slicing() != Slicing::kUniform)
    return geom::Status(geom::Error::kInvalidArgument, "check voxelize needs uniform slicing");
  const GridSpec& g = ours.grid();
  const int W = g.width(), H = g.height(), N = g.depth();
  const int axes[3] = {g.u_axis(), g.v_axis(), g.axis};
  ExactAxis ax[3];
  double mincell = 1e300, mag = 0;
  for (int c = 0; c < 3; ++c) {
    ax[c] = ExactAxis{g.min[axes[c]], g.max[axes[c]], g.res[axes[c]]};
    mincell = std::min(mincell, g.cell_size(c));
    mag = std::max({mag, g.max[c] - g.min[c], std::fabs(g.min[c]), std::fabs(g.max[c])});
  }
  const bool persp = g.perspective;
  const PerspectiveCamera cam(persp ? g : GridSpec());
  const ExactCamera ecam = cam.exact();
  if (persp) {
    // Pixel footprints at the near plane and the slice thickness; the size of the scene seen.
    mincell = std::min({g.near * g.cell_size(0), g.near * g.cell_size(1), g.cell_size(2)});
    mag = g.far;
    for (int c = 0; c < 3; ++c) mag = std::max(mag, std::fabs(g.eye[c]));
  }
  const double tol_world = options.reference_tolerance > 0 ? options.reference_tolerance : 1e-5 * mag;
  const double tol = tol_world / mincell;  // in grid units (pixels or slices), generous
  const double snap = 2.0 / 256;           // twice the 1/512-pixel snapping distance

  // Grid-space vertices and a 2D bucket index of the projected triangles.
  std::vector<Vec3d> gv(mesh.positions.size()), cv;
  if (persp) {
    cv.resize(gv.size());
    for (size_t i = 0; i < gv.size(); ++i) {
      cv[i] = cam.f.to_camera(mesh.positions[i]);
      gv[i] = cam.project(cv[i]);
    }
  } else {
    for (size_t i = 0; i < gv.size(); ++i) gv[i] = g.to_grid_space(mesh.positions[i]);
  }
  // Perspective: the projected pieces of a triangle (clipped at the eye).
  auto pieces_of = [&](const std::array<uint32_t, 3>& tri, std::array<std::array<Vec3d, 3>, 2>& pc) {
    return clip_and_project(cam, {cv[tri[0]], cv[tri[1]], cv[tri[2]]}, pc);
  };
  const int BW = std::min(W, 256), BH = std::min(H, 256);
  std::vector<std::vector<uint32_t>> bucket(static_cast<size_t>(BW) * BH);
  const double slack = 1.0 + tol;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    if (persp) {
      std::array<std::array<Vec3d, 3>, 2> pc;
      const int np = pieces_of(tri, pc);
      for (int k = 0; k < np; ++k)
        for (const Vec3d& q : pc[k]) {
          x0 = std::min(x0, q[0]), x1 = std::max(x1, q[0]);
          y0 = std::min(y0, q[1]), y1 = std::max(y1, q[1]);
        }
    } else {
      for (uint32_t i : tri) {
        x0 = std::min(x0, gv[i][0]), x1 = std::max(x1, gv[i][0]);
        y0 = std::min(y0, gv[i][1]), y1 = std::max(y1, gv[i][1]);
      }
    }
    if (!(x0 <= x1)) continue;
    x0 = std::max(x0, -1e9), y0 = std::max(y0, -1e9), x1 = std::min(x1, 1e9), y1 = std::min(y1, 1e9);
    if (x1 + slack < 0 || y1 + slack < 0 || x0 - slack > W || y0 - slack > H) continue;
    const int bx0 = std::clamp(int(std::floor((x0 - slack) / W * BW)), 0, BW - 1);
    const int bx1 = std::clamp(int(std::floor((x1 + slack) / W * BW)), 0, BW - 1);
    const int by0 = std::clamp(int(std::floor((y0 - slack) / H * BH)), 0, BH - 1);
    const int by1 = std::clamp(int(std::floor((y1 + slack) / H * BH)), 0, BH - 1);
    for (int by = by0; by <= by1; ++by)
      for (int bx = bx0; bx <= bx1; ++bx) bucket[size_t(by) * BW + bx].push_back(uint32_t(t));
  }

  std::vector<VoxelCheckCounts> rows(H);
  tbb::parallel_for(0, H, [&](int v) {
    VoxelCheckCounts& rc = rows[v];
    std::vector<uint8_t> ref(N), truth(N);
    std::vector<Candidate> cands;
    for (int u = 0; u < W; ++u) {
      ++rc.columns;
      rc.voxels += uint64_t(N);
      // The reference column.
      std::vector<ColumnHit> hits = rays(u, v);
      std::fill(ref.begin(), ref.end(), 0);
      const double wmin = persp ? g.near : g.min[g.axis], dw = g.cell_size(g.axis);
      if (mode == VoxelMode::kSolid) {
        std::vector<double> d;
        d.reserve(hits.size());
        for (auto& h : hits) d.push_back(h.depth);
        std::sort(d.begin(), d.end());
        size_t behind = d.size();  // hits with depth >= centre k
        size_t first = 0;
        for (int k = 0; k < N; ++k) {
          const double c = wmin + (double(k) + 0.5) * dw;
          while (first < d.size() && d[first] < c) ++first;
          behind = d.size() - first;
          ref[k] = uint8_t(behind & 1);
        }
      } else {
        for (auto& h : hits) {
          const double t = (h.depth - wmin) / dw;
          if (!(t >= 0) || !(t <= N)) continue;
          ref[std::min(int(std::floor(t)), N - 1)] = 1;
        }
      }
      const uint64_t* col = ours.column(u, v);
      bool any = false;
      for (int k = 0; k < N && !any; ++k) any = ref[k] != ((col[k >> 6] >> (k & 63)) & 1);
      if (!any) continue;

      // The exact truth of this column, from the candidate triangles.
      const double cx = u + 0.5, cy = v + 0.5;
      cands.clear();
      const int bx = std::min(BW - 1, int(cx / W * BW)), by = std::min(BH - 1, int(cy / H * BH));
      for (uint32_t t : bucket[size_t(by) * BW + bx]) {
        const auto& tri = mesh.triangles[t];
        Candidate c;
        if (persp) {
          for (int i = 0; i < 3; ++i) c.p[i] = mesh.positions[tri[i]], c.g[i] = cv[tri[i]];
          const int o = persp_orient(ecam, c.p[0], c.p[1], c.p[2]);
          if (o < 0) std::swap(c.p[1], c.p[2]), std::swap(c.g[1], c.g[2]);
          std::array<std::array<Vec3d, 3>, 2> pc;
          const int np = pieces_of(tri, pc);
          c.edge_dist = 1e300;
          bool near_box = false;
          for (int k = 0; k < np; ++k) {
            const double x0 = std::min({pc[k][0][0], pc[k][1][0], pc[k][2][0]}),
                         x1 = std::max({pc[k][0][0], pc[k][1][0], pc[k][2][0]});
            const double y0 = std::min({pc[k][0][1], pc[k][1][1], pc[k][2][1]}),
                         y1 = std::max({pc[k][0][1], pc[k][1][1], pc[k][2][1]});
            near_box = near_box || !(cx < x0 - slack || cx > x1 + slack || cy < y0 - slack || cy > y1 + slack);
            for (int i = 0; i < 3; ++i)
              c.edge_dist = std::min(c.edge_dist, seg_dist(cx, cy, pc[k][i], pc[k][(i + 1) % 3]));
          }
          if (!near_box) continue;
          if (o != 0) {
            bool in = true;
            for (int i = 0; i < 3 && in; ++i) {
              int sg = persp_edge(ecam, c.p[i], c.p[(i + 1) % 3], 2 * int64_t(u) + 1, 2 * int64_t(v) + 1);
              for (int k = 0; k < 2 && sg == 0; ++k) sg = persp_edge_dir(ecam, c.p[i], c.p[(i + 1) % 3], k);
              in = sg > 0;
            }
            c.covers = in;
            // Approximate crossing depth along the pixel's ray, and the slice
            // coordinate's screen gradient from the q = 1/depth plane.
            const Vec3d Q = cam.ray(u, v);
            const Vec3d& A = c.g[0];
            const Vec3d e1{c.g[1][0] - A[0], c.g[1][1] - A[1], c.g[1][2] - A[2]};
            const Vec3d e2{c.g[2][0] - A[0], c.g[2][1] - A[1], c.g[2][2] - A[2]};
            const Vec3d n{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
            const double nQ = n[0] * Q[0] + n[1] * Q[1] + n[2] * Q[2];
            const double lambda = (n[0] * A[0] + n[1] * A[1] + n[2] * A[2]) / nQ;
            if (np > 0 && std::isfinite(lambda) && lambda > 0) {
              const auto& q = pc[0];
              const double dx1 = q[1][0] - q[0][0], dy1 = q[1][1] - q[0][1], dz1 = q[1][2] - q[0][2];
              const double dx2 = q[2][0] - q[0][0], dy2 = q[2][1] - q[0][1], dz2 = q[2][2] - q[0][2];
              const double D = dx1 * dy2 - dx2 * dy1;
              if (D != 0) {
                const double gx = (dz1 * dy2 - dz2 * dy1) / D, gy = (dx1 * dz2 - dx2 * dz1) / D;
                c.depth = cam.slice_of(1.0 / lambda);
                c.grad = (std::fabs(gx) + std::fabs(gy)) * cam.inv_slice * lambda * lambda;
                c.plane_ok = std::isfinite(c.depth) && std::isfinite(c.grad);
              }
            }
          }
          cands.push_back(c);
          continue;
        }
        for (int i = 0; i < 3; ++i) {
          c.g[i] = gv[tri[i]];
          for (int a = 0; a < 3; ++a) c.p[i][a] = mesh.positions[tri[i]][axes[a]];
        }
        double x0 = std::min({c.g[0][0], c.g[1][0], c.g[2][0]}), x1 = std::max({c.g[0][0], c.g[1][0], c.g[2][0]});
        double y0 = std::min({c.g[0][1], c.g[1][1], c.g[2][1]}), y1 = std::max({c.g[0][1], c.g[1][1], c.g[2][1]});
        if (cx < x0 - slack || cx > x1 + slack || cy < y0 - slack || cy > y1 + slack) continue;
        const int o = geom::orient2d({c.p[0][0], c.p[0][1]}, {c.p[1][0], c.p[1][1]}, {c.p[2][0], c.p[2][1]});
        if (o < 0) std::swap(c.p[1], c.p[2]), std::swap(c.g[1], c.g[2]);
        c.edge_dist = 1e300;
        for (int i = 0; i < 3; ++i) c.edge_dist = std::min(c.edge_dist, seg_dist(cx, cy, c.g[i], c.g[(i + 1) % 3]));
        if (o != 0) {
          bool in = true;
          for (int i = 0; i < 3 && in; ++i) {
            const Vec3d& a = c.p[i];
            const Vec3d& b = c.p[(i + 1) % 3];
            const int s = orient2d_at({a[0], a[1]}, {b[0], b[1]}, ax[0], 2 * int64_t(u) + 1, ax[1], 2 * int64_t(v) + 1);
            const bool top_left = b[1] < a[1] || (b[1] == a[1] && b[0] > a[0]);
            in = s > 0 || (s == 0 && top_left);
          }
          c.covers = in;
          const double dx1 = c.g[1][0] - c.g[0][0], dy1 = c.g[1][1] - c.g[0][1], dz1 = c.g[1][2] - c.g[0][2];
          const double dx2 = c.g[2][0] - c.g[0][0], dy2 = c.g[2][1] - c.g[0][1], dz2 = c.g[2][2] - c.g[0][2];
          const double D = dx1 * dy2 - dx2 * dy1;
          if (D != 0) {
            const double gx = (dz1 * dy2 - dz2 * dy1) / D, gy = (dx1 * dz2 - dx2 * dz1) / D;
            c.depth = c.g[0][2] + gx * (cx - c.g[0][0]) + gy * (cy - c.g[0][1]);
            c.grad = std::fabs(gx) + std::fabs(gy);
            c.plane_ok = std::isfinite(c.depth) && std::isfinite(c.grad);
          }
        }
        cands.push_back(c);
      }
      auto behind = [&](const Candidate& c, int64_t h) {  // ax_w(h) <= crossing
        if (persp) return persp_depth(ecam, c.p[0], c.p[1], c.p[2], 2 * int64_t(u) + 1, 2 * int64_t(v) + 1, h) <= 0;
        return orient3d_at(c.p[0], c.p[1], c.p[2], ax[0], 2 * int64_t(u) + 1, ax[1], 2 * int64_t(v) + 1, ax[2], h) <= 0;
      };
      std::fill(truth.begin(), truth.end(), 0);
      for (const Candidate& c : cands) {
        if (!c.covers) continue;
        if (mode == VoxelMode::kSolid) {
          // Toggle the prefix of centres at or before the crossing (exactly).
          int64_t m = c.plane_ok
                          ? std::clamp<int64_t>(int64_t(std::floor(std::clamp(c.depth + 0.5, -1.0, N + 1.0))), 0, N)
                          : N / 2;
          while (m > 0 && !behind(c, 2 * (m - 1) + 1)) --m;
          while (m < N && behind(c, 2 * m + 1)) ++m;
          for (int64_t k = 0; k < m; ++k) truth[k] ^= 1;
        } else {
          int64_t k =
              c.plane_ok ? std::clamp<int64_t>(int64_t(std::floor(std::clamp(c.depth, -1.0, N + 1.0))), 0, N - 1) : 0;
          while (k > 0 && !behind(c, 2 * k)) --k;
          while (k < N - 1 && behind(c, 2 * (k + 1))) ++k;
          if (!behind(c, 2 * k)) continue;
          const int far_side =
              persp ? persp_depth(ecam, c.p[0], c.p[1], c.p[2], 2 * int64_t(u) + 1, 2 * int64_t(v) + 1, 2 * int64_t(N))
                    : orient3d_at(c.p[0], c.p[1], c.p[2], ax[0], 2 * int64_t(u) + 1, ax[1], 2 * int64_t(v) + 1, ax[2],
                                  2 * int64_t(N));
          if (k == N - 1 && far_side < 0) continue;
          truth[k] = 1;
        }
      }
      for (int k = 0; k < N; ++k) {
        const bool o = (col[k >> 6] >> (k & 63)) & 1;
        if (truth[k] != ref[k]) ++rc.exact_vs_embree;
        if (o == bool(ref[k])) continue;
        ++rc.disagreements;
        const double target = mode == VoxelMode::kSolid ? k + 0.5 : double(k);
        auto near_depth = [&](double slack_depth, bool snap_scaled) {
          for (const Candidate& c : cands) {
            if (!c.plane_ok) continue;
            if (!c.covers && c.edge_dist > snap + tol) continue;
            const double lim = snap_scaled ? (c.grad + 1) * snap : slack_depth;
            if (std::fabs(c.depth - target) <= lim ||
                (mode == VoxelMode::kSurface && std::fabs(c.depth - (k + 1)) <= lim))
              return true;
          }
          return false;
        };
        double edge = 1e300;
        for (const Candidate& c : cands) edge = std::min(edge, c.edge_dist);
        if (o == bool(truth[k])) {
          if (near_depth(tol, false)) ++rc.tie_at_voxel_center;
          else if (edge <= tol) ++rc.embree_wrong_at_edge_or_vertex;
          else ++rc.embree_wrong_elsewhere;
        } else if (rules != RasterRules::kExact && (edge <= snap || near_depth(0, true))) {
          ++rc.gpu_snapping;
        } else {
          ++rc.ours_wrong;
          if (rc.ours_wrong_examples.size() < 20) {
            auto vox = g.to_voxel(u, v, k);
            rc.ours_wrong_examples.push_back(vox);
          }
        }
      }
    }
  });
  VoxelCheckCounts total;
  for (auto& r : rows) {
    total.columns += r.columns;
    total.voxels += r.voxels;
    total.disagreements += r.disagreements;
    total.embree_wrong_at_edge_or_vertex += r.embree_wrong_at_edge_or_vertex;
    total.tie_at_voxel_center += r.tie_at_voxel_center;
    total.embree_wrong_elsewhere += r.embree_wrong_elsewhere;
    total.gpu_snapping += r.gpu_snapping;
    total.ours_wrong += r.ours_wrong;
    total.exact_vs_embree += r.exact_vs_embree;
    for (auto& e : r.ours_wrong_examples)
      if (total.ours_wrong_examples.size() < 20) total.ours_wrong_examples.push_back(e);
  }
  return total;
}

}  // namespace check
