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
/// Perspective grids (SPEC.md `--eye/--target/[--up]/--fov-deg`,
/// `perspective = true`): the voxels are frustum cells. `res` is (W, H, N):
/// W × H columns (pixels of the camera image) and N slices; `axis` is 2 and
/// (u, v, s) = (i, j, k), so the `.npy` indices are (column x, column y,
/// slice). `min`, `max` are unused.
///  - Camera frame (`frame()`, doubles, computed once; it *defines* the grid,
///    the exact rules work on it exactly): forward f = normalize(target −
///    eye); up = `up`, or +Z when `up` is zero, or +Y when the view is along
///    Z (|f_z| > 1 − 1e-9); right r = normalize(f × up); down d = normalize(f
///    × r). Camera coordinates of a point p: c = (r·(p−eye), d·(p−eye),
///    f·(p−eye)), a right-handed (x right, y down, z forward) frame; c_z is
///    the view depth.
///  - Image: vertical field of view `fov_deg`, square pixels: sy = tan(fov/2),
///    sx = sy · W / H. Pixel column x spans c_x/c_z ∈ [−sx + 2x·sx/W,
///    −sx + 2(x+1)·sx/W], row y (downward, row 0 at the top) likewise with sy
///    and H; the ray of pixel (x, y) runs from the eye through Q = (−sx +
///    (2x+1)·sx/W, −sy + (2y+1)·sy/H, 1) (camera coordinates).
///  - Slices: uniform in view depth (thesis ch. 7 §3.2: "we use the real
///    distance to the camera's near plane" rather than the non-linear
///    window depth), slice k = c_z ∈ [near + k·Δ, near + (k+1)·Δ], Δ = (far −
///    near)/N; the centre of voxel (x, y, k) is the point of depth near +
///    (k+0.5)·Δ on the ray of pixel (x, y).
///  - Grid space for the gpu rules: pixel coordinates px = (c_x/c_z)·(W/(2sx))
///    + W/2, py = (c_y/c_z)·(H/(2sy)) + H/2, and the depth attribute q = 1/c_z,
///    which is affine over the projected triangle (perspective-correct
///    interpolation), so the canonical depth plane of vis/raster.h is fitted
///    to (px, py, q) and the slice coordinate of a fragment is t = (1/q −
///    near) · N/(far − near).
///  - Behind the eye: triangles are clipped against the plane c_z = near/1024
///    (a tiny plane at the eye, not the near plane: depth clamp still holds
///    for everything in front of it). Crossings cut off lie before every
///    voxel centre, so solid and surface results are those of the whole
///    mesh along the rays from the eye (a grid seen from inside a volume is
///    solid). The exact rules need no clipping (they test the forward ray).

#include <array>
#include <cstdint>
#include <string>

#include "geom/enum_names.h"
#include "geom/mesh.h"
#include "geom/status.h"

namespace vis {

/// The camera frame of a perspective grid (see the header comment).
struct PerspectiveFrame {
  geom::Vec3d eye{0, 0, 0};
  geom::Vec3d right{1, 0, 0}, down{0, 1, 0}, forward{0, 0, 1};
  double sx = 1, sy = 1;  ///< tan of the half field of view, horizontally and vertically
  /// Camera coordinates of p (right, down, forward components of p − eye).
  geom::Vec3d to_camera(const geom::Vec3d& p) const {
    const double a = p[0] - eye[0], b = p[1] - eye[1], c = p[2] - eye[2];
    return {right[0] * a + right[1] * b + right[2] * c, down[0] * a + down[1] * b + down[2] * c,
            forward[0] * a + forward[1] * b + forward[2] * c};
  }
  /// World direction of camera-space vector (x, y, z).
  geom::Vec3d to_world_dir(double x, double y, double z) const {
    geom::Vec3d w;
    for (int i = 0; i < 3; ++i) w[i] = right[i] * x + down[i] * y + forward[i] * z;
    return w;
  }
};

struct GridSpec {
  geom::Vec3d min{0, 0, 0};
  geom::Vec3d max{1, 1, 1};
  std::array<int, 3> res{64, 64, 64};  ///< NX, NY, NZ
  int axis = 2;                        ///< column axis: 0 = x, 1 = y, 2 = z
  /// Perspective grid (frustum cells); then the fields below apply and `min`, `max` do not.
  bool perspective = false;
  geom::Vec3d eye{0, 0, 0}, target{0, 0, 1};
  geom::Vec3d up{0, 0, 0};   ///< zero: +Z, or +Y when the view is along Z
  double fov_deg = 60;       ///< vertical field of view, in (0, 180)
  double near = 0, far = 0;  ///< view-depth range divided into the slices, 0 < near < far

  int u_axis() const { return (axis + 1) % 3; }
  int v_axis() const { return (axis + 2) % 3; }
  int width() const { return res[u_axis()]; }   ///< image width (columns along u)
  int height() const { return res[v_axis()]; }  ///< image height (columns along v)
  int depth() const { return res[axis]; }       ///< cells per column
  /// Orthographic: the cell size along world axis a. Perspective: a = 2 gives
  /// the slice thickness in view depth, a = 0, 1 the pixel size at depth 1.
  double cell_size(int a) const;
  /// Centre of voxel (i, j, k) in world coordinates (SPEC.md formula; the
  /// frustum cell's centre for a perspective grid, rounded to double).
  geom::Vec3d center(int i, int j, int k) const;
  /// (u, v, s) image coordinates of voxel (i, j, k), and back.
  std::array<int, 3> to_image(int i, int j, int k) const;
  std::array<int, 3> to_voxel(int u, int v, int s) const;
  /// Grid-space coordinates (u, v, w) of a world point (see above); for a
  /// perspective grid (px, py, slice coordinate) of a point in front of the eye.
  geom::Vec3d to_grid_space(const geom::Vec3d& p) const;
  /// The same with the perspective frame given (frame() computed once for many points).
  geom::Vec3d to_grid_space(const geom::Vec3d& p, const PerspectiveFrame& f) const;
  /// The camera frame of a perspective grid.
  PerspectiveFrame frame() const;
  uint64_t voxel_count() const { return uint64_t(res[0]) * uint64_t(res[1]) * uint64_t(res[2]); }
};

/// Checks a grid: resolutions in [1, 2^20], finite bounds with min < max on
/// every axis, axis in {0, 1, 2}; perspective: finite eye ≠ target, fov in
/// (0, 180), up not parallel to the view, finite 0 < near < far, axis 2.
/// Errors: kInvalidArgument naming the field.
geom::Status validate_grid(const GridSpec& grid);

/// A grid around `mesh`'s bounding box with the given resolution. A flat box
/// side (zero extent) is widened by 1e-6 of the largest extent (or 1 for a
/// single point) so every axis has a positive size.
GridSpec grid_around(const geom::Mesh& mesh, std::array<int, 3> res, int axis = 2);

/// A perspective grid whose slices span `mesh`'s view-depth range seen from
/// `eye` (min and max c_z of its vertices) unless `near` / `far` are given
/// (> 0). When some vertex lies at or behind the eye plane the default near
/// is far/1024; a flat range is widened by 1e-6 of the depth. Errors:
/// kInvalidArgument (bad camera, or the whole mesh at or behind the eye
/// without an explicit far, or near ≥ far).
geom::Result<GridSpec> perspective_grid_around(const geom::Mesh& mesh, const geom::Vec3d& eye,
                                               const geom::Vec3d& target, const geom::Vec3d& up, double fov_deg,
                                               std::array<int, 3> res, double near = 0, double far = 0);

/// The axes by name: "x", "y", "z" for 0, 1, 2 (GridSpec::axis).
inline constexpr geom::EnumName<int> kAxisNames[] = {{0, "x"}, {1, "y"}, {2, "z"}};
inline geom::Result<int> parse_axis(std::string_view name) { return geom::parse_enum(kAxisNames, name, "axis"); }
inline const char* axis_name(int axis) { return geom::enum_name(kAxisNames, axis); }

}  // namespace vis
