// The interface of viscell_vdb.so, the module that holds everything OpenVDB
// (libvis/vdb/slicemap_vdb_module.cpp), loaded by write_slicemap_vdb on first
// use. Debian's libopenvdb is linked with BIND_NOW: linked into viscell, its
// 69k symbol relocations cost every process about 70 ms at startup (measured:
// an empty program 1.8 ms, linked to libopenvdb 70 ms), whatever the command.
// Module and loader are built together (same compiler, same libstdc++), so
// C++ types cross the boundary; kVdbModuleAbi guards against a stale module.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace vis::detail {

inline constexpr int kVdbModuleAbi = 1;
inline constexpr const char* kVdbModuleSymbol = "viscell_vdb_encode";

/// A slicemap's words and its orthographic grid, as plain data.
struct VdbEncodeInput {
  int abi = kVdbModuleAbi;
  const uint64_t* words = nullptr;  ///< Slicemap::data(): column (u, v) at (v · width + u) · words_per_column
  int width = 0, height = 0, depth = 0, words_per_column = 0;
  int axis = 2;            ///< column axis: (u, v, s) = (axis + 1, axis + 2, axis) mod 3
  int res[3] = {0, 0, 0};  ///< NX, NY, NZ
  double min[3] = {0, 0, 0}, max[3] = {1, 1, 1};
  double cell[3] = {1, 1, 1};  ///< GridSpec::cell_size(a)
  const char* grid_name = "voxels";
};

enum class VdbEncodeResult : int { kOk = 0, kOutOfMemory = 1, kFailed = 2, kAbiMismatch = 3 };

/// viscell_vdb_encode: the whole .vdb file in `bytes`. `keep_alive` receives
/// the grid, whose nodes the caller frees (resets) while it writes the bytes.
/// On failure, `error` says why.
using VdbEncodeFn = VdbEncodeResult (*)(const VdbEncodeInput& in, std::string& bytes,
                                        std::shared_ptr<const void>& keep_alive, std::string& error);

}  // namespace vis::detail
