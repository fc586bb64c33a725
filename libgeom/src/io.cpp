// Format dispatch, validation and atomic writing for mesh files. The
// per-format parsers and encoders live in io_<format>.cpp.
#include "geom/io.h"

#include <cmath>
#include <filesystem>
#include <limits>

#include "geom/file_util.h"
#include "internal/formats.h"

namespace geom {

std::string mesh_format_list() {
  std::string s;
  for (const auto& f : kMeshFormatNames) s += (s.empty() ? "" : " ") + std::string(f.name);
  return s;
}

MeshFormat format_from_path(const std::string& path) {
  std::string ext = lower_extension(path);
  // NAME.ply.gz: read_file decompresses it; the format is the one before ".gz".
  if (ext == "gz") ext = lower_extension(path.substr(0, path.size() - 3));
  auto f = parse_mesh_format(ext);
  return f ? *f : MeshFormat::kAuto;
}

namespace detail {
Status validate_mesh(const Mesh& m, const std::string& path) {
  const FileLoc loc{path};
  for (size_t i = 0; i < m.positions.size(); ++i)
    for (double c : m.positions[i])
      if (!std::isfinite(c)) return bad_input("vertex " + std::to_string(i) + " has a non-finite coordinate", loc);
  const size_t nv = m.positions.size(), nt = m.triangles.size();
  for (size_t t = 0; t < nt; ++t)
    for (uint32_t v : m.triangles[t])
      if (v >= nv)
        return bad_input("triangle " + std::to_string(t) + " uses vertex " + std::to_string(v) + " but there are " +
                             std::to_string(nv) + " vertices",
                         loc);
  auto sized = [&](size_t got, size_t want, const char* what) -> Status {
    if (got != 0 && got != want) return Status(Error::kInternal, std::string(what) + " array has the wrong size", loc);
    return Status::ok();
  };
  VISCELL_RETURN_IF_ERROR(sized(m.normals.size(), nv, "normal"));
  VISCELL_RETURN_IF_ERROR(sized(m.uvs.size(), nv, "uv"));
  VISCELL_RETURN_IF_ERROR(sized(m.colors.size(), nv, "color"));
  VISCELL_RETURN_IF_ERROR(sized(m.corner_normals.size(), 3 * nt, "corner normal"));
  VISCELL_RETURN_IF_ERROR(sized(m.corner_uvs.size(), 3 * nt, "corner uv"));
  VISCELL_RETURN_IF_ERROR(sized(m.triangle_materials.size(), nt, "material id"));
  for (int32_t id : m.triangle_materials)
    if (id < -1 || id >= int32_t(m.materials.size())) return Status(Error::kInternal, "material id out of range", loc);
  return Status::ok();
}

Status check_float32_positions(const Mesh& m, const char* why) {
  for (size_t i = 0; i < m.positions.size(); ++i)
    for (double c : m.positions[i])
      if (!std::isfinite(c) || std::fabs(c) > double(std::numeric_limits<float>::max()))
        return Status(Error::kInvalidArgument,
                      "vertex " + std::to_string(i) + " does not fit in float32, which " + why);
  return Status::ok();
}
}  // namespace detail

Result<Mesh> parse_mesh(std::string_view bytes, const std::string& path, const ReadOptions& o) {
  MeshFormat f = o.format == MeshFormat::kAuto ? format_from_path(path) : o.format;
  Result<Mesh> r =
      Status(Error::kUnsupported,
             "unknown mesh format: none was given and the extension is none of " + mesh_format_list(), FileLoc{path});
  std::vector<Warning> warnings;
  switch (f) {
    case MeshFormat::kObj: r = detail::parse_obj(bytes, path, warnings); break;
    case MeshFormat::kPly: r = detail::parse_ply(bytes, path, warnings); break;
    case MeshFormat::kOff: r = detail::parse_off(bytes, path); break;
    case MeshFormat::kStl: r = detail::parse_stl(bytes, path, warnings); break;
    case MeshFormat::kGltf: r = detail::parse_gltf(bytes, path, false); break;
    case MeshFormat::kGlb: r = detail::parse_gltf(bytes, path, true); break;
    case MeshFormat::kDrc: r = detail::parse_drc(bytes, path); break;
    case MeshFormat::kAuto: break;
  }
  if (!r) return r;
  VISCELL_RETURN_IF_ERROR(detail::validate_mesh(*r, path));
  if (!o.allow_empty && r->triangles.empty()) return bad_input("the mesh has no triangle", FileLoc{path});
  if (o.warnings) o.warnings->insert(o.warnings->end(), warnings.begin(), warnings.end());
  return r;
}

Result<Mesh> read_mesh(const std::string& path, const ReadOptions& o) {
  if (path == "-" && o.format == MeshFormat::kAuto)
    return Status(Error::kInvalidArgument, "reading standard input needs a mesh format (it has no extension)");
  Result<FileBytes> bytes = map_file(path, o.max_file_bytes);
  if (!bytes) return bytes.status();
  return parse_mesh(bytes->view(), path == "-" ? std::string("<stdin>") : path, o);
}

Status write_mesh(const std::string& path, const Mesh& mesh, const WriteOptions& o) {
  MeshFormat f = o.format == MeshFormat::kAuto ? format_from_path(path) : o.format;
  VISCELL_RETURN_IF_ERROR(detail::validate_mesh(mesh, path));
  Result<detail::Encoded> enc = Status(Error::kUnsupported, "unknown output format", FileLoc{path});
  switch (f) {
    case MeshFormat::kObj: enc = detail::encode_obj(mesh, path, o); break;
    case MeshFormat::kPly: enc = detail::encode_ply(mesh, o); break;
    case MeshFormat::kOff: enc = detail::encode_off(mesh, o); break;
    case MeshFormat::kStl: enc = detail::encode_stl(mesh, o); break;
    case MeshFormat::kGltf: enc = detail::encode_gltf(mesh, false, o); break;
    case MeshFormat::kGlb: enc = detail::encode_gltf(mesh, true, o); break;
    case MeshFormat::kDrc: enc = detail::encode_drc(mesh, o); break;
    case MeshFormat::kAuto: break;
  }
  if (!enc) {
    Status s = enc.status();
    return s.loc() ? s : Status(s.error(), s.message(), FileLoc{path});
  }
  if (!enc->sidecar_name.empty()) {
    std::filesystem::path side = std::filesystem::path(path).parent_path() / enc->sidecar_name;
    VISCELL_RETURN_IF_ERROR(write_file_atomic(side.string(), enc->sidecar_bytes));
  }
  if (!enc->stream_rest && enc->tail.empty()) return write_file_atomic(path, enc->bytes);
  Result<AtomicWriter> w = AtomicWriter::open(path);
  if (!w) return w.status();
  VISCELL_RETURN_IF_ERROR(w->write(enc->bytes));
  VISCELL_RETURN_IF_ERROR(w->write(enc->tail));
  if (enc->stream_rest) VISCELL_RETURN_IF_ERROR(enc->stream_rest(*w));
  return w->commit();
}

}  // namespace geom
