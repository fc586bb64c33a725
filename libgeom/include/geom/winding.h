#pragma once
/// Fast generalized winding numbers (Barill, Dickson, Schmidt, Levin and
/// Jacobson 2018, after Jacobson, Kavan and Sorkine-Hornung 2013): a
/// bounding-volume tree over the triangles whose far nodes contribute their
/// dipole term N·(p − q) / (4π |p − q|³) (N the sum of the nodes' area
/// vectors, p their area-weighted centroid) and whose near leaves add the
/// exact signed solid angles (Van Oosterom and Strackee). 1 inside a closed
/// outward surface, 0 outside, a smooth value in between near holes and
/// where shells overlap (2 inside two overlapping shells).
///
/// Accuracy: a node is expanded unless |p − q| > beta · r (r: the largest
/// distance from p to the node's vertices); the dipole's relative error
/// falls with beta. tests/unit/geom/winding_test.cpp measures the error
/// against the O(T) sum (generalized_winding_number) on real meshes: worst
/// 0.069 at beta 2 and 0.016 at beta 4, at points near the surface (first
/// order only; Barill et al.'s second-order terms would lower it).
/// Floating point, deterministic (the same tree and order for any thread).

#include <cstdint>
#include <span>
#include <vector>

#include "geom/mesh.h"

namespace geom {

class WindingTree {
 public:
  /// Indices must be in range; degenerate triangles add nothing.
  WindingTree(std::span<const Vec3d> points, std::span<const Tri> triangles, double beta = 2.0);
  /// The generalized winding number at q.
  double at(const Vec3d& q) const;
  /// at(a) and at(b), the same bits, in one walk of the tree: each node is visited for the points
  /// that at() would visit it for, in the same order (two probes beside one triangle share most nodes).
  void at_pair(const Vec3d& a, const Vec3d& b, double* wa, double* wb) const;
  size_t nodes() const { return nodes_.size(); }

 private:
  struct Node {
    Vec3d centre{}, area_vector{};  ///< area-weighted centroid, sum of the area vectors (½ cross)
    double radius = 0;              ///< max distance from centre to the node's vertices
    uint32_t first = 0, count = 0;  ///< leaf: triangles order_[first, first + count)
    int32_t left = -1, right = -1;  ///< children (-1 for a leaf)
  };
  int32_t build(uint32_t first, uint32_t count, std::vector<Vec3d>& centroids);
  std::vector<Vec3d> tri_points_;  ///< 3 per triangle, in order_
  std::vector<uint32_t> order_;
  std::vector<Node> nodes_;
  double beta_;
};

}  // namespace geom
