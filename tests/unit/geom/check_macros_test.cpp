// VISCELL_CHECK_EQ and friends: silent when the invariant holds, abort
// printing the expression and both values when it does not.
#include <gtest/gtest.h>

#include "geom/status.h"

namespace {

TEST(CheckMacros, PassingChecksAreSilent) {
  VISCELL_CHECK_EQ(3, 3);
  VISCELL_CHECK_NE(size_t(1), size_t(2));
  VISCELL_CHECK_LT(-1.5, 0.0);
  VISCELL_CHECK_LE(2, 2);
  VISCELL_CHECK_GT(uint64_t(5), uint64_t(4));
  VISCELL_CHECK_GE(0.1, 0.1);
}

TEST(CheckMacrosDeathTest, FailingChecksPrintBothValues) {
  const int words = 3, expected = 4;
  EXPECT_DEATH(VISCELL_CHECK_EQ(words, expected), "words == expected \\(3 vs 4\\)");
  EXPECT_DEATH(VISCELL_CHECK_LT(0.1, 0.1), "0.1 < 0.1 \\(0.1 vs 0.1\\)");
  enum class Kind { kA, kB };
  EXPECT_DEATH(VISCELL_CHECK_EQ(Kind::kA, Kind::kB), "\\(0 vs 1\\)");
}

}  // namespace
