#pragma once
/// Slicemap files streamed from the 64-bit column words: no byte-per-voxel
/// copy of the grid in memory, unpacking and run-length encoding in parallel,
/// writing overlapped with the unpacking (.npy, binvox), or a sparse OpenVDB
/// tree built from the words (.vdb). The bytes do not depend on the thread
/// count. Writes are atomic (geom::AtomicWriter).

#include <array>
#include <string>

#include "geom/status.h"
#include "vis/slicemap.h"

namespace vis {

/// `.npy` of a slicemap (SPEC.md): uint8 0/1 of shape (NX, NY, NZ) in C
/// order, or with `packed` uint8 of shape (NX, NY, ceil(NZ/8)) where bit b
/// (least significant first) of byte m in row (i, j) is voxel (i, j, 8m + b):
/// `numpy.unpackbits(a, axis=2, bitorder='little')[..., :NZ]` is the dense grid.
geom::Status write_slicemap_npy(const std::string& path, const Slicemap& s, bool packed = false);

/// binvox v1 of a slicemap: the same bytes as encode_binvox of its dense grid
/// (padded to a cube of dim = max(NX, NY, NZ), y fastest, then z, then x),
/// run-length encoded from the words.
geom::Status write_slicemap_binvox(const std::string& path, const Slicemap& s, const std::array<double, 3>& translate,
                                   double scale);

/// OpenVDB `.vdb` of a slicemap: one `openvdb::BoolGrid` named `grid_name`
/// (background false, class GRID_UNKNOWN) whose active voxels, all true, are
/// the set voxels at index (i, j, k) = world voxel indices; its linear
/// transform (ScaleTranslateMap, or UniformScaleTranslateMap for cubic
/// cells) maps index (i, j, k) to the voxel centre min + (i + 0.5) · h.
/// Sparse: built 8³ leaf by 8³ leaf from the words (empty words skipped, 64
/// columns at a time; full 8³ blocks become tiles, merged upwards by
/// tools::prune), so a file costs what its surface costs, about 204 bytes
/// per partly set 8³ block (bool leaves are stored uncompressed). Metadata:
/// creator "viscell", grid_res (Vec3i), grid_min and grid_max (Vec3d), and
/// OpenVDB's file_* statistics. The bytes do not depend on the thread count
/// (the header's UUID, random in OpenVDB, is a digest of the rest of the
/// file). The file is assembled in memory, then written atomically ("-" =
/// standard output). OpenVDB lives in the module viscell_vdb.so, loaded on
/// the first call (0.1-0.2 s here; linked in, it would cost every process
/// 75 ms at startup). Errors: kUnsupported for a perspective grid (frustum cells:
/// no affine transform), local slicing, or no loadable module;
/// kResourceLimit out of memory; kInternal when OpenVDB fails; kIo.
geom::Status write_slicemap_vdb(const std::string& path, const Slicemap& s, const std::string& grid_name = "voxels");

}  // namespace vis
