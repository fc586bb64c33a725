// Stability study of the validity closed forms on stiff and extreme cases
// (issue 3): the double path (the thesis' literal forms, the stable forms,
// and the automatic path that switches to 256-bit MPFR) against the 256-bit
// MPFR evaluation of the same formulas, and the automatic path against the
// exact predicate. Prints the markdown table of docs/ACCURACY.md.
//
//   validity_accuracy [samples_per_case]   (default 400)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>

#include "geom/validity.h"
#include "geom/validity_study.h"
#include "geom/vec.h"

namespace {

using geom::kPi;
using geom::Vec2d;
using geom::Vec3d;
namespace study = geom::study;
constexpr double kDeg = kPi / 180;

struct Row {
  std::string name;
  int samples = 0;
  double thesis = 0, stable = 0, autop = 0;  // worst relative errors vs MPFR
  int fallbacks = 0, mismatched_bounded = 0;
  int exact_checked = 0, exact_failed = 0, exact_skipped = 0;
  bool has_thesis = false;
};

double rel(double a, double ref) {
  if (!std::isfinite(ref) && !std::isfinite(a)) return 0;
  if (!std::isfinite(ref) || !std::isfinite(a)) return INFINITY;
  if (ref == 0) return a == 0 ? 0 : INFINITY;
  return std::fabs(a - ref) / std::fabs(ref);
}

std::string g(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.12g", x);
  return b;
}

void print(const Row& r) {
  auto f = [](double x, bool have) {
    char b[32];
    if (!have) return std::string("—");
    std::snprintf(b, sizeof b, "%.2e", x);
    return std::string(b);
  };
  std::printf("| %s | %d | %s | %s | %s | %d | %d/%d (%d skipped) |\n", r.name.c_str(), r.samples,
              f(r.thesis, r.has_thesis).c_str(), f(r.stable, true).c_str(), f(r.autop, true).c_str(), r.fallbacks,
              r.exact_checked - r.exact_failed, r.exact_checked, r.exact_skipped);
}

geom::ValidityOptions stable_only() {
  geom::ValidityOptions o;
  o.max_rel_error = INFINITY;
  return o;
}

/// Segment-viewcell sample: compares the paths and checks the exact predicate
/// at t(1 ± δ) where Θ's rounding cannot move the answer by δ.
void segment_sample(Row& row, const Vec2d& m, const Vec2d& a, const Vec2d& b, const Vec2d& d, double th,
                    bool thesis_line) {
  geom::Viewcell2 cell = geom::Viewcell2::segment(a, b);
  auto ref = study::mpfr_segment_extent(m, a, b, d, th);
  auto st = geom::validity_extent(cell, m, d, th, stable_only());
  auto au = geom::validity_extent(cell, m, d, th);
  if (!st || !au) return;
  ++row.samples;
  const double tref = ref.t;  // +inf when unbounded
  row.stable = std::max(row.stable, rel(st->t, tref));
  row.autop = std::max(row.autop, rel(au->t, tref));
  row.fallbacks += au->precision_bits > 53;
  if (au->bounded != ref.bounded) ++row.mismatched_bounded;
  if (thesis_line) {  // eq. 5.6 literally, both circles, in the line's frame
    row.has_thesis = true;
    row.thesis = std::max(row.thesis, rel(study::thesis_line_extent(m, a, b, d, th), tref));
  }
  if (!ref.bounded || ref.t == 0) return;
  // Sensitivity to Θ (the predicate decides for Θ up to one rounding).
  const double h = 1e-7 * th;
  auto r2 = study::mpfr_segment_extent(m, a, b, d, th + h);
  const double kappa = r2.bounded ? std::fabs(r2.t - ref.t) / ref.t / (h / th) : INFINITY;
  const double delta = 1e-9;
  if (!(kappa * 1.2e-16 < delta / 10)) {
    ++row.exact_skipped;
    return;
  }
  ++row.exact_checked;
  if (!study::exact_valid_segment_at(m, d, au->t * (1 - delta), a, b, th) ||
      study::exact_valid_segment_at(m, d, au->t * (1 + delta), a, b, th))
    ++row.exact_failed;
}

Vec2d rot(const Vec2d& v, double g) {
  return {std::cos(g) * v[0] - std::sin(g) * v[1], std::sin(g) * v[0] + std::cos(g) * v[1]};
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 400;
  std::printf(
      "| case | samples | thesis form (double) | stable form (double) | automatic | MPFR fallbacks | "
      "exact predicate agrees |\n|---|---|---|---|---|---|---|\n");
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0, 1);
  auto rdir = [&] {
    const double g = 2 * kPi * u(rng);
    return Vec2d{std::cos(g), std::sin(g)};
  };

  // 1. Θ from 1e-9° to 90° − 1e-9°: single viewpoint (eq. 5.4 literal vs
  // stable) and segment viewcells.
  for (double deg : {1e-9, 1e-6, 1e-3, 1.0, 45.0, 89.0, 90.0 - 1e-6, 90.0 - 1e-9}) {
    const double th = deg * kDeg;
    Row pt;
    pt.name = "single viewpoint, Θ = " + g(deg) + "°";
    pt.has_thesis = true;
    for (int i = 0; i < n; ++i) {
      Vec2d m{u(rng) * 2 - 1, 1 + u(rng)}, v{u(rng) * 4 - 2, 0}, d = rdir();
      auto ref = study::mpfr_viewpoint_extent(m, v, d, th);
      const double tref = ref.t;
      auto st = geom::validity_extent(geom::Viewcell2::point(v), m, d, th, stable_only());
      auto au = geom::validity_extent(geom::Viewcell2::point(v), m, d, th);
      const double tt = study::thesis_viewpoint_extent(m, v, d, th);
      ++pt.samples;
      pt.thesis = std::max(pt.thesis, rel(tt > 0 ? tt : INFINITY, tref));
      pt.stable = std::max(pt.stable, rel(st->t, tref));
      pt.autop = std::max(pt.autop, rel(au->t, tref));
      pt.fallbacks += au->precision_bits > 53;
      if (ref.bounded && ref.t > 0) {
        ++pt.exact_checked;
        if (!study::exact_valid_viewpoint_at(m, d, au->t * (1 - 1e-9), v, th) ||
            study::exact_valid_viewpoint_at(m, d, au->t * (1 + 1e-9), v, th))
          ++pt.exact_failed;
      }
    }
    print(pt);
    Row sg;
    sg.name = "segment viewcell, Θ = " + g(deg) + "°";
    for (int i = 0; i < n; ++i) segment_sample(sg, {u(rng) * 2 - 1, 0.5 + u(rng)}, {-1, 0}, {1, 0}, rdir(), th, false);
    print(sg);
  }

  // 2. Directions within 1e-12 of the singular angles (d → e± = (±cosΘ, sinΘ)
  // in the line's frame: one circle's denominator 1 − ⟨d, e⟩ vanishes).
  for (double off : {1e-12, 1e-9, 1e-6}) {
    Row r;
    r.name = "singular circle's t, d within " + g(off) + " rad of e±";
    r.has_thesis = true;
    for (int i = 0; i < n; ++i) {
      const double th = (1 + 60 * u(rng)) * kDeg;
      const int k = (i & 1) ? 1 : -1;
      const double ga = (k > 0 ? th : kPi - th) + ((i & 2) ? off : -off) * (0.5 + u(rng));
      const double m2 = 0.5 + u(rng), d1 = std::cos(ga), d2 = std::sin(ga);
      const double tref = study::mpfr_circle_t(m2, d1, d2, th, k);
      const double tt = study::thesis_circle_t(m2, d1, d2, th, k);
      ++r.samples;
      r.thesis = std::max(r.thesis, rel(tt > 0 ? tt : INFINITY, tref));
      r.stable = std::max(r.stable, rel(study::stable_circle_t(m2, d1, d2, th, k), tref));
      r.autop = r.stable;  // no automatic path for a lone circle: see the line rows
    }
    print(r);
    Row l;
    l.name = "line viewcell, d within " + g(off) + " rad of e±";
    for (int i = 0; i < n; ++i) {
      const double th = (1 + 60 * u(rng)) * kDeg;
      const int k = (i & 1) ? 1 : -1;
      const double ga = (k > 0 ? th : kPi - th) + ((i & 2) ? off : -off) * (0.5 + u(rng));
      segment_sample(l, {u(rng) * 2 - 1, 0.5 + u(rng)}, {-1e6, 0}, {1e6, 0}, {std::cos(ga), std::sin(ga)}, th, true);
    }
    print(l);
  }

  // 3. Points at 1e-12 and 1e12 from a (rotated) viewcell line.
  for (double h : {1e-12, 1e-6, 1e12}) {
    Row r;
    r.name = "distance " + g(h) + " from a tilted line";
    for (int i = 0; i < n; ++i) {
      const double g = 2 * kPi * u(rng), th = (1 + 40 * u(rng)) * kDeg;
      Vec2d a = rot({-2, 0}, g), b = rot({2, 0}, g), m = rot({u(rng) * 2 - 1, h}, g);
      segment_sample(r, m, a, b, rdir(), th, true);
    }
    print(r);
  }

  // 4. Viewcell segments of length 1e-9 and 1e9.
  for (double L : {1e-9, 1e9}) {
    Row r;
    r.name = "segment of length " + g(L);
    for (int i = 0; i < n; ++i) {
      const double th = (1 + 40 * u(rng)) * kDeg;
      segment_sample(r, {u(rng) * 2 - 1, 0.5 + u(rng)}, {-L / 2, 0}, {L / 2, 0}, rdir(), th, false);
    }
    print(r);
  }

  // 5. Coordinates at 1e8 offsets.
  {
    Row r;
    r.name = "coordinates offset by 1e8";
    for (int i = 0; i < n; ++i) {
      const double th = (1 + 40 * u(rng)) * kDeg, o = 1e8;
      Vec2d a{o - 1 + u(rng), o - u(rng)}, b{o + 1 + u(rng), o + u(rng) * 0.3}, m{o + u(rng) * 2 - 1, o + 1 + u(rng)};
      segment_sample(r, m, a, b, rdir(), th, false);
    }
    print(r);
  }

  // 6. Faces: nearly vertical (cos γ → 0) and nearly along a view-cone ray
  // (sin(Θ+γ) → 0: hyperbola; cos(Θ+γ) → 0: parabola), single viewpoint.
  for (int kind = 0; kind < 3; ++kind)
    for (double eps : {1e-12, 1e-6}) {
      Row r;
      const char* names[] = {"face nearly vertical", "face along the cone ray (sin(Θ+γ)→0)",
                             "face at the parabola case (cos(Θ+γ)→0)"};
      r.name = std::string(names[kind]) + ", ε = " + g(eps);
      for (int i = 0; i < n; ++i) {
        const double th = (1 + 40 * u(rng)) * kDeg;
        const double gam = kind == 0 ? kPi / 2 - eps : kind == 1 ? -th + eps : kPi / 2 - th + eps;
        Vec2d e{0, 0}, a{u(rng) * 2 - 1, 1 + u(rng)};
        Vec2d b{a[0] + std::cos(gam), a[1] + std::sin(gam)};
        Vec2d nrm{0, 1};
        const double ref = study::mpfr_face_single_viewpoint_min(a, b, e, nrm, th);
        const double val = study::face_single_viewpoint_min(a, b, e, nrm, th);
        auto lib = geom::face_validity(geom::Viewcell2::point(e), a, b, nrm, th);
        ++r.samples;
        r.stable = std::max(r.stable, rel(val, ref));
        r.autop = std::max(r.autop, rel(lib->upper, ref));
      }
      print(r);
    }

  // 7. 3D planes: Θ sweep against the MPFR rotation of the 2D solution.
  for (double deg : {1e-9, 1.0, 89.0, 90.0 - 1e-9}) {
    Row r;
    r.name = "3D plane, Θ = " + g(deg) + "°";
    const double th = deg * kDeg;
    for (int i = 0; i < n; ++i) {
      std::normal_distribution<double> gn;
      Vec3d nrm{gn(rng), gn(rng), gn(rng)}, d{gn(rng), gn(rng), gn(rng)};
      Vec3d p{u(rng), u(rng), u(rng)}, m{p[0] + nrm[0] * 2 + u(rng), p[1] + nrm[1] * 2, p[2] + nrm[2] * 2};
      geom::Viewcell3 cell;
      cell.planes.push_back({p, nrm, false});
      auto ref = study::mpfr_plane_extent(m, p, nrm, d, th);
      geom::ValidityOptions o = stable_only();
      o.certify = false;
      auto st = geom::validity_extent(cell, m, d, th, o);
      auto au = geom::validity_extent(cell, m, d, th);
      ++r.samples;
      r.stable = std::max(r.stable, rel(st->t, ref.t));
      r.autop = std::max(r.autop, rel(au->t, ref.t));
      r.fallbacks += au->precision_bits > 53;
      ++r.exact_checked;
      if (!au->certified || !(au->t_lower <= ref.t * (1 + 1e-15) && au->t_upper >= ref.t * (1 - 1e-15)))
        ++r.exact_failed;
    }
    print(r);
  }
  return 0;
}
