// Draco (.drc) mesh reading and writing through the Draco 1.5 library.
//
// What a .drc written here holds:
//  - POSITION, NORMAL, TEX_COORD (uv, bottom-left origin as in OBJ) and COLOR
//    (float RGBA) attributes, float32, each quantized with the bits of
//    WriteOptions (0 = stored losslessly as float32);
//  - per-triangle material ids as a GENERIC int32 attribute whose attribute
//    metadata has name = "material_id" (-1 = none). Draco's own MATERIAL
//    attribute type exists only in transcoder builds and is not understood by
//    other decoders, hence GENERIC. Draco attributes are per point, so a
//    vertex used by triangles of two materials is encoded as two points; the
//    reader merges points whose other attribute values are shared again;
//  - materials (name, base color, texture uri) and the OBJ material library
//    name in the geometry metadata: "material_count", and per material i a
//    sub-metadata "material_<i>" with "name", "base_color" (4 doubles) and
//    "base_color_texture".
// Draco stores points, not vertices, and reorders points and triangles; the
// reader returns one vertex per group of points that share all their
// NORMAL / TEX_COORD / COLOR / POSITION value indices. So with the edgebreaker
// coder (levels 1-10) the material-seam splits above are undone, but
// non-manifold vertices come back split (Draco's corner table separates
// them); the sequential coder (level 0) gives every point its own values, so
// seam vertices stay split there. Positions are float32 at best.
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <new>
#include <string>
#include <unordered_map>
#include <vector>

#include "internal/formats.h"

namespace geom::detail {
namespace {

constexpr const char* kMaterialAttributeName = "material_id";

// Adds a float attribute with `values` (ncomp floats per value) and the point
// -> value map `value_of_point` (empty = identity).
int add_float_attribute(draco::Mesh* dm, draco::GeometryAttribute::Type type, int ncomp,
                        const std::vector<float>& values, const std::vector<uint32_t>& value_of_point) {
  draco::GeometryAttribute ga;
  ga.Init(type, nullptr, int8_t(ncomp), draco::DT_FLOAT32, false, int64_t(sizeof(float)) * ncomp, 0);
  const size_t nvalues = values.size() / size_t(ncomp);
  const int id = dm->AddAttribute(ga, value_of_point.empty(), uint32_t(nvalues));
  draco::PointAttribute* pa = dm->attribute(id);
  for (size_t i = 0; i < nvalues; ++i)
    pa->SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), &values[i * size_t(ncomp)]);
  if (!value_of_point.empty())
    for (size_t p = 0; p < value_of_point.size(); ++p)
      pa->SetPointMapEntry(draco::PointIndex(uint32_t(p)), draco::AttributeValueIndex(value_of_point[p]));
  return id;
}

Status check_bits(int bits, const char* what) {
  if (bits < 0 || bits > 30)
    return Status(
        Error::kInvalidArgument,
        std::string("Draco ") + what + " quantization bits must be 0 (none) to 30, got " + std::to_string(bits));
  return Status::ok();
}

// Reads `ncomp` components of the value a point maps to, as doubles (Draco
// scales normalized integers to [0, 1]).
bool read_value(const draco::PointAttribute& a, draco::PointIndex p, int ncomp, double* out) {
  return a.ConvertValue<double>(a.mapped_index(p), int8_t(ncomp), out);
}

double integer_type_max(draco::DataType t) {
  switch (t) {
    case draco::DT_INT8: return 127.0;
    case draco::DT_UINT8: return 255.0;
    case draco::DT_INT16: return 32767.0;
    case draco::DT_UINT16: return 65535.0;
    case draco::DT_INT32: return 2147483647.0;
    case draco::DT_UINT32: return 4294967295.0;
    default: return 1.0;
  }
}

struct KeyHash {
  size_t operator()(const std::array<uint32_t, 4>& k) const {
    uint64_t h = 1469598103934665603ull;
    for (uint32_t v : k) h = (h ^ v) * 1099511628211ull;
    return size_t(h);
  }
};

// A Draco triangle mesh from `size` bytes; `what` starts the messages ("Draco", ...).
Result<std::unique_ptr<draco::Mesh>> decode_draco_mesh(const char* data, size_t size, const std::string& what,
                                                       const FileLoc& loc) {
  draco::DecoderBuffer buf;
  buf.Init(data, size);
  auto type = draco::Decoder::GetEncodedGeometryType(&buf);
  if (!type.ok()) return bad_input(what + ": " + type.status().error_msg_string(), loc);
  if (type.value() == draco::POINT_CLOUD)
    return bad_input(what + ": the data holds a point cloud (no faces), not a triangle mesh", loc);
  if (type.value() != draco::TRIANGULAR_MESH) return bad_input(what + ": not a Draco mesh", loc);
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buf);
  if (!decoded.ok()) {
    const std::string why = decoded.status().error_msg_string();
    return bad_input(what + ": " + (why.empty() ? std::string("the mesh cannot be decoded") : why), loc);
  }
  std::unique_ptr<draco::Mesh> dm = std::move(decoded).value();
  if (!dm) return bad_input(what + ": the mesh cannot be decoded", loc);
  return dm;
}

}  // namespace

Result<Mesh> parse_drc(std::string_view bytes, const std::string& path) {
  const FileLoc loc{path};
  try {
    Result<std::unique_ptr<draco::Mesh>> decoded = decode_draco_mesh(bytes.data(), bytes.size(), "Draco", loc);
    if (!decoded) return decoded.status();
    const std::unique_ptr<draco::Mesh> dm = std::move(*decoded);

    const draco::PointAttribute* pos = dm->GetNamedAttribute(draco::GeometryAttribute::POSITION);
    if (!pos) return bad_input("Draco: the mesh has no POSITION attribute", loc);
    if (pos->num_components() < 3) return bad_input("Draco: POSITION has fewer than 3 components", loc);
    const draco::PointAttribute* nrm = dm->GetNamedAttribute(draco::GeometryAttribute::NORMAL);
    const draco::PointAttribute* uv = dm->GetNamedAttribute(draco::GeometryAttribute::TEX_COORD);
    const draco::PointAttribute* col = dm->GetNamedAttribute(draco::GeometryAttribute::COLOR);
    if (nrm && nrm->num_components() < 3) nrm = nullptr;
    if (uv && uv->num_components() < 2) uv = nullptr;
    if (col && (col->num_components() < 3 || col->num_components() > 4)) col = nullptr;
    const draco::PointAttribute* mat = nullptr;
    {
      const int id = dm->GetAttributeIdByMetadataEntry("name", kMaterialAttributeName);
      if (id >= 0) mat = dm->attribute(id);
#ifdef DRACO_TRANSCODER_SUPPORTED
      if (!mat) mat = dm->GetNamedAttribute(draco::GeometryAttribute::MATERIAL);
#endif
      if (mat && mat->num_components() != 1) mat = nullptr;
    }

    Mesh m;
    // Materials from our geometry metadata.
    if (const draco::GeometryMetadata* md = dm->GetMetadata()) {
      int32_t count = 0;
      if (md->GetEntryInt("material_count", &count) && count > 0) {
        if (count > 1 << 20) return bad_input("Draco: implausible material_count in the metadata", loc);
        for (int32_t i = 0; i < count; ++i) {
          Material mm;
          if (const draco::Metadata* sub = md->GetSubMetadata("material_" + std::to_string(i))) {
            sub->GetEntryString("name", &mm.name);
            std::vector<double> c;
            if (sub->GetEntryDoubleArray("base_color", &c) && c.size() == 4)
              for (int k = 0; k < 4; ++k) mm.base_color[size_t(k)] = float(c[size_t(k)]);
            sub->GetEntryString("base_color_texture", &mm.base_color_texture);
          }
          m.materials.push_back(std::move(mm));
        }
      }
      md->GetEntryString("material_library", &m.material_library);
    }

    // Points become vertices; points that differ only in attributes we do not
    // carry (the material id among them) are one vertex again.
    const uint32_t np = dm->num_points();
    std::vector<uint32_t> vertex_of_point(np);
    std::unordered_map<std::array<uint32_t, 4>, uint32_t, KeyHash> vertex_of_key;
    const uint32_t kNone = std::numeric_limits<uint32_t>::max();
    for (uint32_t p = 0; p < np; ++p) {
      const draco::PointIndex pi(p);
      const std::array<uint32_t, 4> key{pos->mapped_index(pi).value(), nrm ? nrm->mapped_index(pi).value() : kNone,
                                        uv ? uv->mapped_index(pi).value() : kNone,
                                        col ? col->mapped_index(pi).value() : kNone};
      auto [it, fresh] = vertex_of_key.try_emplace(key, uint32_t(m.positions.size()));
      vertex_of_point[p] = it->second;
      if (!fresh) continue;
      double v[4] = {0, 0, 0, 1};
      if (!read_value(*pos, pi, 3, v))
        return bad_input("Draco: cannot read POSITION of point " + std::to_string(p), loc);
      m.positions.push_back({v[0], v[1], v[2]});
      if (nrm) {
        if (!read_value(*nrm, pi, 3, v))
          return bad_input("Draco: cannot read NORMAL of point " + std::to_string(p), loc);
        m.normals.push_back({v[0], v[1], v[2]});
      }
      if (uv) {
        if (!read_value(*uv, pi, 2, v))
          return bad_input("Draco: cannot read TEX_COORD of point " + std::to_string(p), loc);
        m.uvs.push_back({v[0], v[1]});
      }
      if (col) {
        v[3] = 1;
        const int nc = col->num_components();
        if (!read_value(*col, pi, nc, v))
          return bad_input("Draco: cannot read COLOR of point " + std::to_string(p), loc);
        if (col->data_type() != draco::DT_FLOAT32 && col->data_type() != draco::DT_FLOAT64 && !col->normalized())
          for (int k = 0; k < nc; ++k) v[k] /= integer_type_max(col->data_type());
        m.colors.push_back({float(v[0]), float(v[1]), float(v[2]), nc == 4 ? float(v[3]) : 1.f});
      }
    }

    const uint32_t nf = dm->num_faces();
    m.triangles.reserve(nf);
    if (mat) m.triangle_materials.reserve(nf);
    int32_t max_material = -1;
    for (uint32_t f = 0; f < nf; ++f) {
      const draco::Mesh::Face& face = dm->face(draco::FaceIndex(f));
      Tri t;
      for (int k = 0; k < 3; ++k) {
        const uint32_t p = face[k].value();
        if (p >= np) return bad_input("Draco: face " + std::to_string(f) + " uses a point out of range", loc);
        t[size_t(k)] = vertex_of_point[p];
      }
      m.triangles.push_back(t);
      if (mat) {
        double id = -1;
        if (!mat->ConvertValue<double>(mat->mapped_index(face[0]), 1, &id) || !std::isfinite(id) || id < -1 ||
            id > double(1 << 30))
          return bad_input("Draco: face " + std::to_string(f) + " has an invalid material id", loc);
        m.triangle_materials.push_back(int32_t(id));
        max_material = std::max(max_material, int32_t(id));
      }
    }
    if (max_material >= int32_t(m.materials.size())) {
      // Ids without our metadata (another writer): unnamed default materials.
      if (max_material > 1 << 20) return bad_input("Draco: implausible material id", loc);
      while (int32_t(m.materials.size()) <= max_material)
        m.materials.push_back(Material{"material_" + std::to_string(m.materials.size()), {1.f, 1.f, 1.f, 1.f}, ""});
    }
    return m;
  } catch (const std::bad_alloc&) {
    return Status(Error::kResourceLimit, "Draco: out of memory while decoding", loc);
  } catch (const std::exception& e) {
    return bad_input(std::string("Draco: ") + e.what(), loc);
  }
}

Result<DracoPrimitive> decode_draco_primitive(const unsigned char* data, size_t size,
                                              const std::map<std::string, int>& ids, const FileLoc& loc) {
  try {
    Result<std::unique_ptr<draco::Mesh>> decoded =
        decode_draco_mesh(reinterpret_cast<const char*>(data), size, "glTF Draco primitive", loc);
    if (!decoded) return decoded.status();
    const std::unique_ptr<draco::Mesh> dm = std::move(*decoded);
    DracoPrimitive out;
    out.points = dm->num_points();
    for (const auto& [name, id] : ids) {
      const draco::PointAttribute* a = dm->GetAttributeByUniqueId(uint32_t(id));
      if (!a)
        return bad_input("glTF Draco primitive: attribute " + name + " has unique id " + std::to_string(id) +
                             ", which the Draco data does not hold",
                         loc);
      DracoPrimitive::Attribute& dst = out.attributes[name];
      dst.components = a->num_components();
      dst.values.resize(size_t(out.points) * size_t(dst.components));
      const bool integer = a->data_type() != draco::DT_FLOAT32 && a->data_type() != draco::DT_FLOAT64;
      const double scale = integer && a->normalized() ? 1.0 / integer_type_max(a->data_type()) : 1.0;
      for (uint32_t p = 0; p < out.points; ++p) {
        double* v = dst.values.data() + size_t(p) * size_t(dst.components);
        if (!read_value(*a, draco::PointIndex(p), dst.components, v))
          return bad_input("glTF Draco primitive: cannot read " + name + " of point " + std::to_string(p), loc);
        // Signed normalized integers: the most negative value clamps to -1, as glTF defines.
        for (int c = 0; c < dst.components; ++c) v[c] = scale != 1.0 ? std::max(v[c] * scale, -1.0) : v[c];
      }
    }
    out.indices.reserve(size_t(dm->num_faces()) * 3);
    for (uint32_t f = 0; f < dm->num_faces(); ++f)
      for (const draco::PointIndex& p : dm->face(draco::FaceIndex(f))) out.indices.push_back(p.value());
    return out;
  } catch (const std::bad_alloc&) {
    return Status(Error::kResourceLimit, "out of memory while decoding a glTF Draco primitive", loc);
  }
}

Result<Encoded> encode_drc(const Mesh& in, const WriteOptions& o) { return encode_drc(in, o, nullptr); }

Result<Encoded> encode_drc(const Mesh& in, const WriteOptions& o, std::map<std::string, int>* gltf_ids) {
  if (o.draco_level < 0 || o.draco_level > 10)
    return Status(Error::kInvalidArgument,
                  "Draco compression level must be 0 to 10, got " + std::to_string(o.draco_level));
  VISCELL_RETURN_IF_ERROR(check_bits(o.draco_position_bits, "position"));
  VISCELL_RETURN_IF_ERROR(check_bits(o.draco_normal_bits, "normal"));
  VISCELL_RETURN_IF_ERROR(check_bits(o.draco_uv_bits, "uv"));
  VISCELL_RETURN_IF_ERROR(check_bits(o.draco_color_bits, "color"));
  if (o.draco_normal_bits == 1)
    return Status(Error::kInvalidArgument, "Draco normal quantization needs at least 2 bits");
  try {
    Mesh split;
    const Mesh& m = per_vertex_view(in, split);
    const size_t nv = m.positions.size(), nt = m.triangles.size();
    if (nt == 0) return Status(Error::kInvalidArgument, "Draco cannot store a mesh without triangles");
    if (nv >= std::numeric_limits<uint32_t>::max() || nt >= std::numeric_limits<uint32_t>::max() / 3)
      return Status(Error::kResourceLimit, "Draco: too many vertices or triangles");
    VISCELL_RETURN_IF_ERROR(check_float32_positions(m, "Draco stores"));

    // Points: the vertices, split where triangles of different materials
    // share one (Draco attributes are per point).
    const bool with_mat = !m.triangle_materials.empty();
    std::vector<uint32_t> vertex_of_point, point_material;
    std::vector<Tri> faces(m.triangles);
    if (with_mat) {
      std::unordered_map<uint64_t, uint32_t> point_of;
      for (size_t t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) {
          const uint32_t v = m.triangles[t][size_t(k)];
          const int32_t mat = m.triangle_materials[t];
          const uint64_t key = uint64_t(v) << 32 | uint32_t(mat + 1);
          auto [it, fresh] = point_of.try_emplace(key, uint32_t(vertex_of_point.size()));
          if (fresh) {
            vertex_of_point.push_back(v);
            point_material.push_back(uint32_t(mat + 1));
          }
          faces[t][size_t(k)] = it->second;
        }
    }
    const size_t np = with_mat ? vertex_of_point.size() : nv;

    draco::Mesh dm;
    dm.set_num_points(uint32_t(np));
    dm.SetNumFaces(nt);
    for (size_t t = 0; t < nt; ++t) {
      draco::Mesh::Face f;
      for (int k = 0; k < 3; ++k) f[size_t(k)] = draco::PointIndex(faces[t][size_t(k)]);
      dm.SetFace(draco::FaceIndex(uint32_t(t)), f);
    }

    // Geometry metadata (materials) before attribute metadata, which lives in it.
    auto md = std::make_unique<draco::GeometryMetadata>();
    if (!m.materials.empty()) {
      md->AddEntryInt("material_count", int32_t(m.materials.size()));
      for (size_t i = 0; i < m.materials.size(); ++i) {
        const Material& mat = m.materials[i];
        auto sub = std::make_unique<draco::Metadata>();
        // Empty strings cannot be read back from Draco metadata: omit them.
        if (!mat.name.empty()) sub->AddEntryString("name", mat.name);
        sub->AddEntryDoubleArray("base_color",
                                 {mat.base_color[0], mat.base_color[1], mat.base_color[2], mat.base_color[3]});
        if (!mat.base_color_texture.empty()) sub->AddEntryString("base_color_texture", mat.base_color_texture);
        md->AddSubMetadata("material_" + std::to_string(i), std::move(sub));
      }
    }
    if (!m.material_library.empty()) md->AddEntryString("material_library", m.material_library);
    dm.AddMetadata(std::move(md));

    std::vector<float> values;
    values.reserve(nv * 3);
    for (const Vec3d& p : m.positions)
      for (double c : p) values.push_back(float(c));
    auto record = [&](const char* name, int id) {
      if (gltf_ids) (*gltf_ids)[name] = int(dm.attribute(id)->unique_id());
    };
    record("POSITION", add_float_attribute(&dm, draco::GeometryAttribute::POSITION, 3, values, vertex_of_point));
    if (!m.normals.empty()) {
      values.clear();
      for (const Vec3d& n : m.normals)
        for (double c : n) values.push_back(float(c));
      record("NORMAL", add_float_attribute(&dm, draco::GeometryAttribute::NORMAL, 3, values, vertex_of_point));
    }
    if (!m.uvs.empty()) {
      values.clear();
      for (const Vec2d& uv : m.uvs)
        for (double c : uv) values.push_back(float(c));
      record("TEXCOORD_0", add_float_attribute(&dm, draco::GeometryAttribute::TEX_COORD, 2, values, vertex_of_point));
    }
    if (!m.colors.empty()) {
      values.clear();
      for (const Vec4f& c : m.colors) values.insert(values.end(), c.begin(), c.end());
      record("COLOR_0", add_float_attribute(&dm, draco::GeometryAttribute::COLOR, 4, values, vertex_of_point));
    }
    if (with_mat) {
      draco::GeometryAttribute ga;
      ga.Init(draco::GeometryAttribute::GENERIC, nullptr, 1, draco::DT_INT32, false, sizeof(int32_t), 0);
      const int id = dm.AddAttribute(ga, false, uint32_t(m.materials.size() + 1));
      draco::PointAttribute* pa = dm.attribute(id);
      for (size_t i = 0; i <= m.materials.size(); ++i) {
        const int32_t v = int32_t(i) - 1;  // value index i holds material i - 1
        pa->SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), &v);
      }
      for (size_t p = 0; p < np; ++p)
        pa->SetPointMapEntry(draco::PointIndex(uint32_t(p)), draco::AttributeValueIndex(point_material[p]));
      auto am = std::make_unique<draco::AttributeMetadata>();
      am->AddEntryString("name", kMaterialAttributeName);
      dm.AddAttributeMetadata(id, std::move(am));
    }

    draco::Encoder enc;
    const int speed = 10 - o.draco_level;
    enc.SetSpeedOptions(speed, speed);
    // 0 bits: no quantization call, the attribute stays lossless float32.
    if (o.draco_position_bits > 0)
      enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, o.draco_position_bits);
    if (o.draco_normal_bits > 0) enc.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, o.draco_normal_bits);
    if (o.draco_uv_bits > 0) enc.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, o.draco_uv_bits);
    if (o.draco_color_bits > 0) enc.SetAttributeQuantization(draco::GeometryAttribute::COLOR, o.draco_color_bits);
    draco::EncoderBuffer out;
    const draco::Status st = enc.EncodeMeshToBuffer(dm, &out);
    if (!st.ok()) return Status(Error::kInternal, "Draco encoder: " + st.error_msg_string());
    Encoded e;
    e.bytes.assign(out.data(), out.size());
    return e;
  } catch (const std::bad_alloc&) {
    return Status(Error::kResourceLimit, "Draco: out of memory while encoding");
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("Draco encoder: ") + e.what());
  }
}

}  // namespace geom::detail
