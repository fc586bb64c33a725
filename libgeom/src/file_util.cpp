// Whole-file reads and atomic writes (temporary file in the target folder, then rename).
#include "geom/file_util.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <sstream>
#include <utility>

namespace geom {

namespace fs = std::filesystem;

namespace {

bool has_gz_suffix(const std::string& path) {
  return path.size() > 3 &&
         (path.compare(path.size() - 3, 3, ".gz") == 0 || path.compare(path.size() - 3, 3, ".GZ") == 0);
}

Result<std::string> gunzip(const std::string& gz, const std::string& path, uint64_t max_bytes) {
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK)
    return Status(Error::kInternal, "zlib: cannot start inflating", FileLoc{path});
  std::string out;
  // gzip's trailer holds the size mod 2^32: a first guess for the allocation.
  if (gz.size() >= 4) {
    uint32_t isize = 0;
    for (int i = 0; i < 4; ++i) isize |= uint32_t(uint8_t(gz[gz.size() - 4 + size_t(i)])) << (8 * i);
    out.reserve(std::min<uint64_t>(isize, max_bytes));
  }
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(gz.data()));
  size_t in_left = gz.size();
  char buf[1 << 16];
  int rc = Z_OK;
  while (true) {
    if (zs.avail_in == 0 && in_left > 0) {
      zs.avail_in = uInt(std::min<size_t>(in_left, size_t(1) << 30));
      in_left -= zs.avail_in;
    }
    zs.next_out = reinterpret_cast<Bytef*>(buf);
    zs.avail_out = sizeof buf;
    rc = inflate(&zs, Z_NO_FLUSH);
    out.append(buf, sizeof buf - zs.avail_out);
    if (out.size() > max_bytes) {
      inflateEnd(&zs);
      return Status(Error::kResourceLimit,
                    "decompressed, the file exceeds the limit of " + std::to_string(max_bytes) + " bytes",
                    FileLoc{path});
    }
    if (rc == Z_STREAM_END) {
      if (zs.avail_in == 0 && in_left == 0) break;
      inflateReset(&zs);  // another gzip member follows
      continue;
    }
    if (rc != Z_OK && rc != Z_BUF_ERROR) break;
    if (rc == Z_BUF_ERROR && zs.avail_in == 0 && in_left == 0) break;  // truncated
  }
  const int64_t at = int64_t(zs.total_in);
  inflateEnd(&zs);
  if (rc != Z_STREAM_END)
    return Status(Error::kBadInput, std::string("gzip data is ") + (rc == Z_BUF_ERROR ? "truncated" : "corrupt"),
                  FileLoc{path, 0, at});
  return out;
}

}  // namespace

Result<std::string> read_file(const std::string& path, uint64_t max_bytes) {
  if (path == "-") {
    std::string data((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
    if (data.size() > max_bytes) return Status(Error::kResourceLimit, "standard input is larger than the limit");
    return data;
  }
  std::error_code ec;
  if (fs::is_directory(path, ec)) return Status(Error::kIo, "is a directory", FileLoc{path});
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status(Error::kIo, std::string("cannot open: ") + std::strerror(errno), FileLoc{path});
  in.seekg(0, std::ios::end);
  std::streamoff size = in.tellg();
  if (size < 0) return Status(Error::kIo, "cannot determine the file size", FileLoc{path});
  if (uint64_t(size) > max_bytes)
    return Status(Error::kResourceLimit,
                  "file of " + std::to_string(size) + " bytes exceeds the limit of " + std::to_string(max_bytes),
                  FileLoc{path});
  in.seekg(0);
  std::string data(static_cast<size_t>(size), '\0');
  if (size > 0 && !in.read(data.data(), size)) return Status(Error::kIo, "read failed", FileLoc{path});
  if (has_gz_suffix(path)) return gunzip(data, path, max_bytes);
  return data;
}

FileBytes::FileBytes(std::string owned) : owned_(std::move(owned)) {
  data_ = owned_.data();
  size_ = owned_.size();
}

FileBytes::FileBytes(FileBytes&& o) noexcept { *this = std::move(o); }

FileBytes& FileBytes::operator=(FileBytes&& o) noexcept {
  if (this == &o) return *this;
  release();
  mapped_ = o.mapped_;
  size_ = o.size_;
  path_ = std::move(o.path_);
  mtime_ns_ = o.mtime_ns_;
  inode_ = o.inode_;
  if (mapped_) {
    data_ = o.data_;
  } else {
    owned_ = std::move(o.owned_);
    data_ = owned_.data();
  }
  o.mapped_ = false;
  o.owned_.clear();
  o.data_ = "";
  o.size_ = 0;
  return *this;
}

FileBytes::~FileBytes() { release(); }

bool FileBytes::changed_since_mapped() const {
  if (!mapped_) return false;
  struct stat st {};
  if (::stat(path_.c_str(), &st) != 0) return true;
  return uint64_t(st.st_size) != size_ || uint64_t(st.st_ino) != inode_ ||
         int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec != mtime_ns_;
}

void FileBytes::release() {
  if (mapped_) ::munmap(const_cast<char*>(data_), size_);
  mapped_ = false;
  owned_.clear();
  data_ = "";
  size_ = 0;
}

Result<FileBytes> map_file(const std::string& path, uint64_t max_bytes) {
  auto by_reading = [&]() -> Result<FileBytes> {
    Result<std::string> bytes = read_file(path, max_bytes);
    if (!bytes) return bytes.status();
    return FileBytes(std::move(*bytes));
  };
  if (path == "-" || has_gz_suffix(path)) return by_reading();
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return by_reading();  // read_file names the error
  struct stat st {};
  // Only non-empty regular files are mapped (pipes, devices and /proc files report no size).
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_size <= 0) {
    ::close(fd);
    return by_reading();
  }
  if (uint64_t(st.st_size) > max_bytes) {
    ::close(fd);
    return Status(Error::kResourceLimit,
                  "file of " + std::to_string(st.st_size) + " bytes exceeds the limit of " + std::to_string(max_bytes),
                  FileLoc{path});
  }
  // MAP_POPULATE maps the cached pages now, instead of one page fault per 4 KiB while parsing.
  void* m = ::mmap(nullptr, size_t(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
  ::close(fd);
  if (m == MAP_FAILED) return by_reading();
  FileBytes f;
  f.data_ = static_cast<const char*>(m);
  f.size_ = size_t(st.st_size);
  f.mapped_ = true;
  f.path_ = path;
  f.mtime_ns_ = int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  f.inode_ = uint64_t(st.st_ino);
  return f;
}

namespace {
std::atomic<bool> g_durable{false};
int g_data_fd = -1;  // the original standard output, once reserved for "-" outputs
}  // namespace

Status reserve_stdout_for_data() {
  if (g_data_fd >= 0) return Status::ok();
  if (::isatty(STDOUT_FILENO))
    return Status(Error::kInvalidArgument,
                  "standard output is a terminal: data is not written to one (redirect it with > FILE or | "
                  "COMMAND, or give a file name)");
  std::fflush(stdout);
  std::cout.flush();
  g_data_fd = ::dup(STDOUT_FILENO);
  if (g_data_fd < 0 || ::dup2(STDERR_FILENO, STDOUT_FILENO) < 0)
    return Status(Error::kIo, std::string("cannot redirect standard output: ") + std::strerror(errno));
  return Status::ok();
}

void set_durable_writes(bool on) { g_durable = on; }
bool durable_writes() { return g_durable; }

Result<AtomicWriter> AtomicWriter::open(const std::string& path) {
  if (path == "-") {
    VISCELL_RETURN_IF_ERROR(reserve_stdout_for_data());
    AtomicWriter w;
    w.path_ = path;
    w.fd_ = g_data_fd;
    return w;
  }
  fs::path target(path);
  fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::random_device rd;
  // Built with append: GCC 12 warns falsely (-Wrestrict, bug 105651) on "." + std::string.
  std::string name(1, '.');
  name.append(target.filename().string()).append(".tmp").append(std::to_string(::getpid()));
  name.append("_").append(std::to_string(rd()));
  AtomicWriter w;
  w.path_ = path;
  w.tmp_ = (dir / name).string();
  w.fd_ = ::open(w.tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (w.fd_ < 0) return Status(Error::kIo, std::string("cannot create: ") + std::strerror(errno), FileLoc{path});
  return w;
}

AtomicWriter::AtomicWriter(AtomicWriter&& o) noexcept
    : fd_(std::exchange(o.fd_, -1)), path_(std::move(o.path_)), tmp_(std::move(o.tmp_)), written_(o.written_) {}

AtomicWriter& AtomicWriter::operator=(AtomicWriter&& o) noexcept {
  if (this != &o) {
    discard();
    fd_ = std::exchange(o.fd_, -1);
    path_ = std::move(o.path_);
    tmp_ = std::move(o.tmp_);
    written_ = o.written_;
  }
  return *this;
}

AtomicWriter::~AtomicWriter() { discard(); }

void AtomicWriter::discard() {
  if (fd_ < 0) return;
  if (tmp_.empty()) {  // standard output: what went out stays out; the stream stays open
    fd_ = -1;
    return;
  }
  ::close(fd_);
  fd_ = -1;
  std::error_code ec;
  fs::remove(tmp_, ec);
}

Status AtomicWriter::write(const void* data, size_t size) {
  if (fd_ < 0) return Status(Error::kIo, "write after a failed write or a commit", FileLoc{path_});
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd_, p, std::min<size_t>(size, size_t(1) << 30));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n < 0 ? std::strerror(errno) : "no progress";
      discard();
      return Status(Error::kIo, "write failed (disk full?): " + why, FileLoc{path_});
    }
    p += n, size -= size_t(n), written_ += uint64_t(n);
  }
  return Status::ok();
}

Status AtomicWriter::commit() {
  if (fd_ < 0) return Status(Error::kIo, "commit after a failed write", FileLoc{path_});
  if (tmp_.empty()) {
    fd_ = -1;
    return Status::ok();
  }
  if (g_durable && ::fsync(fd_) != 0) {
    const std::string why = std::strerror(errno);
    discard();
    return Status(Error::kIo, "fsync failed: " + why, FileLoc{path_});
  }
  const int rc = ::close(std::exchange(fd_, -1));
  std::error_code ec;
  if (rc != 0) {
    fs::remove(tmp_, ec);
    return Status(Error::kIo, "write failed (disk full?)", FileLoc{path_});
  }
  fs::rename(tmp_, path_, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(tmp_, ec);
    return Status(Error::kIo, "cannot rename temporary file into place: " + why, FileLoc{path_});
  }
  return Status::ok();
}

Status write_file_atomic(const std::string& path, const std::string& bytes) {
  Result<AtomicWriter> w = AtomicWriter::open(path);
  if (!w) return w.status();
  VISCELL_RETURN_IF_ERROR(w->write(bytes));
  return w->commit();
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace geom
