// EXT_meshopt_compression (the glTF that gltfpack and gltf-transform write):
// every compressed bufferView is decoded by meshoptimizer's own decoders and
// filters, and the asset is handed to tinygltf as a GLB whose one buffer holds
// every bufferView, decoded or copied. tinygltf knows nothing of the extension
// and would read the fallback buffer, which has no data.
#include <meshoptimizer.h>
#include <tiny_gltf.h>

#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "internal/formats.h"

namespace geom::detail {
namespace {

using json = nlohmann::json;

uint32_t get_u32(std::string_view s, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t(uint8_t(s[at + size_t(i)])) << (8 * i);
  return v;
}

void put_u32(std::string& s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s += char((v >> (8 * i)) & 0xff);
}

struct Asset {
  json doc;
  std::string bin;  // the GLB's BIN chunk (empty for .gltf)
};

Result<Asset> split_asset(std::string_view bytes, bool binary, const FileLoc& loc) {
  Asset a;
  std::string text;
  if (binary) {
    if (bytes.size() < 20 || bytes.compare(0, 4, "glTF") != 0 || bytes.compare(16, 4, "JSON") != 0)
      return Status(Error::kBadInput, "GLB: no JSON chunk after the header", loc);
    const size_t json_len = get_u32(bytes, 12);
    if (json_len > bytes.size() - 20) return Status(Error::kBadInput, "GLB: the JSON chunk runs past the file", loc);
    text = bytes.substr(20, json_len);
    const size_t bin_at = 20 + ((json_len + 3) & ~size_t(3));
    if (bin_at + 8 <= bytes.size() && bytes.compare(bin_at + 4, 4, std::string("BIN\0", 4)) == 0) {
      const size_t bin_len = get_u32(bytes, bin_at);
      if (bin_len > bytes.size() - bin_at - 8)
        return Status(Error::kBadInput, "GLB: the BIN chunk runs past the file", loc);
      a.bin = bytes.substr(bin_at + 8, bin_len);
    }
  } else {
    text = bytes;
  }
  a.doc = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (a.doc.is_discarded() || !a.doc.is_object())
    return Status(Error::kBadInput, "glTF: the JSON cannot be parsed", loc);
  return a;
}

// The bytes of buffer `i`: the BIN chunk, a data URI or a file beside the asset.
// A fallback buffer (EXT_meshopt_compression "fallback": true) may have none.
Result<std::string> buffer_bytes(const Asset& a, size_t i, bool binary, const std::string& base_dir,
                                 const FileLoc& loc) {
  const json& b = a.doc["buffers"][i];
  const std::string what = "glTF buffer " + std::to_string(i);
  if (!b.is_object()) return Status(Error::kBadInput, what + " is not an object", loc);
  if (!b.contains("uri")) {
    if (binary && i == 0) return a.bin;
    return std::string();  // no data (a fallback buffer), checked where it is used
  }
  if (!b["uri"].is_string()) return Status(Error::kBadInput, what + ": 'uri' is not a string", loc);
  const std::string uri = b["uri"].get<std::string>();
  if (tinygltf::IsDataURI(uri)) {
    std::vector<unsigned char> out;
    std::string mime;
    if (!tinygltf::DecodeDataURI(&out, mime, uri, 0, false))
      return Status(Error::kBadInput, what + ": its data URI cannot be decoded", loc);
    return std::string(out.begin(), out.end());
  }
  if (base_dir.empty() && loc.path == "<stdin>")
    return Status(Error::kBadInput, what + " refers to the file '" + uri + "', which a glTF on stdin cannot reach",
                  loc);
  const std::filesystem::path p = std::filesystem::path(base_dir) / uri_decode(uri);
  std::ifstream f(p, std::ios::binary);
  if (!f) return Status(Error::kBadInput, what + ": cannot open '" + p.string() + "'", loc);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

size_t get_size(const json& o, const char* key, size_t def) {
  const auto it = o.find(key);
  if (it == o.end()) return def;
  if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<int64_t>() >= 0)) return size_t(-1);
  return it->get<size_t>();
}

// Decodes one compressed bufferView `v` (its extension object `e`) into `out`.
Status decode_view(const json& e, size_t v, const std::vector<std::string>& buffers, std::string* out,
                   const FileLoc& loc) {
  const std::string what = "bufferView " + std::to_string(v) + " (EXT_meshopt_compression)";
  auto bad = [&](const std::string& why) { return Status(Error::kBadInput, what + ": " + why, loc); };
  if (!e.is_object()) return bad("the extension is not an object");
  const size_t buffer = get_size(e, "buffer", size_t(-1)), offset = get_size(e, "byteOffset", 0),
               length = get_size(e, "byteLength", size_t(-1)), stride = get_size(e, "byteStride", size_t(-1)),
               count = get_size(e, "count", size_t(-1));
  if (buffer >= buffers.size()) return bad("'buffer' is missing or names no buffer");
  if (length == size_t(-1) || stride == size_t(-1) || count == size_t(-1) || offset == size_t(-1))
    return bad("'byteLength', 'byteStride' and 'count' must be non-negative integers");
  const std::string& src = buffers[buffer];
  if (offset > src.size() || length > src.size() - offset)
    return bad("bytes " + std::to_string(offset) + " + " + std::to_string(length) + " lie beyond buffer " +
               std::to_string(buffer) + " of " + std::to_string(src.size()) + " bytes");
  const std::string mode = e.value("mode", std::string());
  const std::string filter = e.value("filter", std::string("NONE"));
  if (stride == 0 || stride > 256 || (count > 0 && count > (size_t(1) << 32) / stride))
    return bad("byteStride " + std::to_string(stride) + " and count " + std::to_string(count) + " are out of range");
  out->assign(count * stride, '\0');
  const auto* in = reinterpret_cast<const unsigned char*>(src.data() + offset);
  int rc;
  if (mode == "ATTRIBUTES") {
    if (stride % 4 != 0) return bad("ATTRIBUTES need a byteStride that is a multiple of 4");
    rc = meshopt_decodeVertexBuffer(out->data(), count, stride, in, length);
  } else if (mode == "TRIANGLES" || mode == "INDICES") {
    if (stride != 2 && stride != 4) return bad(mode + " need a byteStride of 2 or 4");
    if (mode == "TRIANGLES" && count % 3 != 0) return bad("TRIANGLES need a count that is a multiple of 3");
    rc = mode == "TRIANGLES" ? meshopt_decodeIndexBuffer(out->data(), count, stride, in, length)
                             : meshopt_decodeIndexSequence(out->data(), count, stride, in, length);
  } else {
    return bad("unknown mode '" + mode + "' (ATTRIBUTES, TRIANGLES or INDICES)");
  }
  if (rc != 0) return bad("meshoptimizer cannot decode it (error " + std::to_string(rc) + ")");
  if (filter != "NONE" && mode != "ATTRIBUTES") return bad("a filter needs mode ATTRIBUTES");
  if (filter == "OCTAHEDRAL") {
    if (stride != 4 && stride != 8) return bad("OCTAHEDRAL needs a byteStride of 4 or 8");
    meshopt_decodeFilterOct(out->data(), count, stride);
  } else if (filter == "QUATERNION") {
    if (stride != 8) return bad("QUATERNION needs a byteStride of 8");
    meshopt_decodeFilterQuat(out->data(), count, stride);
  } else if (filter == "EXPONENTIAL") {
    meshopt_decodeFilterExp(out->data(), count, stride);
  } else if (filter != "NONE") {
    return bad("unknown filter '" + filter + "'");
  }
  return Status::ok();
}

// gltfpack writes an image it could not read as one with neither a uri nor a bufferView, which
// tinygltf refuses: such images are dropped and their textures left without a source (valid glTF).
void drop_images_without_data(json& doc) {
  if (!doc.contains("images") || !doc["images"].is_array()) return;
  std::vector<int> new_index;
  json kept = json::array();
  for (const json& im : doc["images"]) {
    const bool has_data = im.is_object() && (im.contains("uri") || im.contains("bufferView"));
    new_index.push_back(has_data ? int(kept.size()) : -1);
    if (has_data) kept.push_back(im);
  }
  if (kept.size() == doc["images"].size()) return;
  doc["images"] = kept;
  if (doc.contains("textures") && doc["textures"].is_array())
    for (json& t : doc["textures"])
      if (t.is_object() && t.contains("source") && t["source"].is_number_integer()) {
        const int64_t src = t["source"].get<int64_t>();
        if (src < 0 || size_t(src) >= new_index.size() || new_index[size_t(src)] < 0) t.erase("source");
        else t["source"] = new_index[size_t(src)];
      }
}

void drop_extension_name(json& doc, const char* key, const char* name) {
  if (!doc.contains(key) || !doc[key].is_array()) return;
  json kept = json::array();
  for (const json& x : doc[key])
    if (!(x.is_string() && x.get<std::string>() == name)) kept.push_back(x);
  if (kept.empty()) doc.erase(key);
  else doc[key] = kept;
}

}  // namespace

Status decode_meshopt_gltf(std::string_view bytes, bool binary, const std::string& base_dir, const FileLoc& loc,
                           std::string* glb, bool* changed) {
  *changed = false;
  Result<Asset> asset = split_asset(bytes, binary, loc);
  if (!asset) return asset.status();
  json& doc = asset->doc;
  if (!doc.contains("bufferViews") || !doc["bufferViews"].is_array()) return Status::ok();
  json& views = doc["bufferViews"];
  bool any = false;
  for (const json& v : views)
    if (v.is_object() && v.contains("extensions") && v["extensions"].is_object() &&
        v["extensions"].contains("EXT_meshopt_compression"))
      any = true;
  if (!any) return Status::ok();
  if (!doc.contains("buffers") || !doc["buffers"].is_array())
    return Status(Error::kBadInput, "glTF: bufferViews but no 'buffers' array", loc);

  std::vector<std::string> buffers;
  for (size_t i = 0; i < doc["buffers"].size(); ++i) {
    Result<std::string> b = buffer_bytes(*asset, i, binary, base_dir, loc);
    if (!b) return b.status();
    buffers.push_back(std::move(*b));
  }
  // One new buffer: each view decoded (compressed) or copied (plain), 4-byte aligned.
  std::string bin;
  std::string decoded;
  for (size_t v = 0; v < views.size(); ++v) {
    json& view = views[v];
    if (!view.is_object())
      return Status(Error::kBadInput, "bufferView " + std::to_string(v) + " is not an object", loc);
    const bool compressed = view.contains("extensions") && view["extensions"].is_object() &&
                            view["extensions"].contains("EXT_meshopt_compression");
    if (compressed) {
      VISCELL_RETURN_IF_ERROR(decode_view(view["extensions"]["EXT_meshopt_compression"], v, buffers, &decoded, loc));
      view["extensions"].erase("EXT_meshopt_compression");
      if (view["extensions"].empty()) view.erase("extensions");
    } else {
      const size_t buffer = get_size(view, "buffer", size_t(-1)), offset = get_size(view, "byteOffset", 0),
                   length = get_size(view, "byteLength", size_t(-1));
      if (buffer >= buffers.size() || offset == size_t(-1) || length == size_t(-1) || offset > buffers[buffer].size() ||
          length > buffers[buffer].size() - offset)
        return Status(Error::kBadInput,
                      "bufferView " + std::to_string(v) +
                          " lies beyond its buffer (or names none, or a fallback "
                          "buffer without data)",
                      loc);
      decoded = buffers[buffer].substr(offset, length);
    }
    while (bin.size() % 4) bin += '\0';
    view["buffer"] = 0;
    view["byteOffset"] = bin.size();
    view["byteLength"] = decoded.size();
    bin += decoded;
  }
  while (bin.size() % 4) bin += '\0';
  if (bin.size() > (size_t(1) << 31))
    return Status(Error::kResourceLimit, "glTF: the decoded EXT_meshopt_compression data exceeds 2 GiB", loc);
  doc["buffers"] = json::array({json{{"byteLength", bin.size()}}});
  drop_images_without_data(doc);
  drop_extension_name(doc, "extensionsUsed", "EXT_meshopt_compression");
  drop_extension_name(doc, "extensionsRequired", "EXT_meshopt_compression");

  std::string text = doc.dump();
  while (text.size() % 4) text += ' ';
  glb->clear();
  glb->reserve(28 + text.size() + bin.size());
  *glb += "glTF";
  put_u32(*glb, 2);
  put_u32(*glb, uint32_t(12 + 8 + text.size() + 8 + bin.size()));
  put_u32(*glb, uint32_t(text.size()));
  *glb += "JSON";
  *glb += text;
  put_u32(*glb, uint32_t(bin.size()));
  *glb += std::string("BIN\0", 4);
  *glb += bin;
  *changed = true;
  return Status::ok();
}

}  // namespace geom::detail
