#pragma once
// The 256-bit MPFR evaluations of the validity closed forms (the same
// templates as the double path, internal/validity_forms.h). Used as the
// automatic high-precision fallback and, through geom/validity_study.h, as
// the reference of the stability study (bench/validity_accuracy.cpp).

#include <array>

#include "geom/mesh.h"
#include "geom/mpfr.h"

namespace geom::detail {

// The public geom::Mp (geom/mpfr.h) under the name the detail code uses.
using ::geom::Mp;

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

}  // namespace geom::detail
