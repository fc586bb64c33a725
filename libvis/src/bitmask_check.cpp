// Classification of the (sample, texel) pairs where a reference (Embree)
// disagrees with the bitmask visibility: brute force over every triangle
// with exact predicates (CGAL Epick), then what makes the pair delicate.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>

#include "vis/bitmask.h"

namespace vis {
namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
K::Point_3 kp(const geom::Vec3d& p) { return {p[0], p[1], p[2]}; }
}  // namespace

PairClass classify_pair(const geom::Mesh& mesh, const geom::Vec3d& s, const geom::Vec3d& r, bool ours,
                        double tolerance) {
  const K::Point_3 S = kp(s), R = kp(r);
  bool exact = false, tie = false;
  double near2 = INFINITY;
  const K::Segment_3 seg(S, R);
  for (const auto& t : mesh.triangles) {
    const geom::Vec3d &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    const K::Point_3 A = kp(a), B = kp(b), C = kp(c);
    if (CGAL::collinear(A, B, C)) continue;  // ignored by the sampling, as documented
    const bool hit = segment_meets_triangle_exact(s, r, a, b, c);
    exact = exact || hit;
    if (hit && !tie) {
      const CGAL::Orientation os = CGAL::orientation(A, B, C, S), orr = CGAL::orientation(A, B, C, R);
      tie = os == CGAL::COPLANAR || orr == CGAL::COPLANAR || CGAL::orientation(S, R, A, B) == CGAL::COPLANAR ||
            CGAL::orientation(S, R, B, C) == CGAL::COPLANAR || CGAL::orientation(S, R, C, A) == CGAL::COPLANAR;
    }
    for (int e = 0; e < 3; ++e) {
      const K::Point_3& p = e == 0 ? A : e == 1 ? B : C;
      const K::Point_3& q = e == 0 ? B : e == 1 ? C : A;
      near2 = std::min(near2, CGAL::to_double(CGAL::squared_distance(seg, K::Segment_3(p, q))));
    }
  }
  if (exact != ours) return PairClass::kOursWrong;
  if (tie) return PairClass::kTie;
  if (near2 <= tolerance * tolerance) return PairClass::kReferenceWrongAtEdge;
  return PairClass::kReferenceWrongElsewhere;
}

}  // namespace vis
