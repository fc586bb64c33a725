// The files of a billboard-cloud output (geom/billboard_texture.h
// encode_billboard_files): the mesh encoders of io_*.cpp, then what a
// billboard needs that a plain mesh does not say: the alpha mask (MTL map_d,
// glTF alphaMode MASK) and two-sided quads (glTF doubleSided), and the atlas
// pages beside the mesh or, in a GLB, inside its buffer.

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "geom/billboard_texture.h"
#include "geom/io.h"
#include "internal/formats.h"

namespace geom {
namespace {

using json = nlohmann::ordered_json;

bool is_billboard_material(const json& m) {
  return m.contains("name") && m["name"].is_string() && m["name"].get<std::string>().rfind("billboard_", 0) == 0;
}

// Billboards are seen from both sides; a textured one is cut out by its alpha.
void patch_materials(json& doc) {
  if (!doc.contains("materials")) return;
  for (json& m : doc["materials"]) {
    if (!is_billboard_material(m)) continue;
    m["doubleSided"] = true;
    if (m["pbrMetallicRoughness"].contains("baseColorTexture")) {
      m["alphaMode"] = "MASK";
      m["alphaCutoff"] = 0.5;
    }
  }
}

void put_u32(std::string& s, uint32_t v) {
  for (int k = 0; k < 4; ++k) s += char((v >> (8 * k)) & 0xff);
}
uint32_t get_u32(const std::string& s, size_t at) {
  uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v |= uint32_t(uint8_t(s[at + size_t(k)])) << (8 * k);
  return v;
}

// The GLB with its JSON patched and the pages appended to its buffer as images.
Result<std::string> patch_glb(const std::string& glb, const std::vector<std::string>& names,
                              const std::vector<std::string>& pngs) {
  if (glb.size() < 20 || glb.compare(0, 4, "glTF") != 0) return Status(Error::kInternal, "GLB encoder output");
  const uint32_t jlen = get_u32(glb, 12);
  json doc = json::parse(glb.substr(20, jlen));
  std::string bin;
  if (20 + size_t(jlen) + 8 <= glb.size()) {
    const uint32_t blen = get_u32(glb, 20 + jlen);
    bin = glb.substr(28 + jlen, blen);
  }
  patch_materials(doc);
  if (doc.contains("images")) {
    for (json& im : doc["images"]) {
      if (!im.contains("uri")) continue;
      for (size_t k = 0; k < names.size(); ++k) {
        if (im["uri"] != names[k]) continue;
        while (bin.size() % 4) bin += '\0';
        doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", pngs[k].size()}});
        bin += pngs[k];
        im.erase("uri");
        im["bufferView"] = doc["bufferViews"].size() - 1;
        im["mimeType"] = "image/png";
        break;  // the uri is gone: comparing it with the next names would insert "uri": null
      }
    }
  }
  while (bin.size() % 4) bin += '\0';
  if (!doc.contains("buffers") || doc["buffers"].empty()) doc["buffers"] = json::array({json::object()});
  doc["buffers"][0]["byteLength"] = bin.size();
  std::string js = doc.dump();
  while (js.size() % 4) js += ' ';
  const uint64_t total = 12 + 8 + uint64_t(js.size()) + 8 + uint64_t(bin.size());
  if (total > UINT32_MAX) return Status(Error::kResourceLimit, "GLB: the output would exceed 4 GiB");
  std::string out = "glTF";
  put_u32(out, 2);
  put_u32(out, uint32_t(total));
  put_u32(out, uint32_t(js.size()));
  put_u32(out, 0x4E4F534A);  // "JSON"
  out += js;
  put_u32(out, uint32_t(bin.size()));
  put_u32(out, 0x004E4942);  // "BIN\0"
  out += bin;
  return out;
}

// Every "map_Kd X" line followed by "map_d X": the alpha of the same RGBA page is the mask.
std::string patch_mtl(const std::string& mtl) {
  std::istringstream in(mtl);
  std::string line, out;
  while (std::getline(in, line)) {
    out += line + "\n";
    if (line.rfind("map_Kd ", 0) == 0) out += "map_d " + line.substr(7) + "\n";
  }
  return out;
}

}  // namespace

Result<std::vector<BillboardFile>> encode_billboard_files(const Mesh& textured, const std::string& path,
                                                          const std::string& format,
                                                          const std::vector<std::string>& page_names,
                                                          const std::vector<std::string>& png_pages, bool draco) {
  if (page_names.size() != png_pages.size())
    return Status(Error::kInvalidArgument, "one name per atlas page is needed");
  VISCELL_RETURN_IF_ERROR(detail::validate_mesh(textured, path));
  WriteOptions wo;
  wo.gltf_draco = draco;
  std::vector<BillboardFile> files;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  auto beside = [&](const std::string& name) { return (dir / name).string(); };
  if (format == "obj") {
    auto e = detail::encode_obj(textured, path, wo);
    if (!e) return e.status();
    files.push_back({path, std::move(e->bytes), "obj"});
    if (!e->sidecar_name.empty()) files.push_back({beside(e->sidecar_name), patch_mtl(e->sidecar_bytes), "mtl"});
  } else if (format == "gltf" || format == "glb") {
    auto e = detail::encode_gltf(textured, format == "glb", wo);
    if (!e) return e.status();
    if (format == "gltf") {
      json doc = json::parse(e->bytes);
      patch_materials(doc);
      files.push_back({path, doc.dump(1), "gltf"});
    } else {
      auto g = patch_glb(e->bytes + e->tail, page_names, png_pages);
      if (!g) return g.status();
      files.push_back({path, std::move(*g), "glb"});
      return files;  // the pages are inside
    }
  } else {
    return Status(Error::kInvalidArgument, "billboard clouds are written as obj, gltf or glb");
  }
  for (size_t k = 0; k < page_names.size(); ++k) files.push_back({beside(page_names[k]), png_pages[k], "png"});
  return files;
}

}  // namespace geom
