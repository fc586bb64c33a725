// Where the two ends of every (sample, texel) pair of the bitmask visibility
// sampling lie: texel centres (lifted on a height-field receiver) and source
// samples (translated per texel when decorrelating).
// Based on: thesis ch. 12 §3.6.2 (decorrelation), §4 (bumpy receivers).
#include <algorithm>
#include <cmath>

#include "vis/bitmask.h"

namespace vis {
namespace {

uint64_t splitmix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
double unit_double(uint64_t k) { return double(k >> 11) * 0x1.0p-53; }  // [0, 1)

}  // namespace

PairPoints::PairPoints(const Patch& source, std::span<const SourceSample> samples, const Patch& receiver, int width,
                       int height, const VisibilityOptions& options)
    : source_(source),
      receiver_(receiver),
      samples_(samples),
      heights_(options.receiver_heights),
      width_(width),
      height_(height),
      decorrelate_(options.decorrelate),
      seed_(options.decorrelation_seed) {
  if (decorrelate_ && !samples.empty())
    h_ = options.decorrelation_range > 0 ? options.decorrelation_range : 0.5 / std::sqrt(double(samples.size()));
  const geom::Vec3d& u = receiver.u;
  const geom::Vec3d& v = receiver.v;
  geom::Vec3d n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (len > 0) n_ = {n[0] / len, n[1] / len, n[2] / len};
  if (!heights_.empty()) {
    hmin_ = *std::min_element(heights_.begin(), heights_.end());
    hmax_ = *std::max_element(heights_.begin(), heights_.end());
  }
}

geom::Vec3d PairPoints::texel(int x, int y) const {
  geom::Vec3d r = receiver_.at((x + 0.5) / width_, (y + 0.5) / height_);
  if (!heights_.empty()) {
    const double h = heights_[size_t(y) * size_t(width_) + size_t(x)];
    for (int k = 0; k < 3; ++k) r[k] = r[k] + h * n_[k];
  }
  return r;
}

std::array<double, 2> PairPoints::offset(int x, int y) const {
  if (!decorrelate_) return {0, 0};
  const uint64_t k = splitmix64(seed_ ^ splitmix64((uint64_t(uint32_t(y)) << 32) | uint32_t(x)));
  const uint64_t k2 = splitmix64(k);
  return {(2 * unit_double(k) - 1) * h_, (2 * unit_double(k2) - 1) * h_};
}

geom::Vec3d PairPoints::sample(size_t i, int x, int y) const {
  const std::array<double, 2> d = offset(x, y);
  return source_.at(samples_[i][0] + d[0], samples_[i][1] + d[1]);
}

}  // namespace vis
