// Wavefront OBJ (+MTL) reading and writing: positions, optional vertex
// colours (the `v x y z r g b` extension), texture coordinates and normals
// with their own indices, materials (usemtl / mtllib: Kd, d, map_Kd).
#include <cmath>
#include <filesystem>
#include <map>
#include <unordered_map>

#include "geom/file_util.h"
#include "internal/formats.h"
#include "internal/number_format.h"
#include "internal/obj_parts.h"
#include "internal/record_encode.h"
#include "internal/text_scanner.h"
#include "internal/triangulate.h"

namespace geom::detail {

namespace {

// Parses "v", "v/vt", "v//vn", "v/vt/vn" with OBJ's 1-based and negative
// (relative) indices; `counts` are the element counts defined so far.
bool parse_corner(std::string_view tok, const size_t counts[3], ObjCorner& c, std::string& why) {
  int64_t out[3] = {-1, -1, -1};
  size_t field = 0, b = 0;
  for (size_t i = 0; i <= tok.size(); ++i) {
    if (i < tok.size() && tok[i] != '/') continue;
    if (field > 2) {
      why = "too many '/' in face corner '" + std::string(tok) + "'";
      return false;
    }
    std::string_view f = tok.substr(b, i - b);
    if (f.empty()) {
      if (field == 0) {
        why = "face corner '" + std::string(tok) + "' has no vertex index";
        return false;
      }
    } else {
      int64_t k;
      if (!TextScanner::to_int64(f, k)) {
        why = "face corner '" + std::string(tok) + "' is not an index";
        return false;
      }
      if (k == 0) {
        why = "index 0 in face corner '" + std::string(tok) + "' (OBJ indices start at 1)";
        return false;
      }
      int64_t r = k > 0 ? k - 1 : int64_t(counts[field]) + k;
      if (r < 0) {
        why = "relative index " + std::to_string(k) + " points before the first element";
        return false;
      }
      out[field] = r;
    }
    ++field;
    b = i + 1;
  }
  c = {out[0], out[1], out[2]};
  return true;
}

bool read_numbers(TextScanner& sc, double* out, int min, int max, int& got) {
  got = 0;
  std::string_view tok;
  while (sc.next_token(tok)) {
    if (got == max) return false;
    if (!TextScanner::to_double(tok, out[got])) return false;
    ++got;
  }
  return got >= min;
}

// The name a `newmtl`, `usemtl` or `mtllib` statement gives: the rest of the
// line after `key`, inner spaces kept.
std::string statement_name(const TextScanner& sc, std::string_view key) {
  std::string name(sc.line().substr(key.size()));
  while (!name.empty() && (name.front() == ' ' || name.front() == '\t')) name.erase(0, 1);
  return name;
}

// Reads Kd, d and map_Kd of the materials of an MTL file; unknown
// statements are skipped. A missing MTL is not an error (the OBJ stays usable).
void read_mtl(const std::string& mtl_path, std::map<std::string, Material>& out) {
  Result<std::string> bytes = read_file(mtl_path, uint64_t(64) << 20);
  if (!bytes) return;
  TextScanner sc(*bytes, mtl_path);
  Material* cur = nullptr;
  while (sc.next_line()) {
    std::string_view key;
    sc.next_token(key);
    if (key == "newmtl") {
      const std::string name = statement_name(sc, key);
      cur = &out[name];
      cur->name = name;
    } else if (cur && key == "Kd") {
      double v[3];
      int got;
      if (read_numbers(sc, v, 3, 3, got))
        for (int k = 0; k < 3; ++k) cur->base_color[k] = float(v[k]);
    } else if (cur && key == "d") {
      double v[1];
      int got;
      if (read_numbers(sc, v, 1, 1, got)) cur->base_color[3] = float(v[0]);
    } else if (cur && key == "map_Kd") {
      // The file name is the last token (options such as -s may precede it).
      std::string_view tok, last;
      while (sc.next_token(tok)) last = tok;
      cur->base_color_texture = std::string(last);
    }
  }
}

}  // namespace

namespace {

// The parts into the Mesh: MTL files read in statement order, attributes per
// vertex when each position carries one value, per corner otherwise
// (texture seams); materials looked up in the MTLs.
Mesh finish_obj(ObjParts&& p, const std::string& path, std::vector<Warning>& warnings) {
  Mesh m = std::move(p.m);
  std::map<std::string, Material> mtl;
  for (const std::string& name : p.mtllibs) {
    m.material_library = name;
    std::filesystem::path f = std::filesystem::path(path).parent_path() / name;
    read_mtl(f.string(), mtl);
  }
  if (p.lines || p.points)
    warnings.push_back({"obj_elements_skipped",
                        std::to_string(p.lines) + " line ('l') and " + std::to_string(p.points) +
                            " point ('p') elements skipped: they are not surfaces",
                        FileLoc{path, p.first_skipped, -1}});
  const std::vector<ObjCorner>& corners = p.corners;
  auto distribute = [&](auto& per_vertex, auto& per_corner, const auto& values, auto member, auto fallback) {
    using V = std::decay_t<decltype(values[0])>;
    std::vector<int64_t> seen(m.positions.size(), -2);
    bool per_vertex_ok = true;
    for (size_t i = 0; i < corners.size() && per_vertex_ok; ++i) {
      int64_t a = corners[i].*member;
      int64_t& s = seen[size_t(corners[i].v)];
      if (s == -2) s = a;
      else if (s != a && !(a >= 0 && s >= 0 && values[size_t(a)] == values[size_t(s)])) per_vertex_ok = false;
    }
    if (per_vertex_ok) {
      per_vertex.assign(m.positions.size(), V(fallback));
      for (size_t v = 0; v < seen.size(); ++v)
        if (seen[v] >= 0) per_vertex[v] = values[size_t(seen[v])];
    } else {
      per_corner.resize(corners.size());
      for (size_t i = 0; i < corners.size(); ++i) {
        int64_t a = corners[i].*member;
        per_corner[i] = a >= 0 ? values[size_t(a)] : V(fallback);
      }
    }
  };
  if (p.has_vt) distribute(m.uvs, m.corner_uvs, p.vts, &ObjCorner::vt, Vec2d{0, 0});
  if (p.has_vn) distribute(m.normals, m.corner_normals, p.vns, &ObjCorner::vn, Vec3d{0, 0, 0});
  if (p.any_color) m.colors = std::move(p.vcolors);

  if (p.any_material) {
    for (Material& mat : m.materials) {
      auto it = mtl.find(mat.name);
      if (it != mtl.end()) mat = it->second;
      else
        warnings.push_back({"obj_missing_material",
                            "material '" + mat.name + "' is used but no MTL file defines it" +
                                (m.material_library.empty() ? " (there is no mtllib)" : ""),
                            FileLoc{path}});
    }
  } else {
    m.triangle_materials.clear();
  }
  return m;
}

// The line-by-line reader: the reference, and the one that says what is
// wrong where (the fast path hands it every file it gives up on).
Result<ObjParts> parse_obj_lines(std::string_view bytes, const std::string& path) {
  if (int64_t bad = first_invalid_utf8(bytes); bad >= 0)
    return bad_input("not a text file: invalid UTF-8 or NUL byte", FileLoc{path, 0, bad});
  ObjParts parts;
  Mesh& m = parts.m;
  std::vector<Vec2d>& vts = parts.vts;
  std::vector<Vec3d>& vns = parts.vns;
  std::vector<Vec4f>& vcolors = parts.vcolors;
  std::vector<ObjCorner> corners;  // 3 per triangle
  std::vector<int64_t> tri_line;
  std::map<std::string, int32_t> material_ids;
  int32_t cur_mat = -1;

  TextScanner sc(bytes, path);
  sc.set_line_continuation(true);
  std::vector<ObjCorner> poly;
  std::vector<Vec3d> poly_pts;
  std::vector<std::array<uint32_t, 3>> local;
  while (sc.next_line()) {
    std::string_view key;
    sc.next_token(key);
    double v[6];
    int got = 0;
    if (key == "v") {
      if (!read_numbers(sc, v, 3, 7, got) || got == 5)
        return sc.error("'v' needs 3 coordinates (optionally w or r g b): '" + std::string(sc.line()) + "'");
      for (int k = 0; k < 3; ++k)
        if (!std::isfinite(v[k]))
          return sc.error("vertex " + std::to_string(m.positions.size() + 1) + " has a non-finite coordinate");
      m.positions.push_back({v[0], v[1], v[2]});
      if (got >= 6) {
        vcolors.push_back({float(v[3]), float(v[4]), float(v[5]), 1.f});
        parts.any_color = true;
      } else {
        vcolors.push_back({1.f, 1.f, 1.f, 1.f});
      }
    } else if (key == "vt") {
      if (!read_numbers(sc, v, 1, 3, got)) return sc.error("'vt' needs 1 to 3 numbers");
      vts.push_back({v[0], got > 1 ? v[1] : 0.0});
    } else if (key == "vn") {
      if (!read_numbers(sc, v, 3, 3, got)) return sc.error("'vn' needs 3 numbers");
      vns.push_back({v[0], v[1], v[2]});
    } else if (key == "f") {
      poly.clear();
      std::string_view tok;
      const size_t counts[3] = {m.positions.size(), vts.size(), vns.size()};
      while (sc.next_token(tok)) {
        ObjCorner c;
        std::string why;
        if (!parse_corner(tok, counts, c, why)) return sc.error(why);
        poly.push_back(c);
      }
      if (poly.size() < 3) return sc.error("face with " + std::to_string(poly.size()) + " vertices");
      // Range checks against the final counts happen after the whole file
      // (OBJ allows forward references); remember the line for the message.
      poly_pts.clear();
      bool in_range = true;
      for (const ObjCorner& c : poly) {
        if (c.v >= int64_t(m.positions.size())) in_range = false;
        poly_pts.push_back(in_range ? m.positions[size_t(c.v)] : Vec3d{0, 0, 0});
      }
      local.clear();
      if (in_range) triangulate_polygon(poly_pts, local);
      else
        for (uint32_t k = 1; k + 1 < poly.size(); ++k) local.push_back({0, k, k + 1});
      for (const auto& t : local) {
        for (uint32_t k : t) corners.push_back(poly[k]);
        tri_line.push_back(sc.line_number());
        m.triangle_materials.push_back(cur_mat);
      }
    } else if (key == "usemtl") {
      const std::string name = statement_name(sc, key);
      auto [it, fresh] = material_ids.try_emplace(name, int32_t(m.materials.size()));
      if (fresh) {
        Material mat;
        mat.name = name;
        m.materials.push_back(mat);
      }
      cur_mat = it->second;
      parts.any_material = true;
    } else if (key == "mtllib") {
      parts.mtllibs.push_back(statement_name(sc, key));
    } else if (key == "l" || key == "p") {
      // Polylines and points: not surfaces, counted and reported.
      (key == "l" ? parts.lines : parts.points) += 1;
      if (!parts.first_skipped) parts.first_skipped = sc.line_number();
    }
    // Everything else (groups, smoothing groups, free-form geometry, vendor
    // extensions) carries nothing a triangle mesh keeps.
  }

  const size_t nt = tri_line.size();
  m.triangles.resize(nt);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const ObjCorner& c = corners[3 * t + k];
      FileLoc loc{path, tri_line[t], -1};
      if (c.v >= int64_t(m.positions.size()))
        return bad_input("vertex index " + std::to_string(c.v + 1) + " out of range (" +
                             std::to_string(m.positions.size()) + " vertices)",
                         loc);
      if (c.vt >= int64_t(vts.size()))
        return bad_input("texture index " + std::to_string(c.vt + 1) + " out of range (" + std::to_string(vts.size()) +
                             " texture coordinates)",
                         loc);
      if (c.vn >= int64_t(vns.size()))
        return bad_input(
            "normal index " + std::to_string(c.vn + 1) + " out of range (" + std::to_string(vns.size()) + " normals)",
            loc);
      m.triangles[t][k] = uint32_t(c.v);
      parts.has_vt |= c.vt >= 0;
      parts.has_vn |= c.vn >= 0;
    }
  if (parts.has_vt || parts.has_vn) parts.corners = std::move(corners);
  return parts;
}

}  // namespace

Result<ObjParts> parse_obj_parts_by_lines(std::string_view bytes, const std::string& path) {
  return parse_obj_lines(bytes, path);
}

Result<Mesh> parse_obj(std::string_view bytes, const std::string& path, std::vector<Warning>& warnings) {
  if (std::optional<ObjParts> fast = parse_obj_fast(bytes)) return finish_obj(std::move(*fast), path, warnings);
  auto parts = parse_obj_lines(bytes, path);
  if (!parts) return parts.status();
  return finish_obj(std::move(*parts), path, warnings);
}

Result<Encoded> encode_obj(const Mesh& mesh, const std::string& path, const WriteOptions& o) {
  Encoded e;
  std::string& s = e.bytes;
  s.reserve(mesh.positions.size() * 60 + mesh.triangles.size() * 30);
  s += "# written by viscell\n";
  if (!mesh.materials.empty() && path != "-") {  // a stream holds one file: no MTL beside it
    e.sidecar_name = std::filesystem::path(path).stem().string() + ".mtl";
    s += "mtllib " + e.sidecar_name + "\n";
    std::string& t = e.sidecar_bytes;
    t += "# written by viscell\n";
    for (const Material& mat : mesh.materials) {
      t += "newmtl " + mat.name + "\nKd ";
      for (int k = 0; k < 3; ++k) {
        append_number(t, mat.base_color[k], 9);
        t += k < 2 ? " " : "\n";
      }
      t += "d ";
      append_number(t, mat.base_color[3], 9);
      t += "\n";
      if (!mat.base_color_texture.empty()) t += "map_Kd " + mat.base_color_texture + "\n";
    }
  }
  const bool col = !mesh.colors.empty();
  append_records(s, mesh.positions.size(), [&](size_t i, std::string& out) {
    out += "v ";
    append_numbers(out, mesh.positions[i], o.precision);
    if (col)
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        append_number(out, mesh.colors[i][k], 9);
      }
    out += '\n';
  });
  // Texture coordinates and normals: one per vertex or one per corner.
  const bool vt = !mesh.uvs.empty() || !mesh.corner_uvs.empty();
  const bool vn = !mesh.normals.empty() || !mesh.corner_normals.empty();
  const std::vector<Vec2d>& uvs = mesh.uvs.empty() ? mesh.corner_uvs : mesh.uvs;
  append_records(s, uvs.size(), [&](size_t i, std::string& out) {
    out += "vt ";
    append_numbers(out, uvs[i], o.precision);
    out += '\n';
  });
  const std::vector<Vec3d>& normals = mesh.normals.empty() ? mesh.corner_normals : mesh.normals;
  append_records(s, normals.size(), [&](size_t i, std::string& out) {
    out += "vn ";
    append_numbers(out, normals[i], o.precision);
    out += '\n';
  });
  // A face names its material when it differs from the previous face's (none before the first).
  append_records(s, mesh.triangles.size(), [&](size_t t, std::string& out) {
    if (!mesh.triangle_materials.empty()) {
      const int32_t cur = mesh.triangle_materials[t], prev = t ? mesh.triangle_materials[t - 1] : -1;
      if (cur != prev && cur >= 0) {
        out += "usemtl ";
        out += mesh.materials[size_t(cur)].name;
        out += '\n';
      }
    }
    out += 'f';
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      append_uint(out, uint64_t(mesh.triangles[t][k]) + 1);
      if (vt || vn) {
        out += '/';
        if (vt) append_uint(out, (mesh.uvs.empty() ? 3 * t + size_t(k) : mesh.triangles[t][k]) + 1);
        if (vn) {
          out += '/';
          append_uint(out, (mesh.normals.empty() ? 3 * t + size_t(k) : mesh.triangles[t][k]) + 1);
        }
      }
    }
    out += '\n';
  });
  return e;
}

}  // namespace geom::detail
