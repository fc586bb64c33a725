// The bit-by-bit comparison of a GPU hidden-samples map with the CPU's
// Hough fragments, each differing bit classified by the admissible choices
// of the lookup (neighbouring table texels at bin ties, all words), the
// influence region's edge, and the exact answer.
// Based on: thesis ch. 12 §3.2-3.5 (influence region, texture of bitmasks,
// AND of the edge masks, OR into the map), SPEC.md "Visibility sampling".
#include "check/gpu_hidden_check.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace check {
namespace {

using Fragment = vis::HoughFragments::Fragment;

// What one triangle near one texel can contribute.
struct Candidate {
  bool covered = false;                     // the CPU evaluates this fragment
  bool near_edge = false;                   // the texel centre lies within the tolerance of its box
  std::vector<uint64_t> base;               // the fragment's words (whether or not covered)
  std::vector<uint64_t> all_words;          // the same over every word (empty: no such variant)
  std::vector<std::vector<uint64_t>> ties;  // one neighbouring table texel at a bin tie
};

bool bit(const std::vector<uint64_t>& m, int i) { return !m.empty() && ((m[size_t(i >> 6)] >> (i & 63)) & 1); }

std::vector<uint64_t> mask_of(const vis::HoughFragments& model, const Fragment& f) {
  std::vector<uint64_t> m(size_t(model.words()), 0);
  model.apply(f, m.data());
  return m;
}

// The fragments with one line's texel moved to a neighbouring bin it ties with.
std::vector<Fragment> tie_variants(const vis::HoughFragments& model, const Fragment& f, double tol) {
  std::vector<Fragment> out;
  const vis::HoughTable& t = model.table();
  const int T = t.theta_res(), R = t.r_res();
  const double bin_r = std::numbers::sqrt2 / R;
  for (int k = 0; k < f.lines; ++k) {
    const auto& l = f.line[size_t(k)];
    const double len = std::sqrt(l.nx * l.nx + l.ny * l.ny);
    if (!(len > 0)) continue;
    auto with = [&](int theta, int r) {
      Fragment v = f;
      v.line[size_t(k)].theta = theta, v.line[size_t(k)].r = r;
      out.push_back(v);
    };
    const double s_lo = (t.boundary_x(l.theta) * l.ny - t.boundary_y(l.theta) * l.nx) / len;
    const double s_hi = -(t.boundary_x(l.theta + 1) * l.ny - t.boundary_y(l.theta + 1) * l.nx) / len;
    if (s_lo <= tol) with(l.theta == 0 ? T - 1 : l.theta - 1, l.r);
    if (s_hi <= tol) with(l.theta == T - 1 ? 0 : l.theta + 1, l.r);
    const double f_r = (l.c / len + std::numbers::sqrt2 / 2) * (R / std::numbers::sqrt2);
    if (f_r >= 0 && f_r <= R) {
      if ((f_r - l.r) * bin_r <= tol && l.r > 0) with(l.theta, l.r - 1);
      if ((l.r + 1 - f_r) * bin_r <= tol && l.r + 1 < R) with(l.theta, l.r + 1);
    }
  }
  return out;
}

std::vector<Candidate> candidates(const vis::HoughFragments& model, int x, int y, const GpuHiddenOptions& o) {
  std::vector<Candidate> out;
  const double cx = x + 0.5, cy = y + 0.5;
  for (size_t k = 0; k < model.size(); ++k) {
    const vis::HoughFragments::Region r = model.region(k);
    if (cx < r.xmin - 1 || cx > r.xmax + 1 || cy < r.ymin - 1 || cy > r.ymax + 1) continue;
    Candidate c;
    c.covered = model.covers(size_t(k), x, y);
    const double tol = o.region_tolerance;
    c.near_edge = !r.unbounded && (std::fabs(cx - r.xmin) <= tol || std::fabs(cx - r.xmax) <= tol ||
                                   std::fabs(cy - r.ymin) <= tol || std::fabs(cy - r.ymax) <= tol);
    if (!c.covered && !c.near_edge) continue;
    const Fragment f = model.fragment(k, x, y);
    c.base = mask_of(model, f);
    if (f.slab && f.lines > 0 && (f.w0 > 0 || f.w1 < model.words() - 1)) {
      Fragment all = f;
      all.w0 = 0, all.w1 = model.words() - 1;
      c.all_words = mask_of(model, all);
    }
    for (const Fragment& v : tie_variants(model, f, o.tie_tolerance)) c.ties.push_back(mask_of(model, v));
    out.push_back(std::move(c));
  }
  return out;
}

HiddenBitClass classify(const std::vector<Candidate>& cands, int i, bool gpu, bool exact) {
  if (gpu) {  // the CPU sets no bit i: some admissible choice must set it
    for (const Candidate& c : cands)
      if (c.covered)
        for (const auto& t : c.ties)
          if (bit(t, i)) return HiddenBitClass::kBinTie;
    for (const Candidate& c : cands)
      if (c.covered && bit(c.all_words, i)) return HiddenBitClass::kAllWords;
    for (const Candidate& c : cands)
      if (!c.covered && c.near_edge && (bit(c.base, i) || bit(c.all_words, i))) return HiddenBitClass::kRegionEdge;
  } else {  // every fragment setting bit i must have a choice that does not
    bool all_ties = true, all_ties_or_edge = true, any = false;
    for (const Candidate& c : cands) {
      if (!c.covered || !bit(c.base, i)) continue;
      any = true;
      bool tie = false;
      for (const auto& t : c.ties) tie = tie || !bit(t, i);
      all_ties = all_ties && tie;
      all_ties_or_edge = all_ties_or_edge && (tie || c.near_edge);
    }
    if (any && all_ties) return HiddenBitClass::kBinTie;
    if (any && all_ties_or_edge) return HiddenBitClass::kRegionEdge;
  }
  return gpu == exact ? HiddenBitClass::kExactAgrees : HiddenBitClass::kUnexplained;
}

}  // namespace

geom::Result<GpuHiddenCounts> compare_gpu_hidden(const vis::HoughFragments& model, const vis::HiddenMap& cpu,
                                                 const vis::HiddenMap& exact, const vis::PackedBits& gpu,
                                                 const GpuHiddenOptions& options) {
  const int W = model.width(), H = model.height(), words = model.words();
  const int N = int(model.num_samples());
  if (gpu.width != W || gpu.height != H)
    return geom::Status(geom::Error::kBadInput, "the GPU map is " + std::to_string(gpu.width) + " x " +
                                                    std::to_string(gpu.height) + " texels; the receiver map is " +
                                                    std::to_string(W) + " x " + std::to_string(H));
  const int gw = gpu.words_per_column;
  GpuHiddenCounts out;
  out.bits = uint64_t(W) * uint64_t(H) * uint64_t(N);
  out.per_texel.assign(size_t(W) * H, 0);
  // The texels with a difference, then their bits classified in parallel.
  std::vector<int> texels;
  for (int t = 0; t < W * H; ++t) {
    const uint64_t* a = cpu.bits.data() + size_t(t) * words;
    const uint64_t* b = gpu.bits.data() + size_t(t) * gw;
    for (int w = 0; w < std::max(words, gw); ++w)
      if ((w < words ? a[w] : 0) != (w < gw ? b[w] : 0)) {
        texels.push_back(t);
        break;
      }
  }
  std::vector<std::vector<HiddenBitDiff>> found(texels.size());
  tbb::parallel_for(size_t(0), texels.size(), [&](size_t ti) {
    const int t = texels[ti], x = t % W, y = t / W;
    const uint64_t* a = cpu.bits.data() + size_t(t) * words;
    const uint64_t* b = gpu.bits.data() + size_t(t) * gw;
    const uint64_t* e = exact.bits.data() + size_t(t) * words;
    const std::vector<Candidate> cands = candidates(model, x, y, options);
    for (int w = 0; w < std::max(words, gw); ++w) {
      uint64_t d = (w < words ? a[w] : 0) ^ (w < gw ? b[w] : 0);
      while (d) {
        const int bt = __builtin_ctzll(d);
        d &= d - 1;
        HiddenBitDiff diff;
        diff.x = x, diff.y = y, diff.sample = w * 64 + bt;
        diff.gpu = w < gw && ((b[w] >> bt) & 1);
        diff.cls =
            diff.sample < N ? classify(cands, diff.sample, diff.gpu, (e[w] >> bt) & 1) : HiddenBitClass::kUnexplained;
        found[ti].push_back(diff);
      }
    }
  });
  for (size_t ti = 0; ti < texels.size(); ++ti)
    for (const HiddenBitDiff& d : found[ti]) {
      ++out.differing;
      ++out.per_texel[size_t(texels[ti])];
      if (d.sample >= N) ++out.beyond_samples;
      switch (d.cls) {
        case HiddenBitClass::kBinTie: ++out.bin_tie; break;
        case HiddenBitClass::kAllWords: ++out.all_words; break;
        case HiddenBitClass::kRegionEdge: ++out.region_edge; break;
        case HiddenBitClass::kExactAgrees: ++out.exact_agrees; break;
        case HiddenBitClass::kUnexplained: ++out.unexplained; break;
      }
      if (out.first.size() < options.max_listed) out.first.push_back(d);
    }
  return out;
}

}  // namespace check
