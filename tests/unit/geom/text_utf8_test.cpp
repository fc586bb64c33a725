// first_invalid_utf8 (the text readers' check that a file is text) against a
// byte-by-byte decoder written from RFC 3629, on random text with one bad or
// multi-byte sequence at every position around the word-at-a-time fast path's
// 8- and 32-byte steps.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "internal/text_scanner.h"

namespace {

// The offset of the first byte that does not start a valid sequence (NUL included), or -1.
int64_t reference_first_invalid(const std::string& s) {
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    size_t len = 0;
    if (c >= 0x01 && c <= 0x7F) len = 1;
    else if (c >= 0xC2 && c <= 0xDF) len = 2;
    else if (c >= 0xE0 && c <= 0xEF) len = 3;
    else if (c >= 0xF0 && c <= 0xF7) len = 4;
    if (len == 0 || i + len > s.size()) return int64_t(i);
    for (size_t k = 1; k < len; ++k)
      if ((static_cast<unsigned char>(s[i + k]) & 0xC0) != 0x80) return int64_t(i);
    i += len;
  }
  return -1;
}

TEST(TextUtf8, FirstInvalidByteAgreesWithAByteByByteDecoder) {
  std::mt19937 rng(7);
  const std::string inserts[] = {std::string(1, '\0'), "\x80",     "\xff",         "\xc0\xaf",        "\xc3",
                                 "\xe2\x82",           "\xc3\xa9", "\xe2\x82\xac", "\xf0\x9f\x98\x80"};
  int invalid = 0, valid = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const size_t n = rng() % 150;
    std::string s;
    for (size_t i = 0; i < n; ++i) s += char(' ' + rng() % 95);
    const std::string& ins = inserts[rng() % std::size(inserts)];
    s.insert(s.size() ? rng() % (s.size() + 1) : 0, ins);
    if (rng() % 3 == 0) s += inserts[rng() % std::size(inserts)];
    const int64_t want = reference_first_invalid(s);
    ASSERT_EQ(geom::detail::first_invalid_utf8(s), want) << "trial " << trial << ", size " << s.size();
    (want < 0 ? valid : invalid)++;
  }
  EXPECT_GT(valid, 500);  // both outcomes are drawn often
  EXPECT_GT(invalid, 500);
}

}  // namespace
