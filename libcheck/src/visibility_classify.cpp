// Classification of the (sample, texel) pairs where a reference (Embree)
// disagrees with the bitmask visibility: brute force over every triangle
// with the exact segment–triangle predicate, then what makes the pair
// delicate (a tie through an edge or an endpoint, or an edge within the
// reference's float tolerance).
// Based on: thesis ch. 12 §3 (a sample is hidden iff its segment meets a triangle).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>

#include "check/visibility_check.h"
#include "geom/predicates.h"

namespace check {
namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
K::Point_3 kp(const geom::Vec3d& p) { return {p[0], p[1], p[2]}; }
}  // namespace

PairClass classify_pair(const geom::Mesh& mesh, const geom::Vec3d& s, const geom::Vec3d& r, bool ours,
                        double tolerance) {
  bool exact = false, tie = false;
  double near2 = INFINITY;
  // Distances only: CGAL's segment–segment distance (inexact constructions).
  const K::Segment_3 seg(kp(s), kp(r));
  for (const auto& t : mesh.triangles) {
    const geom::Vec3d &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    if (geom::collinear(a, b, c)) continue;  // ignored by the sampling, as documented
    const bool hit = geom::segment_meets_triangle(s, r, a, b, c);
    exact = exact || hit;
    if (hit && !tie)
      tie = geom::orient3d(a, b, c, s) == 0 || geom::orient3d(a, b, c, r) == 0 || geom::orient3d(s, r, a, b) == 0 ||
            geom::orient3d(s, r, b, c) == 0 || geom::orient3d(s, r, c, a) == 0;
    for (int e = 0; e < 3; ++e) {
      const geom::Vec3d& p = e == 0 ? a : e == 1 ? b : c;
      const geom::Vec3d& q = e == 0 ? b : e == 1 ? c : a;
      near2 = std::min(near2, CGAL::to_double(CGAL::squared_distance(seg, K::Segment_3(kp(p), kp(q)))));
    }
  }
  if (exact != ours) return PairClass::kOursWrong;
  if (tie) return PairClass::kTie;
  if (near2 <= tolerance * tolerance) return PairClass::kReferenceWrongAtEdge;
  return PairClass::kReferenceWrongElsewhere;
}

}  // namespace check
