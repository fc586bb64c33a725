// Whole-file reads and atomic writes (temporary file in the target folder, then rename).
#include "geom/file_util.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <sstream>

namespace geom {

namespace fs = std::filesystem;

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
  return data;
}

Status write_file_atomic(const std::string& path, const std::string& bytes) {
  fs::path target(path);
  fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::random_device rd;
  // Built with append: GCC 12 warns falsely (-Wrestrict, bug 105651) on "." + std::string.
  std::string name(1, '.');
  name.append(target.filename().string()).append(".tmp").append(std::to_string(::getpid()));
  name.append("_").append(std::to_string(rd()));
  fs::path tmp = dir / name;
  {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) return Status(Error::kIo, std::string("cannot create: ") + std::strerror(errno), FileLoc{path});
    bool ok = bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    ok = (std::fflush(f) == 0) && ok;
    ok = (::fsync(::fileno(f)) == 0) && ok;
    ok = (std::fclose(f) == 0) && ok;
    if (!ok) {
      std::error_code ec;
      fs::remove(tmp, ec);
      return Status(Error::kIo, "write failed (disk full?)", FileLoc{path});
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return Status(Error::kIo, "cannot rename temporary file into place: " + ec.message(), FileLoc{path});
  }
  return Status::ok();
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace geom
