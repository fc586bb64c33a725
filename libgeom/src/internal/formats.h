#pragma once
// One parser and one encoder per mesh format; io.cpp dispatches on the format
// and does the file handling. Parsers get the whole file in memory, so byte
// offsets in messages are exact and header counts can be checked against the
// bytes present before allocating.

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "geom/file_util.h"
#include "geom/io.h"
#include "geom/mesh.h"
#include "geom/status.h"

namespace geom::detail {

Result<Mesh> parse_obj(std::string_view bytes, const std::string& path, std::vector<Warning>& warnings);
/// An ascii body is read on threads, in chunks of about `ascii_chunk_bytes`,
/// where its layout allows (0: the record-by-record reader, the reference the
/// tests compare with); `read_in_parallel` says whether it was.
Result<Mesh> parse_ply(std::string_view bytes, const std::string& path, std::vector<Warning>& warnings,
                       size_t ascii_chunk_bytes = size_t(1) << 20, bool* read_in_parallel = nullptr);
/// A plain OFF body (no comment, triangles only) is read on threads in chunks of about
/// `chunk_bytes` (0: the line-by-line reader, the reference the tests compare with);
/// `read_in_parallel` says whether it was.
Result<Mesh> parse_off(std::string_view bytes, const std::string& path, size_t chunk_bytes = size_t(1) << 20,
                       bool* read_in_parallel = nullptr);
/// The body of a plain OFF (keyword "OFF") from byte `body` on: true when it was read into `m`
/// (positions and triangles); false leaves `m` empty for the line reader (io_off_fast.cpp).
bool parse_off_body_fast(std::string_view bytes, size_t body, int64_t nv, int64_t nf, Mesh& m, size_t chunk_bytes);
Result<Mesh> parse_stl(std::string_view bytes, const std::string& path, std::vector<Warning>& warnings);
Result<Mesh> parse_gltf(std::string_view bytes, const std::string& path, bool binary);
/// "%20" and the like decoded, as glTF uris are percent-encoded.
std::string uri_decode(const std::string& s);
/// EXT_meshopt_compression: when a bufferView of the asset (`binary`: a GLB) is compressed, `*glb`
/// becomes the same asset as a GLB with one buffer holding every bufferView decoded (meshoptimizer's
/// decoders and filters) and `*changed` is set; external buffers are read from `base_dir`
/// (io_gltf_meshopt.cpp). Errors: kBadInput naming `loc`.
Status decode_meshopt_gltf(std::string_view bytes, bool binary, const std::string& base_dir, const FileLoc& loc,
                           std::string* glb, bool* changed);
Result<Mesh> parse_drc(std::string_view bytes, const std::string& path);

/// A KHR_draco_mesh_compression primitive decoded: per glTF attribute name
/// (POSITION, NORMAL, TEXCOORD_0, COLOR_0, ...) the value of every point as
/// `components` doubles each (normalized integers mapped to [0, 1] or [-1, 1]),
/// and the faces as point indices, 3 per triangle.
struct DracoPrimitive {
  struct Attribute {
    int components = 0;
    std::vector<double> values;
  };
  uint32_t points = 0;
  std::map<std::string, Attribute> attributes;
  std::vector<uint32_t> indices;
};
/// Decodes `size` bytes at `data`; `ids` maps glTF attribute names to the
/// Draco unique ids the extension gives. Errors: kBadInput naming `loc`.
Result<DracoPrimitive> decode_draco_primitive(const unsigned char* data, size_t size,
                                              const std::map<std::string, int>& ids, const FileLoc& loc);

/// An encoded file plus, for OBJ, the sibling MTL (empty when none).
struct Encoded {
  std::string bytes;
  std::string sidecar_name;  ///< file name next to the output (e.g. "x.mtl")
  std::string sidecar_bytes;
  /// Bytes of the file after `bytes` (a GLB's BIN chunk), kept apart so that they are not copied.
  std::string tail;
  /// When set, the rest of the file after `bytes` and `tail`, streamed in chunks (binary records: no whole-file
  /// buffer). It refers to the mesh given to the encoder: write_mesh calls it at once.
  std::function<Status(AtomicWriter&)> stream_rest;
};

/// An Encoded that is just `bytes`.
inline Encoded encoded_bytes(std::string bytes) {
  Encoded e;
  e.bytes = std::move(bytes);
  return e;
}

/// `path` is the destination (OBJ derives its MTL name from it).
Result<Encoded> encode_obj(const Mesh& mesh, const std::string& path, const WriteOptions& o);
Result<Encoded> encode_ply(const Mesh& mesh, const WriteOptions& o);
Result<Encoded> encode_off(const Mesh& mesh, const WriteOptions& o);
Result<Encoded> encode_stl(const Mesh& mesh, const WriteOptions& o);
Result<Encoded> encode_gltf(const Mesh& mesh, bool binary, const WriteOptions& o);
Result<Encoded> encode_drc(const Mesh& mesh, const WriteOptions& o);
/// encode_drc, also giving the Draco unique id of each attribute under its glTF
/// name (POSITION, NORMAL, TEXCOORD_0, COLOR_0), for KHR_draco_mesh_compression.
Result<Encoded> encode_drc(const Mesh& mesh, const WriteOptions& o, std::map<std::string, int>* gltf_ids);

/// Checks what every parser must guarantee of its result: finite positions,
/// indices in range, attribute arrays of the right sizes, material ids in
/// range. `loc` names the file for the message.
Status validate_mesh(const Mesh& mesh, const std::string& path);

/// kInvalidArgument "vertex <i> does not fit in float32, which <why>" for the
/// first position that is not a finite float32; for the float32 encoders.
Status check_float32_positions(const Mesh& mesh, const char* why);

}  // namespace geom::detail
