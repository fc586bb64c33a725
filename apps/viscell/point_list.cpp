// Reading the point and segment lists of `query` and `transmittance`.
#include "point_list.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "geom/file_util.h"

namespace cli {

geom::Result<std::vector<std::array<double, 6>>> read_number_records(const std::string& path, int count) {
  auto bytes = geom::read_file(path);
  if (!bytes) return bytes.status();
  std::vector<std::array<double, 6>> out;
  std::istringstream in(*bytes);
  std::string line;
  int64_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    for (char& c : line)
      if (c == ',' || c == '\t' || c == '\r') c = ' ';
    const size_t first = line.find_first_not_of(' ');
    if (first == std::string::npos || line[first] == '#') continue;
    std::array<double, 6> rec{};
    int n = 0;
    const char* p = line.c_str();
    for (;;) {
      while (*p == ' ') ++p;
      if (*p == '\0') break;
      char* end = nullptr;
      const double v = std::strtod(p, &end);
      if (end == p || !std::isfinite(v) || n >= count)
        return geom::Status(geom::Error::kBadInput,
                            "expected " + std::to_string(count) + " finite numbers per line, got '" + line + "'",
                            geom::FileLoc{path, line_no});
      rec[n++] = v;
      p = end;
    }
    if (n != count)
      return geom::Status(geom::Error::kBadInput,
                          "expected " + std::to_string(count) + " numbers per line, got " + std::to_string(n),
                          geom::FileLoc{path, line_no});
    out.push_back(rec);
  }
  return out;
}

}  // namespace cli
