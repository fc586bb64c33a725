#pragma once
/// The triangle mesh every algorithm consumes.
///
/// Positions are doubles; triangles index them. Topology (what `diagnose`
/// sees) is given by these indices exactly as the file defines them: OBJ
/// position indices, PLY/OFF vertex indices, glTF indices; STL, which has no
/// indices, is welded by exact position equality when read.
///
/// Attributes are optional and live in one of two domains:
///  - per vertex (`normals`, `uvs`, `colors`: empty or one per position), as
///    in PLY, OFF, glTF and Draco;
///  - per corner (`corner_normals`, `corner_uvs`: empty or 3 per triangle),
///    as OBJ's separate `vt`/`vn` indices give them when one position carries
///    several UVs (texture seams). Writers of per-vertex formats split
///    vertices where corners differ (`split_corners`).
/// At most one domain is used per attribute. Texture coordinates have their
/// origin at the bottom left (OBJ, PLY, Draco); glTF's top-left v is flipped
/// on read and write.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace geom {

using Vec2d = std::array<double, 2>;
using Vec3d = std::array<double, 3>;
using Vec4f = std::array<float, 4>;
using Tri = std::array<uint32_t, 3>;

/// A material reference, enough to carry OBJ/MTL and glTF textures through a
/// pipeline. Texture paths are kept as written in the source (relative to it).
struct Material {
  std::string name;
  Vec4f base_color{1.f, 1.f, 1.f, 1.f};  ///< MTL Kd (+d), glTF baseColorFactor
  std::string base_color_texture;        ///< MTL map_Kd, glTF baseColorTexture uri
};

struct Mesh {
  std::vector<Vec3d> positions;
  std::vector<Tri> triangles;

  std::vector<Vec3d> normals;  ///< per vertex, or empty
  std::vector<Vec2d> uvs;      ///< per vertex, or empty
  std::vector<Vec4f> colors;   ///< per vertex RGBA in [0,1], or empty

  std::vector<Vec3d> corner_normals;  ///< 3 per triangle, or empty
  std::vector<Vec2d> corner_uvs;      ///< 3 per triangle, or empty

  std::vector<int32_t> triangle_materials;  ///< per triangle index into materials (-1 none), or empty
  std::vector<Material> materials;
  std::string material_library;  ///< OBJ mtllib name as written, if any

  size_t num_vertices() const { return positions.size(); }
  size_t num_triangles() const { return triangles.size(); }
  bool empty() const { return triangles.empty(); }
  bool has_corner_attributes() const { return !corner_normals.empty() || !corner_uvs.empty(); }
};

/// Returns a copy whose per-corner attributes are turned into per-vertex
/// ones, duplicating a vertex for each distinct (position, uv, normal) tuple.
/// A mesh without corner attributes is returned unchanged; with them,
/// unreferenced vertices are dropped.
Mesh split_corners(const Mesh& mesh);

/// `mesh` itself when it has no corner attributes, else split_corners(mesh)
/// stored in `storage`: the per-vertex view that PLY/OFF/STL/glTF/Draco write.
const Mesh& per_vertex_view(const Mesh& mesh, Mesh& storage);

/// Axis-aligned bounding box of the positions ({+inf..} / {-inf..} when empty).
struct Box3 {
  Vec3d min, max;
};
Box3 bounding_box(const Mesh& mesh);

}  // namespace geom
