// Voxel grids: validation, voxel centres, image <-> voxel indices (SPEC.md "Voxel grids").
#include "vis/grid.h"

#include <cmath>

#include "vis/raster.h"

namespace vis {

geom::Vec3d GridSpec::center(int i, int j, int k) const {
  const int idx[3] = {i, j, k};
  geom::Vec3d c;
  for (int a = 0; a < 3; ++a) c[a] = min[a] + (double(idx[a]) + 0.5) * cell_size(a);
  return c;
}

std::array<int, 3> GridSpec::to_image(int i, int j, int k) const {
  const int idx[3] = {i, j, k};
  return {idx[u_axis()], idx[v_axis()], idx[axis]};
}

std::array<int, 3> GridSpec::to_voxel(int u, int v, int s) const {
  std::array<int, 3> idx{};
  idx[u_axis()] = u;
  idx[v_axis()] = v;
  idx[axis] = s;
  return idx;
}

geom::Vec3d GridSpec::to_grid_space(const geom::Vec3d& p) const {
  const int a[3] = {u_axis(), v_axis(), axis};
  geom::Vec3d g;
  for (int c = 0; c < 3; ++c) g[c] = (p[a[c]] - min[a[c]]) * (double(res[a[c]]) / (max[a[c]] - min[a[c]]));
  return g;
}

geom::Status validate_grid(const GridSpec& g) {
  if (g.axis < 0 || g.axis > 2) return geom::Status(geom::Error::kInvalidArgument, "grid axis must be x, y or z");
  static const char* names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if (g.res[a] < 1 || g.res[a] > kMaxViewportSide)
      return geom::Status(geom::Error::kInvalidArgument, std::string("grid resolution along ") + names[a] +
                                                             " must be in [1, 1048576], got " +
                                                             std::to_string(g.res[a]));
    if (!std::isfinite(g.min[a]) || !std::isfinite(g.max[a]) || !(g.min[a] < g.max[a]))
      return geom::Status(geom::Error::kInvalidArgument,
                          std::string("grid box must have finite min < max along ") + names[a]);
  }
  return geom::Status::ok();
}

GridSpec grid_around(const geom::Mesh& mesh, std::array<int, 3> res, int axis) {
  GridSpec g;
  geom::Box3 b = geom::bounding_box(mesh);
  double ext = 0;
  for (int a = 0; a < 3; ++a) ext = std::max(ext, b.max[a] - b.min[a]);
  for (int a = 0; a < 3; ++a) {
    g.min[a] = b.min[a];
    g.max[a] = b.max[a];
    if (!(g.max[a] > g.min[a])) {
      const double pad = ext > 0 ? 1e-6 * ext : 1.0;
      g.min[a] -= pad;
      g.max[a] += pad;
    }
  }
  g.res = res;
  g.axis = axis;
  return g;
}

int parse_axis(const std::string& name) {
  if (name == "x" || name == "X") return 0;
  if (name == "y" || name == "Y") return 1;
  if (name == "z" || name == "Z") return 2;
  return -1;
}

}  // namespace vis
