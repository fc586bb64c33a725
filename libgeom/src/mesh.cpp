// Mesh helpers: corner attributes split into per-vertex ones, bounding boxes.
#include "geom/mesh.h"

#include <limits>
#include <map>
#include <tuple>

namespace geom {

Mesh split_corners(const Mesh& in) {
  if (!in.has_corner_attributes()) return in;
  Mesh out;
  out.materials = in.materials;
  out.material_library = in.material_library;
  out.triangle_materials = in.triangle_materials;
  const bool cu = !in.corner_uvs.empty(), cn = !in.corner_normals.empty();
  const bool vu = !in.uvs.empty(), vn = !in.normals.empty(), vc = !in.colors.empty();
  using Key = std::tuple<uint32_t, Vec2d, Vec3d>;
  std::map<Key, uint32_t> ids;
  out.triangles.resize(in.triangles.size());
  for (size_t t = 0; t < in.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      uint32_t p = in.triangles[t][k];
      Vec2d uv = cu ? in.corner_uvs[3 * t + k] : vu ? in.uvs[p] : Vec2d{0, 0};
      Vec3d n = cn ? in.corner_normals[3 * t + k] : vn ? in.normals[p] : Vec3d{0, 0, 0};
      auto [it, fresh] = ids.try_emplace(Key{p, uv, n}, uint32_t(out.positions.size()));
      if (fresh) {
        out.positions.push_back(in.positions[p]);
        if (cu || vu) out.uvs.push_back(uv);
        if (cn || vn) out.normals.push_back(n);
        if (vc) out.colors.push_back(in.colors[p]);
      }
      out.triangles[t][k] = it->second;
    }
  }
  return out;
}

const Mesh& per_vertex_view(const Mesh& mesh, Mesh& storage) {
  if (!mesh.has_corner_attributes()) return mesh;
  storage = split_corners(mesh);
  return storage;
}

Box3 bounding_box(const Mesh& mesh) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  Box3 b{{inf, inf, inf}, {-inf, -inf, -inf}};
  for (const Vec3d& p : mesh.positions)
    for (int a = 0; a < 3; ++a) {
      if (p[a] < b.min[a]) b.min[a] = p[a];
      if (p[a] > b.max[a]) b.max[a] = p[a];
    }
  return b;
}

}  // namespace geom
