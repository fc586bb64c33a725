// The line tokenizer of the text mesh formats, and the byte checks they share.
#include "internal/text_scanner.h"

#include <algorithm>
#include <cstring>

namespace geom::detail {

namespace {
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
}  // namespace

bool TextScanner::next_line(char comment) {
  while (pos_ < s_.size()) {
    size_t end = s_.find('\n', pos_);
    if (end == std::string::npos) end = s_.size();
    std::string_view l(s_.data() + pos_, end - pos_);
    pos_ = end < s_.size() ? end + 1 : end;
    ++line_no_;
    auto continued = [](std::string_view x) {
      while (!x.empty() && x.back() == '\r') x.remove_suffix(1);
      return !x.empty() && x.back() == '\\';
    };
    if (continuation_ && continued(l)) {
      joined_.clear();
      while (continued(l)) {
        while (l.back() == '\r') l.remove_suffix(1);
        joined_.append(l.substr(0, l.size() - 1)).push_back(' ');
        if (pos_ >= s_.size()) {
          l = {};
          break;
        }
        end = s_.find('\n', pos_);
        if (end == std::string::npos) end = s_.size();
        l = std::string_view(s_.data() + pos_, end - pos_);
        pos_ = end < s_.size() ? end + 1 : end;
        ++line_no_;
      }
      joined_.append(l);
      l = joined_;
    }
    if (comment) {
      size_t c = l.find(comment);
      if (c != std::string_view::npos) l = l.substr(0, c);
    }
    while (!l.empty() && is_space(l.back())) l.remove_suffix(1);
    size_t b = 0;
    while (b < l.size() && is_space(l[b])) ++b;
    l.remove_prefix(b);
    if (l.empty()) continue;
    line_ = l;
    tok_pos_ = 0;
    return true;
  }
  line_ = {};
  return false;
}

bool TextScanner::next_token(std::string_view& tok) {
  while (tok_pos_ < line_.size() && is_space(line_[tok_pos_])) ++tok_pos_;
  if (tok_pos_ >= line_.size()) return false;
  size_t b = tok_pos_;
  while (tok_pos_ < line_.size() && !is_space(line_[tok_pos_])) ++tok_pos_;
  tok = line_.substr(b, tok_pos_ - b);
  return true;
}

bool TextScanner::at_line_end() {
  while (tok_pos_ < line_.size() && is_space(line_[tok_pos_])) ++tok_pos_;
  return tok_pos_ >= line_.size();
}

bool TextScanner::to_double(std::string_view tok, double& out) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  auto r = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}

bool TextScanner::to_int64(std::string_view tok, int64_t& out) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  auto r = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}

std::string quoted(std::string_view t) {
  std::string q(1, '\'');
  q.append(t.substr(0, 40));
  q += '\'';
  return q;
}

std::string describe_byte(unsigned char c) {
  static const char* kHex = "0123456789abcdef";
  std::string s("0x");
  s += kHex[c >> 4];
  s += kHex[c & 15];
  return s;
}

int64_t line_of_offset(std::string_view s, size_t off) {
  return 1 + std::count(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(std::min(off, s.size())), '\n');
}

int64_t first_invalid_utf8(std::string_view s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  size_t n = s.size(), i = 0;
  while (i < n) {
    // ASCII bytes, none of them NUL, 32 and then 8 at a time (the common case of text meshes).
    const uint64_t high = 0x8080808080808080ull, ones = 0x0101010101010101ull;
    while (i + 32 <= n) {
      uint64_t w[4];
      std::memcpy(w, p + i, 32);
      // A word without high bits has a NUL byte exactly when (w - ones) & ~w has a high bit there.
      const uint64_t any_high = (w[0] | w[1] | w[2] | w[3]) & high;
      const uint64_t any_nul =
          ((w[0] - ones) & ~w[0]) | ((w[1] - ones) & ~w[1]) | ((w[2] - ones) & ~w[2]) | ((w[3] - ones) & ~w[3]);
      if (any_high | (any_nul & high)) break;
      i += 32;
    }
    while (i + 8 <= n) {
      uint64_t w;
      std::memcpy(&w, p + i, 8);
      if ((w & high) || ((w - ones) & ~w & high)) break;
      i += 8;
    }
    if (i >= n) break;
    unsigned char c = p[i];
    if (c < 0x80) {
      if (c == 0) return int64_t(i);  // NUL never belongs in a text mesh file
      ++i;
      continue;
    }
    int len = (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (len == 0 || i + len > n) return int64_t(i);
    for (int k = 1; k < len; ++k)
      if ((p[i + k] & 0xC0) != 0x80) return int64_t(i);
    if (len == 2 && c < 0xC2) return int64_t(i);  // overlong
    i += len;
  }
  return -1;
}

Status check_utf8_text(std::string_view bytes, size_t start, const std::string& path, std::string_view where) {
  const int64_t bad = first_invalid_utf8(std::string_view(bytes).substr(start));
  if (bad < 0) return Status::ok();
  const size_t off = start + static_cast<size_t>(bad);
  std::string msg = "byte " + describe_byte(static_cast<unsigned char>(bytes[off])) + " is not UTF-8 text";
  msg.append(where);
  return bad_input(msg, FileLoc{path, line_of_offset(bytes, off), static_cast<int64_t>(off)});
}

}  // namespace geom::detail
