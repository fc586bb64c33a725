#pragma once
/// One name table per enum that users name (on the command line, in
/// reports), and the parse / to_string pair every such enum offers:
///
///   inline constexpr geom::EnumName<Slicing> kSlicingNames[] = {{Slicing::kUniform, "uniform"}, ...};
///   inline Result<Slicing> parse_slicing(std::string_view s) { return geom::parse_enum(kSlicingNames, s, "slicing"); }
///   inline const char* to_string(Slicing s) { return geom::enum_name(kSlicingNames, s); }
///
/// The command line takes its choices from the same table (enum_names), so
/// a name is spelled in exactly one place.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "geom/status.h"

namespace geom {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

/// The value named `text`; kInvalidArgument listing the names otherwise
/// ("unknown slicing 'x' (expected uniform | local)"). `what` names the kind.
template <class E, size_t N>
Result<E> parse_enum(const EnumName<E> (&table)[N], std::string_view text, const char* what) {
  for (const EnumName<E>& e : table)
    if (text == e.name) return e.value;
  std::string choices;
  for (const EnumName<E>& e : table) choices += (choices.empty() ? "" : " | ") + std::string(e.name);
  return Status(Error::kInvalidArgument,
                "unknown " + std::string(what) + " '" + std::string(text) + "' (expected " + choices + ")");
}

/// The name of `value` ("?" for a value outside the table, a programming error).
template <class E, size_t N>
const char* enum_name(const EnumName<E> (&table)[N], E value) {
  for (const EnumName<E>& e : table)
    if (e.value == value) return e.name;
  return "?";
}

/// Every name, in table order.
template <class E, size_t N>
std::vector<std::string> enum_names(const EnumName<E> (&table)[N]) {
  std::vector<std::string> out;
  for (const EnumName<E>& e : table) out.emplace_back(e.name);
  return out;
}

}  // namespace geom
