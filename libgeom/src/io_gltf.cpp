// glTF 2.0 (.gltf / .glb) mesh reading through tinygltf and single-file writing.
//
// Reading flattens the default scene: every node's mesh is transformed to
// world space (positions by the node's global matrix, normals by its inverse
// transpose, winding reversed where the determinant is negative, as the glTF
// spec defines) and all triangle primitives are merged into one geom::Mesh.
// Images are never decoded or even read: only their uri is kept as the
// material's texture reference.
//
// Writing produces one buffer (a base64 data URI in .gltf, the BIN chunk in
// .glb) with float32 vertex attributes shared by one uint32-indexed primitive
// per material. glTF has no double precision: positions are rounded to
// float32 (relative error up to 2^-24, so a scene far from the origin loses
// detail, e.g. ~0.5 mm at 10 km).
//
// Texture coordinates: glTF puts the uv origin at the image's top-left corner,
// OBJ / PLY / Draco at the bottom-left; geom::Mesh uses the latter, so v is
// flipped (v' = 1 - v) on reading and on writing.
#include <tiny_gltf.h>

#if __has_include(<dlfcn.h>)
#include <dlfcn.h>
#define VISCELL_HAVE_DLADDR 1
#endif

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <new>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "internal/formats.h"
#include "internal/record_encode.h"

namespace geom::detail {
namespace {

using Mat4 = std::array<double, 16>;  // column-major, as glTF stores it

constexpr Mat4 kIdentity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

Mat4 mul(const Mat4& a, const Mat4& b) {
  Mat4 r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[k * 4 + row] * b[c * 4 + k];
      r[c * 4 + row] = s;
    }
  return r;
}

// The node's local matrix: `matrix` when given, else T * R * S.
Mat4 local_matrix(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    Mat4 m;
    std::copy(n.matrix.begin(), n.matrix.end(), m.begin());
    return m;
  }
  Mat4 t = kIdentity, r = kIdentity, s = kIdentity;
  if (n.translation.size() == 3)
    for (int i = 0; i < 3; ++i) t[12 + i] = n.translation[i];
  if (n.rotation.size() == 4) {
    const double x = n.rotation[0], y = n.rotation[1], z = n.rotation[2], w = n.rotation[3];
    // Column-major rotation matrix of the unit quaternion (x, y, z, w).
    r = {1 - 2 * (y * y + z * z),
         2 * (x * y + z * w),
         2 * (x * z - y * w),
         0,
         2 * (x * y - z * w),
         1 - 2 * (x * x + z * z),
         2 * (y * z + x * w),
         0,
         2 * (x * z + y * w),
         2 * (y * z - x * w),
         1 - 2 * (x * x + y * y),
         0,
         0,
         0,
         0,
         1};
  }
  if (n.scale.size() == 3)
    for (int i = 0; i < 3; ++i) s[i * 5] = n.scale[i];
  return mul(t, mul(r, s));
}

double det3(const Mat4& m) {
  auto a = [&](int row, int col) { return m[col * 4 + row]; };
  return a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) - a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0)) +
         a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
}

// Cofactor matrix of the upper 3x3 (row-major 3x3 result): equals
// det * inverse-transpose, so it maps normals correctly up to the sign of det
// and stays defined for singular transforms.
std::array<double, 9> cofactor3(const Mat4& m) {
  auto a = [&](int row, int col) { return m[col * 4 + row]; };
  std::array<double, 9> c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      c[i * 3 + j] = a(i1, j1) * a(i2, j2) - a(i1, j2) * a(i2, j1);
    }
  return c;
}

std::string join_lines(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  std::string out;
  for (char ch : s) {
    if (ch == '\r') continue;
    if (ch == '\n') out += "; ";
    else out += ch;
  }
  return out;
}

bool is_image_path(const std::string& p) {
  std::string ext = std::filesystem::path(p).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  static const char* const kImage[] = {".png", ".jpg", ".jpeg", ".ktx", ".ktx2", ".webp", ".dds", ".basis",
                                       ".gif", ".bmp", ".tga",  ".hdr", ".exr",  ".tif",  ".tiff"};
  for (const char* e : kImage)
    if (ext == e) return true;
  return false;
}

// Image files are reported missing so tinygltf keeps their uri without
// reading them (buffers, which must be read, are never image files).
bool file_exists_skipping_images(const std::string& abs_filename, void* user) {
  if (is_image_path(abs_filename)) return false;
  return tinygltf::FileExists(abs_filename, user);
}

std::string expand_nothing(const std::string& p, void*) { return p; }

// Keeps the uri (set by tinygltf before the call); never decodes pixels.
bool keep_image_uri(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                    void*) {
  return true;
}

}  // namespace

std::string uri_decode(const std::string& s) {
  auto hex_value = [](char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      const int h = hex_value(s[i + 1]), l = hex_value(s[i + 2]);
      if (h >= 0 && l >= 0) {
        out += char(h * 16 + l);
        i += 2;
        continue;
      }
    }
    out += s[i];
  }
  return out;
}

namespace {

std::string uri_encode(const std::string& s) {
  static const char* const kHex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
      out += char(c);
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

// ---------------------------------------------------------------- reading

class Reader {
 public:
  Reader(const tinygltf::Model& model, const std::string& path) : model_(model), loc_{path} {}

  Result<Mesh> run();

 private:
  struct Block {  // the vertices one primitive's attribute accessors produced
    uint32_t base = 0;
    uint32_t count = 0;
  };

  Status fail(const std::string& msg) const { return bad_input("glTF: " + msg, loc_); }

  // Reads accessor `index` (used as `what`) into `out` as count x ncomp
  // doubles, with every range checked. `ncomp` is the accessor's component
  // count; `allowed_ncomp` is a bitmask of acceptable counts (bit n = n).
  Status read_accessor(int index, const std::string& what, unsigned allowed_ncomp, bool allow_int,
                       std::vector<double>* out, int* ncomp, size_t* count) const;
  Status view_range(int view, const std::string& what, const unsigned char** data, size_t* size, size_t* stride) const;
  Status add_node_mesh(int node, const Mat4& world);
  Status add_primitive(int node, int mesh, int prim_index, const Mat4& world, double det,
                       const std::array<double, 9>& cof);
  // The KHR_texture_transform of a material's base colour texture as the 2x3 matrix of the extension
  // (translation * rotation * scale), or none when it has none: gltfpack dequantizes uvs with it.
  std::optional<std::array<double, 6>> uv_transform(int material) const;
  Status read_block(int mesh, int prim_index, const tinygltf::Primitive& prim, const Mat4& world, double det,
                    const std::array<double, 9>& cof, Block* block);
  // A KHR_draco_mesh_compression primitive: its vertices appended (as read_block) and its indices.
  Status read_draco(const std::string& where, const tinygltf::Value& ext, const Mat4& world, double det,
                    const std::array<double, 9>& cof, Block* block, std::vector<uint32_t>* idx);
  // Appends n vertices: positions (3 per vertex) and optional normals (3), uvs (2), colours
  // (color_nc per vertex), transformed by the node's matrix.
  Status append_vertices(size_t n, const std::vector<double>& pos, const std::vector<double>* nrm,
                         const std::vector<double>* uv, const std::vector<double>* col, int color_nc, const Mat4& world,
                         double det, const std::array<double, 9>& cof, Block* block);

  const tinygltf::Model& model_;
  FileLoc loc_;
  Mesh mesh_;
  bool any_material_ = false;
  // (node, POSITION, NORMAL, TEXCOORD_0, COLOR_0, material when it transforms its uvs, else -1)
  std::map<std::tuple<int, int, int, int, int, int>, Block> blocks_;
};

Status Reader::view_range(int view, const std::string& what, const unsigned char** data, size_t* size,
                          size_t* stride) const {
  if (view < 0 || size_t(view) >= model_.bufferViews.size())
    return fail(what + " refers to bufferView " + std::to_string(view) + ", which does not exist");
  const tinygltf::BufferView& bv = model_.bufferViews[size_t(view)];
  if (bv.buffer < 0 || size_t(bv.buffer) >= model_.buffers.size())
    return fail("bufferView " + std::to_string(view) + " refers to buffer " + std::to_string(bv.buffer) +
                ", which does not exist");
  const std::vector<unsigned char>& buf = model_.buffers[size_t(bv.buffer)].data;
  if (bv.byteOffset > buf.size() || bv.byteLength > buf.size() - bv.byteOffset)
    return fail("bufferView " + std::to_string(view) + " (bytes " + std::to_string(bv.byteOffset) + " + " +
                std::to_string(bv.byteLength) + ") lies beyond the end of buffer " + std::to_string(bv.buffer) +
                " of " + std::to_string(buf.size()) + " bytes");
  *data = buf.data() + bv.byteOffset;
  *size = bv.byteLength;
  *stride = bv.byteStride;
  return Status::ok();
}

// One component of type T as a double; a normalized integer maps to [0, 1]
// (unsigned) or [-1, 1] (signed, its most negative value clamped), as the
// glTF spec defines.
template <class T>
double load_component(const unsigned char* p, bool normalized) {
  T v;
  std::memcpy(&v, p, sizeof v);
  if constexpr (std::is_integral_v<T>) {
    if (normalized) {
      const double x = v / double(std::numeric_limits<T>::max());
      return std::is_signed_v<T> ? std::max(x, -1.0) : x;
    }
  }
  return v;
}

double component(const unsigned char* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return load_component<int8_t>(p, normalized);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return load_component<uint8_t>(p, normalized);
    case TINYGLTF_COMPONENT_TYPE_SHORT: return load_component<int16_t>(p, normalized);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return load_component<uint16_t>(p, normalized);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return load_component<uint32_t>(p, normalized);
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return load_component<float>(p, normalized);
    default: return 0;
  }
}

Status Reader::read_accessor(int index, const std::string& what, unsigned allowed_ncomp, bool allow_int,
                             std::vector<double>* out, int* ncomp_out, size_t* count_out) const {
  if (index < 0 || size_t(index) >= model_.accessors.size())
    return fail(what + " refers to accessor " + std::to_string(index) + ", which does not exist");
  const tinygltf::Accessor& a = model_.accessors[size_t(index)];
  const std::string name = "accessor " + std::to_string(index) + " (" + what + ")";
  const int ncomp = tinygltf::GetNumComponentsInType(uint32_t(a.type));
  if (ncomp < 1 || ncomp > 4 || !(allowed_ncomp & (1u << ncomp))) return fail(name + " has an unexpected type");
  const int csize = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
  const bool is_float = a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT;
  if (csize <= 0 || csize == 8 || (!is_float && !allow_int && !a.normalized))
    return fail(name + " has an unsupported componentType " + std::to_string(a.componentType));
  const size_t elem = size_t(ncomp) * size_t(csize);
  const size_t count = a.count;

  out->clear();
  if (a.bufferView >= 0) {
    const unsigned char* data;
    size_t size, stride;
    VISCELL_RETURN_IF_ERROR(view_range(a.bufferView, name, &data, &size, &stride));
    if (stride == 0) stride = elem;
    if (stride < elem) return fail(name + " has a byteStride smaller than its element size");
    if (count > 0) {
      // offset + (count - 1) * stride + elem <= size, without overflow.
      if (a.byteOffset > size || elem > size - a.byteOffset || (count - 1) > (size - a.byteOffset - elem) / stride)
        return fail(name + " reads " + std::to_string(count) + " elements from byte " + std::to_string(a.byteOffset) +
                    " beyond the end of its bufferView of " + std::to_string(size) + " bytes");
    }
    out->resize(count * size_t(ncomp));
    for (size_t i = 0; i < count; ++i) {
      const unsigned char* p = data + a.byteOffset + i * stride;
      for (int c = 0; c < ncomp; ++c)
        (*out)[i * size_t(ncomp) + size_t(c)] = component(p + c * csize, a.componentType, a.normalized);
    }
  } else {
    // No bufferView: zeros (then usually sparse). Bound the size by the data
    // present so a forged count cannot exhaust memory.
    size_t total = 0;
    for (const tinygltf::Buffer& b : model_.buffers) total += b.data.size();
    if (count > total + (size_t(1) << 20)) return fail(name + " has no bufferView and an implausible count");
    out->assign(count * size_t(ncomp), 0.0);
  }

  if (a.sparse.isSparse) {
    const int n = a.sparse.count;
    if (n < 1 || size_t(n) > count) return fail(name + " has an invalid sparse count");
    const int itype = a.sparse.indices.componentType;
    const int isize = tinygltf::GetComponentSizeInBytes(uint32_t(itype));
    if (itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        itype != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      return fail(name + " has sparse indices of an invalid componentType");
    const unsigned char *idata, *vdata;
    size_t isz, vsz, unused;
    VISCELL_RETURN_IF_ERROR(view_range(a.sparse.indices.bufferView, name + " sparse indices", &idata, &isz, &unused));
    VISCELL_RETURN_IF_ERROR(view_range(a.sparse.values.bufferView, name + " sparse values", &vdata, &vsz, &unused));
    const size_t ioff = size_t(std::max(0, a.sparse.indices.byteOffset));
    const size_t voff = size_t(std::max(0, a.sparse.values.byteOffset));
    if (ioff > isz || size_t(n) > (isz - ioff) / size_t(isize) || voff > vsz || size_t(n) > (vsz - voff) / elem)
      return fail(name + " has sparse data beyond its bufferView");
    for (int k = 0; k < n; ++k) {
      const double di = component(idata + ioff + size_t(k) * size_t(isize), itype, false);
      const size_t target = size_t(di);
      if (target >= count) return fail(name + " has a sparse index " + std::to_string(target) + " out of range");
      for (int c = 0; c < ncomp; ++c)
        (*out)[target * size_t(ncomp) + size_t(c)] =
            component(vdata + voff + size_t(k) * elem + size_t(c) * size_t(csize), a.componentType, a.normalized);
    }
  }

  for (size_t i = 0; i < out->size(); ++i)
    if (!std::isfinite((*out)[i]))
      return fail(name + " has a non-finite value in element " + std::to_string(i / size_t(ncomp)));
  *ncomp_out = ncomp;
  *count_out = count;
  return Status::ok();
}

// Fills `v` with `def` up to `n` entries: the earlier vertices whose
// primitives lacked this attribute.
template <class T>
void pad_to(std::vector<T>* v, size_t n, const T& def) {
  if (v->size() < n) v->resize(n, def);
}

const Vec3d kDefaultNormal{0, 0, 0};
const Vec2d kDefaultUv{0, 0};
const Vec4f kDefaultColor{1.f, 1.f, 1.f, 1.f};

Status Reader::append_vertices(size_t n, const std::vector<double>& v, const std::vector<double>* nrm,
                               const std::vector<double>* uv, const std::vector<double>* col, int color_nc,
                               const Mat4& world, double det, const std::array<double, 9>& cof, Block* block) {
  if (n > size_t(std::numeric_limits<uint32_t>::max()) - mesh_.positions.size())
    return Status(Error::kResourceLimit, "glTF: more than 2^32 vertices", loc_);
  const size_t base = mesh_.positions.size();
  mesh_.positions.reserve(base + n);
  for (size_t i = 0; i < n; ++i) {
    const double x = v[3 * i], y = v[3 * i + 1], z = v[3 * i + 2];
    Vec3d p;
    for (int r = 0; r < 3; ++r) p[r] = world[r] * x + world[4 + r] * y + world[8 + r] * z + world[12 + r];
    mesh_.positions.push_back(p);
  }
  if (nrm) {
    pad_to(&mesh_.normals, base, kDefaultNormal);
    const double sign = det < 0 ? -1.0 : 1.0;
    const std::vector<double>& w = *nrm;
    for (size_t i = 0; i < n; ++i) {
      Vec3d q;
      for (int r = 0; r < 3; ++r)
        q[r] = sign * (cof[r * 3] * w[3 * i] + cof[r * 3 + 1] * w[3 * i + 1] + cof[r * 3 + 2] * w[3 * i + 2]);
      const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
      if (len > 0 && std::isfinite(len))
        for (double& c : q) c /= len;
      mesh_.normals.push_back(q);
    }
  }
  if (uv) {
    pad_to(&mesh_.uvs, base, kDefaultUv);
    for (size_t i = 0; i < n; ++i) mesh_.uvs.push_back({(*uv)[2 * i], 1.0 - (*uv)[2 * i + 1]});
  }
  if (col) {
    pad_to(&mesh_.colors, base, kDefaultColor);
    for (size_t i = 0; i < n; ++i) {
      const double* c = &(*col)[i * size_t(color_nc)];
      mesh_.colors.push_back({float(c[0]), float(c[1]), float(c[2]), color_nc == 4 ? float(c[3]) : 1.f});
    }
  }
  block->base = uint32_t(base);
  block->count = uint32_t(n);
  return Status::ok();
}

Status Reader::read_block(int mesh, int prim_index, const tinygltf::Primitive& prim, const Mat4& world, double det,
                          const std::array<double, 9>& cof, Block* block) {
  const std::string where = "mesh " + std::to_string(mesh) + " primitive " + std::to_string(prim_index);
  auto attr = [&](const char* name) {
    auto it = prim.attributes.find(name);
    return it == prim.attributes.end() ? -1 : it->second;
  };
  std::vector<double> pos, nrm, uv, col;
  int nc, color_nc = 4;
  size_t n;
  VISCELL_RETURN_IF_ERROR(read_accessor(attr("POSITION"), "POSITION of " + where, 1u << 3, true, &pos, &nc, &n));
  auto check_count = [&](size_t got, const char* what) -> Status {
    if (got != n)
      return fail(std::string(what) + " of " + where + " has " + std::to_string(got) + " elements but POSITION has " +
                  std::to_string(n));
    return Status::ok();
  };
  size_t got;
  const int in = attr("NORMAL"), it = attr("TEXCOORD_0"), ic = attr("COLOR_0");
  if (in >= 0) {
    VISCELL_RETURN_IF_ERROR(read_accessor(in, "NORMAL of " + where, 1u << 3, false, &nrm, &nc, &got));
    VISCELL_RETURN_IF_ERROR(check_count(got, "NORMAL"));
  }
  if (it >= 0) {
    // Integer uvs that are not normalized are allowed by KHR_mesh_quantization.
    VISCELL_RETURN_IF_ERROR(read_accessor(it, "TEXCOORD_0 of " + where, 1u << 2, true, &uv, &nc, &got));
    VISCELL_RETURN_IF_ERROR(check_count(got, "TEXCOORD_0"));
  }
  if (ic >= 0) {
    VISCELL_RETURN_IF_ERROR(
        read_accessor(ic, "COLOR_0 of " + where, (1u << 3) | (1u << 4), false, &col, &color_nc, &got));
    VISCELL_RETURN_IF_ERROR(check_count(got, "COLOR_0"));
  }
  if (it >= 0)
    if (const auto t = uv_transform(prim.material))
      for (size_t i = 0; i < n; ++i) {
        const double u = uv[2 * i], v = uv[2 * i + 1];
        uv[2 * i] = (*t)[0] * u + (*t)[1] * v + (*t)[2];
        uv[2 * i + 1] = (*t)[3] * u + (*t)[4] * v + (*t)[5];
      }
  return append_vertices(n, pos, in >= 0 ? &nrm : nullptr, it >= 0 ? &uv : nullptr, ic >= 0 ? &col : nullptr, color_nc,
                         world, det, cof, block);
}

std::optional<std::array<double, 6>> Reader::uv_transform(int material) const {
  if (material < 0 || size_t(material) >= model_.materials.size()) return std::nullopt;
  const auto& ext = model_.materials[size_t(material)].pbrMetallicRoughness.baseColorTexture.extensions;
  const auto e = ext.find("KHR_texture_transform");
  if (e == ext.end() || !e->second.IsObject()) return std::nullopt;
  auto pair = [&](const char* key, double def0, double def1) {
    const tinygltf::Value& v = e->second.Get(key);
    if (!v.IsArray() || v.ArrayLen() != 2 || !v.Get(0).IsNumber() || !v.Get(1).IsNumber())
      return std::array<double, 2>{def0, def1};
    return std::array<double, 2>{v.Get(0).GetNumberAsDouble(), v.Get(1).GetNumberAsDouble()};
  };
  const auto offset = pair("offset", 0, 0), scale = pair("scale", 1, 1);
  const tinygltf::Value& r = e->second.Get("rotation");
  const double rot = r.IsNumber() ? r.GetNumberAsDouble() : 0.0;
  // The extension's GLSL: mat3(cos, sin, 0, -sin, cos, 0, 0, 0, 1), column-major.
  const double c = std::cos(rot), s = std::sin(rot);
  return std::array<double, 6>{c * scale[0], -s * scale[1], offset[0], s * scale[0], c * scale[1], offset[1]};
}

Status Reader::read_draco(const std::string& where, const tinygltf::Value& ext, const Mat4& world, double det,
                          const std::array<double, 9>& cof, Block* block, std::vector<uint32_t>* idx) {
  if (!ext.IsObject() || !ext.Has("bufferView") || !ext.Get("bufferView").IsInt() || !ext.Has("attributes") ||
      !ext.Get("attributes").IsObject())
    return fail(where + ": KHR_draco_mesh_compression needs an integer 'bufferView' and an 'attributes' object");
  std::map<std::string, int> ids;
  const tinygltf::Value& attrs = ext.Get("attributes");
  for (const std::string& key : attrs.Keys()) {
    if (key != "POSITION" && key != "NORMAL" && key != "TEXCOORD_0" && key != "COLOR_0") continue;
    if (!attrs.Get(key).IsInt()) return fail(where + ": Draco attribute " + key + " has no integer id");
    ids[key] = attrs.Get(key).GetNumberAsInt();
  }
  if (!ids.count("POSITION")) return fail(where + " has no Draco POSITION attribute");
  const unsigned char* data;
  size_t size, stride;
  VISCELL_RETURN_IF_ERROR(
      view_range(ext.Get("bufferView").GetNumberAsInt(), "the Draco data of " + where, &data, &size, &stride));
  Result<DracoPrimitive> d = decode_draco_primitive(data, size, ids, loc_);
  if (!d) return d.status();
  for (const auto& [name, a] : d->attributes) {
    const int want = name == "TEXCOORD_0" ? 2 : 3;
    if (a.components != want && !(name == "COLOR_0" && a.components == 4))
      return fail(where + ": the Draco attribute " + name + " has " + std::to_string(a.components) +
                  " components, not " + std::to_string(want));
  }
  auto values = [&](const char* name) -> const std::vector<double>* {
    auto a = d->attributes.find(name);
    return a == d->attributes.end() ? nullptr : &a->second.values;
  };
  const std::vector<double>* pos = values("POSITION");
  const std::vector<double>* col = values("COLOR_0");
  const int color_nc = col ? d->attributes["COLOR_0"].components : 4;
  VISCELL_RETURN_IF_ERROR(
      append_vertices(d->points, *pos, values("NORMAL"), values("TEXCOORD_0"), col, color_nc, world, det, cof, block));
  for (uint32_t i : d->indices)
    if (i >= d->points) return fail(where + ": a Draco face uses a point out of range");
  *idx = std::move(d->indices);
  return Status::ok();
}

Status Reader::add_primitive(int node, int mesh, int prim_index, const Mat4& world, double det,
                             const std::array<double, 9>& cof) {
  const tinygltf::Primitive& prim = model_.meshes[size_t(mesh)].primitives[size_t(prim_index)];
  const std::string where = "mesh " + std::to_string(mesh) + " primitive " + std::to_string(prim_index);
  const int mode = prim.mode;
  if (mode == TINYGLTF_MODE_POINTS || mode == TINYGLTF_MODE_LINE || mode == TINYGLTF_MODE_LINE_LOOP ||
      mode == TINYGLTF_MODE_LINE_STRIP)
    return Status::ok();  // not surfaces
  if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN)
    return fail(where + " has an unknown mode " + std::to_string(mode));
  if (prim.material < -1 || prim.material >= int(model_.materials.size()))
    return fail(where + " refers to material " + std::to_string(prim.material) + ", which does not exist");

  auto attr = [&](const char* name) {
    auto it = prim.attributes.find(name);
    return it == prim.attributes.end() ? -1 : it->second;
  };
  Block block;
  std::vector<uint32_t> idx;
  const auto draco = prim.extensions.find("KHR_draco_mesh_compression");
  if (draco != prim.extensions.end()) {
    // The accessors only describe what the Draco data decodes to.
    VISCELL_RETURN_IF_ERROR(read_draco(where, draco->second, world, det, cof, &block, &idx));
  } else {
    if (attr("POSITION") < 0) return fail(where + " has no POSITION attribute");
    // Primitives of one node that share their vertex accessors (one primitive
    // per material, as we write them) share their vertices too.
    const int uv_material = uv_transform(prim.material) ? prim.material : -1;
    const auto key =
        std::make_tuple(node, attr("POSITION"), attr("NORMAL"), attr("TEXCOORD_0"), attr("COLOR_0"), uv_material);
    auto it = blocks_.find(key);
    if (it == blocks_.end()) {
      Block b;
      VISCELL_RETURN_IF_ERROR(read_block(mesh, prim_index, prim, world, det, cof, &b));
      it = blocks_.emplace(key, b).first;
    }
    block = it->second;
  }
  if (draco != prim.extensions.end()) {
    // read_draco gave the indices.
  } else if (prim.indices >= 0) {
    std::vector<double> v;
    int nc;
    size_t n;
    VISCELL_RETURN_IF_ERROR(read_accessor(prim.indices, "indices of " + where, 1u << 1, true, &v, &nc, &n));
    const int ct = model_.accessors[size_t(prim.indices)].componentType;
    if (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      return fail("indices of " + where + " are not of an unsigned integer type");
    idx.resize(n);
    for (size_t i = 0; i < n; ++i) {
      if (v[i] >= double(block.count))
        return fail("index " + std::to_string(uint64_t(v[i])) + " at position " + std::to_string(i) +
                    " of the indices of " + where + " is out of range (" + std::to_string(block.count) + " vertices)");
      idx[i] = uint32_t(v[i]);
    }
  } else {
    idx.resize(block.count);
    for (uint32_t i = 0; i < block.count; ++i) idx[i] = i;
  }

  std::vector<Tri> tris;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    if (idx.size() % 3 != 0)
      return fail(where + " has " + std::to_string(idx.size()) + " indices, not a multiple of 3");
    for (size_t i = 0; i + 2 < idx.size(); i += 3) tris.push_back({idx[i], idx[i + 1], idx[i + 2]});
  } else {
    // Strips and fans as the glTF spec defines them; their degenerate
    // triangles only stitch the strip and are dropped.
    for (size_t i = 0; i + 2 < idx.size(); ++i) {
      Tri t = mode == TINYGLTF_MODE_TRIANGLE_STRIP ? Tri{idx[i], idx[i + 1 + i % 2], idx[i + 2 - i % 2]}
                                                   : Tri{idx[i + 1], idx[i + 2], idx[0]};
      if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) tris.push_back(t);
    }
  }
  if (prim.material >= 0) any_material_ = true;
  for (Tri t : tris) {
    if (det < 0) std::swap(t[1], t[2]);  // mirrored node: keep counter-clockwise fronts
    mesh_.triangles.push_back({t[0] + block.base, t[1] + block.base, t[2] + block.base});
    mesh_.triangle_materials.push_back(prim.material);
  }
  return Status::ok();
}

Status Reader::add_node_mesh(int node, const Mat4& world) {
  const tinygltf::Node& n = model_.nodes[size_t(node)];
  if (n.mesh < 0) return Status::ok();
  if (size_t(n.mesh) >= model_.meshes.size())
    return fail("node " + std::to_string(node) + " refers to mesh " + std::to_string(n.mesh) +
                ", which does not exist");
  const double det = det3(world);
  const std::array<double, 9> cof = cofactor3(world);
  const tinygltf::Mesh& m = model_.meshes[size_t(n.mesh)];
  for (size_t p = 0; p < m.primitives.size(); ++p)
    VISCELL_RETURN_IF_ERROR(add_primitive(node, n.mesh, int(p), world, det, cof));
  return Status::ok();
}

Result<Mesh> Reader::run() {
  // Materials first: primitives index them.
  for (const tinygltf::Material& gm : model_.materials) {
    Material m;
    m.name = gm.name;
    const std::vector<double>& f = gm.pbrMetallicRoughness.baseColorFactor;
    if (f.size() == 4)
      for (int i = 0; i < 4; ++i) m.base_color[size_t(i)] = float(f[size_t(i)]);
    const int tex = gm.pbrMetallicRoughness.baseColorTexture.index;
    if (tex >= 0) {
      if (size_t(tex) >= model_.textures.size())
        return fail("material '" + gm.name + "' refers to texture " + std::to_string(tex) + ", which does not exist");
      const int src = model_.textures[size_t(tex)].source;
      if (src >= 0) {
        if (size_t(src) >= model_.images.size())
          return fail("texture " + std::to_string(tex) + " refers to image " + std::to_string(src) +
                      ", which does not exist");
        m.base_color_texture = uri_decode(model_.images[size_t(src)].uri);  // empty for embedded images
      }
    }
    mesh_.materials.push_back(std::move(m));
  }

  std::vector<int> roots;
  if (!model_.scenes.empty()) {
    const int s = model_.defaultScene >= 0 ? model_.defaultScene : 0;
    if (size_t(s) >= model_.scenes.size()) return fail("the default scene " + std::to_string(s) + " does not exist");
    roots = model_.scenes[size_t(s)].nodes;
  } else {
    // No scene: every node without a parent is a root.
    std::vector<char> child(model_.nodes.size(), 0);
    for (const tinygltf::Node& n : model_.nodes)
      for (int c : n.children)
        if (c >= 0 && size_t(c) < child.size()) child[size_t(c)] = 1;
    for (size_t i = 0; i < model_.nodes.size(); ++i)
      if (!child[i]) roots.push_back(int(i));
  }

  if (model_.scenes.empty() && model_.nodes.empty()) {
    for (size_t m = 0; m < model_.meshes.size(); ++m)
      for (size_t p = 0; p < model_.meshes[m].primitives.size(); ++p)
        VISCELL_RETURN_IF_ERROR(add_primitive(-1 - int(m), int(m), int(p), kIdentity, 1.0, cofactor3(kIdentity)));
  } else {
    // Iterative depth-first walk; glTF nodes form strict trees, so a node met
    // twice means a cycle or a second parent.
    std::vector<char> seen(model_.nodes.size(), 0);
    std::vector<std::pair<int, Mat4>> stack;
    for (auto r = roots.rbegin(); r != roots.rend(); ++r) stack.emplace_back(*r, kIdentity);
    while (!stack.empty()) {
      auto [node, parent] = stack.back();
      stack.pop_back();
      if (node < 0 || size_t(node) >= model_.nodes.size())
        return fail("node " + std::to_string(node) + " does not exist");
      if (seen[size_t(node)])
        return fail("node " + std::to_string(node) + " appears twice in the node hierarchy (a cycle or two parents)");
      seen[size_t(node)] = 1;
      const tinygltf::Node& n = model_.nodes[size_t(node)];
      const Mat4 world = mul(parent, local_matrix(n));
      VISCELL_RETURN_IF_ERROR(add_node_mesh(node, world));
      for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) stack.emplace_back(*c, world);
    }
  }

  const size_t nv = mesh_.positions.size();
  if (!mesh_.normals.empty()) pad_to(&mesh_.normals, nv, kDefaultNormal);
  if (!mesh_.uvs.empty()) pad_to(&mesh_.uvs, nv, kDefaultUv);
  if (!mesh_.colors.empty()) pad_to(&mesh_.colors, nv, kDefaultColor);
  if (!any_material_) mesh_.triangle_materials.clear();
  return std::move(mesh_);
}

// ---------------------------------------------------------------- writing

void put_u32(std::string* s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s->push_back(char((v >> (8 * i)) & 0xff));
}

std::string base64(const std::string& in) {
  static const char* const kChars = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = uint32_t(uint8_t(in[i])) << 16 | uint32_t(uint8_t(in[i + 1])) << 8 | uint8_t(in[i + 2]);
    for (int k = 3; k >= 0; --k) out += kChars[(v >> (6 * k)) & 63];
  }
  if (i < in.size()) {
    uint32_t v = uint32_t(uint8_t(in[i])) << 16;
    if (i + 1 < in.size()) v |= uint32_t(uint8_t(in[i + 1])) << 8;
    out += kChars[(v >> 18) & 63];
    out += kChars[(v >> 12) & 63];
    out += i + 1 < in.size() ? kChars[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// libdraco.so (built with its glTF transcoder) exports a bundled tinygltf of
// another version with the same symbol names; if the executable links draco
// before TinyGLTF, tinygltf's functions bind to that copy and crash on our
// Model layout. Detect it and fail cleanly instead.
Status check_tinygltf_binding() {
#ifdef VISCELL_HAVE_DLADDR
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&tinygltf::FileExists), &info) && info.dli_fname &&
      std::string(info.dli_fname).find("libdraco") != std::string::npos)
    return Status(Error::kInternal,
                  "tinygltf is bound to the copy inside libdraco; link TinyGLTF::TinyGLTF before draco::draco");
#endif
  return Status::ok();
}

}  // namespace

namespace {

// tinygltf (built without its Draco support) rejects an indices accessor without a bufferView,
// which is what a KHR_draco_mesh_compression primitive has: its faces are in the Draco data.
// Drops "indices" from such primitives in the JSON; returns false when there is none.
bool drop_draco_indices(std::string* json_text) {
  auto j = nlohmann::json::parse(*json_text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object() || !j.contains("meshes") || !j["meshes"].is_array()) return false;
  bool changed = false;
  for (auto& mesh : j["meshes"])
    if (mesh.is_object() && mesh.contains("primitives") && mesh["primitives"].is_array())
      for (auto& prim : mesh["primitives"])
        if (prim.is_object() && prim.contains("extensions") && prim["extensions"].is_object() &&
            prim["extensions"].contains("KHR_draco_mesh_compression") && prim.contains("indices")) {
          prim.erase("indices");
          changed = true;
        }
  if (changed) *json_text = j.dump();
  return changed;
}

// The same for a GLB: its JSON chunk rewritten, the container's lengths with it.
bool drop_draco_indices_glb(std::string* glb) {
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(uint8_t((*glb)[at + size_t(i)])) << (8 * i);
    return v;
  };
  if (glb->size() < 20 || glb->compare(0, 4, "glTF") != 0 || glb->compare(16, 4, "JSON") != 0) return false;
  const size_t json_len = u32(12);
  if (json_len > glb->size() - 20) return false;
  std::string json_text = glb->substr(20, json_len);
  if (!drop_draco_indices(&json_text)) return false;
  while (json_text.size() % 4) json_text += ' ';
  std::string out = glb->substr(0, 12);
  auto put = [&](size_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i) out[at + size_t(i)] = char((v >> (8 * i)) & 0xff);
  };
  out += std::string(8, '\0');
  put(12, uint32_t(json_text.size()));
  out.replace(16, 4, "JSON");
  out += json_text;
  out += glb->substr(20 + json_len);
  put(8, uint32_t(out.size()));
  *glb = std::move(out);
  return true;
}

}  // namespace

Result<Mesh> parse_gltf(std::string_view bytes, const std::string& path, bool binary) {
  const FileLoc loc{path};
  try {
    if (bytes.size() > std::numeric_limits<unsigned int>::max())
      return Status(Error::kResourceLimit, "glTF: files of 4 GiB or more are not supported", loc);
    if (Status s = check_tinygltf_binding(); !s.is_ok()) return Status(s.error(), s.message(), loc);
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(&keep_image_uri, nullptr);
    tinygltf::FsCallbacks fs{&file_exists_skipping_images, &expand_nothing, &tinygltf::ReadWholeFile,
                             &tinygltf::WriteWholeFile, nullptr};
    loader.SetFsCallbacks(fs);
    // External buffers are resolved relative to the file's folder.
    const std::string base_dir = path == "<stdin>" ? std::string() : std::filesystem::path(path).parent_path().string();
    tinygltf::Model model;
    std::string err, warn;
    std::string rewritten;
    std::string_view input = bytes;
    if (bytes.find("EXT_meshopt_compression") != std::string::npos) {
      bool changed = false;
      VISCELL_RETURN_IF_ERROR(decode_meshopt_gltf(bytes, binary, base_dir, loc, &rewritten, &changed));
      if (changed) input = rewritten, binary = true;
    }
    if (input.find("KHR_draco_mesh_compression") != std::string::npos) {
      if (input.data() != rewritten.data()) rewritten = input;
      if (binary ? drop_draco_indices_glb(&rewritten) : drop_draco_indices(&rewritten)) input = rewritten;
    }
    const bool ok =
        binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(input.data()),
                                             static_cast<unsigned int>(input.size()), base_dir)
               : loader.LoadASCIIFromString(&model, &err, &warn, input.data(), static_cast<unsigned int>(input.size()),
                                            base_dir);
    if (!ok) {
      std::string why = join_lines(err.empty() ? warn : err);
      return bad_input(std::string(binary ? "GLB" : "glTF") + ": " + (why.empty() ? "cannot be parsed" : why), loc);
    }
    return Reader(model, path).run();
  } catch (const std::bad_alloc&) {
    return Status(Error::kResourceLimit, "glTF: out of memory", loc);
  } catch (const std::exception& e) {
    return bad_input(std::string("glTF: ") + e.what(), loc);
  }
}

namespace {

// KHR_draco_mesh_compression: one primitive per material used, each its own Draco buffer of the
// vertices its triangles use; the accessors only describe what the data decodes to.
Status add_draco_primitives(const Mesh& m, const WriteOptions& o, std::string* bin, nlohmann::ordered_json* views,
                            nlohmann::ordered_json* accessors, nlohmann::ordered_json* prims) {
  using json = nlohmann::ordered_json;
  std::map<int32_t, std::vector<uint32_t>> groups;
  for (size_t t = 0; t < m.triangles.size(); ++t)
    groups[m.triangle_materials.empty() ? -1 : m.triangle_materials[t]].push_back(uint32_t(t));
  for (const auto& [mat, tris] : groups) {
    Mesh sub;
    std::vector<uint32_t> local(m.positions.size(), std::numeric_limits<uint32_t>::max());
    for (uint32_t t : tris) {
      Tri f;
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = m.triangles[t][size_t(k)];
        if (local[v] == std::numeric_limits<uint32_t>::max()) {
          local[v] = uint32_t(sub.positions.size());
          sub.positions.push_back(m.positions[v]);
          if (!m.normals.empty()) {
            const Vec3d& n = m.normals[v];
            const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            sub.normals.push_back(len > 0 && std::isfinite(len) ? Vec3d{n[0] / len, n[1] / len, n[2] / len} : n);
          }
          if (!m.uvs.empty()) sub.uvs.push_back({m.uvs[v][0], 1.0 - m.uvs[v][1]});  // top-left uv origin
          if (!m.colors.empty()) sub.colors.push_back(m.colors[v]);
        }
        f[size_t(k)] = local[v];
      }
      sub.triangles.push_back(f);
    }
    std::map<std::string, int> ids;
    Result<Encoded> drc = encode_drc(sub, o, &ids);
    if (!drc) return drc.status();
    while (bin->size() % 4) *bin += '\0';
    const size_t off = bin->size();
    *bin += drc->bytes;
    views->push_back({{"buffer", 0}, {"byteOffset", off}, {"byteLength", drc->bytes.size()}});
    json attributes = json::object();
    auto describe = [&](const char* name, int component_type, size_t count, const char* type) {
      accessors->push_back({{"componentType", component_type}, {"count", count}, {"type", type}});
      attributes[name] = int(accessors->size()) - 1;
    };
    std::array<double, 3> lo, hi;
    lo.fill(std::numeric_limits<double>::infinity());
    hi.fill(-std::numeric_limits<double>::infinity());
    for (const Vec3d& p : sub.positions)
      for (int a = 0; a < 3; ++a)
        lo[a] = std::min(lo[a], double(float(p[a]))), hi[a] = std::max(hi[a], double(float(p[a])));
    describe("POSITION", 5126, sub.positions.size(), "VEC3");
    accessors->back()["min"] = lo;
    accessors->back()["max"] = hi;
    if (!sub.normals.empty()) describe("NORMAL", 5126, sub.positions.size(), "VEC3");
    if (!sub.uvs.empty()) describe("TEXCOORD_0", 5126, sub.positions.size(), "VEC2");
    if (!sub.colors.empty()) describe("COLOR_0", 5126, sub.positions.size(), "VEC4");
    accessors->push_back({{"componentType", 5125}, {"count", 3 * sub.triangles.size()}, {"type", "SCALAR"}});
    json p;
    p["attributes"] = attributes;
    p["indices"] = int(accessors->size()) - 1;
    if (mat >= 0) p["material"] = mat;
    p["mode"] = 4;
    json ext_attributes = json::object();
    for (const auto& [name, id] : ids) ext_attributes[name] = id;
    p["extensions"] = {
        {"KHR_draco_mesh_compression", {{"bufferView", int(views->size()) - 1}, {"attributes", ext_attributes}}}};
    prims->push_back(p);
  }
  return Status::ok();
}

}  // namespace

Result<Encoded> encode_gltf(const Mesh& in, bool binary, const WriteOptions& o) {
  Mesh split;
  const Mesh& m = per_vertex_view(in, split);
  const size_t nv = m.positions.size(), nt = m.triangles.size();
  using json = nlohmann::ordered_json;

  json doc;
  doc["asset"] = {{"version", "2.0"}, {"generator", "viscell"}};
  doc["scene"] = 0;

  // Materials (all of them, so material indices survive a round trip).
  if (!m.materials.empty()) {
    json mats = json::array(), images = json::array(), textures = json::array();
    std::map<std::string, int> tex_of_uri;
    for (const Material& mat : m.materials) {
      json pbr;
      pbr["baseColorFactor"] = {mat.base_color[0], mat.base_color[1], mat.base_color[2], mat.base_color[3]};
      if (!mat.base_color_texture.empty()) {
        auto [it, fresh] = tex_of_uri.try_emplace(mat.base_color_texture, int(textures.size()));
        if (fresh) {
          images.push_back({{"uri", uri_encode(mat.base_color_texture)}});
          textures.push_back({{"source", int(images.size()) - 1}});
        }
        pbr["baseColorTexture"] = {{"index", it->second}};
      }
      // Carried materials are diffuse (OBJ Kd, PLY colors): not metallic.
      pbr["metallicFactor"] = 0.0;
      json jm;
      if (!mat.name.empty()) jm["name"] = mat.name;
      jm["pbrMetallicRoughness"] = pbr;
      mats.push_back(jm);
    }
    doc["materials"] = mats;
    if (!images.empty()) {
      doc["images"] = images;
      doc["textures"] = textures;
    }
  }

  if (nt == 0) {
    doc["scenes"] = json::array({json::object()});
  } else {
    VISCELL_RETURN_IF_ERROR(check_float32_positions(m, "glTF requires"));
    if (nv > std::numeric_limits<uint32_t>::max())
      return Status(Error::kResourceLimit, "glTF: more than 2^32 vertices");

    std::string bin;
    json views = json::array(), accessors = json::array(), attributes = json::object();
    auto add_view = [&](size_t offset, int target) {
      views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bin.size() - offset}, {"target", target}});
      return int(views.size()) - 1;
    };
    auto add_accessor = [&](int view, int component_type, size_t count, const char* type) {
      accessors.push_back({{"bufferView", view}, {"componentType", component_type}, {"count", count}, {"type", type}});
      return int(accessors.size()) - 1;
    };

    json prims = json::array();
    if (o.gltf_draco) {
      VISCELL_RETURN_IF_ERROR(add_draco_primitives(m, o, &bin, &views, &accessors, &prims));
      doc["extensionsUsed"] = {"KHR_draco_mesh_compression"};
      doc["extensionsRequired"] = {"KHR_draco_mesh_compression"};
    } else {
      static_assert(std::endian::native == std::endian::little, "buffers are copied as little-endian bytes");
      bin.reserve(nv * (12 + (m.normals.empty() ? 0 : 12) + (m.uvs.empty() ? 0 : 8) + (m.colors.empty() ? 0 : 16)) +
                  12 * nt + 16);
      auto put_floats = [](char* d, std::initializer_list<float> fs) { std::memcpy(d, fs.begin(), 4 * fs.size()); };
      {  // POSITION with the min/max glTF requires, of the stored float values
        const size_t off = bin.size();
        fill_records(bin, nv, 12, [&](size_t i, char* d) {
          const Vec3d& p = m.positions[i];
          put_floats(d, {float(p[0]), float(p[1]), float(p[2])});
        });
        std::array<double, 3> lo, hi;
        lo.fill(std::numeric_limits<double>::infinity());
        hi.fill(-std::numeric_limits<double>::infinity());
        for (const Vec3d& p : m.positions)
          for (int a = 0; a < 3; ++a) {
            const float f = float(p[a]);
            lo[a] = std::min(lo[a], double(f));
            hi[a] = std::max(hi[a], double(f));
          }
        const int acc = add_accessor(add_view(off, 34962), 5126, nv, "VEC3");
        accessors[size_t(acc)]["min"] = lo;
        accessors[size_t(acc)]["max"] = hi;
        attributes["POSITION"] = acc;
      }
      if (!m.normals.empty()) {
        const size_t off = bin.size();
        fill_records(bin, nv, 12, [&](size_t i, char* d) {
          const Vec3d& n = m.normals[i];
          const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
          // glTF wants unit normals; a zero (unknown) normal stays zero.
          const bool unit = len > 0 && std::isfinite(len);
          put_floats(
              d, {float(unit ? n[0] / len : n[0]), float(unit ? n[1] / len : n[1]), float(unit ? n[2] / len : n[2])});
        });
        attributes["NORMAL"] = add_accessor(add_view(off, 34962), 5126, nv, "VEC3");
      }
      if (!m.uvs.empty()) {
        const size_t off = bin.size();
        fill_records(bin, nv, 8, [&](size_t i, char* d) {
          put_floats(d, {float(m.uvs[i][0]), float(1.0 - m.uvs[i][1])});  // top-left uv origin
        });
        attributes["TEXCOORD_0"] = add_accessor(add_view(off, 34962), 5126, nv, "VEC2");
      }
      if (!m.colors.empty()) {
        const size_t off = bin.size();
        fill_records(bin, nv, 16, [&](size_t i, char* d) { std::memcpy(d, m.colors[i].data(), 16); });
        attributes["COLOR_0"] = add_accessor(add_view(off, 34962), 5126, nv, "VEC4");
      }

      // One primitive per material used (no material first), sharing the vertices.
      std::map<int32_t, std::vector<uint32_t>> groups;
      if (m.triangle_materials.empty()) {
        std::vector<uint32_t>& g = groups[-1];
        g.resize(3 * nt);
        std::memcpy(g.data(), m.triangles.data(), 12 * nt);
      } else {
        for (size_t t = 0; t < nt; ++t) {
          std::vector<uint32_t>& g = groups[m.triangle_materials[t]];
          g.insert(g.end(), m.triangles[t].begin(), m.triangles[t].end());
        }
      }
      for (const auto& [mat, idx] : groups) {
        const size_t off = bin.size();
        bin.append(reinterpret_cast<const char*>(idx.data()), 4 * idx.size());
        json p;
        p["attributes"] = attributes;
        p["indices"] = add_accessor(add_view(off, 34963), 5125, idx.size(), "SCALAR");
        if (mat >= 0) p["material"] = mat;
        p["mode"] = 4;
        prims.push_back(p);
      }
    }
    doc["meshes"] = json::array({{{"primitives", prims}}});
    doc["nodes"] = json::array({{{"mesh", 0}}});
    doc["scenes"] = json::array({{{"nodes", {0}}}});
    doc["accessors"] = accessors;
    doc["bufferViews"] = views;
    json buffer = {{"byteLength", bin.size()}};
    if (!binary) {
      if (bin.size() / 3 * 4 > std::numeric_limits<unsigned int>::max() / 2)
        return Status(Error::kResourceLimit, "glTF: the embedded buffer is too large for one .gltf file; use .glb");
      buffer["uri"] = "data:application/octet-stream;base64," + base64(bin);
    }
    doc["buffers"] = json::array({buffer});

    if (binary) {
      std::string js = doc.dump();
      while (js.size() % 4) js += ' ';
      while (bin.size() % 4) bin += '\0';
      const uint64_t total = 12 + 8 + uint64_t(js.size()) + 8 + uint64_t(bin.size());
      if (total > std::numeric_limits<uint32_t>::max())
        return Status(Error::kResourceLimit, "GLB: the output would exceed 4 GiB");
      Encoded e;
      e.bytes += "glTF";
      put_u32(&e.bytes, 2);
      put_u32(&e.bytes, uint32_t(total));
      put_u32(&e.bytes, uint32_t(js.size()));
      put_u32(&e.bytes, 0x4E4F534A);  // "JSON"
      e.bytes += js;
      put_u32(&e.bytes, uint32_t(bin.size()));
      put_u32(&e.bytes, 0x004E4942);  // "BIN\0"
      e.tail = std::move(bin);        // written after the JSON as it is, not copied behind it first
      return e;
    }
  }

  if (binary) {  // no triangles: a GLB with a JSON chunk only
    std::string js = doc.dump();
    while (js.size() % 4) js += ' ';
    Encoded e;
    e.bytes += "glTF";
    put_u32(&e.bytes, 2);
    put_u32(&e.bytes, uint32_t(12 + 8 + js.size()));
    put_u32(&e.bytes, uint32_t(js.size()));
    put_u32(&e.bytes, 0x4E4F534A);
    e.bytes += js;
    return e;
  }
  Encoded e;
  e.bytes = doc.dump(1) + "\n";
  return e;
}

}  // namespace geom::detail
