// Shading of the soft-shadow image: the visible fraction V times a Lambert
// term from interpolated vertex normals, or from the thesis' bent normals,
// and the 1/4-1/2-1/4 filter across discontinuities.
// Based on: thesis ch. 13 §3.3.3 ("l_bend = min_{F in adj(v)} dot(l, n_F)
// ... alpha := min(1, max(c l_bend, 0)), alpha l_f + (1 - alpha) l_bend.
// c := 3 works well"; "bent normals with respect to the source's center are
// often sufficient"), app. B (the 1/4, 1/2, 1/4 filter minimizing the L2
// error over unknown step positions; separable, so 3 x 3 is its square).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "geom/vec.h"
#include "vis/soft_shadows.h"

namespace vis {
namespace {

using geom::Vec3d;

// Unit face normal (zero for a degenerate face).
Vec3d face_normal(const geom::Mesh& m, size_t t) {
  const Vec3d& a = m.positions[m.triangles[t][0]];
  const Vec3d n =
      geom::cross(geom::sub(m.positions[m.triangles[t][1]], a), geom::sub(m.positions[m.triangles[t][2]], a));
  const double l = geom::norm(n);
  return l > 0 && std::isfinite(l) ? geom::scale(n, 1 / l) : Vec3d{0, 0, 0};
}

// Vertices welded by equal coordinates (index of the first equal position).
std::vector<uint32_t> welded(const geom::Mesh& m) {
  const size_t nv = m.positions.size();
  std::vector<uint32_t> order(nv), canon(nv);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    return m.positions[a] != m.positions[b] ? m.positions[a] < m.positions[b] : a < b;
  });
  for (size_t k = 0; k < nv; ++k)
    canon[order[k]] = k > 0 && m.positions[order[k]] == m.positions[order[k - 1]] ? canon[order[k - 1]] : order[k];
  return canon;
}

// Barycentric coordinates of p in the triangle (a, b, c), by projection onto its plane (double).
std::array<double, 3> barycentric(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d v0 = geom::sub(b, a), v1 = geom::sub(c, a), v2 = geom::sub(p, a);
  const double d00 = geom::dot(v0, v0), d01 = geom::dot(v0, v1), d11 = geom::dot(v1, v1);
  const double d20 = geom::dot(v2, v0), d21 = geom::dot(v2, v1);
  const double den = d00 * d11 - d01 * d01;
  if (!(den > 0)) return {1.0 / 3, 1.0 / 3, 1.0 / 3};
  const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
  return {1 - v - w, v, w};
}

}  // namespace

std::vector<Vec3d> shading_vertex_normals(const geom::Mesh& mesh) {
  const size_t nt = mesh.triangles.size();
  std::vector<Vec3d> out(nt * 3, Vec3d{0, 0, 0});
  if (mesh.corner_normals.size() == nt * 3) {
    for (size_t k = 0; k < nt * 3; ++k) out[k] = geom::normalized(mesh.corner_normals[k]);
    return out;
  }
  if (mesh.normals.size() == mesh.positions.size()) {
    for (size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) out[t * 3 + size_t(k)] = geom::normalized(mesh.normals[mesh.triangles[t][size_t(k)]]);
    return out;
  }
  // Area-weighted face normals summed per welded vertex.
  const std::vector<uint32_t> canon = welded(mesh);
  std::vector<Vec3d> sum(mesh.positions.size(), Vec3d{0, 0, 0});
  for (size_t t = 0; t < nt; ++t) {
    const auto& tr = mesh.triangles[t];
    const Vec3d& a = mesh.positions[tr[0]];
    const Vec3d n = geom::cross(geom::sub(mesh.positions[tr[1]], a), geom::sub(mesh.positions[tr[2]], a));
    for (uint32_t v : tr) sum[canon[v]] = geom::add(sum[canon[v]], n);
  }
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3d& s = sum[canon[mesh.triangles[t][size_t(k)]]];
      const double l = geom::norm(s);
      out[t * 3 + size_t(k)] = l > 0 ? geom::scale(s, 1 / l) : Vec3d{0, 0, 0};
    }
  return out;
}

std::vector<double> bent_light_terms(const geom::Mesh& mesh, const Vec3d& light) {
  const std::vector<uint32_t> canon = welded(mesh);
  std::vector<double> lb(mesh.positions.size(), std::numeric_limits<double>::infinity());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Vec3d n = face_normal(mesh, t);
    if (n == Vec3d{0, 0, 0}) continue;
    for (uint32_t v : mesh.triangles[t]) {
      const uint32_t w = canon[v];
      const Vec3d l = geom::normalized(geom::sub(light, mesh.positions[w]));
      lb[w] = std::min(lb[w], geom::dot(l, n));
    }
  }
  std::vector<double> out(mesh.positions.size(), 0);
  for (size_t v = 0; v < out.size(); ++v) out[v] = std::isfinite(lb[canon[v]]) ? lb[canon[v]] : 0;
  return out;
}

std::vector<float> shade_visible_fraction(const geom::Mesh& mesh, const ViewSamples& views, std::span<const float> v,
                                          const Vec3d& light, const ShadingOptions& options) {
  std::vector<float> out(v.begin(), v.end());
  if (options.mode != ShadowShading::kVisibility) {
    const std::vector<Vec3d> normals = shading_vertex_normals(mesh);
    std::vector<double> lb;
    if (options.mode == ShadowShading::kBent) lb = bent_light_terms(mesh, light);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, out.size()), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t pix = r.begin(); pix != r.end(); ++pix) {
        const uint32_t t = views.triangle[pix];
        if (t == kNoHit || std::isnan(out[pix])) continue;
        const auto& tr = mesh.triangles[t];
        const Vec3d& p = views.point[pix];
        const auto w = barycentric(p, mesh.positions[tr[0]], mesh.positions[tr[1]], mesh.positions[tr[2]]);
        Vec3d n{0, 0, 0};
        for (int k = 0; k < 3; ++k) n = geom::axpy(n, w[size_t(k)], normals[size_t(t) * 3 + size_t(k)]);
        const double ln = geom::norm(n);
        const Vec3d l = geom::normalized(geom::sub(light, p));
        const double lf = ln > 0 ? std::max(0.0, geom::dot(geom::scale(n, 1 / ln), l)) : 0.0;
        double shade = lf;
        if (options.mode == ShadowShading::kBent) {
          double b = 0;
          for (int k = 0; k < 3; ++k) b += w[size_t(k)] * lb[tr[size_t(k)]];
          const double alpha = std::min(1.0, std::max(options.bend_c * b, 0.0));
          shade = std::max(0.0, alpha * lf + (1 - alpha) * b);
        }
        out[pix] = float(double(out[pix]) * shade);
      }
    });
  }
  if (options.edge_filter) out = edge_filter(out, views.width, views.height, options.edge_threshold);
  return out;
}

std::vector<float> edge_filter(std::span<const float> img, int width, int height, double threshold) {
  std::vector<float> out(img.begin(), img.end());
  const double kw[3] = {0.25, 0.5, 0.25};
  auto at = [&](int x, int y) { return img[size_t(y) * size_t(width) + size_t(x)]; };
  tbb::parallel_for(0, height, [&](int y) {
    for (int x = 0; x < width; ++x) {
      const float c = at(x, y);
      if (std::isnan(c)) continue;
      // A discontinuity: some 8-neighbour (with a hit) differs by more than the threshold.
      bool edge = false;
      for (int dy = -1; dy <= 1 && !edge; ++dy)
        for (int dx = -1; dx <= 1 && !edge; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= width || yy >= height) continue;
          const float n = at(xx, yy);
          edge = !std::isnan(n) && std::fabs(double(n) - double(c)) > threshold;
        }
      if (!edge) continue;
      // (1/4, 1/2, 1/4) in x times the same in y, over the neighbours with a hit (weights renormalized).
      double sum = 0, wsum = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= width || yy >= height) continue;
          const float n = at(xx, yy);
          if (std::isnan(n)) continue;
          const double w = kw[dx + 1] * kw[dy + 1];
          sum += w * double(n), wsum += w;
        }
      out[size_t(y) * size_t(width) + size_t(x)] = float(sum / wsum);
    }
  });
  return out;
}

}  // namespace vis
