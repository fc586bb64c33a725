#pragma once
// GoogleTest names made from file paths and case labels.
#include <cctype>
#include <string>

namespace testing_names {

/// `text` with every character other than an ASCII letter or digit replaced
/// by '_', as GoogleTest wants parameterized test names.
inline std::string identifier(std::string text) {
  for (char& c : text)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return text;
}

}  // namespace testing_names
