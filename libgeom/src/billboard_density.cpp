// The plane-space density of billboard clouds (see geom/billboard_cloud.h
// "Density" and internal/billboard_density.h).

#include "internal/billboard_density.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geom/vec.h"

namespace geom::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// The table margin of the true extents' upper bound (the tabulated maximum
// of a smooth function is within a fraction of a percent of the true one).
constexpr double kTrueReachFactor = 2;

enum Table : uint8_t { kPlaneTable = 0, kHalfspaceTable = 1, kPointTable = 2 };

}  // namespace

Vec3d plane_direction(double theta, double phi) {
  const double c = std::cos(phi);
  return {c * std::cos(theta), c * std::sin(theta), std::sin(phi)};
}

// ---------------------------------------------------------------- extents

Status ExtentTable::build(const Viewcell3& cell, const Vec3d& m, const Vec3d& axis, const Vec3d& perp, double theta) {
  k_.assign(kSamples + 1, 0);
  max_ = 0;
  for (int i = 0; i <= kSamples; ++i) {
    const double c = std::clamp(-1 + 2 * double(i) / kSamples, -1.0, 1.0);
    const double s = std::sqrt(std::max(0.0, 1 - c * c));
    const Vec3d d = add(scale(axis, c), scale(perp, s));
    ValidityOptions vo;
    vo.certify = false;  // a table for the density, not a decision
    auto e = validity_extent(cell, m, d, theta, vo);
    if (!e) return e.status();
    const double t = e->bounded ? std::min(e->t, kCap) : kCap;
    k_[size_t(i)] = t;
    max_ = std::max(max_, t);
  }
  return {};
}

double ExtentTable::at(double c) const {
  const double x = (std::clamp(c, -1.0, 1.0) + 1) * 0.5 * kSamples;
  const int i = std::min(int(x), kSamples - 1);
  const double f = x - i;
  return k_[size_t(i)] * (1 - f) + k_[size_t(i) + 1] * f;
}

BillboardExtents BillboardExtents::constant(double eps, size_t vertices) {
  BillboardExtents e;
  e.constant_ = true;
  e.eps_ = eps;
  e.reach_.assign(vertices, eps);
  e.true_reach_.assign(vertices, eps);
  return e;
}

Result<BillboardExtents> BillboardExtents::view_dependent(const Viewcell3& cell, const std::vector<Vec3d>& positions,
                                                          double theta) {
  BillboardExtents e;
  e.constant_ = false;
  e.tables_.resize(3);
  const Vec3d z{0, 0, 1}, x{1, 0, 0}, o{0, 0, 0}, below{0, 0, -1};
  bool need[3] = {false, false, false};
  for (const auto& pl : cell.planes) need[pl.halfspace ? kHalfspaceTable : kPlaneTable] = true;
  if (!cell.points.empty()) need[kPointTable] = true;
  if (!cell.polygons.empty()) need[kHalfspaceTable] = true;
  if (need[kPlaneTable]) {
    Viewcell3 c;
    c.planes.push_back({o, z, false});
    if (auto s = e.tables_[kPlaneTable].build(c, below, z, x, theta); !s) return s;
  }
  if (need[kHalfspaceTable]) {
    Viewcell3 c;
    c.planes.push_back({o, z, true});
    if (auto s = e.tables_[kHalfspaceTable].build(c, below, z, x, theta); !s) return s;
  }
  if (need[kPointTable]) {
    Viewcell3 c;
    c.points.push_back(o);
    if (auto s = e.tables_[kPointTable].build(c, z, z, x, theta); !s) return s;
  }
  // The polygons' centroid and vertices, for the inner half-spaces.
  std::vector<Vec3d> cell_vertices;
  Vec3d centroid{0, 0, 0};
  for (const auto& poly : cell.polygons)
    for (const Vec3d& v : poly) cell_vertices.push_back(v), centroid = add(centroid, v);
  if (!cell_vertices.empty()) centroid = scale(centroid, 1.0 / double(cell_vertices.size()));

  const size_t n = positions.size();
  e.first_.assign(n + 1, 0);
  e.reach_.assign(n, 0);
  e.true_reach_.assign(n, kInf);
  for (size_t v = 0; v < n; ++v) {
    const Vec3d& m = positions[v];
    e.first_[v] = uint32_t(e.parts_.size());
    double reach = kInf, true_reach = kInf;
    auto add_part = [&](const Vec3d& axis, double s, uint8_t t) {
      e.parts_.push_back({axis, s, t});
      reach = std::min(reach, s * e.tables_[t].max());
    };
    for (const auto& pl : cell.planes) {
      const Vec3d nu = normalized(pl.normal);
      const double h = dot(sub(m, pl.point), nu);
      if (pl.halfspace) {
        add_part(nu, h >= 0 ? 0 : -h, kHalfspaceTable);
      } else {
        add_part(h > 0 ? scale(nu, -1) : nu, std::fabs(h), kPlaneTable);
      }
      true_reach =
          std::min(true_reach, kTrueReachFactor * e.parts_.back().scale * e.tables_[e.parts_.back().table].max());
    }
    for (const Vec3d& p : cell.points) {
      const Vec3d a = sub(m, p);
      const double r = norm(a);
      add_part(r > 0 ? scale(a, 1 / r) : z, r, kPointTable);
    }
    if (!cell_vertices.empty()) {
      const Vec3d a = sub(m, centroid);
      const double l = norm(a);
      double h = 0;
      Vec3d u = z;
      if (l > 0) {
        u = scale(a, 1 / l);
        double s = -kInf;
        for (const Vec3d& w : cell_vertices) s = std::max(s, dot(w, u));
        h = std::max(0.0, dot(m, u) - s);
      }
      add_part(scale(u, -1), h, kHalfspaceTable);
    }
    e.reach_[v] = reach;
    e.true_reach_[v] = true_reach;
  }
  e.first_[n] = uint32_t(e.parts_.size());
  // Shared axes (planes, half-spaces): one part per vertex, at most kMaxAxes (axis, table) pairs.
  e.shared_ = cell.planes.size() == 1 && cell.points.empty() && cell.polygons.empty();
  if (e.shared_) {
    int count = 0;
    e.vscale_.resize(n);
    e.vaxis_.resize(n);
    for (size_t v = 0; v < n && e.shared_; ++v) {
      const Part& p = e.parts_[e.first_[v]];
      int a = 0;
      while (a < count && !(e.axes_[size_t(a)] == p.axis && e.axis_table_[size_t(a)] == p.table)) ++a;
      if (a == count) {
        if (count == kMaxAxes) {
          e.shared_ = false;
          break;
        }
        e.axes_[size_t(a)] = p.axis;
        e.axis_table_[size_t(a)] = p.table;
        ++count;
      }
      e.vscale_[v] = p.scale;
      e.vaxis_[v] = uint8_t(a);
    }
    for (int a = count; a < kMaxAxes; ++a) e.axes_[size_t(a)] = e.axes_[0], e.axis_table_[size_t(a)] = e.axis_table_[0];
  }
  return e;
}

void BillboardExtents::tabulate(const Vec3d& d, double* k) const {
  for (int a = 0; a < kMaxAxes; ++a) {
    const double c = dot(d, axes_[size_t(a)]);
    k[a] = tables_[axis_table_[size_t(a)]].at(c);
    k[kMaxAxes + a] = tables_[axis_table_[size_t(a)]].at(-c);
  }
}

double BillboardExtents::along(uint32_t v, const Vec3d& d) const {
  if (constant_) return eps_;
  double t = kInf;
  for (uint32_t i = first_[v]; i < first_[v + 1]; ++i) {
    const Part& p = parts_[i];
    t = std::min(t, p.scale == 0 ? 0.0 : p.scale * tables_[p.table].at(dot(d, p.axis)));
  }
  return t;
}

// ---------------------------------------------------------------- density

DensityModel::DensityModel(const std::vector<BillboardFace>& faces, const BillboardExtents& extents,
                           double penalty_weight, double penalty_band, double unit)
    : faces_(faces), ext_(extents), penalty_weight_(penalty_weight), penalty_band_(penalty_band), unit_(unit) {}

void DensityModel::range(uint32_t f, const Vec3d& d, double* lo, double* hi, const double* k) const {
  const BillboardFace& F = faces_[f];
  const double r0 = dot(F.p[0], d), r1 = dot(F.p[1], d), r2 = dot(F.p[2], d);
  if (ext_.is_constant()) {
    const double e = ext_.along(0, d);
    *lo = std::max(r0, std::max(r1, r2)) - e;
    *hi = std::min(r0, std::min(r1, r2)) + e;
    return;
  }
  const double r[3] = {r0, r1, r2};
  double l = -kInf, h = kInf;
  if (k) {
    const double* km = k + BillboardExtents::kMaxAxes;
    for (int q = 0; q < 3; ++q) {
      l = std::max(l, r[q] - ext_.along_shared(F.v[size_t(q)], km));
      h = std::min(h, r[q] + ext_.along_shared(F.v[size_t(q)], k));
    }
    *lo = l;
    *hi = h;
    return;
  }
  const Vec3d md = scale(d, -1);
  for (int k = 0; k < 3; ++k) {
    l = std::max(l, r[k] - ext_.along(F.v[size_t(k)], md));
    h = std::min(h, r[k] + ext_.along(F.v[size_t(k)], d));
  }
  *lo = l;
  *hi = h;
}

namespace {

// θ in [t0, t0 + 2π).
double wrap_theta(double t, double t0) {
  const double two_pi = 2 * kPi;
  double r = std::fmod(t - t0, two_pi);
  if (r < 0) r += two_pi;
  return t0 + r;
}

// x to the nearest integer (halves away from 0), symmetric: −x gives −to_fixed(x).
inline int64_t to_fixed(double x) { return x >= 0 ? int64_t(x + 0.5) : -int64_t(-x + 0.5); }

}  // namespace

void resolve_density(const PlaneGrid& g, const std::vector<int64_t>& diff, std::vector<int64_t>& density) {
  density.resize(g.size());
  for (int i = 0; i < g.ntheta; ++i)
    for (int j = 0; j < g.nphi; ++j) {
      int64_t run = 0;
      for (int k = 0; k < g.nrho; ++k) density[g.index(i, j, k)] = run += diff[g.diff_index(i, j, k)];
    }
}

GridDirections::GridDirections(const PlaneGrid& g, const BillboardExtents& ext) {
  corner.resize(size_t((g.ntheta + 1) * (g.nphi + 1)));
  centre.resize(size_t(g.ntheta * g.nphi));
  for (int i = 0; i <= g.ntheta; ++i)
    for (int j = 0; j <= g.nphi; ++j)
      corner[size_t(i * (g.nphi + 1) + j)] = plane_direction(g.theta0 + i * g.dtheta, g.phi0 + j * g.dphi);
  for (int i = 0; i < g.ntheta; ++i)
    for (int j = 0; j < g.nphi; ++j)
      centre[size_t(i * g.nphi + j)] = plane_direction(g.theta0 + (i + 0.5) * g.dtheta, g.phi0 + (j + 0.5) * g.dphi);
  if (ext.shared_axes()) {
    constexpr size_t w = 2 * BillboardExtents::kMaxAxes;
    corner_k.resize(corner.size() * w);
    centre_k.resize(centre.size() * w);
    for (size_t q = 0; q < corner.size(); ++q) ext.tabulate(corner[q], &corner_k[q * w]);
    for (size_t q = 0; q < centre.size(); ++q) ext.tabulate(centre[q], &centre_k[q * w]);
  }
}

void set_face_angles(BillboardFace& f) {
  for (int s = 0; s < 2; ++s) {
    const double sg = s == 0 ? 1 : -1;
    f.phi[size_t(s)] = std::asin(std::clamp(sg * f.normal[2], -1.0, 1.0));
    f.theta[size_t(s)] = std::atan2(sg * f.normal[1], sg * f.normal[0]);
  }
}

void DensityModel::normal_cells(uint32_t f, const PlaneGrid& g, int* cells) const {
  const BillboardFace& F = faces_[f];
  for (int s = 0; s < 2; ++s) {
    cells[2 * s] = cells[2 * s + 1] = -1;
    if (dot(F.normal, F.normal) == 0) continue;
    cells[2 * s] = int(std::floor((wrap_theta(F.theta[size_t(s)], g.theta0) - g.theta0) / g.dtheta));
    cells[2 * s + 1] = int(std::floor((F.phi[size_t(s)] - g.phi0) / g.dphi));
  }
}

void DensityModel::cell_range(uint32_t f, const PlaneGrid& g, const GridDirections& dirs, const int* normal_cell, int i,
                              int j, const double* clo, const double* chi, double* lo, double* hi) const {
  double l = kInf, h = -kInf;
  auto take = [&](double a, double b) {
    if (a <= b) l = std::min(l, a), h = std::max(h, b);
  };
  for (int c = 0; c < 4; ++c) take(clo[c], chi[c]);
  double a, b;
  const size_t qc = size_t(i * g.nphi + j);
  range(f, dirs.centre[qc], &a, &b,
        dirs.centre_k.empty() ? nullptr : &dirs.centre_k[qc * 2 * BillboardExtents::kMaxAxes]);
  take(a, b);
  // ±n when it falls inside the bin.
  for (int s = 0; s < 2; ++s)
    if (normal_cell[2 * s] == i && normal_cell[2 * s + 1] == j) {
      range(f, scale(faces_[f].normal, s == 0 ? 1 : -1), &a, &b);
      take(a, b);
    }
  *lo = l;
  *hi = h;
}

bool DensityModel::accumulate(uint32_t f, const PlaneGrid& g, const GridDirections& dirs, int64_t* acc, int sign,
                              int i0, int i1, uint64_t* cells, uint64_t* bins) const {
  const int words = (g.nphi + 63) / 64;
  auto add_to = [&](size_t idx, int64_t v) { acc[idx] += v; };
  thread_local std::vector<double> vlo, vhi;
  const size_t nv = dirs.corner.size();
  vlo.resize(nv);
  vhi.resize(nv);
  for (size_t q = size_t(i0 * (g.nphi + 1)); q < size_t((i1 + 1) * (g.nphi + 1)); ++q)
    range(f, dirs.corner[q], &vlo[q], &vhi[q],
          dirs.corner_k.empty() ? nullptr : &dirs.corner_k[q * 2 * BillboardExtents::kMaxAxes]);
  const BillboardFace& F = faces_[f];
  int ncell[4];
  normal_cells(f, g, ncell);
  const double rho_end = g.rho0 + g.nrho * g.drho;
  bool met = false;
  for (int i = i0; i < i1; ++i)
    for (int j = 0; j < g.nphi; ++j) {
      const size_t q00 = size_t(i * (g.nphi + 1) + j), q10 = q00 + size_t(g.nphi + 1);
      const double clo[4] = {vlo[q00], vlo[q00 + 1], vlo[q10], vlo[q10 + 1]};
      const double chi[4] = {vhi[q00], vhi[q00 + 1], vhi[q10], vhi[q10 + 1]};
      double lo, hi;
      cell_range(f, g, dirs, ncell, i, j, clo, chi, &lo, &hi);
      if (!(lo <= hi)) continue;
      const double w = F.area * std::fabs(dot(F.normal, dirs.centre[size_t(i * g.nphi + j)])) * unit_;
      // The bins [lo, hi] meets, each with the covered fraction, as differences along ρ.
      auto spread = [&](double a, double b, double weight) {
        const int k0 = std::clamp(int(std::floor((a - g.rho0) / g.drho)), 0, g.nrho - 1);
        const int k1 = std::clamp(int(std::floor((b - g.rho0) / g.drho)), 0, g.nrho - 1);
        auto cover = [&](int k) {
          const double b0 = g.rho0 + k * g.drho, b1 = b0 + g.drho;
          return to_fixed(weight * (std::max(0.0, std::min(b, b1) - std::max(a, b0)) / g.drho));
        };
        const size_t base = g.diff_index(i, j, 0);
        if (k0 == k1) {
          const int64_t c = cover(k0);
          add_to(base + size_t(k0), c);
          add_to(base + size_t(k0) + 1, -c);
          return;
        }
        const int64_t c0 = cover(k0), c1 = cover(k1), full = to_fixed(weight);
        add_to(base + size_t(k0), c0);
        add_to(base + size_t(k0) + 1, full - c0);
        add_to(base + size_t(k1), c1 - full);
        add_to(base + size_t(k1) + 1, -c1);
      };
      if (hi >= g.rho0 && lo <= rho_end) {
        met = true;
        if (cells) cells[i * words + j / 64] |= uint64_t(1) << (j % 64);
        if (bins) {
          const int k0 = std::clamp(int(std::floor((lo - g.rho0) / g.drho)), 0, g.nrho - 1);
          const int k1 = std::clamp(int(std::floor((hi - g.rho0) / g.drho)), 0, g.nrho - 1);
          for (int k = k0; k <= k1; ++k) {
            const size_t q = g.index(i, j, k);
            bins[q / 64] |= uint64_t(1) << (q % 64);
          }
        }
        spread(lo, hi, sign * w);
      }
      // The penalty of the planes that just miss the face: ρ in [lo − band, lo).
      if (penalty_weight_ > 0 && penalty_band_ > 0 && lo > g.rho0 && lo - penalty_band_ < rho_end)
        spread(lo - penalty_band_, lo, -sign * penalty_weight_ * w);
    }
  return met;
}

bool DensityModel::contributes(uint32_t f, const PlaneGrid& g, const GridDirections& dirs, int i, int j, int k) const {
  double clo[4], chi[4];
  for (int c = 0; c < 4; ++c) {
    const size_t q = size_t((i + (c >> 1)) * (g.nphi + 1) + j + (c & 1));
    range(f, dirs.corner[q], &clo[c], &chi[c],
          dirs.corner_k.empty() ? nullptr : &dirs.corner_k[q * 2 * BillboardExtents::kMaxAxes]);
  }
  int ncell[4];
  normal_cells(f, g, ncell);
  double lo, hi;
  cell_range(f, g, dirs, ncell, i, j, clo, chi, &lo, &hi);
  const double b0 = g.rho0 + k * g.drho, b1 = b0 + g.drho;
  return lo <= hi && hi >= b0 && lo <= b1;
}

bool DensityModel::meets_block(uint32_t f, const PlaneGrid& g, const GridDirections& dirs, int bi, int bj,
                               double rho_lo, double rho_hi) const {
  constexpr size_t w = 2 * BillboardExtents::kMaxAxes;
  double l = kInf, h = -kInf;
  auto take = [&](const Vec3d& d, const std::vector<double>& k, size_t q) {
    double a, b;
    range(f, d, &a, &b, k.empty() ? nullptr : &k[q * w]);
    if (a <= b) l = std::min(l, a), h = std::max(h, b);
  };
  for (int a = -1; a <= 2; ++a) {
    const int i = ((bi + a) % g.ntheta + g.ntheta) % g.ntheta;
    for (int b = -1; b <= 2; ++b) {
      const int j = std::clamp(bj + b, 0, g.nphi);
      const size_t q = size_t(i * (g.nphi + 1) + j);
      take(dirs.corner[q], dirs.corner_k, q);
    }
  }
  for (int a = -1; a <= 1; ++a) {
    const int i = ((bi + a) % g.ntheta + g.ntheta) % g.ntheta;
    for (int b = -1; b <= 1; ++b) {
      const int j = bj + b;
      if (j < 0 || j >= g.nphi) continue;
      const size_t q = size_t(i * g.nphi + j);
      take(dirs.centre[q], dirs.centre_k, q);
    }
  }
  return l <= h && h >= rho_lo && l <= rho_hi;
}

bool DensityModel::may_reach(uint32_t f, const Vec3d& d0, double alpha, double rho_lo, double rho_hi) const {
  const BillboardFace& F = faces_[f];
  double l = -kInf, h = kInf;
  for (int k = 0; k < 3; ++k) {
    const Vec3d& p = F.p[size_t(k)];
    const double r = dot(p, d0), slack = norm(p) * alpha + ext_.reach(F.v[size_t(k)]);
    l = std::max(l, r - slack);
    h = std::min(h, r + slack);
  }
  return l <= h && l <= rho_hi && h >= rho_lo;
}

}  // namespace geom::detail
