#pragma once
/// Textures of a billboard cloud (geom/billboard_cloud.h): per billboard an
/// RGBA chart made by rasterizing the input faces assigned to it, projected
/// on its plane, packed into one atlas (a few pages when it is large).
///
/// What a texel holds. Texel centres are points S of the billboard's
/// rectangle. A face covers S when S lies in the face's projection (the
/// mapping of billboard_cloud.h, the orthogonal projection onto the plane,
/// is affine: the point it sends to S is the face point with the same
/// barycentric coordinates). Of the faces that cover S, the one whose point
/// is nearest along the chart's `view_normal` wins (a depth test: the side
/// the billboard is seen from). Its colour: the material's base colour ×
/// the interpolated vertex colour × its base-colour texture sampled
/// bilinearly (repeat) at the interpolated uv, when the caller gives it; a
/// texture alpha below 0.5 lets the faces behind show (alpha test). Shading
/// is baked when `light` is non-zero: × (ambient + (1 − ambient)·|⟨n,
/// light⟩|), n the interpolated vertex normal (else the face's), two-sided.
/// Alpha is 1 where a face covers, 0 elsewhere; uncovered texels take the
/// colour of a covered neighbour (a dilation, `gutter` rounds), so bilinear
/// filtering at the alpha edge blends no foreign colour. Coverage is decided
/// in double: texel centre inside the projected triangle, edges included
/// (a texel on an edge shared by two faces is covered by both; the depth
/// test picks one).
///
/// Texel size (thesis ch. 5 §4: "the same analysis gives the texture
/// resolution"). A texel should not subtend more than `texel_angle` from any
/// viewpoint: at distance d from the nearest viewpoint a texel of size
/// 2·d·tan(texel_angle/2) does, so each billboard gets that size with d the
/// distance between its rectangle and the viewcell (a lower bound of every
/// point's distance: exact for planes, half-spaces and points; for polygons
/// the distance between the convex polygons, which is 0 if they cross; a
/// billboard inside a closed polyhedral viewcell gets its distance to the
/// faces, not 0, so its texels are coarser than the rule asks there).
/// Without a viewcell (the original method): ε·R/2. `texel_size` > 0 fixes
/// it for all. A chart is at most `max_page_side` texels a side; when the
/// charts together exceed `max_texels`, every texel is scaled up by the
/// same factor (`texel_scale` in the stats) until they fit.
///
/// Packing: charts sorted by height (then index), placed on shelves of
/// pages `max_page_side` wide, `gutter` texels apart; the page height is the
/// shelves' (rounded up to a multiple of 4). Deterministic; threads over
/// billboards, every chart written by one task.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "geom/billboard_cloud.h"
#include "geom/mesh.h"
#include "geom/progress.h"
#include "geom/status.h"
#include "geom/validity.h"
#include "geom/vec.h"

namespace geom {

/// An 8-bit RGBA image: pixel (x, y), row 0 at the top, at rgba[4·(y·width + x)].
struct RgbaImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;
};

struct BillboardTextureOptions {
  /// World size of a texel for every billboard (> 0), or 0: from the viewcell (see the header).
  double texel_size = 0;
  /// The angle (radians) one texel may subtend from the nearest viewpoint; default one pixel of a
  /// 60°, 1024-row camera (0.0586°).
  double texel_angle = deg_to_rad(60.0 / 1024);
  /// The original method's ε·R (the texel is half of it when no viewcell is given).
  double epsilon_abs = 0;
  /// Cap on the texels of all charts together; above it every texel grows alike.
  uint64_t max_texels = uint64_t(1) << 24;
  /// Largest page (and chart) side, in texels, in [16, 16384].
  int max_page_side = 4096;
  /// Texels between charts, filled by the dilation, in [0, 16].
  int gutter = 2;
  /// Baked two-sided Lambert shading from this direction (need not be unit); zero: albedo only.
  Vec3d light{0, 0, 0};
  double ambient = 0.35;
  /// Per material of the input: its base-colour texture, decoded by the caller (nullptr: none).
  std::vector<const RgbaImage*> material_textures;
  const Progress* progress = nullptr;
};

/// Where a billboard's texture lies and what it shows.
struct BillboardChart {
  int page = 0, x = 0, y = 0, width = 0, height = 0;  ///< texels; (x, y) its top-left in the page
  double texel_u = 0, texel_v = 0;  ///< world size of a texel along quad[1]−quad[0] and quad[3]−quad[0]
  double view_distance = 0;         ///< the rectangle's distance to the viewcell (inf: none given)
  Vec3d view_normal{0, 0, 1};       ///< the side the texture shows (faces nearest along it win)
  uint64_t covered = 0;             ///< texels some face covers
};

struct BillboardAtlas {
  std::vector<RgbaImage> pages;
  std::vector<BillboardChart> charts;  ///< one per billboard
};

struct BillboardTextureStats {
  uint64_t chart_texels = 0, page_texels = 0, covered_texels = 0;
  uint64_t bytes = 0;  ///< RGBA8 bytes of the pages
  double texel_min = 0, texel_max = 0;
  double texel_scale = 1;     ///< > 1: max_texels made every texel this much larger
  size_t textured_faces = 0;  ///< faces whose material texture was sampled
  double raster_ms = 0;
};

/// Renders the charts and packs them. Errors: kInvalidArgument (options out
/// of range, a cloud that does not belong to `mesh`), kResourceLimit (a page
/// beyond max_page_side² even at the cap), kCancelled.
Result<BillboardAtlas> billboard_atlas(const Mesh& mesh, const BillboardCloud& cloud, const Viewcell3& viewcell,
                                       const BillboardTextureOptions& options, BillboardTextureStats* stats = nullptr);

/// The textured output: per billboard its quad as two triangles whose uvs
/// (bottom-left origin, as Mesh has them) address its chart, with one
/// material per page named "billboard_atlas_<k>" (base colour white, texture
/// `page_names[k]`); kept faces follow as billboard_mesh writes them.
Mesh billboard_textured_mesh(const Mesh& mesh, const BillboardCloud& cloud, const BillboardAtlas& atlas,
                             const std::vector<std::string>& page_names);

/// The distance between the convex planar polygon `poly` and the viewcell
/// (0 when they meet; +inf for an empty viewcell).
double distance_to_viewcell(const std::vector<Vec3d>& poly, const Viewcell3& cell);

/// The colour of `mesh`'s face `f` at barycentric (b0, b1, b2), as a texel
/// shows it (see the header), RGBA in [0, 1]; alpha < 0.5: the texture's
/// alpha test rejects the point.
std::array<double, 4> billboard_face_colour(const Mesh& mesh, size_t f, const std::array<double, 3>& bary,
                                            const BillboardTextureOptions& options);

/// One file of a billboard-cloud output.
struct BillboardFile {
  std::string path, bytes, kind;  ///< kind: the format name, "mtl" or "png"
};

/// The textured cloud encoded as files: the mesh at `path` (OBJ + MTL whose
/// materials carry map_Kd and map_d, the atlas page whose alpha is the
/// mask; glTF / GLB with the pages as baseColorTexture, alphaMode MASK,
/// alphaCutoff 0.5, doubleSided), and the PNG pages `png_pages` (encoded by
/// the caller) named `page_names` beside it — a GLB embeds them instead.
/// `draco`: glTF / GLB primitives with KHR_draco_mesh_compression.
Result<std::vector<BillboardFile>> encode_billboard_files(const Mesh& textured, const std::string& path,
                                                          const std::string& format,
                                                          const std::vector<std::string>& page_names,
                                                          const std::vector<std::string>& png_pages, bool draco);

}  // namespace geom
