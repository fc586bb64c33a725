#pragma once
/// Whole-file reads and atomic writes, shared by every component that
/// touches files.

#include <cstdint>
#include <string>
#include <string_view>

#include "geom/status.h"

namespace geom {

/// The default largest file read whole.
inline constexpr uint64_t kMaxFileBytes = uint64_t(16) << 30;

/// Reads a whole file ("-" = standard input); a path ending in ".gz" is
/// decompressed (gzip, concatenated members too). Fails with kIo when it
/// cannot be opened, kBadInput when its gzip data is broken, and
/// kResourceLimit when it (decompressed) is larger than `max_bytes`.
Result<std::string> read_file(const std::string& path, uint64_t max_bytes = kMaxFileBytes);

/// A whole file's bytes, read-only: a private memory map of a regular file
/// (no copy: the page cache's pages are mapped; the input's parse reads
/// them where the kernel holds them), or an owned string for standard
/// input, a .gz (decompressed) and files that cannot be mapped. A mapped file
/// rewritten by another process while it is parsed changes under the parser
/// (and truncating it raises SIGBUS, as for every mmap reader): parsers stay
/// within the bytes they were given, and changed_since_mapped() lets the
/// caller refuse a result read from a file that changed.
class FileBytes {
 public:
  FileBytes() = default;
  explicit FileBytes(std::string owned);
  FileBytes(FileBytes&& o) noexcept;
  FileBytes& operator=(FileBytes&& o) noexcept;
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  ~FileBytes();

  std::string_view view() const { return {data_, size_}; }
  const char* data() const { return data_; }
  size_t size() const { return size_; }
  bool mapped() const { return mapped_; }
  /// A mapped file whose size, modification time or inode differ now from
  /// when it was mapped (false for owned bytes).
  bool changed_since_mapped() const;

 private:
  friend Result<FileBytes> map_file(const std::string& path, uint64_t max_bytes);
  void release();
  std::string owned_;
  const char* data_ = "";
  size_t size_ = 0;
  bool mapped_ = false;
  std::string path_;  // of a mapped file, with what stat said when it was mapped
  int64_t mtime_ns_ = 0;
  uint64_t inode_ = 0;
};

/// read_file's bytes without copying them where the file can be mapped
/// (same errors, same .gz and "-" handling).
Result<FileBytes> map_file(const std::string& path, uint64_t max_bytes = kMaxFileBytes);

/// Maps `path` whole and returns decode(bytes, path, args...): the read_X
/// of every decode_X (the file's errors, or the decoder's naming `path`).
template <class Decode, class... Args>
auto decode_file(const std::string& path, uint64_t max_bytes, Decode&& decode, const Args&... args)
    -> decltype(decode(std::string_view(), path, args...)) {
  Result<FileBytes> bytes = map_file(path, max_bytes);
  if (!bytes) return bytes.status();
  return decode(bytes->view(), path, args...);
}

/// Makes standard output the data stream of "-" outputs: what the process
/// writes to standard output from now on (reports, summaries) goes to
/// standard error instead (SPEC.md). Refuses (kInvalidArgument) when standard
/// output is a terminal: data is never written to one. Safe to call again.
Status reserve_stdout_for_data();

/// A file written in pieces, atomically: the bytes go to a temporary file in
/// the folder of `path`, and commit() renames it over `path` (after an fsync
/// when durable writes are on). Destroyed without a commit, or after a failed
/// write, the temporary is removed and `path` is untouched. Writes go straight
/// to the file descriptor: callers hand over large blocks.
class AtomicWriter {
 public:
  /// Creates the temporary. Errors: kIo naming `path`. "-" writes the data
  /// stream of reserve_stdout_for_data (reserving it if needed) directly.
  static Result<AtomicWriter> open(const std::string& path);
  AtomicWriter(AtomicWriter&& o) noexcept;
  AtomicWriter& operator=(AtomicWriter&& o) noexcept;
  AtomicWriter(const AtomicWriter&) = delete;
  AtomicWriter& operator=(const AtomicWriter&) = delete;
  ~AtomicWriter();

  Status write(const void* data, size_t size);
  Status write(std::string_view bytes) { return write(bytes.data(), bytes.size()); }
  /// Closes the temporary and renames it into place.
  Status commit();
  uint64_t bytes_written() const { return written_; }

 private:
  AtomicWriter() = default;
  void discard();
  int fd_ = -1;
  std::string path_, tmp_;
  uint64_t written_ = 0;
};

/// Whether AtomicWriter::commit (and so every writer) fsyncs before the
/// rename. Off by default, as np.save and cp: the rename alone keeps readers
/// from seeing a partial file; fsync adds that a power loss right after the
/// command cannot lose it (docs/BENCHMARKS.md gives the cost).
void set_durable_writes(bool on);
bool durable_writes();

/// Writes `bytes` to a temporary file in the folder of `path` and renames it
/// over `path` (AtomicWriter). On any failure the temporary is removed and
/// `path` is untouched.
Status write_file_atomic(const std::string& path, const std::string& bytes);

/// Lower-case extension without the dot ("mesh.PLY" -> "ply"); "" if none.
std::string lower_extension(const std::string& path);

}  // namespace geom
