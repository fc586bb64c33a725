#pragma once
// 256-bit MPFR numbers and the MPFR evaluations of the validity closed forms
// (the same templates as the double path, internal/validity_forms.h). Used as
// the automatic high-precision fallback and as the reference of the
// stability study (bench/validity_accuracy.cpp, docs/ACCURACY.md).

#include <mpfr.h>

#include <array>

#include "geom/mesh.h"

namespace geom::detail {

/// A 256-bit MPFR float with value semantics (round to nearest).
class Mp {
 public:
  static constexpr mpfr_prec_t kBits = 256;
  Mp() { mpfr_init2(v_, kBits); mpfr_set_zero(v_, 1); }
  Mp(double d) { mpfr_init2(v_, kBits); mpfr_set_d(v_, d, MPFR_RNDN); }  // exact
  Mp(int i) { mpfr_init2(v_, kBits); mpfr_set_si(v_, i, MPFR_RNDN); }
  Mp(const Mp& o) { mpfr_init2(v_, kBits); mpfr_set(v_, o.v_, MPFR_RNDN); }
  Mp(Mp&& o) noexcept { mpfr_init2(v_, kBits); mpfr_swap(v_, o.v_); }
  Mp& operator=(const Mp& o) { mpfr_set(v_, o.v_, MPFR_RNDN); return *this; }
  Mp& operator=(Mp&& o) noexcept { mpfr_swap(v_, o.v_); return *this; }
  ~Mp() { mpfr_clear(v_); }

  double to_double() const { return mpfr_get_d(v_, MPFR_RNDN); }
  mpfr_srcptr get() const { return v_; }
  mpfr_ptr get() { return v_; }

  friend Mp operator+(const Mp& a, const Mp& b) { Mp r; mpfr_add(r.v_, a.v_, b.v_, MPFR_RNDN); return r; }
  friend Mp operator-(const Mp& a, const Mp& b) { Mp r; mpfr_sub(r.v_, a.v_, b.v_, MPFR_RNDN); return r; }
  friend Mp operator*(const Mp& a, const Mp& b) { Mp r; mpfr_mul(r.v_, a.v_, b.v_, MPFR_RNDN); return r; }
  friend Mp operator/(const Mp& a, const Mp& b) { Mp r; mpfr_div(r.v_, a.v_, b.v_, MPFR_RNDN); return r; }
  friend Mp operator-(const Mp& a) { Mp r; mpfr_neg(r.v_, a.v_, MPFR_RNDN); return r; }
  Mp& operator+=(const Mp& b) { mpfr_add(v_, v_, b.v_, MPFR_RNDN); return *this; }
  Mp& operator-=(const Mp& b) { mpfr_sub(v_, v_, b.v_, MPFR_RNDN); return *this; }
  Mp& operator*=(const Mp& b) { mpfr_mul(v_, v_, b.v_, MPFR_RNDN); return *this; }
  Mp& operator/=(const Mp& b) { mpfr_div(v_, v_, b.v_, MPFR_RNDN); return *this; }
  friend bool operator<(const Mp& a, const Mp& b) { return mpfr_less_p(a.v_, b.v_); }
  friend bool operator>(const Mp& a, const Mp& b) { return mpfr_greater_p(a.v_, b.v_); }
  friend bool operator<=(const Mp& a, const Mp& b) { return mpfr_lessequal_p(a.v_, b.v_); }
  friend bool operator>=(const Mp& a, const Mp& b) { return mpfr_greaterequal_p(a.v_, b.v_); }
  friend bool operator==(const Mp& a, const Mp& b) { return mpfr_equal_p(a.v_, b.v_); }
  friend bool operator!=(const Mp& a, const Mp& b) { return !mpfr_equal_p(a.v_, b.v_); }
  friend Mp sqrt(const Mp& a) { Mp r; mpfr_sqrt(r.v_, a.v_, MPFR_RNDN); return r; }
  friend Mp abs(const Mp& a) { Mp r; mpfr_abs(r.v_, a.v_, MPFR_RNDN); return r; }
  friend Mp sin(const Mp& a) { Mp r; mpfr_sin(r.v_, a.v_, MPFR_RNDN); return r; }
  friend Mp cos(const Mp& a) { Mp r; mpfr_cos(r.v_, a.v_, MPFR_RNDN); return r; }
  friend Mp atan2(const Mp& y, const Mp& x) { Mp r; mpfr_atan2(r.v_, y.v_, x.v_, MPFR_RNDN); return r; }

 private:
  mpfr_t v_;
};

/// Result of an MPFR closed-form evaluation, rounded to double at the end.
struct MpExtent2 {
  bool bounded = false;
  double t = 0;
  Vec2d viewpoint{0, 0};
};
struct MpExtent3 {
  bool bounded = false;
  double t = 0;
  Vec3d viewpoint{0, 0, 0};
};

// Θ enters as the double `theta`; sin and cos are computed at 256 bits, the
// direction is normalized at 256 bits.
MpExtent2 mp_viewpoint_extent2(const Vec2d& m, const Vec2d& v, const Vec2d& dir, double theta);
MpExtent2 mp_segment_extent2(const Vec2d& m, const Vec2d& a, const Vec2d& b, const Vec2d& dir, double theta);
MpExtent3 mp_viewpoint_extent3(const Vec3d& m, const Vec3d& v, const Vec3d& dir, double theta);
MpExtent3 mp_plane_extent3(const Vec3d& m, const Vec3d& p, const Vec3d& n, const Vec3d& dir, double theta);
/// The single-viewpoint face curve g(α) = ⟨P(α), n⟩ + t_E(P(α)), minimized
/// over α ∈ [0,1] by the candidate set of the double path (see validity_face.cpp).
double mp_face_single_viewpoint_min(const Vec2d& a, const Vec2d& b, const Vec2d& e, const Vec2d& n, double theta,
                                    double* alpha);

// The thesis' literal forms (for the study): eq. 5.4 as the quadratic formula
// and eq. 5.6 with its 1 − ... denominator, evaluated at 256 bits.
double mp_viewpoint_extent_thesis(const Vec2d& m, const Vec2d& v, const Vec2d& dir, double theta);

}  // namespace geom::detail
