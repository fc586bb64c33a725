#pragma once
/// Errors without exceptions across the library boundary.
///
/// Every fallible public function returns `Status` or `Result<T>`. An error
/// carries a kind (`Error`), a human message, and where known the place in
/// an input file (`FileLoc`: path plus line or byte offset).

#include <charconv>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

namespace geom {

/// Kinds of failure. The CLI maps them to exit codes (SPEC.md):
/// kBadInput -> 2, kResourceLimit -> 4, kCheckFailed -> 3, the rest -> 2/1.
enum class Error {
  kOk = 0,
  kBadInput,         ///< malformed or unsupported input data
  kIo,               ///< the file could not be opened, read or written
  kUnsupported,      ///< a valid request this build cannot serve
  kInvalidArgument,  ///< a caller-supplied option is out of range
  kResourceLimit,    ///< a memory or size limit would be exceeded
  kCheckFailed,      ///< a verification found mismatches
  kInternal,         ///< a bridged library failed unexpectedly
  kCancelled,        ///< the caller cancelled through geom::Progress
};

const char* error_name(Error e);

/// A position in an input file. `line` is 1-based (0 = unknown); `byte` is
/// the 0-based byte offset (-1 = unknown).
struct FileLoc {
  std::string path;
  int64_t line = 0;
  int64_t byte = -1;
  std::string to_string() const;  ///< "path:line" or "path: byte N" or "path"
};

/// Something a reader tolerated or a command chose for the user: reported, not an error.
/// `code` is a stable identifier (e.g. "stl_trailing_bytes"), `message` says what happened.
struct Warning {
  std::string code;
  std::string message;
  FileLoc location;
};

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error e, std::string message, std::optional<FileLoc> loc = std::nullopt)
      : error_(e), message_(std::move(message)), loc_(std::move(loc)) {}

  static Status ok() { return {}; }
  bool is_ok() const { return error_ == Error::kOk; }
  explicit operator bool() const { return is_ok(); }
  Error error() const { return error_; }
  const std::string& message() const { return message_; }
  const std::optional<FileLoc>& loc() const { return loc_; }
  /// "file:line: message" — one line, suitable after "error: ".
  std::string to_string() const;

 private:
  Error error_ = Error::kOk;
  std::string message_;
  std::optional<FileLoc> loc_;
};

inline Status bad_input(std::string msg, FileLoc loc) {
  return Status(Error::kBadInput, std::move(msg), std::move(loc));
}

/// A value or the Status that explains why there is none.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}
  Result(Status s) : v_(std::move(s)) {}
  bool is_ok() const { return v_.index() == 0; }
  explicit operator bool() const { return is_ok(); }
  const T& value() const& { return std::get<0>(v_); }
  T& value() & { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }
  /// The error, or an ok Status. A reference, so `r.status().loc()` is safe.
  const Status& status() const {
    static const Status kOkStatus;
    return is_ok() ? kOkStatus : std::get<1>(v_);
  }

 private:
  std::variant<T, Status> v_;
};

/// Programmer errors (never input errors): always on, abort with a message.
[[noreturn]] void check_failed(const char* expr, const char* file, int line);
/// The same for a comparison, with both values printed.
[[noreturn]] void check_op_failed(const char* expr, const std::string& lhs, const std::string& rhs, const char* file,
                                  int line);

namespace detail {
/// A value for a failed check's message: numbers exactly (shortest round
/// trip), enums by their integer, anything else as "(value)".
template <class T>
std::string check_value(const T& v) {
  if constexpr (std::is_floating_point_v<T>) {
    char buf[32];
    return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
  } else if constexpr (std::is_enum_v<T>) {
    return std::to_string(static_cast<long long>(v));
  } else if constexpr (std::is_integral_v<T>) {
    return std::to_string(v);
  } else {
    return "(value)";
  }
}
template <class A, class B, class Op>
void check_op(const A& a, const B& b, Op op, const char* expr, const char* file, int line) {
  if (!op(a, b)) check_op_failed(expr, check_value(a), check_value(b), file, line);
}
}  // namespace detail
}  // namespace geom

#define VISCELL_CHECK(cond) ((cond) ? (void)0 : ::geom::check_failed(#cond, __FILE__, __LINE__))
/// Invariants between two values (always on): on failure both are printed,
/// as meshoptimizer and pbrt-v4 assert their preconditions.
#define VISCELL_CHECK_OP(a, b, op)                                                                                     \
  ::geom::detail::check_op((a), (b), [](const auto& x, const auto& y) { return x op y; }, #a " " #op " " #b, __FILE__, \
                           __LINE__)
#define VISCELL_CHECK_EQ(a, b) VISCELL_CHECK_OP(a, b, ==)
#define VISCELL_CHECK_NE(a, b) VISCELL_CHECK_OP(a, b, !=)
#define VISCELL_CHECK_LT(a, b) VISCELL_CHECK_OP(a, b, <)
#define VISCELL_CHECK_LE(a, b) VISCELL_CHECK_OP(a, b, <=)
#define VISCELL_CHECK_GT(a, b) VISCELL_CHECK_OP(a, b, >)
#define VISCELL_CHECK_GE(a, b) VISCELL_CHECK_OP(a, b, >=)
#ifdef NDEBUG
#define VISCELL_DCHECK(cond) ((void)0)
#else
#define VISCELL_DCHECK(cond) VISCELL_CHECK(cond)
#endif
#define VISCELL_RETURN_IF_ERROR(expr) \
  do {                                \
    ::geom::Status _st = (expr);      \
    if (!_st.is_ok()) return _st;     \
  } while (0)
