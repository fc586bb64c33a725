// Source sample patterns of the bitmask visibility sampling: grid (SPEC.md
// bit order), jitter, Poisson-disc dart throwing, and sample files.
// Based on: thesis ch. 12 §3.6 (regular or irregular source samples).
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "vis/bitmask.h"

namespace vis {

geom::Result<std::vector<SourceSample>> make_source_samples(SamplePattern pattern, int n, uint64_t seed) {
  if (n < 1 || n > (1 << 20))
    return geom::Status(geom::Error::kInvalidArgument, "the number of samples must be in [1, 2^20]");
  std::vector<SourceSample> s;
  s.reserve(size_t(n));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  if (pattern == SamplePattern::kGrid || pattern == SamplePattern::kJitter) {
    const int side = int(std::lround(std::sqrt(double(n))));
    if (side * side != n)
      return geom::Status(geom::Error::kInvalidArgument,
                          "grid and jitter patterns need a square number of samples, not " + std::to_string(n));
    for (int b = 0; b < side; ++b)
      for (int a = 0; a < side; ++a) {
        if (pattern == SamplePattern::kGrid) {
          s.push_back({(a + 0.5) / side, (b + 0.5) / side});
        } else {
          // std::min keeps the sample inside its cell (and [0, 1]) if U returns 1 - ulp.
          const double du = U(rng), dv = U(rng);
          s.push_back({std::min((a + du) / side, 1.0), std::min((b + dv) / side, 1.0)});
        }
      }
    return s;
  }
  // Dart throwing on a background grid of cells of side ≤ radius / √2.
  double radius = 0.75 / std::sqrt(double(n));
  uint64_t rejected = 0;
  while (int(s.size()) < n) {
    const int cells = std::max(1, int(std::floor(1.0 / (radius / std::sqrt(2.0)))));
    std::vector<int> grid(static_cast<size_t>(cells) * cells, -1);
    auto cell = [&](double x) { return std::min(cells - 1, int(x * cells)); };
    for (size_t i = 0; i < s.size(); ++i) grid[size_t(cell(s[i][1])) * cells + cell(s[i][0])] = int(i);
    bool shrink = false;
    while (int(s.size()) < n && !shrink) {
      const SourceSample p{U(rng), U(rng)};
      const int cx = cell(p[0]), cy = cell(p[1]);
      bool ok = true;
      for (int y = std::max(0, cy - 2); y <= std::min(cells - 1, cy + 2) && ok; ++y)
        for (int x = std::max(0, cx - 2); x <= std::min(cells - 1, cx + 2) && ok; ++x) {
          const int j = grid[size_t(y) * cells + x];
          if (j >= 0 && std::hypot(s[size_t(j)][0] - p[0], s[size_t(j)][1] - p[1]) < radius) ok = false;
        }
      if (ok && grid[size_t(cy) * cells + cx] >= 0) ok = false;  // one sample per cell (cell side < radius)
      if (ok) {
        grid[size_t(cy) * cells + cx] = int(s.size());
        s.push_back(p);
        rejected = 0;
      } else if (++rejected > 30 * uint64_t(n)) {
        radius *= 0.99;
        rejected = 0;
        shrink = true;
      }
    }
  }
  return s;
}

geom::Result<std::vector<SourceSample>> read_source_samples(const std::string& path) {
  std::ifstream in(path);
  if (!in) return geom::Status(geom::Error::kIo, path + ": cannot open the sample file");
  std::vector<SourceSample> s;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    double u, v;
    if (!(ls >> u)) continue;  // blank line
    std::string rest;
    if (!(ls >> v) || (ls >> rest))
      return geom::Status(geom::Error::kBadInput, path + ":" + std::to_string(lineno) + ": expected \"u v\"");
    if (!(u >= 0 && u <= 1 && v >= 0 && v <= 1))
      return geom::Status(geom::Error::kBadInput,
                          path + ":" + std::to_string(lineno) + ": sample coordinates must lie in [0, 1]");
    s.push_back({u, v});
    if (s.size() > (size_t(1) << 20)) return geom::Status(geom::Error::kBadInput, path + ": more than 2^20 samples");
  }
  if (s.empty()) return geom::Status(geom::Error::kBadInput, path + ": no samples");
  return s;
}

}  // namespace vis
