// Face validity in 2D: the valid offsets of a simplification line for a face
// projected along the line's normal. Based on: thesis ch. 5 §4 (face
// validity, linear / non-linear decomposition, "Tangents for Face Validity").
//
// For the face P(α) = a + α(b − a) and the normal n, the highest valid offset
// is min_α F(α), F(α) = ⟨P(α), n⟩ + t⁺(P(α)), with t⁺ the point extent along
// n (and the lowest is the same along −n). t⁺ is the minimum of pieces: the
// linear parts (a line max viewpoint inside a viewcell segment: t is linear
// in α, eq. 5.6), and one curve per viewcell extremity (a quadratic
// rational in α). min_α min_k f_k = min_k min_α f_k, and each piece attains
// its minimum at an end of its domain or a critical point: the ends of the
// linear parts (eq. α_e, where the max viewpoint reaches an extremity), the
// face's crossing of a viewcell line, the ends, and the tangents of each
// extremity's curve. F is evaluated at all these candidates with the full
// point extent, so each value is attained and the smallest is the answer.
#include <cmath>
#include <limits>
#include <vector>

#include "geom/validity.h"
#include "geom/vec.h"
#include "internal/validity_forms.h"

namespace geom {
namespace {

void add_single(std::vector<double>& cand, const Vec2d& a, const Vec2d& b, const Vec2d& e, const Vec2d& n, double s,
                double c) {
  double buf[9];
  const int k = detail::face_single_viewpoint_candidates<double>(a, b, e, n, s, c, buf);
  cand.insert(cand.end(), buf, buf + k);
}

/// The segment viewcell [e0, e1]: its extremities' curves, the face's crossing
/// of the viewcell line, and the ends of the linear parts (x(α) = 0 or L).
void add_segment(std::vector<double>& cand, const Vec2d& a, const Vec2d& b, const Vec2d& e0, const Vec2d& e1,
                 const Vec2d& n, double s, double c) {
  add_single(cand, a, b, e0, n, s, c);
  add_single(cand, a, b, e1, n, s, c);
  if (e0 == e1) return;
  const Vec2d ev{e1[0] - e0[0], e1[1] - e0[1]};
  const double len = std::hypot(ev[0], ev[1]);
  const Vec2d u{ev[0] / len, ev[1] / len};
  auto coords = [&](const Vec2d& p, double* m1, double* m2s) {
    const Vec2d q{p[0] - e0[0], p[1] - e0[1]};
    *m1 = q[0] * u[0] + q[1] * u[1];
    *m2s = u[0] * q[1] - u[1] * q[0];
  };
  double m1a, m2a, m1b, m2b;
  coords(a, &m1a, &m2a);
  coords(b, &m1b, &m2b);
  if (m2a != m2b) cand.push_back(m2a / (m2a - m2b));  // crossing of the viewcell line
  const double cun = u[0] * n[1] - u[1] * n[0];
  const double d1 = u[0] * n[0] + u[1] * n[1];
  for (int sg = -1; sg <= 1; sg += 2) {  // side of the line (frame flip)
    const double d2 = sg * cun;
    for (int k = -1; k <= 1; k += 2) {
      detail::LineCircle<double> lc = detail::line_circle(0.0, 1.0, d1, d2, s, c, k);
      if (!lc.touches) continue;
      const double kappa = lc.x;  // x = m1 + m2·κ with m2 = σ·m2s
      const double x0 = m1a + sg * m2a * kappa, x1 = (m1b - m1a) + sg * (m2b - m2a) * kappa;
      if (x1 == 0) continue;
      cand.push_back(-x0 / x1);
      cand.push_back((len - x0) / x1);
    }
  }
}

struct Side {
  double value = std::numeric_limits<double>::infinity();
  double alpha = 0;
  Vec2d viewpoint{0, 0};
};

Result<Side> upper_side(const Viewcell2& cell, const Vec2d& a, const Vec2d& b, const Vec2d& n, double theta,
                        const ValidityOptions& o) {
  const double s = std::sin(theta), c = std::cos(theta);
  std::vector<double> cand{0.0, 1.0};
  for (const Vec2d& v : cell.points) add_single(cand, a, b, v, n, s, c);
  for (const auto& sg : cell.segments) add_segment(cand, a, b, sg[0], sg[1], n, s, c);
  for (const auto& p : cell.polygons)
    for (size_t i = 0; i < p.size(); ++i) add_segment(cand, a, b, p[i], p[(i + 1) % p.size()], n, s, c);
  Side best;
  for (double al : cand) {
    if (!(al >= 0 && al <= 1)) continue;
    const Vec2d p{a[0] + al * (b[0] - a[0]), a[1] + al * (b[1] - a[1])};
    auto e = validity_extent(cell, p, n, theta, o);
    if (!e) return e.status();
    if (!e->bounded) continue;
    const double f = p[0] * n[0] + p[1] * n[1] + e->t;
    if (f < best.value) best = {f, al, e->max_viewpoint};
  }
  return best;
}

}  // namespace

Result<FaceOffsets2> face_validity(const Viewcell2& cell, const Vec2d& a, const Vec2d& b, const Vec2d& normal,
                                   double theta, const ValidityOptions& options) {
  if (!(theta > 0 && theta < kPi / 2)) return Status(Error::kInvalidArgument, "theta must lie in (0, pi/2) radians");
  if (!std::isfinite(a[0]) || !std::isfinite(a[1]) || !std::isfinite(b[0]) || !std::isfinite(b[1]))
    return Status(Error::kInvalidArgument, "non-finite face");
  const double nn = std::hypot(normal[0], normal[1]);
  if (!(nn > 0) || !std::isfinite(nn)) return Status(Error::kInvalidArgument, "the normal must be finite and non-zero");
  const Vec2d n{normal[0] / nn, normal[1] / nn};
  auto up = upper_side(cell, a, b, n, theta, options);
  if (!up) return up.status();
  auto down = upper_side(cell, a, b, {-n[0], -n[1]}, theta, options);
  if (!down) return down.status();
  FaceOffsets2 r;
  r.upper = up->value;
  r.upper_alpha = up->alpha;
  r.upper_viewpoint = up->viewpoint;
  r.lower = -down->value;
  r.lower_alpha = down->alpha;
  r.lower_viewpoint = down->viewpoint;
  return r;
}

}  // namespace geom
