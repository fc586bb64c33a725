#pragma once
/// Quadric-error-metric (QEM) decimation through OpenMesh 9: the
/// simplification baseline other simplifiers are compared with.
///
/// The mesh is copied into an OpenMesh TriMesh (double positions) and
/// simplified by halfedge collapses in order of OpenMesh's
/// Decimater::ModQuadricT priority (Garland-Heckbert plane quadrics, each
/// face's plane weighted by its area); every collapse keeps the mesh
/// manifold (OpenMesh's link-condition test), so a closed input stays
/// closed. Collapsed vertices move to the kept endpoint (no optimal
/// placement): the output's positions are a subset of the input's.
///
/// Import. OpenMesh's TriMesh can only hold manifold configurations: a
/// triangle that would make an edge non-manifold (a third triangle on an
/// edge, or a second one using an edge in the same direction) or a vertex
/// non-manifold in a way the halfedge structure cannot link is refused by
/// TriMesh::add_face. OpenMesh's own file importer then re-adds such a face
/// on fresh copies of its vertices, cutting it off from its neighbours.
/// `decimate` does the same only when `allow_face_loss` is set, and always
/// counts what happened (`DecimateStats`); by default any face the import
/// could not add as given makes it refuse the mesh (kBadInput, with the
/// counts), since the result would otherwise silently differ in topology.
/// Triangles with a repeated vertex index cannot be represented at all;
/// they are dropped and counted under the same rule.
///
/// Only positions and triangles are kept: the other attributes (normals,
/// uvs, colors, materials) are dropped. Vertices no triangle uses are
/// dropped as well. The output's vertex order follows OpenMesh's (input
/// order of the survivors, then any duplicated copies).

#include <cstddef>
#include <limits>

#include "geom/mesh.h"
#include "geom/status.h"

namespace geom {

struct DecimateOptions {
  /// Stop when the mesh has at most this many triangles (each interior
  /// collapse removes 2). 0 = no face target (then `max_quadric_error` must
  /// be finite). Default 0.
  size_t target_triangles = 0;
  /// Refuse collapses whose quadric error exceeds this bound. The error is
  /// ModQuadricT's: the sum over the merged faces' planes of area x squared
  /// distance, so its unit is the input's length^4. Default +inf (only the
  /// face target stops).
  double max_quadric_error = std::numeric_limits<double>::infinity();
  /// Refuse collapses that turn a face normal by more than
  /// `max_normal_deviation` (ModNormalFlippingT). Default true.
  bool prevent_normal_flips = true;
  /// In radians, in (0, pi]. Default pi/2 (a flip is a turn beyond 90 deg).
  double max_normal_deviation = 1.5707963267948966;
  /// Accept an input whose import lost or duplicated faces (see above),
  /// reporting the counts instead of refusing. Default false.
  bool allow_face_loss = false;
};

struct DecimateStats {
  size_t input_triangles = 0;
  /// Triangles with a repeated vertex index (never importable).
  size_t dropped_degenerate = 0;
  /// Triangles TriMesh::add_face refused and that were re-added on
  /// duplicated vertices (only with allow_face_loss).
  size_t duplicated_faces = 0;
  /// Vertex copies made for them.
  size_t duplicated_vertices = 0;
  /// Triangles that could not be added even on fresh vertices (never
  /// expected; counted for completeness).
  size_t dropped_faces = 0;
  size_t output_triangles = 0;
  size_t collapses = 0;
  /// Whether the face target was met (false when the error bound or the
  /// manifold / normal constraints stopped first).
  bool reached_target = false;
};

/// Decimates `mesh`. Errors: kInvalidArgument (no stopping criterion,
/// max_normal_deviation out of range, NaN error bound, an index out of
/// range, a non-finite coordinate); kBadInput when the import loses or
/// duplicates faces and `allow_face_loss` is false (the message gives the
/// counts); kInternal for an OpenMesh exception. O(T log T) time. The
/// counts go to `stats` when given (also when the import is refused).
Result<Mesh> decimate(const Mesh& mesh, const DecimateOptions& options = {}, DecimateStats* stats = nullptr);

}  // namespace geom
