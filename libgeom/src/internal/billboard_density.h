#pragma once
// The plane-space density of billboard clouds (geom/billboard_cloud.h
// "Density"): the per-vertex extent models and the accumulation of faces
// into a (θ, φ, ρ) grid of bins, in 64-bit fixed point.

#include <array>
#include <cstdint>
#include <vector>

#include "geom/mesh.h"
#include "geom/status.h"
#include "geom/validity.h"

namespace geom::detail {

/// A canonical extent function k(c), c = ⟨d, axis⟩ ∈ [−1, 1], sampled and
/// linearly interpolated (values capped at kCap; unbounded = kCap).
class ExtentTable {
 public:
  static constexpr int kSamples = 1024;
  static constexpr double kCap = 1e6;
  /// The extents of the viewcell `cell` at `m` along d(c) = c·axis + √(1−c²)·perp.
  Status build(const Viewcell3& cell, const Vec3d& m, const Vec3d& axis, const Vec3d& perp, double theta);
  double at(double c) const;
  double max() const { return max_; }

 private:
  std::vector<double> k_;
  double max_ = 0;
};

/// The extents of every vertex, for the density (an approximation of the
/// validity extents; geom/billboard_cloud.h says which) and an upper bound
/// used to skip faces that cannot be valid.
class BillboardExtents {
 public:
  /// The original method: ε in every direction.
  static BillboardExtents constant(double eps, size_t vertices);
  /// The view-dependent models of `positions` for `cell` and Θ.
  static Result<BillboardExtents> view_dependent(const Viewcell3& cell, const std::vector<Vec3d>& positions,
                                                 double theta);
  /// The density model's extent of vertex v along the unit direction d.
  double along(uint32_t v, const Vec3d& d) const;
  /// An upper bound of `along` over all directions.
  double reach(uint32_t v) const { return reach_[v]; }
  /// An upper bound of the true validity extents of v in any direction
  /// (infinity when none is known): a face whose vertex moves farther is
  /// not valid.
  double true_reach(uint32_t v) const { return true_reach_[v]; }
  bool is_constant() const { return constant_; }

  /// Shared axes: every vertex has one part and all parts use one of at most
  /// kMaxAxes (axis, table) pairs (a plane or half-space viewcell): then
  /// along(v, d) = scale(v)·k_a(d) with k tabulated once per direction.
  static constexpr int kMaxAxes = 2;
  bool shared_axes() const { return shared_; }
  /// k_a(d) for each shared axis a (kMaxAxes values).
  void tabulate(const Vec3d& d, double* k) const;
  double along_shared(uint32_t v, const double* k) const { return vscale_[v] * k[vaxis_[v]]; }

 private:
  struct Part {
    Vec3d axis;     // unit; c = sign·⟨d, axis⟩
    double scale;   // the vertex's height (or distance): extent = scale·k(c)
    uint8_t table;  // index into tables_
  };
  bool constant_ = true;
  double eps_ = 0;
  std::vector<ExtentTable> tables_;
  std::vector<uint32_t> first_;  // parts of vertex v: parts_[first_[v] .. first_[v+1])
  std::vector<Part> parts_;
  std::vector<double> reach_, true_reach_;
  bool shared_ = false;
  std::array<Vec3d, kMaxAxes> axes_{};
  std::array<uint8_t, kMaxAxes> axis_table_{};
  std::vector<double> vscale_;
  std::vector<uint8_t> vaxis_;
};

/// A face relative to the centre O.
struct BillboardFace {
  std::array<uint32_t, 3> v;
  std::array<Vec3d, 3> p;  // vertex − O
  Vec3d normal{0, 0, 0};   // unit, or zero when degenerate
  double area = 0;
  std::array<double, 2> theta{0, 0}, phi{0, 0};  // of +normal and −normal
};

/// A uniform grid of plane bins: θ = theta0 + (i + ½)·dtheta, ...
struct PlaneGrid {
  double theta0 = 0, dtheta = 0, phi0 = 0, dphi = 0, rho0 = 0, drho = 0;
  int ntheta = 0, nphi = 0, nrho = 0;
  size_t size() const { return size_t(ntheta) * size_t(nphi) * size_t(nrho); }
  size_t index(int i, int j, int k) const { return (size_t(i) * size_t(nphi) + size_t(j)) * size_t(nrho) + size_t(k); }
  /// The accumulators are differences along ρ: nrho + 1 per (θ, φ) column.
  size_t diff_size() const { return size_t(ntheta) * size_t(nphi) * size_t(nrho + 1); }
  size_t diff_index(int i, int j, int k) const {
    return (size_t(i) * size_t(nphi) + size_t(j)) * size_t(nrho + 1) + size_t(k);
  }
};

/// The densities (grid.size(), at grid.index) of the differences `diff`.
void resolve_density(const PlaneGrid& grid, const std::vector<int64_t>& diff, std::vector<int64_t>& density);

/// n(θ, φ) = (cos φ cos θ, cos φ sin θ, sin φ).
Vec3d plane_direction(double theta, double phi);

/// The directions of a grid's bin corners ((ntheta+1)·(nphi+1), corner
/// (i, j) at i·(nphi+1) + j) and centres (ntheta·nphi, at i·nphi + j).
struct GridDirections {
  GridDirections(const PlaneGrid& g, const BillboardExtents& ext);
  std::vector<Vec3d> corner, centre;
  /// Shared-axis extents: kMaxAxes values of k_a(d) then of k_a(−d) per direction.
  std::vector<double> corner_k, centre_k;
};

/// Fills the face's normal angles (theta, phi).
void set_face_angles(BillboardFace& f);

class DensityModel {
 public:
  /// `unit` converts area·|cos| (in the mesh's units²) to fixed point.
  DensityModel(const std::vector<BillboardFace>& faces, const BillboardExtents& extents, double penalty_weight,
               double penalty_band, double unit);
  /// Adds (sign = +1) or removes (−1) face f's contributions to the bins
  /// (i, ·, ·), i ∈ [i0, i1), of `grid` in the differences `acc`
  /// (grid.diff_size()). Callers split θ between threads: no two write the
  /// same entry, and integer sums do not depend on the order. Returns
  /// whether the face's range met one of those bins.
  /// `cells` (optional): bit j % 64 of word i·⌈nphi/64⌉ + j / 64 is set when
  /// the face's range meets bin (i, j, ·) (rows never share a word).
  /// `bins` (optional): bit q % 64 of word q / 64, q = grid.index(i, j, k), is
  /// set when it meets bin (i, j, k).
  bool accumulate(uint32_t f, const PlaneGrid& grid, const GridDirections& dirs, int64_t* acc, int sign, int i0, int i1,
                  uint64_t* cells = nullptr, uint64_t* bins = nullptr) const;
  /// Whether face f's valid ρ range in bin (i, j, k) of `grid` meets the bin.
  bool contributes(uint32_t f, const PlaneGrid& grid, const GridDirections& dirs, int i, int j, int k) const;
  /// Whether the hull of face f's ranges at the 4×4 corner and 3×3 centre
  /// directions of the 3×3 (θ, φ) bins of `grid` around (bi, bj) meets
  /// [rho_lo, rho_hi] (the first filter of a refinement).
  bool meets_block(uint32_t f, const PlaneGrid& grid, const GridDirections& dirs, int bi, int bj, double rho_lo,
                   double rho_hi) const;
  /// Whether face f may contribute to a bin whose directions lie within the
  /// angle `alpha` of the unit d0 and whose ρ lie in [rho_lo, rho_hi].
  bool may_reach(uint32_t f, const Vec3d& d0, double alpha, double rho_lo, double rho_hi) const;

 private:
  // The valid ρ range of face f along the unit direction d (lo > hi: empty);
  // `k`: d's shared-axis values (GridDirections), or null.
  void range(uint32_t f, const Vec3d& d, double* lo, double* hi, const double* k = nullptr) const;
  // The hull of the ranges over bin (i, j)'s directions (corner values given).
  // `normal_cell`: the bins (i, j) of +n and −n (normal_cells).
  void cell_range(uint32_t f, const PlaneGrid& g, const GridDirections& dirs, const int* normal_cell, int i, int j,
                  const double* clo, const double* chi, double* lo, double* hi) const;
  void normal_cells(uint32_t f, const PlaneGrid& g, int* cells) const;

  const std::vector<BillboardFace>& faces_;
  const BillboardExtents& ext_;
  double penalty_weight_, penalty_band_, unit_;
};

}  // namespace geom::detail
