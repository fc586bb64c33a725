// Voxel grids: validation, voxel centres, image <-> voxel indices, perspective camera frames (SPEC.md "Voxel grids",
// "Cameras"). Based on: thesis ch. 7 §3.2 (perspective grids: slices uniform in view depth).
#include "vis/grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geom/vec.h"
#include "vis/raster.h"

namespace vis {

using geom::cross;
using geom::kPi;
using geom::norm;

PerspectiveFrame GridSpec::frame() const {
  PerspectiveFrame f;
  f.eye = eye;
  const geom::Vec3d d{target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]};
  const double dl = norm(d);
  f.forward = dl > 0 ? geom::scale(d, 1.0 / dl) : geom::Vec3d{0, 0, 1};
  geom::Vec3d u = up;
  if (u[0] == 0 && u[1] == 0 && u[2] == 0)
    u = std::fabs(f.forward[2]) > 1 - 1e-9 ? geom::Vec3d{0, 1, 0} : geom::Vec3d{0, 0, 1};
  geom::Vec3d r = cross(f.forward, u);
  const double rl = norm(r);
  f.right = rl > 0 ? geom::scale(r, 1.0 / rl) : geom::Vec3d{1, 0, 0};
  geom::Vec3d dn = cross(f.forward, f.right);
  const double nl = norm(dn);
  f.down = nl > 0 ? geom::scale(dn, 1.0 / nl) : geom::Vec3d{0, 1, 0};
  f.sy = std::tan(0.5 * fov_deg * kPi / 180.0);
  f.sx = f.sy * double(res[0]) / double(res[1]);
  return f;
}

double GridSpec::cell_size(int a) const {
  if (!perspective) return (max[a] - min[a]) / double(res[a]);
  const PerspectiveFrame f = frame();
  if (a == 0) return 2 * f.sx / double(res[0]);
  if (a == 1) return 2 * f.sy / double(res[1]);
  return (far - near) / double(res[2]);
}

geom::Vec3d GridSpec::center(int i, int j, int k) const {
  if (perspective) {
    const PerspectiveFrame f = frame();
    const double qx = -f.sx + double(2 * int64_t(i) + 1) * (f.sx / double(res[0]));
    const double qy = -f.sy + double(2 * int64_t(j) + 1) * (f.sy / double(res[1]));
    const double dk = near + (double(k) + 0.5) * ((far - near) / double(res[2]));
    const geom::Vec3d w = f.to_world_dir(qx * dk, qy * dk, dk);
    return {eye[0] + w[0], eye[1] + w[1], eye[2] + w[2]};
  }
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
  return to_grid_space(p, perspective ? frame() : PerspectiveFrame{});
}

geom::Vec3d GridSpec::to_grid_space(const geom::Vec3d& p, const PerspectiveFrame& f) const {
  if (perspective) {
    const geom::Vec3d c = f.to_camera(p);
    return {c[0] / c[2] * (double(res[0]) / (2 * f.sx)) + 0.5 * res[0],
            c[1] / c[2] * (double(res[1]) / (2 * f.sy)) + 0.5 * res[1],
            (c[2] - near) * (double(res[2]) / (far - near))};
  }
  const int a[3] = {u_axis(), v_axis(), axis};
  geom::Vec3d g;
  for (int c = 0; c < 3; ++c) g[c] = (p[a[c]] - min[a[c]]) * (double(res[a[c]]) / (max[a[c]] - min[a[c]]));
  return g;
}

geom::Status validate_grid(const GridSpec& g) {
  if (g.axis < 0 || g.axis > 2) return geom::Status(geom::Error::kInvalidArgument, "grid axis must be x, y or z");
  static const char* names[3] = {"x", "y", "z"};
  if (g.perspective) {
    static const char* pn[3] = {"width", "height", "slices"};
    for (int a = 0; a < 3; ++a)
      if (g.res[a] < 1 || g.res[a] > kMaxViewportSide)
        return geom::Status(
            geom::Error::kInvalidArgument,
            std::string("perspective grid ") + pn[a] + " must be in [1, 1048576], got " + std::to_string(g.res[a]));
    if (g.axis != 2) return geom::Status(geom::Error::kInvalidArgument, "a perspective grid has axis 2 (slices)");
    if (!geom::is_finite(g.eye) || !geom::is_finite(g.target) || !geom::is_finite(g.up))
      return geom::Status(geom::Error::kInvalidArgument, "perspective grid: eye, target and up must be finite");
    const geom::Vec3d d{g.target[0] - g.eye[0], g.target[1] - g.eye[1], g.target[2] - g.eye[2]};
    if (!(norm(d) > 0)) return geom::Status(geom::Error::kInvalidArgument, "perspective grid: eye and target coincide");
    if (!(g.fov_deg > 0 && g.fov_deg < 180))
      return geom::Status(
          geom::Error::kInvalidArgument,
          "perspective grid: the vertical field of view must be in (0, 180) degrees, got " + std::to_string(g.fov_deg));
    if (!(g.up[0] == 0 && g.up[1] == 0 && g.up[2] == 0) && !(norm(cross(d, g.up)) > 1e-12 * norm(d) * norm(g.up)))
      return geom::Status(geom::Error::kInvalidArgument, "perspective grid: up is parallel to the view direction");
    if (!std::isfinite(g.near) || !std::isfinite(g.far) || !(g.near > 0) || !(g.near < g.far))
      return geom::Status(geom::Error::kInvalidArgument, "perspective grid: need finite 0 < near < far, got near " +
                                                             std::to_string(g.near) + ", far " + std::to_string(g.far));
    return geom::Status::ok();
  }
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

geom::Result<GridSpec> perspective_grid_around(const geom::Mesh& mesh, const geom::Vec3d& eye,
                                               const geom::Vec3d& target, const geom::Vec3d& up, double fov_deg,
                                               std::array<int, 3> res, double near, double far) {
  GridSpec g;
  g.perspective = true;
  g.axis = 2;
  g.res = res;
  g.eye = eye;
  g.target = target;
  g.up = up;
  g.fov_deg = fov_deg;
  g.near = 1;
  g.far = 2;  // placeholders for the camera checks
  VISCELL_RETURN_IF_ERROR(validate_grid(g));
  const PerspectiveFrame f = g.frame();
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  for (const auto& p : mesh.positions) {
    const double z = f.to_camera(p)[2];
    zmin = std::min(zmin, z);
    zmax = std::max(zmax, z);
  }
  if (!(far > 0)) {
    if (!(zmax > 0))
      return geom::Status(geom::Error::kInvalidArgument,
                          mesh.positions.empty()
                              ? "perspective grid: an empty mesh has no depth range; give near and far depths"
                              : "perspective grid: the whole mesh lies at or behind the eye");
    far = zmax;
  }
  if (!(near > 0)) near = zmin > 0 ? std::min(zmin, far) : far / 1024;
  if (near == far && !(mesh.positions.empty())) {
    near = far * (1 - 1e-6);
    far = far * (1 + 1e-6);
  }
  g.near = near;
  g.far = far;
  VISCELL_RETURN_IF_ERROR(validate_grid(g));
  return g;
}

}  // namespace vis
