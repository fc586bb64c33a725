// Status messages and the abort of a failed internal check.
#include "geom/status.h"

#include <cstdio>
#include <cstdlib>

namespace geom {

const char* error_name(Error e) {
  switch (e) {
    case Error::kOk: return "ok";
    case Error::kBadInput: return "bad input";
    case Error::kIo: return "i/o error";
    case Error::kUnsupported: return "unsupported";
    case Error::kInvalidArgument: return "invalid argument";
    case Error::kResourceLimit: return "resource limit";
    case Error::kCheckFailed: return "check failed";
    case Error::kInternal: return "internal error";
    case Error::kCancelled: return "cancelled";
  }
  return "unknown";
}

std::string FileLoc::to_string() const {
  if (line > 0) return path + ":" + std::to_string(line);
  if (byte >= 0) return path + ": byte " + std::to_string(byte);
  return path;
}

std::string Status::to_string() const {
  if (is_ok()) return "ok";
  if (loc_ && !loc_->path.empty()) return loc_->to_string() + ": " + message_;
  return message_;
}

void check_failed(const char* expr, const char* file, int line) {
  std::fprintf(stderr, "internal check failed: %s at %s:%d\n", expr, file, line);
  std::abort();
}

void check_op_failed(const char* expr, const std::string& lhs, const std::string& rhs, const char* file, int line) {
  std::fprintf(stderr, "internal check failed: %s (%s vs %s) at %s:%d\n", expr, lhs.c_str(), rhs.c_str(), file, line);
  std::abort();
}

}  // namespace geom
