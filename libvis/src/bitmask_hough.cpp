// The texture of bitmasks over Hough space (θ, r) and its lookup.
// Based on: thesis ch. 12 §3.4 (Fig. 12.4), after [KLA04].
#include <algorithm>
#include <cmath>
#include <numbers>

#include "vis/bitmask.h"

namespace vis {

HoughTable::HoughTable(std::span<const SourceSample> samples, int theta_res, int r_res)
    : t_(theta_res), r_(r_res), words_(int((samples.size() + 63) / 64)) {
  masks_.assign(size_t(t_) * r_ * words_, 0);
  const double rmax = std::numbers::sqrt2 / 2;
  for (int i = 0; i < t_; ++i) {
    const double th = -std::numbers::pi + (i + 0.5) * 2 * std::numbers::pi / t_;
    const double c = std::cos(th), s = std::sin(th);
    for (int k = 0; k < r_; ++k) {
      const double r = -rmax + (k + 0.5) * 2 * rmax / r_;
      uint64_t* m = masks_.data() + (size_t(i) * r_ + k) * words_;
      for (size_t j = 0; j < samples.size(); ++j)
        if ((samples[j][0] - 0.5) * c + (samples[j][1] - 0.5) * s <= r) m[j >> 6] |= uint64_t(1) << (j & 63);
    }
  }
}

const uint64_t* HoughTable::lookup(double theta, double r) const {
  const double rmax = std::numbers::sqrt2 / 2;
  double ft = (theta + std::numbers::pi) / (2 * std::numbers::pi);
  ft -= std::floor(ft);  // repeat
  int i = int(ft * t_);
  if (i >= t_) i = t_ - 1;
  const double fr = (r + rmax) / (2 * rmax) * r_;
  const int k = fr <= 0 ? 0 : fr >= r_ ? r_ - 1 : int(fr);  // clamp
  return masks_.data() + (size_t(i) * r_ + k) * words_;
}

}  // namespace vis
