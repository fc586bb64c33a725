// The mesh of a billboard cloud: each quad as two triangles with a flat
// colour (see geom/billboard_cloud.h billboard_mesh).

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "geom/billboard_cloud.h"
#include "geom/billboard_texture.h"
#include "geom/vec.h"

namespace geom {
namespace {

// HSV (h in [0, 1)) to RGB.
Vec4f hsv(double h, double s, double v) {
  const double x = h * 6;
  const int i = int(std::floor(x)) % 6;
  const double f = x - std::floor(x), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (i) {
    case 1: r = q, g = v, b = p; break;
    case 2: r = p, g = v, b = t; break;
    case 3: r = p, g = q, b = v; break;
    case 4: r = t, g = p, b = v; break;
    case 5: r = v, g = p, b = q; break;
    default: break;
  }
  return {float(r), float(g), float(b), 1.f};
}

double triangle_area(const Mesh& m, const Tri& t) {
  return 0.5 * norm(cross(sub(m.positions[t[1]], m.positions[t[0]]), sub(m.positions[t[2]], m.positions[t[0]])));
}

// The face's colour: its material's base colour times its vertices' mean colour.
std::array<double, 4> face_colour(const Mesh& m, size_t f) {
  std::array<double, 4> c{1, 1, 1, 1};
  if (!m.triangle_materials.empty() && m.triangle_materials[f] >= 0 &&
      size_t(m.triangle_materials[f]) < m.materials.size()) {
    const Vec4f& b = m.materials[size_t(m.triangle_materials[f])].base_color;
    for (int k = 0; k < 4; ++k) c[size_t(k)] = b[size_t(k)];
  }
  if (m.colors.size() == m.positions.size()) {
    for (int k = 0; k < 4; ++k) {
      double s = 0;
      for (uint32_t v : m.triangles[f]) s += m.colors[v][size_t(k)];
      c[size_t(k)] *= s / 3;
    }
  }
  return c;
}

}  // namespace

Mesh billboard_mesh(const Mesh& mesh, const BillboardCloud& cloud) {
  Mesh out;
  const bool coloured = !mesh.materials.empty() || mesh.colors.size() == mesh.positions.size();
  for (size_t i = 0; i < cloud.billboards.size(); ++i) {
    const Billboard& b = cloud.billboards[i];
    Material mat;
    char name[32];
    std::snprintf(name, sizeof name, "billboard_%zu", i);
    mat.name = name;
    if (coloured) {
      std::array<double, 4> sum{0, 0, 0, 0};
      double w = 0;
      for (uint32_t f : b.faces) {
        const double a = triangle_area(mesh, mesh.triangles[f]);
        const auto c = face_colour(mesh, f);
        for (int k = 0; k < 4; ++k) sum[size_t(k)] += (a > 0 ? a : 1e-300) * c[size_t(k)];
        w += a > 0 ? a : 1e-300;
      }
      for (int k = 0; k < 4; ++k) mat.base_color[size_t(k)] = float(w > 0 ? sum[size_t(k)] / w : 1);
    } else {
      // Golden-ratio hues: neighbours in creation order differ.
      mat.base_color = hsv(std::fmod(double(i) * 0.6180339887498949, 1.0), 0.65, 0.9);
    }
    out.materials.push_back(mat);
    const uint32_t o = uint32_t(out.positions.size());
    const Vec2d uv[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int k = 0; k < 4; ++k) {
      out.positions.push_back(b.quad[size_t(k)]);
      out.normals.push_back(b.normal);
      out.uvs.push_back(uv[k]);
    }
    out.triangles.push_back({o, o + 1, o + 2});
    out.triangles.push_back({o, o + 2, o + 3});
    out.triangle_materials.push_back(int32_t(i));
    out.triangle_materials.push_back(int32_t(i));
  }
  // Faces kept as triangles, with their referenced vertices and materials.
  std::map<uint32_t, uint32_t> remap;
  const int32_t mat_offset = int32_t(out.materials.size());
  bool kept_any = false;
  int32_t kept_material = -1;
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    if (cloud.face_billboard[f] >= 0) continue;
    if (!kept_any) {
      kept_any = true;
      if (mesh.materials.empty()) {
        Material k;
        k.name = "kept_triangles";
        k.base_color = {0.7f, 0.7f, 0.7f, 1.f};
        out.materials.push_back(k);
        kept_material = mat_offset;
      } else {
        out.materials.insert(out.materials.end(), mesh.materials.begin(), mesh.materials.end());
      }
    }
    const Tri& t = mesh.triangles[f];
    const Vec3d fn = [&] {
      const Vec3d c =
          cross(sub(mesh.positions[t[1]], mesh.positions[t[0]]), sub(mesh.positions[t[2]], mesh.positions[t[0]]));
      return norm(c) > 0 ? normalized(c) : Vec3d{0, 0, 1};
    }();
    Tri nt;
    for (int k = 0; k < 3; ++k) {
      auto [it, fresh] = remap.emplace(t[size_t(k)], uint32_t(out.positions.size()));
      if (fresh) {
        out.positions.push_back(mesh.positions[t[size_t(k)]]);
        out.normals.push_back(mesh.normals.size() == mesh.positions.size() ? mesh.normals[t[size_t(k)]] : fn);
        out.uvs.push_back(mesh.uvs.size() == mesh.positions.size() ? mesh.uvs[t[size_t(k)]] : Vec2d{0, 0});
      }
      nt[size_t(k)] = it->second;
    }
    out.triangles.push_back(nt);
    int32_t m = kept_material;
    if (kept_material < 0 && !mesh.triangle_materials.empty() && mesh.triangle_materials[f] >= 0)
      m = mesh.triangle_materials[f] + mat_offset;
    out.triangle_materials.push_back(m);
  }
  return out;
}

}  // namespace geom

namespace geom {

Mesh billboard_textured_mesh(const Mesh& mesh, const BillboardCloud& cloud, const BillboardAtlas& atlas,
                             const std::vector<std::string>& page_names) {
  // The flat mesh has per billboard 4 vertices, 2 triangles and one material, then the kept faces
  // with materials from index nb on: the quads' uvs and materials are replaced by the atlas'.
  Mesh out = billboard_mesh(mesh, cloud);
  const size_t nb = cloud.billboards.size(), np = atlas.pages.size();
  std::vector<Material> mats;
  for (size_t p = 0; p < np; ++p) {
    Material m;
    m.name = "billboard_atlas_" + std::to_string(p);
    m.base_color_texture = p < page_names.size() ? page_names[p] : std::string();
    mats.push_back(m);
  }
  mats.insert(mats.end(), out.materials.begin() + std::ptrdiff_t(nb), out.materials.end());
  out.materials = std::move(mats);
  for (size_t t = 0; t < out.triangles.size(); ++t) {
    int32_t& m = out.triangle_materials[t];
    if (t < 2 * nb) m = int32_t(atlas.charts[t / 2].page);
    else if (m >= 0) m = m - int32_t(nb) + int32_t(np);
  }
  for (size_t i = 0; i < nb; ++i) {
    const BillboardChart& ch = atlas.charts[i];
    const RgbaImage& pg = atlas.pages[size_t(ch.page)];
    const double corner[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int k = 0; k < 4; ++k) {
      const double a = corner[k][0], b = corner[k][1];
      out.uvs[4 * i + size_t(k)] = {(ch.x + a * ch.width) / pg.width,
                                    1 - (ch.y + (1 - b) * ch.height) / double(pg.height)};
    }
  }
  return out;
}

}  // namespace geom
