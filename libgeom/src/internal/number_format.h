#pragma once
// Numbers as text for the text writers (OBJ, OFF, ascii PLY and STL): one
// formatter, so that a precision means the same in every format.

#include <array>
#include <charconv>
#include <cstddef>
#include <string>

namespace geom::detail {

/// Appends `x` with `precision` significant digits as printf's %.<precision>g
/// would, but locale-independent; precision <= 0 or >= 17 appends the
/// shortest text that reads back as exactly `x`.
inline void append_number(std::string& out, double x, int precision) {
  char buf[64];
  const std::to_chars_result r = precision <= 0 || precision >= 17
                                     ? std::to_chars(buf, buf + sizeof buf, x)
                                     : std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, precision);
  out.append(buf, r.ptr);
}

/// Appends the components of `v` separated by single spaces.
template <std::size_t N>
void append_numbers(std::string& out, const std::array<double, N>& v, int precision) {
  for (std::size_t k = 0; k < N; ++k) {
    if (k) out += ' ';
    append_number(out, v[k], precision);
  }
}

}  // namespace geom::detail
