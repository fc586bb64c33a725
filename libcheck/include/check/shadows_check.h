#pragma once
/// Checking the soft-shadow masks of vis::compute_shadows against Embree
/// shadow rays, the comparison of `viscell check shadows` (the command, the
/// reference tests and bench/shadows call these same functions).
///
/// The reference answers the question of vis/soft_shadows.h independently:
/// rule (a) with geom::orient3d directly; rule (b) by one any-hit Embree ray
/// per (view sample, light sample) along the segment from the light sample
/// to the view sample (rtcOccluded16, robust scene), with an intersection
/// filter that drops the view sample's own triangle, degenerate triangles
/// and, with culling, every triangle the light sample does not see strictly
/// from behind (geom::orient3d in the filter). Every pair where Embree and
/// ours differ is settled by brute force over all triangles with the exact
/// segment–triangle predicate (geom/predicates.h) and classified.
///
/// Based on: thesis ch. 13 §2.3, §3.2; SPEC.md "Shadows seen from a camera".

#include <cstdint>
#include <span>
#include <vector>

#include "check/embree_reference.h"
#include "geom/mesh.h"
#include "geom/status.h"
#include "vis/bitmask.h"
#include "vis/soft_shadows.h"

namespace check {

/// The Embree reference masks (HiddenMap layout). Errors: kInvalidArgument
/// for views not of this size, Embree errors as kInternal.
geom::Result<vis::HiddenMap> embree_shadow_map(const EmbreeReference& ref, const geom::Mesh& mesh,
                                               const vis::ViewSamples& views, std::span<const geom::Vec3d> samples,
                                               bool backface_culling);

/// The exact answer for one pair by brute force over every triangle (O(T)):
/// rule (a), then rule (b) with geom::segment_meets_triangle.
bool exact_shadow_pair(const geom::Mesh& mesh, const vis::ViewSamples& views, size_t pixel, const geom::Vec3d& s,
                       bool backface_culling);

enum class ShadowPairClass {
  kEmbreeWrongAtEdge,  ///< ours is exact; the segment passes within `tolerance` of an edge or vertex
  kTie,  ///< ours is exact; the segment touches a triangle exactly (a zero orientation), or s lies in the receiver's
         ///< plane
  kEmbreeWrongElsewhere,  ///< ours is exact, nothing delicate nearby
  kOursWrong,             ///< the exact answer differs from ours
};

/// Classifies one pair where Embree and ours differ. O(T).
ShadowPairClass classify_shadow_pair(const geom::Mesh& mesh, const vis::ViewSamples& views, size_t pixel,
                                     const geom::Vec3d& s, bool ours, bool backface_culling, double tolerance);

/// 1e-5 times the scene's scale (the mesh's extent, the light samples' and
/// view samples' coordinates' magnitude ×1e-3).
double default_shadow_tolerance(const geom::Mesh& mesh, std::span<const geom::Vec3d> samples);

struct ShadowCheckOptions {
  double tolerance = 0;  ///< 0 = default_shadow_tolerance
  int max_examples = 10;
  bool backface_culling = false;  ///< the rule ours was computed with
};

struct ShadowPairExample {
  int x = 0, y = 0;
  uint32_t sample = 0;
  bool ours = false, embree = false;
};

/// The counts; the names are the JSON keys of `viscell check shadows`.
struct ShadowCheckCounts {
  uint64_t view_samples = 0, pairs = 0;
  uint64_t ours_hidden = 0, embree_hidden = 0;
  uint64_t disagreements = 0;
  uint64_t embree_wrong_at_edge_or_vertex = 0, tie = 0, embree_wrong_elsewhere = 0, ours_wrong = 0;
  uint64_t pixels_differing = 0;  ///< pixels with at least one differing bit
  double tolerance = 0;
  std::vector<ShadowPairExample> ours_wrong_examples;
  double ms_build = 0, ms_rays = 0, ms_classify = 0;
};

/// Builds the Embree reference, computes its masks and compares them with
/// `ours`. Errors as embree_shadow_map, and kInvalidArgument when `ours`
/// does not match the views or the samples.
geom::Result<ShadowCheckCounts> check_shadows_with_embree(const geom::Mesh& mesh, const vis::ViewSamples& views,
                                                          std::span<const geom::Vec3d> samples,
                                                          const vis::HiddenMap& ours,
                                                          const ShadowCheckOptions& options = {});

/// Memory of check_shadows_with_embree beyond `ours`: the BVH, the reference
/// masks and one row of segments.
uint64_t estimate_shadow_check_bytes(int width, int height, size_t samples, size_t triangles);

}  // namespace check
