#pragma once
/// Mesh diagnostics (what `viscell info` reports).
///
/// Topology is taken from the triangle indices as stored (see mesh.h).
/// Definitions:
///  - an edge is an unordered pair of distinct vertex indices used by a triangle side;
///  - boundary edge: used by exactly one triangle side; boundary loops: the
///    connected components of the graph of boundary edges (for a manifold
///    boundary, its loops; loops that touch at a vertex count once);
///  - non-manifold edge: used by three or more triangle sides;
///  - non-manifold vertex: a vertex whose incident triangles form more than
///    one fan (fans are connected through the manifold edges, those used by
///    exactly two sides, at that vertex), or that lies on a non-manifold edge;
///  - degenerate triangle: two equal indices, or three exactly collinear
///    positions (decided by an exact predicate, CGAL Epick `collinear`);
///  - duplicate triangle: same vertex set as an earlier triangle (any order);
///  - consistently oriented: every manifold edge is used once in each direction;
///  - closed: no boundary edge, no non-manifold edge and at least one triangle;
///  - components: connected components of the triangles, two triangles being
///    connected when they share a vertex (unreferenced vertices do not count);
///  - volume: signed volume (divergence theorem) when closed and consistently
///    oriented (otherwise the sum depends on the origin), else absent;
///  - inward components: of a closed, consistently oriented mesh, the
///    components whose signed volume is <= 0.

#include <cstdint>
#include <optional>

#include "geom/mesh.h"

namespace geom {

struct MeshDiagnostics {
  size_t vertices = 0;
  size_t triangles = 0;
  size_t unreferenced_vertices = 0;
  Box3 bbox{};
  size_t components = 0;
  size_t edges = 0;
  size_t boundary_edges = 0;
  size_t boundary_loops = 0;
  size_t non_manifold_edges = 0;
  size_t non_manifold_vertices = 0;
  size_t degenerate_triangles = 0;
  size_t duplicate_triangles = 0;
  size_t inconsistent_edges = 0;  ///< manifold edges used twice in the same direction
  bool consistently_oriented = false;
  bool closed = false;
  double area = 0;
  std::optional<double> volume;  ///< only when closed and consistently oriented
  /// Closed and consistently oriented meshes only: components whose own signed
  /// volume is not positive (inverted shells, or the inner shell of a hollow solid).
  size_t inward_components = 0;
};

/// Computes all diagnostics. O(T log T) time, O(T) memory.
MeshDiagnostics diagnose(const Mesh& mesh);

/// Boundary and non-manifold edge counts alone, as diagnose() defines them
/// (an edge used by one, or by three or more triangle sides), for callers
/// that only need "closed?": a bucket pass by the lower vertex, O(T + V),
/// about a tenth of diagnose().
struct EdgeUseCounts {
  size_t boundary_edges = 0, non_manifold_edges = 0;
  bool closed() const { return boundary_edges == 0 && non_manifold_edges == 0; }
};
EdgeUseCounts count_edge_uses(const Mesh& mesh);

}  // namespace geom
