// geom::billboard_cloud: the greedy choice of planes in plane space (see
// geom/billboard_cloud.h). The density lives in billboard_density.cpp, the
// rectangles in billboard_rectangle.cpp, the output mesh in billboard_mesh.cpp.

#include "geom/billboard_cloud.h"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>

#include "geom/simplify.h"
#include "geom/stopwatch.h"
#include "geom/vec.h"
#include "internal/billboard_density.h"
#include "internal/simplify_certify.h"

namespace geom {
namespace {

using detail::BillboardExtents;
using detail::BillboardFace;
using detail::DensityModel;
using detail::PlaneGrid;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Fixed point of the density: the whole surface's area·|cos| is 2^40.
constexpr double kDensityOne = 1099511627776.0;
// Angles seen from a viewcell point reject a face only this far above Θ.
constexpr double kAngleMargin = 1e-9;
// The per-face bin masks are kept up to this many words (512 MiB); beyond, every face is a candidate.
constexpr size_t kMaxCellWords = size_t(64) << 20;

// A plane {X : ⟨X, n⟩ = offset} (world coordinates), n unit. Faces are moved onto it by
// X ↦ X + (offset − ⟨X, n⟩)·n, the very expression of project_on_billboard: what is certified is
// what is written.
struct Plane {
  Vec3d n{0, 0, 1};
  double offset = 0;
};

// The eigenvector of the smallest eigenvalue of the symmetric 3×3 matrix a (Jacobi rotations).
Vec3d smallest_eigenvector(std::array<std::array<double, 3>, 3> a) {
  std::array<std::array<double, 3>, 3> v{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    if (off <= 1e-300) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0) continue;
        const double th = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t = (th >= 0 ? 1 : -1) / (std::fabs(th) + std::sqrt(th * th + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) {
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  int best = 0;
  for (int k = 1; k < 3; ++k)
    if (a[k][k] < a[best][best]) best = k;
  return normalized(Vec3d{v[0][best], v[1][best], v[2][best]});
}

class Builder {
 public:
  Builder(const Mesh& mesh, const Viewcell3& cell, const BillboardOptions& o, BillboardStats& st)
      : mesh_(mesh), cell_(cell), o_(o), st_(st), vd_(o.method == BillboardMethod::kViewDependent) {}

  Result<BillboardCloud> run();

 private:
  struct Cover {
    std::vector<uint32_t> faces;
    std::vector<BillboardDecision> decisions;
    double area = 0;
  };

  // The decision that puts face f on plane P, or none.
  std::optional<BillboardDecision> test(uint32_t f, const Plane& P) const;
  // The remaining faces valid for P, among those near P's direction (near_cells).
  Cover cover(const Plane& P) const;
  // Whether face f's first density met one of the 3×3 main (θ, φ) bins around (bi, bj) (true without masks).
  bool near_cells(uint32_t f, int bi, int bj) const;
  // The faces of `among` valid for P, all of them? (stops at the first that is not)
  bool valid_for_all(const std::vector<uint32_t>& among, const Plane& P) const;
  Plane fit(const std::vector<uint32_t>& faces) const;
  // The plane {⟨X − O, n⟩ = rho}.
  Plane world(const Vec3d& n, double rho) const { return {n, rho + dot(centre_, n)}; }
  Plane own_plane(uint32_t f) const;
  // The refined plane candidates from the densest main bin.
  void refine(size_t best, std::vector<Plane>& candidates) const;
  void assign(const Cover& c, const Plane& P, Billboard::Origin origin);
  // Adds (+1) or removes (−1) faces to the main grid, θ rows split between threads; the first
  // addition records each face's (θ, φ) bins in cells_.
  void accumulate_main(const std::vector<uint32_t>& faces, int sign);
  void finish_billboard(Billboard& b, const Plane& P) const;

  const Mesh& mesh_;
  const Viewcell3& cell_;
  const BillboardOptions& o_;
  BillboardStats& st_;
  const bool vd_;
  Vec3d centre_{0, 0, 0};
  double radius_ = 1, eps_ = 0;
  std::vector<BillboardFace> faces_;
  std::optional<BillboardExtents> ext_;
  std::optional<DensityModel> model_;
  std::optional<detail::PieceCertifier> certifier_;
  std::vector<Vec3d> cell_points_;  // viewpoints of the viewcell that reject faces cheaply (points, polygon corners)
  PlaneGrid grid_;
  std::optional<detail::GridDirections> dirs_;
  std::vector<int64_t> diff_, density_;  // the main grid's differences along ρ, and its densities
  // Per face, the main (θ, φ) bins its range met (DensityModel::accumulate's `cells`); empty when too large.
  std::vector<uint64_t> cells_;
  size_t cell_words_ = 0;
  std::vector<char> assigned_;
  std::vector<uint32_t> remaining_;
  BillboardCloud out_;
  mutable std::atomic<size_t> tests_{0}, refused_invalid_{0}, refused_undecided_{0};
};

std::optional<BillboardDecision> Builder::test(uint32_t f, const Plane& P) const {
  const BillboardFace& F = faces_[f];
  double delta[3];
  bool moved = false;
  for (int k = 0; k < 3; ++k) {
    delta[k] = P.offset - dot(mesh_.positions[F.v[size_t(k)]], P.n);
    if (std::fabs(delta[k]) > ext_->true_reach(F.v[size_t(k)])) return std::nullopt;
    moved = moved || delta[k] != 0;
  }
  if (!vd_) return BillboardDecision::kEpsilon;  // |delta| ≤ ε was the reach test
  if (!moved) return BillboardDecision::kIdentity;
  std::vector<Vec3d> p(3), q(3);
  for (int k = 0; k < 3; ++k) {
    p[size_t(k)] = mesh_.positions[F.v[size_t(k)]];
    q[size_t(k)] = axpy(p[size_t(k)], delta[k], P.n);
  }
  // A viewpoint of the viewcell that sees a vertex move by more than Θ decides "invalid" cheaply.
  for (const Vec3d& v : cell_points_)
    for (int k = 0; k < 3; ++k) {
      if (delta[k] == 0) continue;
      const Vec3d a = sub(p[size_t(k)], v), b = sub(q[size_t(k)], v);
      if (dot(a, a) == 0 || dot(b, b) == 0) return std::nullopt;
      if (std::atan2(norm(cross(a, b)), dot(a, b)) > o_.theta * (1 + kAngleMargin)) return std::nullopt;
    }
  ++tests_;
  SimplifyStats s;
  // Without the plane distance shortcut: a billboard's bound is the closed forms' (the tight one).
  const auto verdict = certifier_->certify(p, q, s, /*shortcut=*/false);
  if (!verdict.proven) {
    ++(verdict.invalid ? refused_invalid_ : refused_undecided_);
    return std::nullopt;
  }
  if (s.pieces_subdivided) return BillboardDecision::kSubdivided;
  if (s.pieces_halfspace) return BillboardDecision::kHalfspace;
  if (s.pieces_distance) return BillboardDecision::kDistance;
  if (s.corners_exact) return BillboardDecision::kPlaneExact;
  return BillboardDecision::kPlaneDouble;
}

bool Builder::near_cells(uint32_t f, int bi, int bj) const {
  if (cells_.empty()) return true;
  const size_t words = size_t((grid_.nphi + 63) / 64);
  const uint64_t* m = &cells_[size_t(f) * cell_words_];
  for (int di = -1; di <= 1; ++di) {
    const int i = (bi + di + grid_.ntheta) % grid_.ntheta;
    for (int j = std::max(0, bj - 1); j <= std::min(grid_.nphi - 1, bj + 1); ++j)
      if ((m[size_t(i) * words + size_t(j / 64)] >> (j % 64)) & 1) return true;
  }
  return false;
}

Builder::Cover Builder::cover(const Plane& P) const {
  // The faces whose first density met the 3×3 (θ, φ) bins around P's direction (as ρ ≥ 0 has it).
  const double rho = P.offset - dot(centre_, P.n);
  const Vec3d n = rho < 0 ? scale(P.n, -1) : P.n;
  double th = std::atan2(n[1], n[0]);
  if (th < 0) th += 2 * kPi;
  const int bi = std::clamp(int(th / grid_.dtheta), 0, grid_.ntheta - 1);
  const int bj = std::clamp(int((std::asin(std::clamp(n[2], -1.0, 1.0)) - grid_.phi0) / grid_.dphi), 0, grid_.nphi - 1);
  std::vector<int8_t> dec(remaining_.size(), -1);
  tbb::parallel_for(size_t(0), remaining_.size(), [&](size_t i) {
    if (!near_cells(remaining_[i], bi, bj)) return;
    if (auto d = test(remaining_[i], P)) dec[i] = int8_t(*d);
  });
  Cover c;
  for (size_t i = 0; i < remaining_.size(); ++i)
    if (dec[i] >= 0) {
      c.faces.push_back(remaining_[i]);
      c.decisions.push_back(BillboardDecision(dec[i]));
      c.area += faces_[remaining_[i]].area;
    }
  return c;
}

bool Builder::valid_for_all(const std::vector<uint32_t>& among, const Plane& P) const {
  std::atomic<bool> ok{true};
  tbb::parallel_for(size_t(0), among.size(), [&](size_t i) {
    if (ok.load(std::memory_order_relaxed) && !test(among[i], P)) ok.store(false, std::memory_order_relaxed);
  });
  return ok.load();
}

Plane Builder::fit(const std::vector<uint32_t>& faces) const {
  double wsum = 0;
  Vec3d c{0, 0, 0};
  for (uint32_t f : faces) {
    const double w = faces_[f].area > 0 ? faces_[f].area : 1e-300;
    for (const Vec3d& p : faces_[f].p) c = axpy(c, w, p);
    wsum += 3 * w;
  }
  c = scale(c, 1 / wsum);
  std::array<std::array<double, 3>, 3> m{};
  for (uint32_t f : faces) {
    const double w = faces_[f].area > 0 ? faces_[f].area : 1e-300;
    for (const Vec3d& p : faces_[f].p) {
      const Vec3d d = sub(p, c);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) m[size_t(a)][size_t(b)] += w * d[size_t(a)] * d[size_t(b)];
    }
  }
  const Vec3d n = smallest_eigenvector(m);
  return world(n, dot(c, n));
}

Plane Builder::own_plane(uint32_t f) const {
  const BillboardFace& F = faces_[f];
  Vec3d n;
  if (dot(F.normal, F.normal) > 0) {
    n = F.normal;
  } else {
    // Degenerate: any plane through its longest edge (or its point).
    Vec3d e{0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      const Vec3d d = sub(F.p[size_t((k + 1) % 3)], F.p[size_t(k)]);
      if (dot(d, d) > dot(e, e)) e = d;
    }
    n = dot(e, e) > 0 ? any_perpendicular(normalized(e)) : Vec3d{0, 0, 1};
  }
  return world(n, dot(F.p[0], n));
}

void Builder::refine(size_t best, std::vector<Plane>& candidates) const {
  const int bi = int(best / (size_t(grid_.nphi) * size_t(grid_.nrho)));
  const int bj = int(best / size_t(grid_.nrho) % size_t(grid_.nphi));
  const int bk = int(best % size_t(grid_.nrho));
  double tc = grid_.theta0 + (bi + 0.5) * grid_.dtheta, pc = grid_.phi0 + (bj + 0.5) * grid_.dphi,
         rc = grid_.rho0 + (bk + 0.5) * grid_.drho;
  double wt = grid_.dtheta, wp = grid_.dphi, wr = grid_.drho;
  // Level 0: the faces whose range met one of the 3×3 (θ, φ) bins around the densest.
  std::vector<uint32_t> cand, set;
  {
    std::vector<char> keep(remaining_.size(), 0);
    const double lo = rc - 1.5 * wr, hi = rc + 1.5 * wr;
    tbb::parallel_for(size_t(0), remaining_.size(), [&](size_t q) {
      const uint32_t f = remaining_[q];
      keep[q] = near_cells(f, bi, bj) && model_->meets_block(f, grid_, *dirs_, bi, bj, lo, hi);
    });
    for (size_t q = 0; q < remaining_.size(); ++q)
      if (keep[q]) cand.push_back(remaining_[q]);
  }
  for (uint32_t f : cand)
    if (model_->contributes(f, grid_, *dirs_, bi, bj, bk)) set.push_back(f);
  std::vector<int64_t> acc, dens;
  for (int level = 0;; ++level) {
    const Plane centre = world(detail::plane_direction(tc, pc), rc);
    if (level >= o_.refine_levels || set.empty() || valid_for_all(set, centre)) break;
    // The 3×3×3 neighbourhood of the bin, split in two along each axis.
    const Vec3d d0 = detail::plane_direction(tc, pc);
    const double alpha = 1.5 * (wt + wp) * (1 + 1e-9);
    std::vector<char> keep(cand.size(), 0);
    tbb::parallel_for(size_t(0), cand.size(),
                      [&](size_t i) { keep[i] = model_->may_reach(cand[i], d0, alpha, rc - 1.5 * wr, rc + 1.5 * wr); });
    std::vector<uint32_t> next;
    for (size_t i = 0; i < cand.size(); ++i)
      if (keep[i]) next.push_back(cand[i]);
    PlaneGrid g;
    g.ntheta = g.nphi = g.nrho = 6;
    g.dtheta = wt / 2, g.dphi = wp / 2, g.drho = wr / 2;
    g.theta0 = tc - 1.5 * wt, g.phi0 = pc - 1.5 * wp, g.rho0 = rc - 1.5 * wr;
    const detail::GridDirections gd(g, *ext_);
    // Per face, the 216 sub-bins its range met; per thread, the densities (integers: any order).
    std::vector<std::array<uint64_t, 4>> met(next.size(), std::array<uint64_t, 4>{0, 0, 0, 0});
    tbb::combinable<std::vector<int64_t>> local([&] { return std::vector<int64_t>(g.diff_size(), 0); });
    tbb::parallel_for(size_t(0), next.size(), [&](size_t i) {
      model_->accumulate(next[i], g, gd, local.local().data(), +1, 0, g.ntheta, nullptr, met[i].data());
    });
    acc.assign(g.diff_size(), 0);
    local.combine_each([&](const std::vector<int64_t>& a) {
      for (size_t q = 0; q < a.size(); ++q) acc[q] += a[q];
    });
    detail::resolve_density(g, acc, dens);
    const size_t b = size_t(std::max_element(dens.begin(), dens.end()) - dens.begin());
    const int i = int(b / 36), j = int(b / 6 % 6), k = int(b % 6);
    auto has = [&](const std::array<uint64_t, 4>& m, int a, int c, int r) {
      const size_t q = g.index(a, c, r);
      return (m[q / 64] >> (q % 64)) & 1;
    };
    // The faces of the chosen sub-bin, and those of its 3×3×3 neighbourhood (the next level's block).
    std::vector<uint32_t> s2;
    cand.clear();
    for (size_t q = 0; q < next.size(); ++q) {
      if (has(met[q], i, j, k)) s2.push_back(next[q]);
      bool near = false;
      for (int a = std::max(0, i - 1); a <= std::min(5, i + 1) && !near; ++a)
        for (int c = std::max(0, j - 1); c <= std::min(5, j + 1) && !near; ++c)
          for (int r = std::max(0, k - 1); r <= std::min(5, k + 1) && !near; ++r) near = has(met[q], a, c, r);
      if (near) cand.push_back(next[q]);
    }
    if (s2.empty()) break;
    set = std::move(s2);
    tc = g.theta0 + (i + 0.5) * g.dtheta, pc = g.phi0 + (j + 0.5) * g.dphi, rc = g.rho0 + (k + 0.5) * g.drho;
    wt = g.dtheta, wp = g.dphi, wr = g.drho;
  }
  // The least-squares plane first: it wins ties (the thesis' "optimally approximating plane").
  if (!set.empty()) candidates.push_back(fit(set));
  candidates.push_back(world(detail::plane_direction(tc, pc), rc));
}

void Builder::accumulate_main(const std::vector<uint32_t>& faces, int sign) {
  const int rows = grid_.ntheta, chunk = std::max(1, rows / 16);
  tbb::parallel_for(0, (rows + chunk - 1) / chunk, [&](int c) {
    const int i0 = c * chunk, i1 = std::min(rows, i0 + chunk);
    for (uint32_t f : faces)
      model_->accumulate(f, grid_, *dirs_, diff_.data(), sign, i0, i1,
                         sign > 0 && !cells_.empty() ? &cells_[size_t(f) * cell_words_] : nullptr);
  });
}

void Builder::assign(const Cover& c, const Plane& P, Billboard::Origin origin) {
  Billboard b;
  b.origin = origin;
  b.faces = c.faces;
  const int32_t idx = int32_t(out_.billboards.size());
  for (size_t i = 0; i < c.faces.size(); ++i) {
    const uint32_t f = c.faces[i];
    assigned_[f] = 1;
    out_.face_billboard[f] = idx;
    out_.face_decision[f] = c.decisions[i];
    ++st_.decisions[size_t(c.decisions[i])];
    for (uint32_t v : faces_[f].v)
      st_.max_distance = std::max(st_.max_distance, std::fabs(P.offset - dot(mesh_.positions[v], P.n)));
  }
  accumulate_main(c.faces, -1);
  std::vector<uint32_t> rest;
  rest.reserve(remaining_.size() - c.faces.size());
  for (uint32_t f : remaining_)
    if (!assigned_[f]) rest.push_back(f);
  remaining_ = std::move(rest);
  Stopwatch quad;
  finish_billboard(b, P);
  st_.quad_ms += quad.ms();
  out_.billboards.push_back(std::move(b));
  ++(origin == Billboard::Origin::kCentre ? st_.from_centre
     : origin == Billboard::Origin::kFit  ? st_.from_fit
                                          : st_.from_face);
}

void Builder::finish_billboard(Billboard& b, const Plane& P) const {
  // Orient along the faces' area-weighted normal; the world plane ⟨X, n⟩ = offset.
  Vec3d sum{0, 0, 0};
  for (uint32_t f : b.faces) {
    sum = axpy(sum, faces_[f].area, faces_[f].normal);
    b.faces_area += faces_[f].area;
  }
  const double s = dot(sum, P.n) < 0 ? -1 : 1;
  b.normal = scale(P.n, s);
  b.offset = s * P.offset;
  const Vec3d u = any_perpendicular(b.normal), w = cross(b.normal, u);
  std::vector<Vec2d> pts;
  pts.reserve(3 * b.faces.size());
  for (uint32_t f : b.faces)
    for (uint32_t v : faces_[f].v) {
      const Vec3d& x = mesh_.positions[v];
      pts.push_back({dot(x, u), dot(x, w)});
    }
  const auto r = min_area_rectangle(pts);
  for (int k = 0; k < 4; ++k)
    b.quad[size_t(k)] = add(scale(b.normal, b.offset), add(scale(u, r[size_t(k)][0]), scale(w, r[size_t(k)][1])));
  b.quad_area = norm(cross(sub(b.quad[1], b.quad[0]), sub(b.quad[3], b.quad[0])));
}

Result<BillboardCloud> Builder::run() {
  const size_t nf = mesh_.triangles.size();
  st_.input_triangles = nf;
  const Box3 box = bounding_box(mesh_);
  centre_ = midpoint(box.min, box.max);
  radius_ = 0.5 * dist(box.min, box.max);
  if (!(radius_ > 0)) radius_ = 1;  // a single point: any unit
  st_.centre = centre_;
  st_.radius = radius_;
  faces_.resize(nf);
  double total = 0;
  for (size_t f = 0; f < nf; ++f) {
    BillboardFace& F = faces_[f];
    for (int k = 0; k < 3; ++k) {
      F.v[size_t(k)] = mesh_.triangles[f][size_t(k)];
      F.p[size_t(k)] = sub(mesh_.positions[F.v[size_t(k)]], centre_);
    }
    const Vec3d c = cross(sub(F.p[1], F.p[0]), sub(F.p[2], F.p[0]));
    const double l = norm(c);
    F.area = 0.5 * l;
    if (l > 0) F.normal = scale(c, 1 / l);
    detail::set_face_angles(F);
    total += F.area;
  }
  Stopwatch clock;
  double penalty = o_.penalty_weight >= 0 ? o_.penalty_weight : (vd_ ? 0.0 : 10.0);
  grid_.ntheta = o_.bins[0], grid_.nphi = o_.bins[1], grid_.nrho = o_.bins[2];
  grid_.theta0 = 0, grid_.dtheta = 2 * kPi / grid_.ntheta;
  grid_.phi0 = -kPi / 2, grid_.dphi = kPi / grid_.nphi;
  grid_.rho0 = 0, grid_.drho = radius_ / grid_.nrho;

  if (vd_) {
    auto e = BillboardExtents::view_dependent(cell_, mesh_.positions, o_.theta);
    if (!e) return e.status();
    ext_.emplace(std::move(*e));
    certifier_.emplace(cell_, o_.theta, o_.max_subdivision);
    cell_points_ = cell_.points;
    for (const auto& poly : cell_.polygons)
      for (const Vec3d& v : poly)
        if (cell_points_.size() < 256) cell_points_.push_back(v);
  } else {
    eps_ = o_.epsilon * radius_;
    st_.epsilon_abs = eps_;
    ext_.emplace(BillboardExtents::constant(eps_, mesh_.positions.size()));
  }
  dirs_.emplace(grid_, *ext_);
  model_.emplace(faces_, *ext_, penalty, vd_ ? grid_.drho : eps_, total > 0 ? kDensityOne / total : 0);
  remaining_.resize(nf);
  for (size_t f = 0; f < nf; ++f) remaining_[f] = uint32_t(f);
  diff_.assign(grid_.diff_size(), 0);
  cell_words_ = size_t(grid_.ntheta) * size_t((grid_.nphi + 63) / 64);
  if (cell_words_ * nf <= kMaxCellWords) cells_.assign(cell_words_ * nf, 0);
  accumulate_main(remaining_, +1);
  st_.density_ms = clock.lap_ms();

  out_.face_billboard.assign(nf, -1);
  out_.face_decision.assign(nf, BillboardDecision::kIdentity);
  assigned_.assign(nf, 0);
  while (!remaining_.empty()) {
    if (o_.max_planes && out_.billboards.size() >= o_.max_planes) break;
    if (o_.progress) {
      o_.progress->report(double(nf - remaining_.size()) / double(nf), "bbc");
      if (o_.progress->cancelled()) return Status(Error::kCancelled, "billboard cloud cancelled");
    }
    detail::resolve_density(grid_, diff_, density_);
    const size_t best = size_t(std::max_element(density_.begin(), density_.end()) - density_.begin());
    std::vector<Plane> candidates;
    if (density_[best] > 0) refine(best, candidates);
    Cover chosen;
    Plane chosen_plane;
    Billboard::Origin origin = Billboard::Origin::kCentre;
    for (size_t c = 0; c < candidates.size(); ++c) {
      Cover cv = cover(candidates[c]);
      if (cv.area > chosen.area || (cv.area == chosen.area && cv.faces.size() > chosen.faces.size())) {
        chosen = std::move(cv);
        chosen_plane = candidates[c];
        origin = c + 1 == candidates.size() ? Billboard::Origin::kCentre : Billboard::Origin::kFit;
      }
    }
    if (chosen.faces.empty()) {
      // Nothing valid: the largest remaining face on its own plane, with what else it holds.
      uint32_t seed = remaining_[0];
      for (uint32_t f : remaining_)
        if (faces_[f].area > faces_[seed].area) seed = f;
      chosen_plane = own_plane(seed);
      chosen = cover(chosen_plane);
      if (std::find(chosen.faces.begin(), chosen.faces.end(), seed) == chosen.faces.end()) {
        chosen.faces.push_back(seed);
        chosen.decisions.push_back(BillboardDecision::kIdentity);
      }
      origin = Billboard::Origin::kFace;
    }
    assign(chosen, chosen_plane, origin);
  }
  st_.select_ms = clock.lap_ms() - st_.quad_ms;
  st_.planes = out_.billboards.size();
  st_.kept = remaining_.size();
  st_.assigned = nf - st_.kept;
  st_.tests = tests_.load();
  st_.refused_invalid = refused_invalid_.load();
  st_.refused_undecided = refused_undecided_.load();
  return std::move(out_);
}

}  // namespace

Vec3d project_on_billboard(const Billboard& b, const Vec3d& p) {
  return axpy(p, b.offset - dot(p, b.normal), b.normal);
}

Result<BillboardCloud> billboard_cloud(const Mesh& mesh, const Viewcell3& viewcell, const BillboardOptions& options,
                                       BillboardStats* stats) {
  BillboardStats local;
  BillboardStats& st = stats ? *stats : local;
  st = {};
  const bool vd = options.method == BillboardMethod::kViewDependent;
  if (vd) {
    if (viewcell.empty()) return Status(Error::kInvalidArgument, "the view-dependent method needs a viewcell");
    if (!(options.theta > 0 && options.theta < kPi / 2))
      return Status(Error::kInvalidArgument, "Θ must lie in (0°, 90°)");
  } else if (!(options.epsilon > 0 && std::isfinite(options.epsilon))) {
    return Status(Error::kInvalidArgument, "ε must be > 0");
  }
  for (int b : options.bins)
    if (b < 2 || b > 4096) return Status(Error::kInvalidArgument, "bins must lie in [2, 4096]");
  if (size_t(options.bins[0]) * size_t(options.bins[1]) * size_t(options.bins[2]) > (size_t(1) << 26))
    return Status(Error::kInvalidArgument, "too many bins (at most 2^26 in all)");
  if (options.refine_levels < 0 || options.refine_levels > 20)
    return Status(Error::kInvalidArgument, "refine_levels must lie in [0, 20]");
  if (options.max_subdivision < 0 || options.max_subdivision > 8)
    return Status(Error::kInvalidArgument, "max_subdivision must lie in [0, 8]");
  if (!std::isfinite(options.penalty_weight))
    return Status(Error::kInvalidArgument, "the penalty weight must be finite");
  if (mesh.triangles.empty()) return Status(Error::kInvalidArgument, "the mesh has no triangle");
  for (const Vec3d& p : mesh.positions)
    if (!is_finite(p)) return Status(Error::kInvalidArgument, "the mesh has a non-finite coordinate");
  for (const Tri& t : mesh.triangles)
    for (uint32_t v : t)
      if (v >= mesh.positions.size()) return Status(Error::kInvalidArgument, "triangle index out of range");
  Builder b(mesh, viewcell, options, st);
  return b.run();
}

}  // namespace geom
