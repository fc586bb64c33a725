#pragma once
/// The independent measurement of a simplification's angular error from a
/// viewcell (`viscell simplify`, its tests and its benchmark): brute force
/// over sampled viewpoints, original points and their images, whatever made
/// the simplification.
///
/// Images: the simplifier's own mapping when it has one (method vd), else
/// the closest point of the simplified surface (CGAL AABB tree), which is
/// the mapping most favourable to methods that give none. The viewpoints
/// sample the viewcell: points; polygons at their corners, along their edges
/// and on a barycentric grid inside; planes and half-spaces on polar rings
/// around the scene's foot on the plane, out to 1000 scene radii (further
/// viewpoints see every error smaller), and for half-spaces on layers below
/// it (one layer, half a scene height in). The maximum found is a lower bound of the true supremum; the
/// closed form of geom::simplification_error over the same pairs is given
/// beside it.

#include <cstdint>
#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"
#include "geom/validity.h"

namespace check {

struct PointImages {
  std::vector<geom::Vec3d> points, images;
};

struct SimplifyEvaluation {
  double max_error = 0;  ///< radians, over the sampled viewpoints
  geom::Vec3d worst_viewpoint{0, 0, 0}, worst_point{0, 0, 0}, worst_image{0, 0, 0};
  double closed_form_max_error = 0;  ///< max of geom::simplification_error over the pairs
  size_t pairs = 0, viewpoints = 0;
  /// Mapping mode: the largest distance of a given image to the simplified
  /// surface (≈ 0 when the images do lie on it).
  double max_image_offset = 0;
};

/// Viewpoints sampling `cell` for a scene with bounding box [lo, hi]; about
/// `density` per polygon edge and ring.
std::vector<geom::Vec3d> sample_viewpoints(const geom::Viewcell3& cell, const geom::Vec3d& lo, const geom::Vec3d& hi,
                                           int density = 24);

/// Points of `original` (its vertices, then area-weighted random points up
/// to `samples` in all, seeded) with their closest points on `simplified`.
geom::Result<PointImages> closest_point_images(const geom::Mesh& original, const geom::Mesh& simplified, size_t samples,
                                               uint64_t seed = 1);

/// The error of the pairs from `viewpoints`, and the distance of each image to
/// `simplified` (when non-null). Threads over pairs; deterministic.
SimplifyEvaluation evaluate_images(const PointImages& pairs, const geom::Viewcell3& cell,
                                   const std::vector<geom::Vec3d>& viewpoints, const geom::Mesh* simplified);

}  // namespace check
