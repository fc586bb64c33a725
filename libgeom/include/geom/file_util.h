#pragma once
/// Whole-file reads and atomic writes, shared by every component that
/// touches files.

#include <cstdint>
#include <string>

#include "geom/status.h"

namespace geom {

/// Reads a whole file ("-" = standard input). Fails with kIo when it cannot
/// be opened and kResourceLimit when it is larger than `max_bytes`.
Result<std::string> read_file(const std::string& path, uint64_t max_bytes = uint64_t(16) << 30);

/// Writes `bytes` to a temporary file in the folder of `path`, flushes it and
/// renames it over `path`. On any failure the temporary is removed and
/// `path` is untouched.
Status write_file_atomic(const std::string& path, const std::string& bytes);

/// Lower-case extension without the dot ("mesh.PLY" -> "ply"); "" if none.
std::string lower_extension(const std::string& path);

}  // namespace geom
