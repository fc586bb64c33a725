#pragma once
/// Operations on slicemaps (thesis ch. 7 §4 and ch. 8): the bit-parallel
/// density map and its normals, morphology, CSG, volume and surface-area
/// estimates, and per-point queries (inside, first crossing along a segment,
/// filled cells between a point and the light for transmittance).
///
/// Everything works on the 64-bit column words of vis::Slicemap (bit s of a
/// column = cell s along the axis) and on uniform slicing only: with local
/// slicing the cells of two columns do not line up (kUnsupported). Cells
/// outside the grid count as empty everywhere. Results are bit-identical for
/// any number of threads. The naive references (one voxel at a time) live in
/// tests/support/slicemap_brute_force.h.

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "geom/enum_names.h"
#include "geom/status.h"
#include "geom/vec.h"
#include "vis/grid.h"
#include "vis/slicemap.h"

namespace vis {

/// The 2×2×2 box-filter density of ch. 7 §4: d(i, j, k) = Σ v(2i+l, 2j+m,
/// 2k+n), l, m, n ∈ {0, 1}, values 0..8. Stored like the slicemap, one
/// column per pixel of the half-resolution image, 4 bits per cell in natural
/// order (cell s = nibble s % 16 of word s / 16). Half sizes are rounded up:
/// an odd grid's last half cell sums the one fine layer there is.
class DensityMap {
 public:
  DensityMap() = default;
  /// All densities 0 (fresh pages: nothing is written until used).
  DensityMap(const GridSpec& fine, int width, int height, int depth);

  const GridSpec& fine_grid() const { return fine_; }
  int width() const { return width_; }    ///< ceil(fine width / 2)
  int height() const { return height_; }  ///< ceil(fine height / 2)
  int depth() const { return depth_; }    ///< ceil(fine depth / 2)
  int words_per_column() const { return words_; }
  /// Shape in world index order (i, j, k): the fine resolution halved, rounded up.
  std::array<int, 3> res() const;

  const uint64_t* column(int u, int v) const { return nibbles_.get() + (size_t(v) * width_ + u) * words_; }
  uint64_t* column(int u, int v) { return nibbles_.get() + (size_t(v) * width_ + u) * words_; }
  /// Density of cell (u, v, s) in image order.
  int at(int u, int v, int s) const { return int((column(u, v)[s >> 4] >> (4 * (s & 15))) & 15); }
  /// Density of voxel (i, j, k) in world index order.
  int voxel(int i, int j, int k) const;
  /// Σ of all densities (= the fine grid's set voxels).
  uint64_t sum() const;
  /// uint8 array of shape res(), C order (i, j, k), values 0..8.
  std::vector<uint8_t> to_dense() const;

 private:
  GridSpec fine_;
  int width_ = 0, height_ = 0, depth_ = 0, words_ = 0;
  uint64_t word_count_ = 0;
  detail::Words nibbles_;  // the slicemap's allocation: fresh zero pages, huge pages when large
};

/// The density map by the bit-parallel sums of ch. 7 §4.2 on 64-bit words:
/// the in-place z-density (c & 0x55…) + ((c >> 1) & 0x55…) (2 bits per pair
/// of cells), then ESum = Σ_4 columns (z & 0x33…) and OSum = Σ (z >> 2) & 0x33…
/// (4 bits per value with two guard bits: pairs 0, 2, 4… and 1, 3, 5…), then
/// the parallel reordering of the sidebox (nibbles spread by shifts and
/// masks, 0,2/1,3 → 0,1,2,3). Errors: kUnsupported for local slicing.
geom::Result<DensityMap> density_map(const Slicemap& s);

namespace detail {
/// Chooses the density map's build: AVX2 (the default where the CPU has it)
/// or baseline x86-64, for the benchmark and the test that both give the
/// same bits. Returns false (and changes nothing) when AVX2 is asked for and
/// missing.
bool use_avx2_density(bool on);
}  // namespace detail

/// A power-of-two box filter of side 2^levels by repeating the 2×2×2 step
/// dyadically: level 1 is density_map; each further level sums 2×2×2 values
/// of the one before (uint16 counts, 0..8^levels). Shape: the fine
/// resolution divided by 2^levels, rounded up; C order (i, j, k).
/// Errors: kUnsupported (local slicing), kInvalidArgument (levels outside 1..5).
struct BoxDensity {
  std::array<int, 3> res{0, 0, 0};
  std::vector<uint16_t> values;
};
geom::Result<BoxDensity> box_density(const Slicemap& s, int levels);

/// Central differences of the density at voxel (i, j, k) (world index order),
/// d(i+1) − d(i−1) per axis (outside: 0): each component in [−8, 8].
std::array<int, 3> density_gradient(const DensityMap& d, int i, int j, int k);
/// The outward normal −∇d / |∇d| in world axes (each difference divided by
/// the fine cell size of its axis, so non-cubic cells give world
/// directions; perspective grids: in index space (column x, column y,
/// slice)), or (0, 0, 0) where the gradient is zero. The ch. 7 §4.3
/// symmetric 6-neighbour kernel.
geom::Vec3d density_normal(const DensityMap& d, int i, int j, int k);
/// Every normal as float32 (res()[0], res()[1], res()[2], 3), C order.
std::vector<float> density_normals(const DensityMap& d);

/// Morphology (ch. 8 §6) with a box kernel of half-sizes `radius` (voxels,
/// world axes x, y, z; 0 = that axis untouched). Erosion keeps a voxel iff
/// every voxel within ±r on each axis is set (outside the grid is empty);
/// dilation sets it iff any is. Separable: one pass per axis, each an OR/AND
/// over a window by doubling (log2 r shifted copies), bit shifts carrying
/// across word boundaries along the columns. Errors: kUnsupported (local
/// slicing), kInvalidArgument (a negative radius).
enum class MorphOp { kErode, kDilate };
geom::Result<Slicemap> morphology(const Slicemap& s, MorphOp op, std::array<int, 3> radius);

/// Boolean set operations of two solid slicemaps on the same grid (ch. 8 §4).
enum class CsgOp { kUnion, kIntersection, kDifference, kXor };
inline constexpr geom::EnumName<CsgOp> kCsgOpNames[] = {{CsgOp::kUnion, "union"},
                                                        {CsgOp::kIntersection, "intersection"},
                                                        {CsgOp::kDifference, "difference"},
                                                        {CsgOp::kXor, "xor"}};
inline geom::Result<CsgOp> parse_csg_op(std::string_view name) {
  return geom::parse_enum(kCsgOpNames, name, "CSG operation");
}
inline const char* to_string(CsgOp op) { return geom::enum_name(kCsgOpNames, op); }
/// a op b word by word. Errors: kInvalidArgument when the grids differ,
/// kUnsupported for local slicing.
geom::Result<Slicemap> combine(const Slicemap& a, const Slicemap& b, CsgOp op);

/// Volume of the set voxels in world units: the popcount times the cell
/// volume; perspective grids: Σ per slice of its count times the frustum
/// cell's volume (4·sx·sy/(W·H) · (z1³ − z0³)/3).
double slicemap_volume(const Slicemap& s);
/// Surface area of the set voxels' boundary (orthographic grids): every
/// exposed cell face (set next to empty or the grid's side) weighs its area
/// / ‖n‖₁, n the unit outward normal of its voxel from the 3×3×3 gradient
/// −Σ o·v(p + o) (1 where that is zero), so a plane of any orientation
/// counts its own area (a face along axis a is exposed |n_a| times per unit
/// area). Errors: kUnsupported for perspective grids and local slicing.
geom::Result<double> slicemap_surface_area(const Slicemap& s);

/// Point and segment queries on a solid slicemap (orthographic grids).
/// Whether `p` lies in a set voxel (outside the grid: false).
bool inside(const Slicemap& s, const geom::Vec3d& p);
/// The first crossing of segment a→b with the voxel boundary: the grid is
/// walked voxel by voxel (3D DDA, Amanatides & Woo) from a; the first voxel
/// whose state differs from a's is the impact, and the impact point is
/// where the segment enters it (back-integration to the boundary, ch. 8 §5).
struct SegmentCrossing {
  bool hit = false;
  bool start_inside = false;  ///< a's state; the crossing is an exit when true
  double t = 0;               ///< impact = a + t (b − a), t in [0, 1]
  geom::Vec3d point{0, 0, 0};
  std::array<int, 3> voxel{0, 0, 0};  ///< first voxel of the other state
};
/// Errors: kUnsupported (perspective grid, local slicing).
geom::Result<SegmentCrossing> first_crossing(const Slicemap& s, const geom::Vec3d& a, const geom::Vec3d& b);

/// Transmittance (ch. 8 §1): the number of set cells strictly between the
/// light and the cell holding p on p's column (the bits below p's cell,
/// counted in log time per word), on a slicemap whose columns run away from
/// the light (a perspective grid with the eye at a point light, or an
/// orthographic one along a directional light). Uniform or local slicing
/// (p's cell from the column's near/far, t ≤ near: 0 cells). A point outside
/// the columns (or behind the eye) gets 0; past the far end, all of them.
int filled_cells_before(const Slicemap& s, const geom::Vec3d& p);
/// The same for many points (threads over the points; the grid's camera
/// frame computed once). out[i] = filled_cells_before(s, points[i]).
std::vector<int> filled_cells_before(const Slicemap& s, const std::vector<geom::Vec3d>& points);

}  // namespace vis
