#pragma once
// Renders of `viscell bbc --render-worst`: the original mesh and its
// billboard cloud seen from one viewpoint (the evaluation's worst), side by
// side, on the CPU rasterizer of vis/raster.h.

#include <vector>

#include "geom/billboard_texture.h"
#include "geom/mesh.h"
#include "vis/image_io.h"

namespace cli {

struct RenderView {
  geom::Vec3d eye{0, 0, 0}, target{0, 0, 1}, up{0, 0, 0};  ///< up zero: +Z (+Y when looking along Z)
  double fov_deg = 60;
  int width = 512, height = 384;
  geom::Vec3d marker{0, 0, 0};  ///< drawn as a red cross when `mark`
  bool mark = false;
};

/// A camera at `eye` looking at the centre of the box [lo, hi] with the field of view that holds its
/// bounding sphere (90° when the eye is inside it).
RenderView view_of_box(const geom::Vec3d& eye, const geom::Vec3d& lo, const geom::Vec3d& hi, const geom::Vec3d& up,
                       int width, int height);

/// Renders `mesh`: per pixel the nearest face whose colour (geom::billboard_face_colour with `colour`:
/// material, vertex colours, textures, shading) passes the alpha test. Triangles below `unlit_below`
/// are not shaded (billboards: their texture holds the shading), the others by colour.light.
vis::PngImage render_mesh(const geom::Mesh& mesh, const geom::BillboardTextureOptions& colour, size_t unlit_below,
                          const RenderView& view);

/// a | b, with a 4-pixel white gap.
vis::PngImage side_by_side(const vis::PngImage& a, const vis::PngImage& b);

}  // namespace cli
