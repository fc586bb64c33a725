#pragma once
/// The pieces of the validity closed forms (thesis ch. 5 §3-4) that the
/// numerical-stability study needs (bench/validity_accuracy.cpp,
/// docs/ACCURACY.md): the thesis' literal forms, the stable double forms
/// below the level of a viewcell, their 256-bit MPFR evaluations and the
/// exact predicate at a point given as m + t·d.
///
/// This header is for accuracy studies, not the API for users: geom/validity.h
/// is (validity_extent, face_validity, is_valid_exact). Each function here
/// evaluates the same templates as the library's own double path and MPFR
/// fallback (libgeom/src/internal/validity_forms.h), so a study measures the
/// code that runs.
///
/// Conventions (those of geom/validity.h unless said otherwise): angles are
/// radians, Θ ∈ (0, π/2); the double functions take sin Θ and cos Θ as
/// std::sin(theta) and std::cos(theta) and use directions *as given* (pass
/// unit ones); the MPFR functions form sin Θ and cos Θ at 256 bits from the
/// double `theta` and, where said, normalize the direction at 256 bits.
/// Results are rounded to double at the end.

#include <limits>

#include "geom/mesh.h"

namespace geom::study {

/// An extent from the MPFR evaluation: t is +∞ when unbounded.
struct MpfrExtent {
  bool bounded = false;
  double t = std::numeric_limits<double>::infinity();
};

// ------------------------------------------------------------ MPFR references

/// Eq. 5.4 in its stable form, 256-bit MPFR: the extent along `dir` (any
/// length, normalized at 256 bits) of the validity region of `m` for the
/// single viewpoint `v`.
MpfrExtent mpfr_viewpoint_extent(const Vec2d& m, const Vec2d& v, const Vec2d& dir, double theta);
/// Segment viewcell [a, b] (eq. 5.4 at the ends, eq. 5.5-5.6 for the two
/// circles tangent to its line), 256-bit MPFR; `dir` normalized at 256 bits.
MpfrExtent mpfr_segment_extent(const Vec2d& m, const Vec2d& a, const Vec2d& b, const Vec2d& dir, double theta);
/// 3D plane viewcell through `p` with normal `n` (any length): the rotation
/// of the 2D solution around n, 256-bit MPFR; `dir` normalized at 256 bits.
/// Always bounded.
MpfrExtent mpfr_plane_extent(const Vec3d& m, const Vec3d& p, const Vec3d& n, const Vec3d& dir, double theta);

// ------------------------------------------------------ the thesis' literal forms

/// Eq. 5.4 literally, in double: the smaller positive root of the quadratic
/// t²(a² − cos²Θ) + 2|w|·t·a·sin²Θ + |w|²sin²Θ = 0 (w = m − v,
/// a = ⟨w/|w|, d⟩) by the textbook formula. `d` unit. Negative when no root
/// is positive (unbounded).
double thesis_viewpoint_extent(const Vec2d& m, const Vec2d& v, const Vec2d& d, double theta);
/// Eq. 5.6 literally, in double, for the segment viewcell [a, b] taken as its
/// whole line: in the line's frame (m = (m1, m2), m2 ≥ 0; d = (d1, d2)) the
/// smaller positive t = 2 sinΘ m2 / (1 − sinΘ d2 ∓ cosΘ d1) of the two
/// circles, +∞ when neither is positive. `d` unit.
double thesis_line_extent(const Vec2d& m, const Vec2d& a, const Vec2d& b, const Vec2d& d, double theta);

// ------------------------------------------- one circle of the bicircle (eq. 5.6)

/// One circle k = ±1 of the bicircle of a line viewcell, in the line's frame:
/// the line is the x-axis, M = (·, m2) with m2 ≥ 0, d = (d1, d2) unit
/// (used as given, also by the MPFR form). t is where the circle becomes
/// tangent to the line.
///
/// Eq. 5.6 literally, in double: 2 sinΘ m2 / (1 − sinΘ d2 − k cosΘ d1), as
/// computed (any sign, ±∞).
double thesis_circle_t(double m2, double d1, double d2, double theta, int k);
/// The stable double form: the denominator written as |d − e_k|²/2,
/// e_k = (k cosΘ, sinΘ). +∞ when the circle never reaches the line.
double stable_circle_t(double m2, double d1, double d2, double theta, int k);
/// The stable form at 256 bits (the reference of the two above).
double mpfr_circle_t(double m2, double d1, double d2, double theta, int k);

// ------------------------------------------------- single-viewpoint face curve

/// Thesis ch. 5 §4: min over α ∈ [0,1] of g(α) = ⟨P(α), n⟩ + t_e(P(α)) for
/// the face P(α) = a + α(b − a), the viewpoint `e` and the projection
/// normal `n` (t_e: eq. 5.4, stable form), by the candidate set of the
/// library's face validity. Double, `n` unit (used as given). +∞ when every
/// candidate is unbounded.
double face_single_viewpoint_min(const Vec2d& a, const Vec2d& b, const Vec2d& e, const Vec2d& n, double theta);
/// The same at 256 bits, `n` (any length) normalized at 256 bits.
double mpfr_face_single_viewpoint_min(const Vec2d& a, const Vec2d& b, const Vec2d& e, const Vec2d& n, double theta);

// ------------------------------------------------------------ exact predicate

/// Exact (rational arithmetic): is S = m + t·d, formed exactly (no rounding
/// of S), valid for `m` under Θ' (Θ up to one rounding, see "Exactness" in
/// geom/validity.h) for the single viewpoint `v`? is_valid_exact takes S as
/// a double point; a study at t(1 ± δ) along a ray needs S exact.
bool exact_valid_viewpoint_at(const Vec2d& m, const Vec2d& d, double t, const Vec2d& v, double theta);
/// The same for the segment viewcell [a, b].
bool exact_valid_segment_at(const Vec2d& m, const Vec2d& d, double t, const Vec2d& a, const Vec2d& b, double theta);

}  // namespace geom::study
