#pragma once
/// A 256-bit MPFR floating-point number with value semantics: the
/// high-precision reference of the stability studies (bench/*_accuracy.cpp,
/// docs/ACCURACY.md) and the number type of libgeom's own MPFR fallback of
/// the validity closed forms.
///
/// Every operation rounds to nearest at 256 bits; conversions from double
/// and int are exact, `to_double` rounds to nearest. The free functions
/// (sqrt, abs, sin, cos, atan2) are found by argument-dependent lookup, so
/// code written for double (`using std::sqrt; sqrt(x)`) also works for Mp.
/// Using this header needs MPFR at link time (libgeom links it through CGAL).

#include <mpfr.h>

namespace geom {

/// A 256-bit MPFR float with value semantics (round to nearest).
class Mp {
 public:
  static constexpr mpfr_prec_t kBits = 256;
  Mp() {
    mpfr_init2(v_, kBits);
    mpfr_set_zero(v_, 1);
  }
  Mp(double d) {
    mpfr_init2(v_, kBits);
    mpfr_set_d(v_, d, MPFR_RNDN);
  }  // exact
  Mp(int i) {
    mpfr_init2(v_, kBits);
    mpfr_set_si(v_, i, MPFR_RNDN);
  }
  Mp(const Mp& o) {
    mpfr_init2(v_, kBits);
    mpfr_set(v_, o.v_, MPFR_RNDN);
  }
  Mp(Mp&& o) noexcept {
    mpfr_init2(v_, kBits);
    mpfr_swap(v_, o.v_);
  }
  Mp& operator=(const Mp& o) {
    mpfr_set(v_, o.v_, MPFR_RNDN);
    return *this;
  }
  Mp& operator=(Mp&& o) noexcept {
    mpfr_swap(v_, o.v_);
    return *this;
  }
  ~Mp() { mpfr_clear(v_); }

  /// Rounded to the nearest double.
  double to_double() const { return mpfr_get_d(v_, MPFR_RNDN); }
  /// The underlying MPFR value, for mpfr_* calls not wrapped here.
  mpfr_srcptr get() const { return v_; }
  mpfr_ptr get() { return v_; }

  friend Mp operator+(const Mp& a, const Mp& b) {
    Mp r;
    mpfr_add(r.v_, a.v_, b.v_, MPFR_RNDN);
    return r;
  }
  friend Mp operator-(const Mp& a, const Mp& b) {
    Mp r;
    mpfr_sub(r.v_, a.v_, b.v_, MPFR_RNDN);
    return r;
  }
  friend Mp operator*(const Mp& a, const Mp& b) {
    Mp r;
    mpfr_mul(r.v_, a.v_, b.v_, MPFR_RNDN);
    return r;
  }
  friend Mp operator/(const Mp& a, const Mp& b) {
    Mp r;
    mpfr_div(r.v_, a.v_, b.v_, MPFR_RNDN);
    return r;
  }
  friend Mp operator-(const Mp& a) {
    Mp r;
    mpfr_neg(r.v_, a.v_, MPFR_RNDN);
    return r;
  }
  Mp& operator+=(const Mp& b) {
    mpfr_add(v_, v_, b.v_, MPFR_RNDN);
    return *this;
  }
  Mp& operator-=(const Mp& b) {
    mpfr_sub(v_, v_, b.v_, MPFR_RNDN);
    return *this;
  }
  Mp& operator*=(const Mp& b) {
    mpfr_mul(v_, v_, b.v_, MPFR_RNDN);
    return *this;
  }
  Mp& operator/=(const Mp& b) {
    mpfr_div(v_, v_, b.v_, MPFR_RNDN);
    return *this;
  }
  friend bool operator<(const Mp& a, const Mp& b) { return mpfr_less_p(a.v_, b.v_); }
  friend bool operator>(const Mp& a, const Mp& b) { return mpfr_greater_p(a.v_, b.v_); }
  friend bool operator<=(const Mp& a, const Mp& b) { return mpfr_lessequal_p(a.v_, b.v_); }
  friend bool operator>=(const Mp& a, const Mp& b) { return mpfr_greaterequal_p(a.v_, b.v_); }
  friend bool operator==(const Mp& a, const Mp& b) { return mpfr_equal_p(a.v_, b.v_); }
  friend bool operator!=(const Mp& a, const Mp& b) { return !mpfr_equal_p(a.v_, b.v_); }
  friend Mp sqrt(const Mp& a) {
    Mp r;
    mpfr_sqrt(r.v_, a.v_, MPFR_RNDN);
    return r;
  }
  friend Mp abs(const Mp& a) {
    Mp r;
    mpfr_abs(r.v_, a.v_, MPFR_RNDN);
    return r;
  }
  /// Radians, evaluated at 256 bits (the argument is taken as given: Mp(kPi)
  /// is π rounded to double, not π).
  friend Mp sin(const Mp& a) {
    Mp r;
    mpfr_sin(r.v_, a.v_, MPFR_RNDN);
    return r;
  }
  friend Mp cos(const Mp& a) {
    Mp r;
    mpfr_cos(r.v_, a.v_, MPFR_RNDN);
    return r;
  }
  friend Mp atan2(const Mp& y, const Mp& x) {
    Mp r;
    mpfr_atan2(r.v_, y.v_, x.v_, MPFR_RNDN);
    return r;
  }

 private:
  mpfr_t v_;
};

}  // namespace geom
