// The bridge to meshopt_simplify (see meshopt_bridge.h).

#include "internal/meshopt_bridge.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <vector>

namespace geom::detail {

Result<Mesh> meshopt_simplify_mesh(const Mesh& mesh, size_t target_triangles, double target_error,
                                   double* result_error) {
  std::vector<float> xyz(mesh.positions.size() * 3);
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    for (int k = 0; k < 3; ++k) xyz[3 * i + size_t(k)] = float(mesh.positions[i][size_t(k)]);
  std::vector<unsigned> indices(mesh.triangles.size() * 3), out(indices.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) indices[3 * t + size_t(k)] = mesh.triangles[t][size_t(k)];
  float err = 0;
  // Materials: meshoptimizer sees one index buffer; keep each material's triangles apart by simplifying per material.
  std::vector<int32_t> groups = {-1};
  if (!mesh.triangle_materials.empty()) {
    groups = mesh.triangle_materials;
    std::sort(groups.begin(), groups.end());
    groups.erase(std::unique(groups.begin(), groups.end()), groups.end());
  }
  Mesh r;
  r.materials = mesh.materials;
  r.material_library = mesh.material_library;
  std::vector<uint32_t> remap(mesh.positions.size(), UINT32_MAX);
  double worst = 0;
  for (int32_t g : groups) {
    std::vector<unsigned> idx;
    for (size_t t = 0; t < mesh.triangles.size(); ++t)
      if (mesh.triangle_materials.empty() || mesh.triangle_materials[t] == g)
        idx.insert(idx.end(), indices.begin() + long(3 * t), indices.begin() + long(3 * t + 3));
    const double share = double(idx.size()) / double(indices.size());
    const size_t target = target_triangles ? size_t(double(target_triangles) * share + 0.5) * 3 : 0;
    std::vector<unsigned> dst(idx.size());
    const size_t n = meshopt_simplify(dst.data(), idx.data(), idx.size(), xyz.data(), mesh.positions.size(),
                                      3 * sizeof(float), target, float(target_error), 0, &err);
    worst = std::max(worst, double(err));
    for (size_t i = 0; i + 2 < n; i += 3) {
      Tri f;
      for (int k = 0; k < 3; ++k) {
        const unsigned v = dst[i + size_t(k)];
        if (remap[v] == UINT32_MAX) {
          remap[v] = uint32_t(r.positions.size());
          r.positions.push_back(mesh.positions[v]);
          if (!mesh.uvs.empty()) r.uvs.push_back(mesh.uvs[v]);
          if (!mesh.normals.empty()) r.normals.push_back(mesh.normals[v]);
          if (!mesh.colors.empty()) r.colors.push_back(mesh.colors[v]);
        }
        f[size_t(k)] = remap[v];
      }
      r.triangles.push_back(f);
      if (!mesh.triangle_materials.empty()) r.triangle_materials.push_back(g);
    }
  }
  if (result_error) *result_error = worst;
  return r;
}

}  // namespace geom::detail
