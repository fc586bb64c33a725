#pragma once
/// Checking a hidden-samples map against Embree segment occlusion, the
/// comparison of `viscell check visibility` (the command and the reference
/// tests call these same functions).
///
/// Every (sample, texel) pair's segment, with both ends from vis::PairPoints
/// (so decorrelation, height fields, swapped orientation and masks are
/// checked as computed), goes to rtcOccluded16 (robust scene) in batches of
/// one texel row; every disagreement with our bit is settled by brute force
/// over all triangles with the exact segment–triangle predicate
/// (geom/predicates.h), then classified by what makes the pair delicate.
///
/// Based on: thesis ch. 12 §3 (a sample is hidden iff the segment to the
/// texel meets a triangle), SPEC.md "Visibility sampling".

#include <cstdint>
#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"
#include "vis/bitmask.h"

namespace check {

/// Classification of a (sample, texel) pair where a reference (Embree)
/// disagrees with our answer.
enum class PairClass {
  kReferenceWrongAtEdge,  ///< the exact answer is ours; the segment passes within `tolerance` of an edge or vertex
  kTie,  ///< ours is right and the segment touches a triangle exactly (endpoint on it, coplanar, through an edge)
  kReferenceWrongElsewhere,  ///< ours is right, nothing degenerate nearby
  kOursWrong,                ///< the exact answer differs from ours
};

/// Classifies one disagreeing pair: `ours` is our bit; `tolerance` the world
/// distance below which a segment is "at" an edge or vertex. Brute force over
/// every triangle (degenerate ones are ignored, as the sampling ignores
/// them). O(T).
PairClass classify_pair(const geom::Mesh& mesh, const geom::Vec3d& s, const geom::Vec3d& r, bool ours,
                        double tolerance);

/// The default tolerance: 1e-5 times the scene's scale (the patches' edge
/// lengths and 1e-3 of their corners' coordinates, the heights, the mesh's
/// extent).
double default_pair_tolerance(const geom::Mesh& mesh, const vis::PairPoints& points);

struct VisibilityCheckOptions {
  /// Embree's float tolerance in world units; 0 = default_pair_tolerance.
  double tolerance = 0;
  /// ours-wrong pairs listed in the result.
  int max_examples = 10;
};

/// A pair where ours is wrong.
struct PairExample {
  int x = 0, y = 0;     ///< the texel
  uint32_t sample = 0;  ///< the sample index
  bool ours = false, embree = false;
};

/// The counts of the comparison; the names are the JSON keys of `viscell
/// check visibility` (classes under "classes").
struct VisibilityCheckCounts {
  uint64_t pairs = 0;
  uint64_t embree_hidden = 0;  ///< pairs Embree finds occluded
  uint64_t disagreements = 0;
  uint64_t embree_wrong_at_edge_or_vertex = 0;
  uint64_t tie = 0;
  uint64_t embree_wrong_elsewhere = 0;
  uint64_t ours_wrong = 0;
  double tolerance = 0;  ///< the tolerance used
  std::vector<PairExample> ours_wrong_examples;
  double ms_build = 0, ms_compare = 0;  ///< Embree build; rays and classification
};

/// Compares `ours` (computed for `points`' pairs) with Embree on `mesh`.
/// Errors: kInvalidArgument when the map's size differs from the points';
/// Embree errors as kInternal.
geom::Result<VisibilityCheckCounts> check_hidden_samples_with_embree(const geom::Mesh& mesh, const vis::HiddenMap& ours,
                                                                     const vis::PairPoints& points,
                                                                     const VisibilityCheckOptions& options = {});

/// Memory of check_hidden_samples_with_embree beyond the map itself: the
/// Embree BVH and one texel row of segments and answers, in bytes.
uint64_t estimate_visibility_check_bytes(int width, size_t samples, size_t triangles);

}  // namespace check
