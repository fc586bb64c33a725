#pragma once
/// Tetrahedralization of a closed triangle surface with TetGen 1.5.
///
/// The surface is handed to TetGen as a piecewise linear complex (PLC, the
/// 'p' switch): one facet per triangle. By default the surface is preserved
/// exactly ('Y': no Steiner point is inserted on the boundary), so the
/// boundary faces of the result are the input triangles (up to splitting
/// only if `preserve_surface` is false) and the sum of the tet volumes equals
/// the surface's enclosed volume up to rounding. That makes "TetGen
/// tetrahedralizes it as a PLC" a usable validity check for a repaired
/// surface: TetGen refuses self-intersecting surfaces, facets closer than
/// its tolerance and (with 'Y') surfaces it cannot recover without boundary
/// Steiner points.
///
/// TetGen's stdout is silenced with the 'Q' switch; what TetGen still prints
/// (the facets it found intersecting, for one) is captured by pointing the
/// process's stdout at a temporary file during the call, and appended to
/// the error message. Another thread writing to stdout meanwhile would lose
/// its output. TetGen keeps global state, so calls are serialized (a
/// process-wide mutex).
///
/// TetGen 1.5.0 as packaged by Debian double-frees its mesh on every error;
/// the bridge works around it (see tetgen_bridge.cpp), so an error is a
/// Status, not a crash. TetGen leaks a few tens of kilobytes per failed call.

#include <array>
#include <cstdint>
#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"

namespace geom {

struct TetOptions {
  /// Quality mesh ('q'): refine until every tet's radius-edge ratio is at
  /// most `max_radius_edge_ratio` (TetGen's default bound is 2; it must be
  /// > 1 — TetGen may not terminate below about 1.1). Default off.
  /// With `preserve_surface`, TetGen 1.5 rejects every Steiner point that
  /// would encroach upon the boundary, so the refinement (and `max_volume`)
  /// is only as good as it can be without touching the surface: on a coarse
  /// surface (a cube's 12 triangles) it adds no point at all. When
  /// `max_volume` also applies, TetGen may leave some tets above the ratio
  /// bound (seen on an icosphere: 14 of 2357 tets at 1.77 for a bound of 1.6).
  bool quality = false;
  double max_radius_edge_ratio = 2.0;
  /// Maximum tet volume ('a'), in the input's units cubed; 0 = unbounded.
  /// Default 0.
  double max_volume = 0;
  /// Preserve the surface ('Y'): no Steiner point on the boundary. Default
  /// true. With false, TetGen may split boundary triangles to recover them
  /// or to meet the quality bounds.
  bool preserve_surface = true;
};

/// A tetrahedral mesh. The first `input_points` points are the input
/// positions in their order (TetGen keeps them; an input vertex that no
/// triangle uses is kept too); the rest are Steiner points TetGen added.
struct TetMesh {
  std::vector<Vec3d> points;
  std::vector<std::array<uint32_t, 4>> tets;
  size_t input_points = 0;
};

/// Signed volume of tet `i`: det(b-a, c-a, d-a) / 6 for corners (a, b, c, d).
/// Every tet TetGen returns is positive in this convention (d lies on the
/// side of triangle abc that its counter-clockwise normal points to).
double tet_signed_volume(const TetMesh& mesh, size_t i);

/// Sum of |tet_signed_volume| over all tets. For a surface tetrahedralized
/// with `preserve_surface`, this is the volume the surface encloses.
double tet_volume_sum(const TetMesh& mesh);

/// Tetrahedralizes the region bounded by `closed_surface` (its triangles,
/// either orientation; the other attributes are ignored).
/// Preconditions checked (kInvalidArgument): indices in range, finite
/// coordinates, options in range (max_radius_edge_ratio > 1, max_volume >=
/// 0). Checked (kBadInput): at least 4 triangles, no triangle with a
/// repeated vertex index, and the surface closed: every edge used by
/// exactly two triangles (the counts of boundary and non-manifold edges are
/// in the message).
/// TetGen failures (kBadInput unless said otherwise, the message says
/// which): 3 self-intersecting surface, 4 very small input feature, 5 two
/// very close facets, 10 input error (including duplicated faces), 1 out of
/// memory (kResourceLimit), 2 TetGen internal error (kInternal).
Result<TetMesh> tetrahedralize(const Mesh& closed_surface, const TetOptions& options = {});

}  // namespace geom
