// geom/validity_study.h: thin wrappers that instantiate the closed-form
// templates of internal/validity_forms.h (and call the MPFR evaluations and
// exact predicates) for the stability study; no formula is written here.
#include "geom/validity_study.h"

#include <cmath>
#include <limits>

#include "geom/mpfr.h"
#include "internal/mpfr_eval.h"
#include "internal/validity_exact.h"
#include "internal/validity_forms.h"

namespace geom::study {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

template <class E>
MpfrExtent from_mp(const E& e) {
  return {e.bounded, e.bounded ? e.t : kInf};
}

}  // namespace

MpfrExtent mpfr_viewpoint_extent(const Vec2d& m, const Vec2d& v, const Vec2d& dir, double theta) {
  return from_mp(detail::mp_viewpoint_extent2(m, v, dir, theta));
}

MpfrExtent mpfr_segment_extent(const Vec2d& m, const Vec2d& a, const Vec2d& b, const Vec2d& dir, double theta) {
  return from_mp(detail::mp_segment_extent2(m, a, b, dir, theta));
}

MpfrExtent mpfr_plane_extent(const Vec3d& m, const Vec3d& p, const Vec3d& n, const Vec3d& dir, double theta) {
  return from_mp(detail::mp_plane_extent3(m, p, n, dir, theta));
}

double thesis_viewpoint_extent(const Vec2d& m, const Vec2d& v, const Vec2d& d, double theta) {
  return detail::viewpoint_extent_thesis<double>(m, v, d, std::sin(theta), std::cos(theta));
}

double thesis_line_extent(const Vec2d& m, const Vec2d& a, const Vec2d& b, const Vec2d& d, double theta) {
  const detail::SegmentFrame<double> f = detail::segment_frame<double>(m, a, b, d);
  double best = kInf;
  for (int k = -1; k <= 1; k += 2) {
    const double t = thesis_circle_t(f.m2, f.d1, f.d2, theta, k);
    if (t > 0 && t < best) best = t;
  }
  return best;
}

double thesis_circle_t(double m2, double d1, double d2, double theta, int k) {
  return detail::line_circle_t_thesis(m2, d1, d2, std::sin(theta), std::cos(theta), k);
}

// m1 = 0: t does not depend on it (only the tangent point does).
double stable_circle_t(double m2, double d1, double d2, double theta, int k) {
  const auto lc = detail::line_circle<double>(0.0, m2, d1, d2, std::sin(theta), std::cos(theta), k);
  return lc.touches ? lc.t : kInf;
}

double mpfr_circle_t(double m2, double d1, double d2, double theta, int k) {
  const Mp th(theta);
  const auto lc = detail::line_circle<Mp>(Mp(0.0), Mp(m2), Mp(d1), Mp(d2), sin(th), cos(th), k);
  return lc.touches ? lc.t.to_double() : kInf;
}

double face_single_viewpoint_min(const Vec2d& a, const Vec2d& b, const Vec2d& e, const Vec2d& n, double theta) {
  double value = 0, alpha = 0;
  if (!detail::face_single_viewpoint_min<double>(a, b, e, n, std::sin(theta), std::cos(theta), &value, &alpha))
    return kInf;
  return value;
}

double mpfr_face_single_viewpoint_min(const Vec2d& a, const Vec2d& b, const Vec2d& e, const Vec2d& n, double theta) {
  double alpha = 0;
  return detail::mp_face_single_viewpoint_min(a, b, e, n, theta, &alpha);
}

bool exact_valid_viewpoint_at(const Vec2d& m, const Vec2d& d, double t, const Vec2d& v, double theta) {
  return detail::exact_valid_viewpoint2(m, detail::ExactS2{m, d, t}, v, theta);
}

bool exact_valid_segment_at(const Vec2d& m, const Vec2d& d, double t, const Vec2d& a, const Vec2d& b, double theta) {
  return detail::exact_valid_segment2(m, detail::ExactS2{m, d, t}, a, b, theta);
}

}  // namespace geom::study
