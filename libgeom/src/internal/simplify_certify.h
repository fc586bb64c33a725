#pragma once
// Proves that an affine piece of a simplification function stays within Θ of
// the original as seen from every viewpoint of a 3D viewcell (geom/simplify.h
// explains the paths: exact corners for planes, bounds for points/polygons).

#include <vector>

#include "geom/mesh.h"
#include "geom/simplify.h"
#include "geom/validity.h"
#include "internal/viewcell_parts.h"

namespace geom::detail {

class PieceCertifier {
 public:
  /// theta = 0: no bound to prove; `bound` then returns the error bound only.
  PieceCertifier(const Viewcell3& cell, double theta, int max_subdivision);

  struct Verdict {
    double bound = 0;      ///< an upper bound of the piece's error (radians), π when unbounded
    bool proven = true;    ///< theta > 0: bound ≤ theta
    bool invalid = false;  ///< theta > 0: the piece is known to exceed theta (not merely unproven)
    /// A plane part was proven by the distance bound, looser than its closed form: `tight_bound`
    /// gives the closed form's bound (the one reported), which needs no decision any more.
    bool loose = false;
  };
  /// The convex piece with corners p[i] (original) and their images q[i].
  /// shortcut = false: no plane distance shortcut (the reference the tests compare with).
  Verdict certify(const std::vector<Vec3d>& p, const std::vector<Vec3d>& q, SimplifyStats& stats,
                  bool shortcut = true) const;
  /// The bound `certify` gives without the plane distance shortcut (thread-safe: `stats` is the caller's).
  double tight_bound(const std::vector<Vec3d>& p, const std::vector<Vec3d>& q, SimplifyStats& stats) const;

 private:
  using Plane = ViewcellParts::Plane;
  using Polygon = ViewcellParts::Polygon;
  // Each part's bound; returns π when nothing proves it (and sets *invalid when a corner is known to exceed Θ).
  // `loose` non-null: the distance bound may decide first (and then sets *loose).
  double plane_bound(const Plane& pl, const std::vector<Vec3d>& p, const std::vector<Vec3d>& q, SimplifyStats& st,
                     bool* invalid, bool* loose) const;
  Verdict decide(const std::vector<Vec3d>& p, const std::vector<Vec3d>& q, SimplifyStats& st, bool shortcut) const;
  // A point part (`point`), or all polygons together (nullptr).
  double corner_bound(const std::vector<Vec3d>& p, const std::vector<Vec3d>& q, const Vec3d* point, SimplifyStats& st,
                      bool* invalid) const;
  double subdivided(const Vec3d p[3], const Vec3d q[3], const Vec3d* point, const Polygon* poly, int depth,
                    bool* invalid) const;

  ViewcellParts cell_;
  Vec3d cell_centroid_{0, 0, 0};
  double theta_ = 0;
  int max_subdivision_ = 0;
};

}  // namespace geom::detail
