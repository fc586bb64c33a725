// OpenVDB output of a slicemap (vis/slicemap_export.h): the checks, the module that builds and serializes
// the grid (viscell_vdb.so, loaded on first use: slicemap_vdb_module.h says why), and the atomic write.
#include <dlfcn.h>

#include <filesystem>
#include <future>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "geom/file_util.h"
#include "slicemap_vdb_module.h"
#include "vis/slicemap_export.h"

namespace vis {

using geom::Error;
using geom::Status;

namespace {

constexpr const char* kModuleName = "viscell_vdb.so";

struct VdbModule {
  detail::VdbEncodeFn encode = nullptr;
  std::string error;  ///< why no candidate loaded
};

// Installed: PREFIX/lib/viscell next to PREFIX/bin/viscell; in the build tree: where CMake put it.
std::vector<std::string> module_candidates() {
  std::vector<std::string> out;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back((exe.parent_path().parent_path() / "lib" / "viscell" / kModuleName).string());
#ifdef VISCELL_VDB_MODULE_PATH
  out.push_back(VISCELL_VDB_MODULE_PATH);
#endif
  return out;
}

// Loaded once per process and never unloaded (the grids it returns are freed by its code).
const VdbModule& vdb_module() {
  static const VdbModule module = [] {
    VdbModule m;
    for (const std::string& path : module_candidates()) {
      std::error_code ec;
      if (!std::filesystem::exists(path, ec)) {
        m.error += (m.error.empty() ? "" : "; ") + path + ": not found";
        continue;
      }
      void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) {
        m.error += (m.error.empty() ? "" : "; ") + std::string(::dlerror());
        continue;
      }
      if (void* sym = ::dlsym(handle, detail::kVdbModuleSymbol)) {
        m.encode = reinterpret_cast<detail::VdbEncodeFn>(sym);
        m.error.clear();
        return m;
      }
      m.error += (m.error.empty() ? "" : "; ") + path + ": no symbol " + detail::kVdbModuleSymbol;
      ::dlclose(handle);
    }
    return m;
  }();
  return module;
}

}  // namespace

Status write_slicemap_vdb(const std::string& path, const Slicemap& s, const std::string& grid_name) {
  const GridSpec& g = s.grid();
  if (g.perspective)
    return Status(Error::kUnsupported,
                  "a .vdb transform is affine and a perspective grid's cells are frustum cells; write a perspective "
                  "grid as .npy or .exr",
                  geom::FileLoc{path});
  if (s.slicing() == Slicing::kLocal)
    return Status(Error::kUnsupported,
                  "--slicing local: each column's cells span its own depth range, which no .vdb transform "
                  "describes; use --slicing uniform or write .npy or .exr",
                  geom::FileLoc{path});
  const VdbModule& module = vdb_module();
  if (!module.encode)
    return Status(Error::kUnsupported,
                  std::string("cannot load the OpenVDB writer ") + kModuleName + ": " + module.error,
                  geom::FileLoc{path});
  detail::VdbEncodeInput in;
  in.words = s.data();
  in.width = s.width();
  in.height = s.height();
  in.depth = s.depth();
  in.words_per_column = s.words_per_column();
  in.axis = g.axis;
  for (int a = 0; a < 3; ++a) {
    in.res[a] = g.res[a];
    in.min[a] = g.min[a];
    in.max[a] = g.max[a];
    in.cell[a] = g.cell_size(a);
  }
  in.grid_name = grid_name.c_str();
  std::string bytes, error;
  std::shared_ptr<const void> grid;
  switch (module.encode(in, bytes, grid, error)) {
    case detail::VdbEncodeResult::kOk: break;
    case detail::VdbEncodeResult::kOutOfMemory: return Status(Error::kResourceLimit, error, geom::FileLoc{path});
    default: return Status(Error::kInternal, error, geom::FileLoc{path});
  }
  // Freeing the tree's nodes takes about as long as writing the file (30 ms for 80k leaves): meanwhile, in
  // the background (the future waits on destruction). Where no thread can start, the grid goes here.
  std::future<void> freeing;
  try {
    freeing = std::async(std::launch::async, [p = std::move(grid)]() mutable { p.reset(); });
  } catch (const std::system_error&) {
  }
  return geom::write_file_atomic(path, bytes);
}

}  // namespace vis
