#pragma once
// Text lists of points or segments for `query` and `transmittance`: one
// record per line, numbers separated by spaces, tabs or commas; blank lines
// and lines starting with '#' are skipped.
#include <array>
#include <string>
#include <vector>

#include "geom/status.h"

namespace cli {

/// Each record has exactly `count` finite numbers (3: x y z; 6: x0 y0 z0 x1 y1 z1).
/// Errors: kBadInput naming the file and line; kNotFound / kIo from reading.
geom::Result<std::vector<std::array<double, 6>>> read_number_records(const std::string& path, int count);

}  // namespace cli
