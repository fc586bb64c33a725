// 256-bit MPFR evaluations of the validity closed forms (thesis ch. 5 eq.
// 5.4-5.6 and the face curve of §4), instantiating the same templates as the
// double path: the automatic high-precision fallback and the reference of
// the stability study.
#include "internal/mpfr_eval.h"

#include "internal/validity_forms.h"

namespace geom::detail {
namespace {

template <size_t D>
Vt<Mp, D> to_mp(const std::array<double, D>& a) {
  Vt<Mp, D> r;
  for (size_t i = 0; i < D; ++i) r[i] = Mp(a[i]);
  return r;
}
template <size_t D>
std::array<double, D> to_d(const Vt<Mp, D>& a) {
  std::array<double, D> r;
  for (size_t i = 0; i < D; ++i) r[i] = a[i].to_double();
  return r;
}

}  // namespace

MpExtent2 mp_viewpoint_extent2(const Vec2d& m, const Vec2d& v, const Vec2d& dir, double theta) {
  Mp th(theta);
  FormExtent<Mp, 2> e = viewpoint_extent<Mp, 2>(to_mp(m), to_mp(v), vnormalized(to_mp(dir)), sin(th), cos(th));
  return {e.bounded, e.t.to_double(), to_d(e.viewpoint)};
}

MpExtent2 mp_segment_extent2(const Vec2d& m, const Vec2d& a, const Vec2d& b, const Vec2d& dir, double theta) {
  Mp th(theta);
  FormExtent<Mp, 2> e = segment_extent<Mp>(to_mp(m), to_mp(a), to_mp(b), vnormalized(to_mp(dir)), sin(th), cos(th));
  return {e.bounded, e.t.to_double(), to_d(e.viewpoint)};
}

MpExtent3 mp_viewpoint_extent3(const Vec3d& m, const Vec3d& v, const Vec3d& dir, double theta) {
  Mp th(theta);
  FormExtent<Mp, 3> e = viewpoint_extent<Mp, 3>(to_mp(m), to_mp(v), vnormalized(to_mp(dir)), sin(th), cos(th));
  return {e.bounded, e.t.to_double(), to_d(e.viewpoint)};
}

MpExtent3 mp_plane_extent3(const Vec3d& m, const Vec3d& p, const Vec3d& n, const Vec3d& dir, double theta) {
  Mp th(theta);
  FormExtent<Mp, 3> e = plane_extent<Mp>(to_mp(m), to_mp(p), to_mp(n), vnormalized(to_mp(dir)), sin(th), cos(th));
  return {e.bounded, e.t.to_double(), to_d(e.viewpoint)};
}

double mp_face_single_viewpoint_min(const Vec2d& a, const Vec2d& b, const Vec2d& e, const Vec2d& n, double theta,
                                    double* alpha) {
  Mp th(theta), value, al;
  if (!face_single_viewpoint_min<Mp>(to_mp(a), to_mp(b), to_mp(e), vnormalized(to_mp(n)), sin(th), cos(th), &value,
                                     &al)) {
    *alpha = 0;
    return std::numeric_limits<double>::infinity();
  }
  *alpha = al.to_double();
  return value.to_double();
}

}  // namespace geom::detail
