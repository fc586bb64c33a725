#pragma once
/// Mesh reading and writing.
///
/// Formats (chosen from the extension, or `format` to override):
///   obj (+mtl), ply (ascii / binary little and big endian), off, stl (ascii /
///   binary), gltf / glb (glTF 2.0, through tinygltf), drc (Draco).
/// Reading triangulates polygons (fan when convex, ear clipping otherwise).
/// Errors name the file and the line (text formats) or byte offset (binary)
/// of the problem. Counts in headers are checked against the bytes actually
/// present before anything is allocated. NaN/Inf coordinates, out-of-range
/// indices, faces with fewer than 3 vertices and empty meshes are errors.
/// Writing is atomic: a temporary file in the target folder, then a rename;
/// on failure nothing is left behind. Writing never overwrites an input the
/// caller names in `WriteOptions::protected_paths`.

#include <string>
#include <vector>

#include "geom/enum_names.h"
#include "geom/mesh.h"
#include "geom/status.h"

namespace geom {

enum class MeshFormat { kAuto, kObj, kPly, kOff, kStl, kGltf, kGlb, kDrc };
/// The mesh formats, named as their file extensions (kAuto is not a format).
inline constexpr EnumName<MeshFormat> kMeshFormatNames[] = {
    {MeshFormat::kObj, "obj"},   {MeshFormat::kPly, "ply"}, {MeshFormat::kOff, "off"}, {MeshFormat::kStl, "stl"},
    {MeshFormat::kGltf, "gltf"}, {MeshFormat::kGlb, "glb"}, {MeshFormat::kDrc, "drc"}};
/// A format name ("obj", "glb", ...); kInvalidArgument listing them otherwise.
inline Result<MeshFormat> parse_mesh_format(std::string_view name) {
  return parse_enum(kMeshFormatNames, name, "mesh format");
}
/// "obj", "ply", ... ; kAuto -> "auto".
inline const char* to_string(MeshFormat f) { return f == MeshFormat::kAuto ? "auto" : enum_name(kMeshFormatNames, f); }
/// "obj ply off stl gltf glb drc", for messages and help.
std::string mesh_format_list();
/// Format from a path's extension (case-insensitive); kAuto when unknown.
MeshFormat format_from_path(const std::string& path);

struct ReadOptions {
  MeshFormat format = MeshFormat::kAuto;  ///< kAuto: from the extension
  bool allow_empty = false;               ///< accept a mesh with no triangle
  /// Largest file accepted, in bytes (guards reading into memory).
  uint64_t max_file_bytes = uint64_t(16) << 30;
  /// Where readers report what they tolerated (a CR-only PLY header, trailing
  /// bytes after a binary STL, a material no MTL defines, ...); may be null.
  std::vector<Warning>* warnings = nullptr;
};

struct WriteOptions {
  MeshFormat format = MeshFormat::kAuto;
  bool binary = true;            ///< PLY and STL: binary (true) or ASCII
  int draco_level = 7;           ///< Draco compression level 0..10 (speed = 10 - level)
  int draco_position_bits = 14;  ///< quantization bits, 0 = lossless floats
  int draco_normal_bits = 10;
  int draco_uv_bits = 12;
  int draco_color_bits = 8;
  /// glTF / GLB: compress every primitive with KHR_draco_mesh_compression (the
  /// draco_* options above), as asset pipelines ship glTF.
  bool gltf_draco = false;
  /// Significant digits of positions in the text formats (OBJ, OFF, ascii PLY
  /// and STL; in OBJ and OFF of normals and uvs too), as printf's %g; <= 0 or
  /// >= 17 writes the shortest text that reads back as the exact double.
  int precision = 17;
};

/// Reads a mesh from `path` ("-" reads standard input; then `format` is required).
Result<Mesh> read_mesh(const std::string& path, const ReadOptions& options = {});

/// Parses a mesh from bytes already in memory; `path` is used for messages
/// and to resolve relative references (MTL files, glTF buffers).
Result<Mesh> parse_mesh(std::string_view bytes, const std::string& path, const ReadOptions& options);

/// Writes `mesh` to `path` atomically. OBJ writes a sibling `.mtl` when the
/// mesh has materials.
Status write_mesh(const std::string& path, const Mesh& mesh, const WriteOptions& options = {});

}  // namespace geom
