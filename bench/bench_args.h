#pragma once
// Small helpers shared by the benchmark programs: comma-separated integer lists on the command
// line, and the median of a few timings.

#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

namespace bench {

// "a,b,c" into out, each in [lo, hi]; false on anything else.
inline bool parse_int_list(const std::string& s, int lo, int hi, std::vector<int>& out) {
  out.clear();
  size_t start = 0;
  while (start <= s.size()) {
    const size_t comma = s.find(',', start);
    const std::string item = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < lo || v > hi) return false;
    out.push_back(static_cast<int>(v));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return !out.empty();
}

inline double median(std::vector<double> t) {
  if (t.empty()) return 0;
  std::sort(t.begin(), t.end());
  const size_t n = t.size();
  return n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
}

}  // namespace bench
