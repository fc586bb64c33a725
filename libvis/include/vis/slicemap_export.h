#pragma once
/// Slicemap files streamed from the 64-bit column words: no byte-per-voxel
/// copy of the grid in memory, unpacking and run-length encoding in parallel,
/// writing overlapped with the unpacking. The bytes do not depend on the
/// thread count. Writes are atomic (geom::AtomicWriter).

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

}  // namespace vis
