#pragma once
// The parse_X / to_string contract of the enums users name (geom/enum_names.h), checked table by table.
#include <gtest/gtest.h>

#include <cstddef>
#include <string>

#include "geom/enum_names.h"

namespace enum_checks {

/// Every name of `table` parses to its value and prints back as itself;
/// an empty or unknown name is refused as kInvalidArgument with every
/// choice listed in the message.
template <class E, size_t N, class Parse>
void expect_round_trips(const geom::EnumName<E> (&table)[N], Parse parse) {
  for (const auto& e : table) {
    auto v = parse(e.name);
    ASSERT_TRUE(v.is_ok()) << e.name;
    EXPECT_EQ(*v, e.value);
    EXPECT_STREQ(to_string(*v), e.name);
  }
  for (const char* unknown : {"", "no-such-name"}) {
    auto bad = parse(unknown);
    ASSERT_FALSE(bad.is_ok()) << "'" << unknown << "'";
    EXPECT_EQ(bad.status().error(), geom::Error::kInvalidArgument);
    for (const auto& e : table)
      EXPECT_NE(bad.status().message().find(e.name), std::string::npos) << "the choices are listed: " << e.name;
  }
}

}  // namespace enum_checks
