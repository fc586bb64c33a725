#pragma once
/// Whole-file reads and atomic writes, shared by every component that
/// touches files.

#include <cstdint>
#include <string>

#include "geom/status.h"

namespace geom {

/// The default largest file read whole.
inline constexpr uint64_t kMaxFileBytes = uint64_t(16) << 30;

/// Reads a whole file ("-" = standard input). Fails with kIo when it cannot
/// be opened and kResourceLimit when it is larger than `max_bytes`.
Result<std::string> read_file(const std::string& path, uint64_t max_bytes = kMaxFileBytes);

/// Reads `path` whole and returns decode(bytes, path, args...): the read_X
/// of every decode_X (the file's errors, or the decoder's naming `path`).
template <class Decode, class... Args>
auto decode_file(const std::string& path, uint64_t max_bytes, Decode&& decode, const Args&... args)
    -> decltype(decode(std::string(), path, args...)) {
  Result<std::string> bytes = read_file(path, max_bytes);
  if (!bytes) return bytes.status();
  return decode(*bytes, path, args...);
}

/// Writes `bytes` to a temporary file in the folder of `path`, flushes it and
/// renames it over `path`. On any failure the temporary is removed and
/// `path` is untouched.
Status write_file_atomic(const std::string& path, const std::string& bytes);

/// Lower-case extension without the dot ("mesh.PLY" -> "ply"); "" if none.
std::string lower_extension(const std::string& path);

}  // namespace geom
