#pragma once
/// Voxel grids (SPEC.md, "Voxel grids"): an axis-aligned box divided into
/// NX × NY × NZ cells, viewed along one of the axes.
///
/// Voxel (i, j, k) has its centre at min + ((i+0.5)·dx, (j+0.5)·dy,
/// (k+0.5)·dz), dx = (XMAX − XMIN)/NX, ... whatever the column axis.
///
/// Columns run along `axis` from its min plane (the near plane) to its max
/// plane. The slicemap image is the cross-section spanned by the two other
/// axes in cyclic order, so that (u, v, axis) is right-handed:
///   axis z: (u, v) = (x, y);  axis x: (u, v) = (y, z);  axis y: (u, v) = (z, x).
/// Pixel (u, v) of the image is the column of cells whose u- and v-indices
/// are those; slice s is the cell index along the axis (0 nearest).
///
/// Grid space: a world point p maps to pixel/slice coordinates
///   g_a = (p_a − min_a) · (n_a / (max_a − min_a))   (double, in this order)
/// so that cell centres sit at half-integers. The `gpu` rules work on these
/// coordinates; the `exact` rules on the world coordinates themselves.
///
/// Perspective grids (SPEC.md `--eye/--target/--fov-deg`) are not implemented yet.

#include <array>
#include <cstdint>
#include <string>

#include "geom/mesh.h"
#include "geom/status.h"

namespace vis {

struct GridSpec {
  geom::Vec3d min{0, 0, 0};
  geom::Vec3d max{1, 1, 1};
  std::array<int, 3> res{64, 64, 64};  ///< NX, NY, NZ
  int axis = 2;                        ///< column axis: 0 = x, 1 = y, 2 = z

  int u_axis() const { return (axis + 1) % 3; }
  int v_axis() const { return (axis + 2) % 3; }
  int width() const { return res[u_axis()]; }   ///< image width (columns along u)
  int height() const { return res[v_axis()]; }  ///< image height (columns along v)
  int depth() const { return res[axis]; }       ///< cells per column
  double cell_size(int a) const { return (max[a] - min[a]) / double(res[a]); }
  /// Centre of voxel (i, j, k) in world coordinates (SPEC.md formula).
  geom::Vec3d center(int i, int j, int k) const;
  /// (u, v, s) image coordinates of voxel (i, j, k), and back.
  std::array<int, 3> to_image(int i, int j, int k) const;
  std::array<int, 3> to_voxel(int u, int v, int s) const;
  /// Grid-space coordinates (u, v, w) of a world point (see above).
  geom::Vec3d to_grid_space(const geom::Vec3d& p) const;
  uint64_t voxel_count() const { return uint64_t(res[0]) * uint64_t(res[1]) * uint64_t(res[2]); }
};

/// Checks a grid: resolutions in [1, 2^20], finite bounds with min < max on
/// every axis, axis in {0, 1, 2}. Errors: kInvalidArgument naming the field.
geom::Status validate_grid(const GridSpec& grid);

/// A grid around `mesh`'s bounding box with the given resolution. A flat box
/// side (zero extent) is widened by 1e-6 of the largest extent (or 1 for a
/// single point) so every axis has a positive size.
GridSpec grid_around(const geom::Mesh& mesh, std::array<int, 3> res, int axis = 2);

/// "x", "y", "z" -> 0, 1, 2; -1 otherwise.
int parse_axis(const std::string& name);

}  // namespace vis
