// The bit-by-bit comparison of a GPU slicemap with the CPU rasterizer, each
// differing bit classified by the rule choices that decide it (exact
// predicates on the input, the gpu and llvmpipe snappings' integer edge
// functions, and depth tolerances), and the raw dump reader.
// Based on: thesis ch. 7 §3.1-3.4 (slicemap layout, surface and solid
// voxelization), SPEC.md "GPU outputs".
#include "check/gpu_slicemap_check.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "geom/predicates.h"
#include "geom/vec.h"
#include "vis/exact_grid.h"
#include "vis/perspective_camera.h"
#include "vis/raster.h"

namespace check {
namespace {

using geom::Vec3d;
using vis::Int128;

// One rule set's decision at the column's sample point.
struct Decision {
  bool covers = false;  // the sample is covered
  bool tie = false;     // the sample lies on the closed triangle's boundary (an edge function is 0)
};

// Coverage of pixel (u, v) by a set-up triangle, and whether it is a tie.
Decision snapped_decision(const vis::TriangleSetup& t, int u, int v) {
  Decision d;
  vis::for_each_covered_pixel(t, u, u, v, v, [&](int, int) { d.covers = true; });
  const Int128 px = Int128(u) * vis::kSubPixelScale + vis::kSubPixelScale / 2;
  const Int128 py = Int128(v) * vis::kSubPixelScale + vis::kSubPixelScale / 2;
  bool inside_closed = true, on_edge = false;
  for (int i = 0; i < 3; ++i) {
    const Int128 e = t.a[i] * px + t.b[i] * py + t.c[i];
    inside_closed = inside_closed && e >= 0;
    on_edge = on_edge || e == 0;
  }
  d.tie = inside_closed && on_edge;
  return d;
}

// The depth models: the double plane through the unsnapped vertices, the
// gpu rules' double plane through the snapped ones, llvmpipe's binary32 plane.
enum Model { kUnsnapped = 0, kSnapped = 1, kBinary32 = 2 };

// What one triangle does at one column, under each rule set.
struct Candidate {
  Decision exact, gpu, llvmpipe;
  std::array<Vec3d, 3> p;               // world (u, v, w) coordinates, positive orientation
  bool exact_ok = false;                // nonzero exact projected area
  bool has[3] = {false, false, false};  // the depth models present, by Model
  double by[3] = {0, 0, 0};             // their crossing depths (slices) at the sample
  double t[3] = {0, 0, 0};              // the same packed: t[0 .. nt)
  int nt = 0;
  double tol = 0;         // binary32 interpolation tolerance
  double snap_shift = 0;  // depth shift of 1/256-pixel vertex moves
  bool covers_any() const { return exact.covers || gpu.covers || llvmpipe.covers; }
  bool coverage_differs() const {
    return exact.covers != gpu.covers || exact.covers != llvmpipe.covers || gpu.covers != llvmpipe.covers;
  }
  bool tie() const { return exact.tie || gpu.tie || llvmpipe.tie; }
  // Models a and b put the crossing on different sides of boundary b0.
  bool straddles(double b0, Model a, Model b) const { return has[a] && has[b] && (by[a] >= b0) != (by[b] >= b0); }
  // Some depth model within `slack` of `b`.
  bool near(double b, double slack) const {
    for (int i = 0; i < nt; ++i)
      if (std::fabs(t[i] - b) <= slack) return true;
    return false;
  }
};

}  // namespace

geom::Result<GpuSlicemapCounts> compare_gpu_slicemap(const geom::Mesh& mesh, const vis::Slicemap& cpu,
                                                     const vis::PackedBits& gpu, vis::VoxelMode mode,
                                                     vis::RasterRules rules, const GpuCheckOptions& options) {
  // The depth model of the CPU result.
  const Model reference = rules == vis::RasterRules::kGpu        ? kSnapped
                          : rules == vis::RasterRules::kLlvmpipe ? kBinary32
                                                                 : kUnsnapped;
  const bool solid = mode == vis::VoxelMode::kSolid;
  if (!solid && mode != vis::VoxelMode::kSurface)
    return geom::Status(
        geom::Error::kInvalidArgument,
        std::string("GPU slicemaps are compared in the modes surface and solid, not ") + vis::to_string(mode));
  const vis::GridSpec& g = cpu.grid();
  if (cpu.slicing() != vis::Slicing::kUniform)
    return geom::Status(geom::Error::kInvalidArgument, "GPU slicemaps are compared with uniform slicing");
  const bool persp = g.perspective;
  const vis::PerspectiveCamera cam(persp ? g : vis::GridSpec());
  const vis::ExactCamera ecam = cam.exact();
  const int W = g.width(), H = g.height(), N = g.depth();
  if (gpu.width != W || gpu.height != H)
    return geom::Status(geom::Error::kBadInput, "the GPU image is " + std::to_string(gpu.width) + "x" +
                                                    std::to_string(gpu.height) + ", the grid's image " +
                                                    std::to_string(W) + "x" + std::to_string(H));
  if (gpu.words_per_column < 0 || gpu.bits.size() != size_t(W) * H * size_t(gpu.words_per_column))
    return geom::Status(geom::Error::kBadInput, "the GPU image's words do not match its size");
  const int cw = cpu.words_per_column(), gw = gpu.words_per_column;
  const int axes[3] = {g.u_axis(), g.v_axis(), g.axis};
  vis::ExactAxis ax[3];
  for (int c = 0; c < 3; ++c) ax[c] = vis::ExactAxis{g.min[axes[c]], g.max[axes[c]], g.res[axes[c]]};

  GpuSlicemapCounts out;
  out.bits = uint64_t(W) * H * N;
  out.per_column.assign(size_t(W) * H, 0);
  // The differing columns first: most outputs differ nowhere or in few places.
  std::vector<uint32_t> columns;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const uint64_t* a = cpu.column(u, v);
      const uint64_t* b = gpu.bits.data() + (size_t(v) * W + u) * gw;
      bool differs = false;
      for (int w = 0; w < std::max(cw, gw) && !differs; ++w) differs = (w < cw ? a[w] : 0) != (w < gw ? b[w] : 0);
      if (differs) columns.push_back(uint32_t(v) * W + u);
    }
  if (columns.empty()) return out;

  // Grid-space vertices (perspective: camera coordinates) and a bucket grid
  // of the projected triangles.
  std::vector<Vec3d> gv(mesh.positions.size());
  for (size_t i = 0; i < gv.size(); ++i)
    gv[i] = persp ? cam.f.to_camera(mesh.positions[i]) : g.to_grid_space(mesh.positions[i]);
  // A triangle in grid space: itself, or its (px, py, q) pieces clipped at the eye, as the rasterizer has them.
  auto pieces_of = [&](const std::array<uint32_t, 3>& tri, std::array<std::array<Vec3d, 3>, 2>& pc) {
    if (!persp) {
      pc[0] = {gv[tri[0]], gv[tri[1]], gv[tri[2]]};
      return 1;
    }
    return vis::clip_and_project(cam, {gv[tri[0]], gv[tri[1]], gv[tri[2]]}, pc);
  };
  const int BW = std::min(W, 256), BH = std::min(H, 256);
  std::vector<std::vector<uint32_t>> bucket(size_t(BW) * BH);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    std::array<std::array<Vec3d, 3>, 2> pc;
    const int np = pieces_of(mesh.triangles[t], pc);
    for (int k = 0; k < np; ++k)
      for (const Vec3d& q : pc[k]) {
        x0 = std::min(x0, q[0]), x1 = std::max(x1, q[0]);
        y0 = std::min(y0, q[1]), y1 = std::max(y1, q[1]);
      }
    if (!(x0 <= x1) || !(y0 <= y1) || x1 + 1 < 0 || y1 + 1 < 0 || x0 - 1 > W || y0 - 1 > H) continue;
    const int bx0 = std::clamp(int(std::floor((x0 - 1) / W * BW)), 0, BW - 1);
    const int bx1 = std::clamp(int(std::floor((x1 + 1) / W * BW)), 0, BW - 1);
    const int by0 = std::clamp(int(std::floor((y0 - 1) / H * BH)), 0, BH - 1);
    const int by1 = std::clamp(int(std::floor((y1 + 1) / H * BH)), 0, BH - 1);
    for (int by = by0; by <= by1; ++by)
      for (int bx = bx0; bx <= bx1; ++bx) bucket[size_t(by) * BW + bx].push_back(uint32_t(t));
  }
  // Slice coordinate of a depth attribute (perspective: q = 1/depth).
  auto slice = [&](double a) { return persp ? cam.slice_of(a) : a; };
  auto slice32 = [&](float a) { return persp ? cam.slice_of_binary32(a) : double(a); };

  std::vector<std::vector<GpuBitDiff>> found(columns.size());
  tbb::parallel_for(size_t(0), columns.size(), [&](size_t ci) {
    const int u = int(columns[ci] % uint32_t(W)), v = int(columns[ci] / uint32_t(W));
    const double cx = u + 0.5, cy = v + 0.5;
    const int64_t hu = 2 * int64_t(u) + 1, hv = 2 * int64_t(v) + 1;
    std::vector<Candidate> cands;
    const int bx = std::min(BW - 1, int(cx / W * BW)), by = std::min(BH - 1, int(cy / H * BH));
    for (uint32_t t : bucket[size_t(by) * BW + bx]) {
      const auto& tri = mesh.triangles[t];
      std::array<std::array<Vec3d, 3>, 2> pc;
      const int np = pieces_of(tri, pc);
      bool near_box = false;
      for (int k = 0; k < np; ++k) {
        const auto& q = pc[k];
        near_box = near_box ||
                   !(cx < std::min({q[0][0], q[1][0], q[2][0]}) - 1 || cx > std::max({q[0][0], q[1][0], q[2][0]}) + 1 ||
                     cy < std::min({q[0][1], q[1][1], q[2][1]}) - 1 || cy > std::max({q[0][1], q[1][1], q[2][1]}) + 1);
      }
      if (!near_box) continue;
      Candidate c;
      // The snapped rules on each piece (a sample lies in at most one piece, or on their shared edge).
      for (int k = 0; k < np; ++k) {
        vis::TriangleSetup s;
        if (vis::setup_triangle(pc[k], s) == vis::SetupResult::kOk) {
          const Decision d = snapped_decision(s, u, v);
          if (d.covers || !c.has[kSnapped]) c.by[kSnapped] = slice(vis::depth_at_pixel(s, u, v));
          c.has[kSnapped] = true;
          c.gpu.covers = c.gpu.covers || d.covers;
          c.gpu.tie = c.gpu.tie || d.tie;
        }
        vis::LlvmpipePlane lp;
        if (vis::setup_triangle_llvmpipe(pc[k], s, lp) == vis::SetupResult::kOk) {
          const Decision d = snapped_decision(s, u, v);
          if (d.covers || !c.has[kBinary32]) c.by[kBinary32] = slice32(lp.at(u, v));
          c.has[kBinary32] = true;
          c.llvmpipe.covers = c.llvmpipe.covers || d.covers;
          c.llvmpipe.tie = c.llvmpipe.tie || d.tie;
        }
      }
      double grad = 0;  // |∂t/∂u| + |∂t/∂v| at the sample
      if (!persp) {
        for (int i = 0; i < 3; ++i)
          for (int a = 0; a < 3; ++a) c.p[i][a] = mesh.positions[tri[i]][axes[a]];
        const int o = geom::orient2d({c.p[0][0], c.p[0][1]}, {c.p[1][0], c.p[1][1]}, {c.p[2][0], c.p[2][1]});
        std::array<Vec3d, 3> qq = pc[0];
        if (o < 0) std::swap(c.p[1], c.p[2]), std::swap(qq[1], qq[2]);
        c.exact_ok = o != 0;
        if (c.exact_ok) {
          bool in = true, closed = true, zero = false;
          for (int i = 0; i < 3; ++i) {
            const Vec3d& a = c.p[i];
            const Vec3d& b = c.p[(i + 1) % 3];
            const int sg = vis::orient2d_at({a[0], a[1]}, {b[0], b[1]}, ax[0], hu, ax[1], hv);
            const bool top_left = b[1] < a[1] || (b[1] == a[1] && b[0] > a[0]);
            in = in && (sg > 0 || (sg == 0 && top_left));
            closed = closed && sg >= 0;
            zero = zero || sg == 0;
          }
          c.exact = {in, closed && zero};
          const double dx1 = qq[1][0] - qq[0][0], dy1 = qq[1][1] - qq[0][1], dz1 = qq[1][2] - qq[0][2];
          const double dx2 = qq[2][0] - qq[0][0], dy2 = qq[2][1] - qq[0][1], dz2 = qq[2][2] - qq[0][2];
          const double D = dx1 * dy2 - dx2 * dy1;
          const double gx = (dz1 * dy2 - dz2 * dy1) / D, gy = (dx1 * dz2 - dx2 * dz1) / D;
          const double t = qq[0][2] + gx * (cx - qq[0][0]) + gy * (cy - qq[0][1]);
          if (std::isfinite(t) && std::isfinite(gx) && std::isfinite(gy)) {
            c.has[kUnsnapped] = true, c.by[kUnsnapped] = t;
            grad = std::fabs(gx) + std::fabs(gy);
          }
        }
      } else {
        // Exactly on the camera-space triangle: the forward ray of the pixel centre (vis/exact_grid.h).
        std::array<Vec3d, 3> cc{gv[tri[0]], gv[tri[1]], gv[tri[2]]};
        for (int i = 0; i < 3; ++i) c.p[i] = mesh.positions[tri[i]];
        const int o = vis::persp_orient(ecam, c.p[0], c.p[1], c.p[2]);
        if (o < 0) std::swap(c.p[1], c.p[2]), std::swap(cc[1], cc[2]);
        c.exact_ok = o != 0;
        if (c.exact_ok) {
          bool in = true, closed = true, zero = false;
          for (int i = 0; i < 3; ++i) {
            int sg = vis::persp_edge(ecam, c.p[i], c.p[(i + 1) % 3], hu, hv);
            closed = closed && sg >= 0;
            zero = zero || sg == 0;
            for (int k = 0; k < 2 && sg == 0; ++k) sg = vis::persp_edge_dir(ecam, c.p[i], c.p[(i + 1) % 3], k);
            in = in && sg > 0;
          }
          c.exact = {in, closed && zero};
          // The crossing along the pixel's ray Q: depth λ with n · (λQ − A) = 0.
          const Vec3d Q = cam.ray(u, v);
          const Vec3d& A = cc[0];
          const Vec3d n = geom::cross(geom::sub(cc[1], A), geom::sub(cc[2], A));
          const double lambda = geom::dot(n, A) / geom::dot(n, Q);
          // d t / d pixel from the q plane of the first piece, times dt/dq = −inv_slice / q².
          const auto& q = pc[0];
          const double dx1 = q[1][0] - q[0][0], dy1 = q[1][1] - q[0][1], dz1 = q[1][2] - q[0][2];
          const double dx2 = q[2][0] - q[0][0], dy2 = q[2][1] - q[0][1], dz2 = q[2][2] - q[0][2];
          const double D = dx1 * dy2 - dx2 * dy1;
          const double gq = (std::fabs(dz1 * dy2 - dz2 * dy1) + std::fabs(dx1 * dz2 - dx2 * dz1)) / std::fabs(D);
          const double t = (lambda - cam.near) * cam.inv_slice;
          if (np > 0 && lambda > 0 && std::isfinite(t) && std::isfinite(gq)) {
            c.has[kUnsnapped] = true, c.by[kUnsnapped] = t;
            grad = gq * cam.inv_slice * lambda * lambda;
          }
        }
      }
      for (int m = 0; m < 3; ++m)
        if (c.has[m]) c.t[c.nt++] = c.by[m];
      if (c.nt == 0 || !(c.covers_any() || c.tie())) continue;
      double tmax = 0;
      for (int i = 0; i < c.nt; ++i) tmax = std::max(tmax, std::fabs(c.t[i]));
      c.tol = std::ldexp(1.0, -20) * (1 + tmax + grad * (W + H));
      c.snap_shift = 2 * grad / 256;
      cands.push_back(c);
    }
    // The triangles that set (surface) or toggle (solid) cell s.
    auto affects = [&](const Candidate& c, int s) {
      if (solid) {
        for (int i = 0; i < c.nt; ++i)
          if (c.t[i] + c.tol + c.snap_shift >= s + 0.5) return true;
        return false;
      }
      for (int i = 0; i < c.nt; ++i)
        if (c.t[i] >= s - c.tol - c.snap_shift && c.t[i] <= s + 1 + c.tol + c.snap_shift) return true;
      return false;
    };
    auto exact_depth_tie = [&](const Candidate& c, int64_t h) {
      if (!c.exact_ok) return false;
      if (persp) return vis::persp_depth(ecam, c.p[0], c.p[1], c.p[2], hu, hv, h) == 0;
      return vis::orient3d_at(c.p[0], c.p[1], c.p[2], ax[0], hu, ax[1], hv, ax[2], h) == 0;
    };
    // The boundaries bit s depends on: its centre (solid), its two bounds (surface).
    auto boundaries = [&](int s, double b[2]) {
      if (solid) return b[0] = s + 0.5, 1;
      return b[0] = s, b[1] = s + 1, 2;
    };
    auto classify = [&](int s) {
      for (const Candidate& c : cands)
        if (c.tie() && affects(c, s)) return GpuBitClass::kCoverageTie;
      for (const Candidate& c : cands)
        if (c.coverage_differs() && affects(c, s)) return GpuBitClass::kSnapping;
      double b[2];
      const int nb = boundaries(s, b);
      // Another depth model than the CPU's puts the crossing on the other
      // side of the boundary: binary32 against double arithmetic is a depth
      // tie (first: every GPU interpolates in binary32); a model with snapped
      // vertices against one without, snapping.
      auto straddled = [&](const Candidate& c, bool snapping) {
        for (int m = 0; m < 3; ++m) {
          if (m == reference || (m == kSnapped || reference == kSnapped) != snapping) continue;
          for (int i = 0; i < nb; ++i)
            if (c.straddles(b[i], Model(m), reference)) return true;
        }
        return false;
      };
      for (const Candidate& c : cands)
        if (c.covers_any() && straddled(c, false)) return GpuBitClass::kDepthTie;
      for (const Candidate& c : cands)
        if (c.covers_any() && straddled(c, true)) return GpuBitClass::kSnapping;
      // Then the windows, for arithmetic or snapping neither model has.
      for (const Candidate& c : cands)
        for (int i = 0; i < nb && c.covers_any(); ++i)
          if (c.near(b[i], c.tol) || exact_depth_tie(c, solid ? 2 * int64_t(s) + 1 : 2 * int64_t(s) + 2 * i))
            return GpuBitClass::kDepthTie;
      // Another snapping than the two modelled ones (within 2/256 pixel of the vertices' moves).
      for (const Candidate& c : cands)
        for (int i = 0; i < nb && c.covers_any(); ++i)
          if (c.near(b[i], c.tol + c.snap_shift)) return GpuBitClass::kSnapping;
      return GpuBitClass::kUnexplained;
    };
    const uint64_t* a = cpu.column(u, v);
    const uint64_t* b = gpu.bits.data() + (size_t(v) * W + u) * gw;
    for (int w = 0; w < std::max(cw, gw); ++w) {
      uint64_t x = (w < cw ? a[w] : 0) ^ (w < gw ? b[w] : 0);
      while (x) {
        const int bit = __builtin_ctzll(x);
        x &= x - 1;
        GpuBitDiff d;
        d.u = u, d.v = v, d.s = w * 64 + bit;
        d.gpu = w < gw && ((b[w] >> bit) & 1);
        if (d.s < N) {
          d.voxel = g.to_voxel(u, v, d.s);
          d.cls = classify(d.s);
        } else {
          d.voxel = {-1, -1, -1};
        }
        found[ci].push_back(d);
      }
    }
  });
  for (size_t ci = 0; ci < columns.size(); ++ci)
    for (const GpuBitDiff& d : found[ci]) {
      ++out.differing;
      ++out.per_column[columns[ci]];
      if (d.s >= N) ++out.beyond_depth;
      switch (d.cls) {
        case GpuBitClass::kCoverageTie: ++out.coverage_tie; break;
        case GpuBitClass::kSnapping: ++out.snapping; break;
        case GpuBitClass::kDepthTie: ++out.depth_tie; break;
        case GpuBitClass::kUnexplained: ++out.unexplained; break;
      }
      if (out.first.size() < options.max_listed) out.first.push_back(d);
    }
  return out;
}

geom::Result<vis::PackedBits> decode_gpu_raw(std::string_view bytes, const std::string& name, int width, int height,
                                             int channels) {
  if (width < 1 || height < 1 || channels < 1)
    return geom::Status(geom::Error::kInvalidArgument, "raw dump sizes must be at least 1");
  const uint64_t expected = uint64_t(width) * uint64_t(height) * uint64_t(channels) * 4;
  if (bytes.size() != expected)
    return geom::Status(geom::Error::kBadInput, name + ": " + std::to_string(bytes.size()) + " bytes, expected " +
                                                    std::to_string(expected) + " (" + std::to_string(width) + " x " +
                                                    std::to_string(height) + " x " + std::to_string(channels) +
                                                    " little-endian uint32)");
  vis::PackedBits p;
  p.width = width;
  p.height = height;
  p.words_per_column = (channels + 1) / 2;
  p.bits.assign(size_t(width) * height * p.words_per_column, 0);
  const auto* q = reinterpret_cast<const unsigned char*>(bytes.data());
  for (size_t px = 0; px < size_t(width) * height; ++px)
    for (int c = 0; c < channels; ++c) {
      const unsigned char* e = q + (px * channels + c) * 4;
      const uint64_t x = uint64_t(e[0]) | uint64_t(e[1]) << 8 | uint64_t(e[2]) << 16 | uint64_t(e[3]) << 24;
      p.bits[px * p.words_per_column + c / 2] |= x << (32 * (c & 1));
    }
  return p;
}

}  // namespace check
