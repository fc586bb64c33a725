#pragma once
/// Slicemap voxelization (thesis ch. 7 §3): one column per pixel of the
/// grid's cross-section (vis/grid.h), one bit per cell, bit 0 nearest.
///
/// Encoding. Column (u, v) holds `words_per_column` 64-bit words; cell s is
/// bit s % 64 of word s / 64 (layout of vis::PackedBits: word w of pixel
/// (u, v) is bits[(v · width + u) · words_per_column + w]). Any depth is
/// allowed (not only multiples of 32). The GPU layout (32-bit UINT
/// channels, bit b of channel c = cell 32c + b, or 31 cells per channel with
/// the "skip the 32nd bit" variant of ch. 7 §3.6) is produced by
/// `gpu_channels`.
///
/// Modes (SPEC.md "Voxel grids"):
///  - surface: the cell containing each fragment's depth (OR of one-bit
///    masks). A fragment at depth t (slice units) sets cell floor(t), t = N
///    sets cell N − 1; fragments outside [0, N] set nothing.
///  - solid: voxel s is set iff the number of crossings on its column at
///    depth ≥ its centre s + 0.5 is odd (the XOR of prefix masks, with the
///    half-voxel shift of §3.4 removed by sampling centres). Computed by
///    toggling bit m − 1, m = #{centres ≤ t}, per fragment and a suffix XOR
///    per column afterwards: identical bits. Crossings before the near plane
///    or beyond the far plane are kept (depth clamp), so a grid inside a
///    volume is solid.
///  - conservative-surface: every cell the conservative depth interval of a
///    conservatively rasterized pixel meets (vis/raster.h):
///    cells floor(lo) … floor(hi), clamped to the column.
///  - conservative-solid: solid ∪ conservative-surface (overestimate).
///  - interior: conservative-solid XOR conservative-surface (underestimate:
///    solid cells no conservative fragment touches).
///
/// Rules: `gpu` rasterizes grid-space coordinates with the hardware rules of
/// vis/raster.h and computes m = clamp(floor(t + 0.5), 0, N) from the
/// canonical depth plane's t in double (surface: floor(t)). `exact` decides
/// coverage (top-left tie break), zero area, and each comparison of a
/// crossing with a cell centre (or boundary, for surface) with exact
/// predicates on the world coordinates, the cell centres being the exact
/// rationals of SPEC.md. `llvmpipe` (surface and solid) reproduces Mesa's
/// llvmpipe running libvis/gl's GLSL: coverage and the binary32 plane of
/// `setup_triangle_llvmpipe` (vis/raster.h) fitted to the binary32 t
/// (perspective: to q, then t = (1/q − near) · (N/(far − near)) in binary32),
/// then floor(t) and m as for gpu from that binary32 t. The conservative modes are exact in coverage and
/// compute their depth intervals in double, widened outward by 1e-9·(1 + |t|)
/// slices. For every mode, a zero-area triangle's interval is its whole
/// [min z, max z] (an overestimate for walls parallel to the columns).
///
/// Perspective grids (vis/grid.h): the gpu rules rasterize the projected
/// vertices (px, py) with the same 16.8 snapping, integer edge functions and
/// top-left rule, and fit the canonical depth plane to q = 1/c_z (affine in
/// screen space: perspective-correct depth); a fragment's slice coordinate
/// is t = (1/q − near) · N/(far − near), then m, floor(t) and the
/// conservative intervals (whose q interval flips) as above. Triangles are
/// clipped at c_z = near/1024 first (canonical edge points: shared edges stay
/// watertight). The exact rules decide, in exact camera coordinates A, B, C
/// (det[A, B, C] > 0 after reordering, 0: no crossing), whether the forward
/// ray of the pixel centre crosses the triangle — every (A_i × A_i+1) · Q > 0,
/// a zero decided by perturbing Q by +ε along x then +ε² along y (the
/// top-left rule of the projection) — and whether a voxel centre d·Q lies at
/// or before the crossing, n · (d·Q − A) ≤ 0; they need no clipping. The
/// conservative modes with exact rules are refused for perspective grids
/// (kUnsupported); with gpu rules they work as above.
///
/// Slicing: `uniform` divides every column between the grid's near and far
/// planes. `local` (ch. 7 §3.3, gpu rules only) first finds each column's
/// near/far depth (the min and max depth of the fragments the mode produces
/// in it, in slice units of the uniform grid) and divides [near, far] into
/// the N cells instead: t_local = (t − near) · (N / (far − near)); a column
/// whose fragments share one depth gets t_local = 0 for all of them. With
/// the llvmpipe rules the scale N / (far − near) and t_local are computed in
/// binary32 (near, far and t are binary32 values there), as libvis/gl does.
/// Columns with no fragment store nothing but zeros.
///
/// Cost. Triangles are binned into square tiles of columns (sized so that a
/// tile's bits stay in cache); tiles run in parallel with TBB; tiles and
/// columns no triangle touches are never written after the allocation
/// (zero pages from the allocator). Results are bit-identical for any number
/// of threads.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "geom/mesh.h"
#include "geom/progress.h"
#include "geom/status.h"
#include "vis/grid.h"
#include "vis/raster.h"

namespace vis {

enum class VoxelMode { kSurface, kSolid, kConservativeSurface, kConservativeSolid, kInterior };
inline constexpr geom::EnumName<VoxelMode> kVoxelModeNames[] = {
    {VoxelMode::kSurface, "surface"},
    {VoxelMode::kSolid, "solid"},
    {VoxelMode::kConservativeSurface, "conservative-surface"},
    {VoxelMode::kConservativeSolid, "conservative-solid"},
    {VoxelMode::kInterior, "interior"}};
inline geom::Result<VoxelMode> parse_voxel_mode(std::string_view name) {
  return geom::parse_enum(kVoxelModeNames, name, "voxelization mode");
}
inline const char* to_string(VoxelMode m) { return geom::enum_name(kVoxelModeNames, m); }

enum class Slicing { kUniform, kLocal };
inline constexpr geom::EnumName<Slicing> kSlicingNames[] = {{Slicing::kUniform, "uniform"}, {Slicing::kLocal, "local"}};
inline geom::Result<Slicing> parse_slicing(std::string_view name) {
  return geom::parse_enum(kSlicingNames, name, "slicing");
}
inline const char* to_string(Slicing s) { return geom::enum_name(kSlicingNames, s); }

struct VoxelizeOptions {
  VoxelMode mode = VoxelMode::kSolid;     ///< default solid
  RasterRules rules = RasterRules::kGpu;  ///< default gpu
  Slicing slicing = Slicing::kUniform;    ///< default uniform
  /// Tile side in columns (0 = automatic: about 256 KiB of bits per tile).
  int tile_size = 0;
  /// Refuse (kResourceLimit, before allocating) when the estimate exceeds
  /// this many bytes; 0 = no limit.
  uint64_t max_memory = 0;
  /// Progress ("voxelize", by groups of tiles) and cancellation
  /// (kCancelled); nullptr = none.
  const geom::Progress* progress = nullptr;
};

/// Counts and timings of one voxelization.
struct VoxelizeStats {
  uint64_t triangles = 0;               ///< input triangles
  uint64_t triangles_rasterized = 0;    ///< triangles that reached at least one tile
  uint64_t fragments = 0;               ///< covered samples (per triangle and column)
  uint64_t conservative_fragments = 0;  ///< conservatively rasterized pixels
  uint64_t exact_fallbacks = 0;         ///< exact rules: decisions the double filter could not settle
  uint64_t occupied_columns = 0;        ///< columns with at least one fragment
  uint64_t set_voxels = 0;              ///< bits set in the result
  uint64_t tiles = 0, tiles_touched = 0;
  uint64_t estimated_bytes = 0;
  double ms_transform = 0, ms_bin = 0, ms_raster = 0, ms_count = 0;
};

namespace detail {
/// Frees a slicemap's words: calloc'd, or mmap'd with huge pages for large grids (base, length).
struct BitsDeleter {
  void* base = nullptr;
  size_t length = 0;
  void operator()(uint64_t* p) const;
};
using Words = std::unique_ptr<uint64_t[], BitsDeleter>;
/// `count` zeroed words (at least one), lazily: fresh pages from the OS, so
/// words never written cost nothing; 2 MiB pages from 4 MiB on (a fresh
/// 64 MiB buffer written by two threads: 11 ms instead of 50 ms of page
/// faults and 10 ms of unmapping, measured on the 2-core VM). Throws
/// std::bad_alloc when the memory is not available.
Words allocate_zeroed_words(uint64_t count);
}  // namespace detail

/// A voxelization result: the bits of every column, and, for local slicing,
/// each column's near and far depth (grid-space slice units).
class Slicemap {
 public:
  Slicemap() = default;
  /// Zero-filled (lazily: fresh pages from the OS, huge pages for large
  /// grids). Throws std::bad_alloc when the memory is not available.
  Slicemap(const GridSpec& grid, Slicing slicing);

  const GridSpec& grid() const { return grid_; }
  Slicing slicing() const { return slicing_; }
  int width() const { return width_; }
  int height() const { return height_; }
  int depth() const { return depth_; }
  int words_per_column() const { return words_; }
  uint64_t word_count() const { return uint64_t(width_) * uint64_t(height_) * uint64_t(words_); }

  const uint64_t* data() const { return bits_.get(); }
  uint64_t* data() { return bits_.get(); }
  const uint64_t* column(int u, int v) const { return bits_.get() + (uint64_t(v) * width_ + u) * words_; }
  uint64_t* column(int u, int v) { return bits_.get() + (uint64_t(v) * width_ + u) * words_; }
  bool cell(int u, int v, int s) const { return (column(u, v)[s >> 6] >> (s & 63)) & 1; }
  /// Voxel (i, j, k) in world index order, whatever the axis.
  bool voxel(int i, int j, int k) const;

  /// Local slicing: per column near / far (NaN for a column with no fragment).
  const std::vector<double>& near_depth() const { return near_; }
  const std::vector<double>& far_depth() const { return far_; }
  std::vector<double>& near_depth() { return near_; }
  std::vector<double>& far_depth() { return far_; }

  /// Number of set bits.
  uint64_t count_set() const;

  /// uint8 0/1 array of shape (NX, NY, NZ), C order (SPEC.md `.npy`).
  std::vector<uint8_t> to_dense() const;

  /// The GPU layout: channels[c][v · width + u] holds cells of pixel (u, v):
  /// bit b of channel c is cell 32c + b, or, with `skip_32nd_bit`, cell 31c + b
  /// (b < 31; bit 31 is always 0). ceil(depth / 32) (or / 31) channels.
  std::vector<std::vector<uint32_t>> gpu_channels(bool skip_32nd_bit = false) const;

 private:
  GridSpec grid_;
  Slicing slicing_ = Slicing::kUniform;
  int width_ = 0, height_ = 0, depth_ = 0, words_ = 0;
  detail::Words bits_;
  std::vector<double> near_, far_;
};

/// Bytes `voxelize` will allocate for this grid and mesh (bits, binning,
/// per-vertex grid coordinates, local depth maps), as checked against
/// `max_memory`.
uint64_t estimate_voxelize_bytes(const GridSpec& grid, const VoxelizeOptions& options, size_t vertices,
                                 size_t triangles);

/// Voxelizes `mesh` in `grid`. The mesh's attributes are ignored; any
/// triangle soup is accepted (solid results are the parity of crossings, the
/// inside for a watertight mesh; intersecting closed objects give their
/// symmetric difference; nested shells are hollow).
/// Errors: kInvalidArgument (grid, an index out of range, local slicing with
/// exact rules, llvmpipe rules with a vertex beyond ±8192 pixels);
/// kUnsupported (conservative modes with exact rules on a perspective grid,
/// llvmpipe rules in a conservative mode); kResourceLimit (estimate over max_memory, said
/// before allocating); kInvalidArgument when a vertex maps beyond ±2^52 pixels.
geom::Result<Slicemap> voxelize(const geom::Mesh& mesh, const GridSpec& grid, const VoxelizeOptions& options = {},
                                VoxelizeStats* stats = nullptr);

}  // namespace vis
