#pragma once
// A line-oriented tokenizer over an in-memory file for the text formats (OBJ,
// OFF, ASCII PLY and STL). It tracks the 1-based line number for messages and
// parses numbers with std::from_chars (locale-independent, exact rounding).

#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>

#include "geom/status.h"

namespace geom::detail {

class TextScanner {
 public:
  TextScanner(std::string_view bytes, std::string path, size_t start = 0)
      : s_(bytes), path_(std::move(path)), pos_(start) {}

  /// Moves to the next line that is not empty; `comment` starts a comment to
  /// the end of line (0 = none). Returns false at end of file.
  bool next_line(char comment = '#');
  /// A line ending in a backslash continues on the next one (OBJ); joined with a space.
  void set_line_continuation(bool on) { continuation_ = on; }
  /// The current line, without the line break and without the comment.
  std::string_view line() const { return line_; }
  int64_t line_number() const { return line_no_; }
  size_t offset() const { return pos_; }  ///< byte offset just past the current line

  /// Tokens of the current line, consumed left to right.
  bool next_token(std::string_view& tok);
  bool at_line_end();  ///< true if only whitespace remains on the current line

  FileLoc loc() const { return FileLoc{path_, line_no_, -1}; }
  Status error(const std::string& msg) const { return bad_input(msg, loc()); }

  /// Parses the whole token as a number; false when it is not one.
  static bool to_double(std::string_view tok, double& out);
  static bool to_int64(std::string_view tok, int64_t& out);

 private:
  std::string_view s_;
  std::string path_;
  size_t pos_ = 0;
  int64_t line_no_ = 0;
  std::string_view line_;
  size_t tok_pos_ = 0;
  bool continuation_ = false;
  std::string joined_;  // a continued line, put together
};

/// 'tok' for messages, cut to 40 characters (built by appending: GCC 12
/// warns falsely, -Wrestrict, on "'" + std::string(...)).
std::string quoted(std::string_view t);
/// "0x1f" for a byte in messages.
std::string describe_byte(unsigned char c);
/// 1-based line number of byte offset `off` in `s`.
int64_t line_of_offset(std::string_view s, size_t off);

/// Checks that `bytes` is valid UTF-8 without NUL; returns the offset of the
/// first invalid byte, or -1. Text formats reject binary garbage with it.
int64_t first_invalid_utf8(std::string_view bytes);
/// kBadInput "byte 0x.. is not UTF-8 text<where>" with the line and offset of
/// the first invalid byte of `bytes` from `start` on; ok when there is none.
Status check_utf8_text(std::string_view bytes, size_t start, const std::string& path, std::string_view where);

}  // namespace geom::detail
