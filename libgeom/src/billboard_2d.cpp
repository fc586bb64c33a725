// geom::billboard_cloud_2d: the 2D view-dependent billboard cloud (see
// geom/billboard_2d.h). Based on: thesis ch. 5 §5.1 (Fig. 5.20, the forest
// around a segment viewcell) on the face validity of §4.

#include "geom/billboard_2d.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>

#include "geom/stopwatch.h"

namespace geom {
namespace {

constexpr double kDensityOne = 1099511627776.0;  // 2^40: the whole projected length

struct Interval {
  double lo = 1, hi = 0;  // empty when lo > hi
};

class Builder2 {
 public:
  Builder2(const std::vector<std::array<Vec2d, 2>>& f, const Viewcell2& c, const Billboard2Options& o,
           Billboard2Stats& st)
      : faces_(f), cell_(c), o_(o), st_(st) {}
  Result<std::vector<BillboardLine>> run();

 private:
  // Adds (sign +1) or removes (−1) face f's density in every direction.
  void accumulate(size_t f, int sign);
  double weight(size_t f, int k) const {
    // |d × n|: the face's length projected on the line (length · |⟨n_face, n⟩|).
    const Vec2d d = sub(faces_[f][1], faces_[f][0]);
    return std::fabs(d[0] * dirs_[size_t(k)][1] - d[1] * dirs_[size_t(k)][0]);
  }
  void assign(BillboardLine& line, const std::vector<size_t>& fs);

  const std::vector<std::array<Vec2d, 2>>& faces_;
  const Viewcell2& cell_;
  const Billboard2Options& o_;
  Billboard2Stats& st_;
  int D_ = 0, B_ = 0;
  Vec2d centre_{0, 0};
  double radius_ = 1, bin_ = 1, scale_ = 0;
  std::vector<Vec2d> dirs_;
  std::vector<Interval> iv_;             // face × direction
  std::vector<int64_t> diff_, partial_;  // per direction, the full-bin differences and the end fractions
  std::vector<char> assigned_;
  std::vector<BillboardLine> out_;
};

void Builder2::accumulate(size_t f, int sign) {
  for (int k = 0; k < D_; ++k) {
    const Interval& I = iv_[f * size_t(D_) + size_t(k)];
    if (I.lo > I.hi) continue;
    const double w = weight(f, k) * scale_;
    if (!(w > 0)) continue;
    const double base = dot(centre_, dirs_[size_t(k)]) - radius_;
    const double a = std::clamp((I.lo - base) / bin_, 0.0, double(B_)),
                 b = std::clamp((I.hi - base) / bin_, 0.0, double(B_));
    if (a >= double(B_) || b <= 0 || (a == b && (a == 0 || a == double(B_)))) continue;
    const int j0 = std::min(B_ - 1, int(a)), j1 = std::min(B_ - 1, int(b));
    int64_t* d = &diff_[size_t(k) * size_t(B_ + 1)];
    int64_t* p = &partial_[size_t(k) * size_t(B_)];
    if (j0 == j1) {
      // Inside one bin: its covered fraction, at least a little (a point interval still holds planes).
      p[j0] += sign * std::max<int64_t>(1, std::llround(w * (b - a)));
      continue;
    }
    p[j0] += sign * std::max<int64_t>(1, std::llround(w * (double(j0 + 1) - a)));
    p[j1] += sign * std::max<int64_t>(1, std::llround(w * (b - double(j1))));
    if (j1 > j0 + 1) {
      const int64_t full = std::llround(w);
      d[j0 + 1] += sign * full;
      d[j1] -= sign * full;
    }
  }
}

void Builder2::assign(BillboardLine& line, const std::vector<size_t>& fs) {
  const Vec2d t{-line.normal[1], line.normal[0]};
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t f : fs) {
    assigned_[f] = 1;
    line.faces.push_back(uint32_t(f));
    accumulate(f, -1);
    for (const Vec2d& p : faces_[f]) {
      const double s = dot(p, t);
      lo = std::min(lo, s), hi = std::max(hi, s);
    }
  }
  line.a = {line.offset * line.normal[0] + lo * t[0], line.offset * line.normal[1] + lo * t[1]};
  line.b = {line.offset * line.normal[0] + hi * t[0], line.offset * line.normal[1] + hi * t[1]};
  out_.push_back(std::move(line));
}

Result<std::vector<BillboardLine>> Builder2::run() {
  const size_t nf = faces_.size();
  st_.faces = nf;
  D_ = o_.directions, B_ = o_.offset_bins;
  Vec2d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()}, hi{-lo[0], -lo[1]};
  double total = 0;
  for (const auto& f : faces_)
    for (const Vec2d& p : f) {
      lo = {std::min(lo[0], p[0]), std::min(lo[1], p[1])};
      hi = {std::max(hi[0], p[0]), std::max(hi[1], p[1])};
    }
  for (const auto& f : faces_) total += norm(sub(f[1], f[0]));
  centre_ = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])};
  radius_ = std::max(0.5 * std::hypot(hi[0] - lo[0], hi[1] - lo[1]), 1e-300);
  bin_ = 2 * radius_ / B_;
  scale_ = total > 0 ? kDensityOne / total : 0;
  for (int k = 0; k < D_; ++k) dirs_.push_back({std::cos(kPi * k / D_), std::sin(kPi * k / D_)});

  Stopwatch clock;
  iv_.assign(nf * size_t(D_), Interval{});
  std::mutex err_mutex;
  Status err;
  std::atomic<bool> failed{false};
  tbb::parallel_for(size_t(0), nf, [&](size_t f) {
    if (failed.load(std::memory_order_relaxed)) return;
    if (faces_[f][0] == faces_[f][1]) return;  // a point: its own line only
    for (int k = 0; k < D_; ++k) {
      auto r = face_validity(cell_, faces_[f][0], faces_[f][1], dirs_[size_t(k)], o_.theta, o_.validity);
      if (!r) {
        std::lock_guard<std::mutex> l(err_mutex);
        if (!failed.exchange(true)) err = r.status();
        return;
      }
      iv_[f * size_t(D_) + size_t(k)] = {r->lower, r->upper};
    }
  });
  if (failed) return err;
  st_.validity_calls = nf * size_t(D_);
  st_.validity_ms = clock.lap_ms();

  diff_.assign(size_t(D_) * size_t(B_ + 1), 0);
  partial_.assign(size_t(D_) * size_t(B_), 0);
  for (size_t f = 0; f < nf; ++f) accumulate(f, +1);
  assigned_.assign(nf, 0);
  size_t left = nf;
  std::vector<int64_t> density(size_t(D_) * size_t(B_));
  while (left > 0) {
    for (int k = 0; k < D_; ++k) {
      int64_t run = 0;
      for (int j = 0; j < B_; ++j) {
        run += diff_[size_t(k) * size_t(B_ + 1) + size_t(j)];
        density[size_t(k) * size_t(B_) + size_t(j)] = run + partial_[size_t(k) * size_t(B_) + size_t(j)];
      }
    }
    const size_t best = size_t(std::max_element(density.begin(), density.end()) - density.begin());
    std::vector<size_t> chosen;
    BillboardLine line;
    if (density[best] > 0) {
      const int k = int(best / size_t(B_)), j = int(best % size_t(B_));
      const double base = dot(centre_, dirs_[size_t(k)]) - radius_;
      const double blo = base + j * bin_, bhi = base + (j + 1) * bin_;
      // The exact best offset in the bin: ends of the remaining faces' intervals, the gap covered most.
      std::vector<std::pair<double, double>> ev;  // (position, +w at a start / −w at an end)
      std::vector<double> xs{blo, bhi};
      for (size_t f = 0; f < nf; ++f) {
        if (assigned_[f]) continue;
        const Interval& I = iv_[f * size_t(D_) + size_t(k)];
        if (I.lo > I.hi || I.hi < blo || I.lo > bhi) continue;
        const double w = weight(f, k);
        ev.push_back({I.lo, w});
        ev.push_back({I.hi, -w});
        if (I.lo > blo && I.lo < bhi) xs.push_back(I.lo);
        if (I.hi > blo && I.hi < bhi) xs.push_back(I.hi);
      }
      std::sort(xs.begin(), xs.end());
      xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
      std::sort(ev.begin(), ev.end());
      double best_w = -1, best_m = 0.5 * (blo + bhi), cover = 0;
      size_t e = 0;
      for (size_t i = 0; i + 1 < xs.size(); ++i) {
        const double m = 0.5 * (xs[i] + xs[i + 1]);
        if (!(m > xs[i] && m < xs[i + 1])) continue;  // no double strictly between
        while (e < ev.size() && ev[e].first < m) cover += ev[e++].second;
        if (cover > best_w) best_w = cover, best_m = m;
      }
      line.normal = dirs_[size_t(k)];
      line.offset = best_m;
      for (size_t f = 0; f < nf; ++f) {
        if (assigned_[f]) continue;
        const Interval& I = iv_[f * size_t(D_) + size_t(k)];
        if (I.lo <= best_m && best_m <= I.hi) chosen.push_back(f);
      }
    }
    if (chosen.empty()) {
      // Nothing a sampled direction accepts: the longest remaining face on its own line.
      size_t seed = nf;
      for (size_t f = 0; f < nf; ++f)
        if (!assigned_[f] &&
            (seed == nf || norm(sub(faces_[f][1], faces_[f][0])) > norm(sub(faces_[seed][1], faces_[seed][0]))))
          seed = f;
      const Vec2d d = sub(faces_[seed][1], faces_[seed][0]);
      const double l = norm(d);
      line.normal = l > 0 ? Vec2d{-d[1] / l, d[0] / l} : Vec2d{0, 1};
      line.offset = dot(faces_[seed][0], line.normal);
      line.own = true;
      ++st_.own_lines;
      chosen = {seed};
    }
    left -= chosen.size();
    assign(line, chosen);
  }
  st_.lines = out_.size();
  st_.select_ms = clock.lap_ms();
  return std::move(out_);
}

}  // namespace

Result<std::vector<BillboardLine>> billboard_cloud_2d(const std::vector<std::array<Vec2d, 2>>& faces,
                                                      const Viewcell2& cell, const Billboard2Options& o,
                                                      Billboard2Stats* stats) {
  Billboard2Stats local;
  Billboard2Stats& st = stats ? *stats : local;
  st = {};
  if (cell.empty()) return Status(Error::kInvalidArgument, "the 2D billboard cloud needs a viewcell");
  if (!(o.theta > 0 && o.theta < kPi / 2)) return Status(Error::kInvalidArgument, "Θ must lie in (0°, 90°)");
  if (o.directions < 2 || o.directions > 4096) return Status(Error::kInvalidArgument, "directions: in [2, 4096]");
  if (o.offset_bins < 2 || o.offset_bins > 65536) return Status(Error::kInvalidArgument, "offset bins: in [2, 65536]");
  if (faces.empty()) return Status(Error::kInvalidArgument, "no face");
  for (const auto& f : faces)
    for (const Vec2d& p : f)
      if (!std::isfinite(p[0]) || !std::isfinite(p[1])) return Status(Error::kInvalidArgument, "a non-finite face");
  Builder2 b(faces, cell, o, st);
  return b.run();
}

}  // namespace geom
