#pragma once
/// The 2D view-dependent billboard cloud of thesis ch. 5 §5.1 (the forest
/// around a segment viewcell, Fig. 5.20): faces are segments, billboards are
/// lines, and a face may go on a line only if the face validity of
/// geom/validity.h (§4, exact in 2D) says every point of the face, projected
/// along the line's normal, stays inside its validity region.
///
/// Lines. Normals n_k = (cos πk/D, sin πk/D), k < D = `directions`; a line
/// is {X : ⟨X, n_k⟩ = o}. For each face and direction, face_validity gives
/// the interval [lower, upper] of valid offsets (empty or not). Density: per
/// direction, offsets relative to the scene centre in [−R, R] are cut into
/// `offset_bins`; a face adds length·|⟨n_face, n_k⟩| (its projected length)
/// to the bins its interval meets, fractionally at the ends (64-bit fixed
/// point: removal exact, no thread dependence). Greedy: the densest (k, bin);
/// in that direction the offset covered by the largest projected length of
/// remaining faces is found exactly by a sweep over the interval ends within
/// the bin (the middle of the best gap between consecutive ends, so no
/// decision sits on an end); every remaining face whose interval holds it is
/// put on that line and its density removed. A face no sampled direction
/// accepts gets its own line (not moved). Repeats until all are assigned.
/// The billboard's extent is the hull of its faces' projected ends.

#include <array>
#include <cstdint>
#include <vector>

#include "geom/status.h"
#include "geom/validity.h"
#include "geom/vec.h"

namespace geom {

struct BillboardLine {
  Vec2d normal{0, 1};  ///< unit
  double offset = 0;   ///< the line {X : ⟨X, normal⟩ = offset}
  std::vector<uint32_t> faces;
  Vec2d a{0, 0}, b{0, 0};  ///< the billboard: the extent of its projected faces
  bool own = false;        ///< a face's own line (nothing else was valid)
};

struct Billboard2Options {
  double theta = 0;      ///< radians, in (0, π/2)
  int directions = 180;  ///< D, in [2, 4096]
  int offset_bins = 256;
  ValidityOptions validity;
};

struct Billboard2Stats {
  size_t faces = 0, lines = 0, own_lines = 0;
  size_t validity_calls = 0;
  double validity_ms = 0, select_ms = 0;
};

/// The 2D billboard cloud of `faces` (segments [a, b]) for `cell` and Θ.
/// Errors: kInvalidArgument (Θ, options, an empty viewcell, non-finite
/// faces), and those of face_validity.
Result<std::vector<BillboardLine>> billboard_cloud_2d(const std::vector<std::array<Vec2d, 2>>& faces,
                                                      const Viewcell2& cell, const Billboard2Options& options,
                                                      Billboard2Stats* stats = nullptr);

/// The image of `p` on `line` (the projection along its normal).
inline Vec2d project_on_line(const BillboardLine& line, const Vec2d& p) {
  const double d = line.offset - dot(p, line.normal);
  return {p[0] + d * line.normal[0], p[1] + d * line.normal[1]};
}

}  // namespace geom
