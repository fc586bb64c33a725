// check::compare_gpu_hidden, the classification of `validate-gpu --kind
// hidden`, against independent answers: the CPU's stepped Hough kernel (a
// different arithmetic of the same lookup) is fully explained by bin ties,
// the exact map (CGAL predicates) by exact_agrees or ties; deliberately
// corrupted maps (flipped bits, rows shifted by one, swapped 32-bit
// channels, reversed bit order) are caught as unexplained.
#include "check/gpu_hidden_check.h"

#include <gtest/gtest.h>

#include <random>

#include "geom/io.h"
#include "test_paths.h"
#include "vis/hough_fragments.h"

namespace {

struct Problem {
  geom::Mesh mesh;
  vis::Patch src, rec;
  std::vector<vis::SourceSample> samples;
  int w = 40, h = 36;
  vis::VisibilityOptions options;
};

Problem spot() {
  Problem p;
  auto m = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  EXPECT_TRUE(m) << m.status().to_string();
  if (m) p.mesh = std::move(*m);
  p.src = {{-0.65, -0.55, 2}, {1.3, 0, 0}, {0, 1.1, 0}};
  p.rec = {{-1.5, -1.5, -1.5}, {3, 0, 0}, {0, 3, 0}};
  p.samples = *vis::make_source_samples(vis::SamplePattern::kPoisson, 300, 9);
  p.options.method = vis::BitmaskMethod::kHough;
  p.options.bound = vis::RegionBound::kAabb;
  p.options.hough_theta = p.options.hough_r = 128;  // coarse: many bin boundaries near edge lines
  return p;
}

vis::PackedBits packed(const vis::HiddenMap& m) { return {m.width, m.height, m.words, m.bits}; }

struct Reference {
  std::unique_ptr<vis::HoughFragments> model;
  vis::HiddenMap cpu, exact;
};
Reference make_reference(const Problem& p) {
  Reference s;
  auto model = vis::HoughFragments::create(p.mesh, p.src, p.samples, p.rec, p.w, p.h, p.options);
  EXPECT_TRUE(model) << model.status().to_string();
  s.model = std::move(*model);
  s.cpu = s.model->compute();
  vis::VisibilityOptions e = p.options;
  e.method = vis::BitmaskMethod::kExact;
  e.bound = vis::RegionBound::kHull;
  s.exact = *vis::compute_hidden_samples(p.mesh, p.src, p.samples, p.rec, p.w, p.h, e);
  return s;
}

check::GpuHiddenCounts compare(const Reference& s, const vis::PackedBits& gpu) {
  auto c = check::compare_gpu_hidden(*s.model, s.cpu, s.exact, gpu);
  EXPECT_TRUE(c) << c.status().to_string();
  return c ? *c : check::GpuHiddenCounts{};
}

TEST(GpuHiddenCheck, OtherArithmeticsOfTheLookupAreExplained) {
  const Problem p = spot();
  const Reference s = make_reference(p);
  EXPECT_EQ(compare(s, packed(s.cpu)).differing, 0u);
  // The stepped kernel: the same lookup, edge functions stepped along rows.
  vis::VisibilityOptions o = p.options;
  auto stepped = vis::compute_hidden_samples(p.mesh, p.src, p.samples, p.rec, p.w, p.h, o);
  ASSERT_TRUE(stepped);
  const check::GpuHiddenCounts c = compare(s, packed(*stepped));
  EXPECT_EQ(c.unexplained, 0u);
  std::printf("stepped vs fragments: %llu of %llu bits differ, %llu bin ties\n", (unsigned long long)c.differing,
              (unsigned long long)c.bits, (unsigned long long)c.bin_tie);
  // The exact answer as a "GPU": every difference is where the lookup is approximate.
  const check::GpuHiddenCounts e = compare(s, packed(s.exact));
  EXPECT_GT(e.differing, 0u);
  EXPECT_EQ(e.unexplained, 0u);
  EXPECT_EQ(e.differing, e.bin_tie + e.all_words + e.region_edge + e.exact_agrees);
  std::printf("exact vs fragments: %llu of %llu bits differ: %llu bin ties, %llu all-words, %llu exact\n",
              (unsigned long long)e.differing, (unsigned long long)e.bits, (unsigned long long)e.bin_tie,
              (unsigned long long)e.all_words, (unsigned long long)e.exact_agrees);
}

TEST(GpuHiddenCheck, CorruptedMapsAreCaught) {
  const Problem p = spot();
  const Reference s = make_reference(p);
  const int W = p.w, H = p.h, words = s.cpu.words;
  {  // flipped bits: 40 random (texel, sample) pairs
    vis::PackedBits g = packed(s.cpu);
    std::mt19937_64 rng(4);
    for (int k = 0; k < 40; ++k) {
      const size_t t = rng() % (size_t(W) * H);
      const size_t i = rng() % p.samples.size();
      g.bits[t * words + i / 64] ^= uint64_t(1) << (i % 64);
    }
    const check::GpuHiddenCounts c = compare(s, g);
    EXPECT_EQ(c.differing, 40u);
    EXPECT_GE(c.unexplained, 36u);  // a flip may land where the lookup is wrong and the GPU becomes exact
  }
  {  // rows shifted by one
    vis::PackedBits g = packed(s.cpu);
    for (int y = H - 1; y > 0; --y)
      std::copy_n(s.cpu.bits.begin() + (size_t(y - 1) * W) * words, size_t(W) * words,
                  g.bits.begin() + (size_t(y) * W) * words);
    const check::GpuHiddenCounts c = compare(s, g);
    EXPECT_GT(c.unexplained, c.differing / 2);
  }
  {  // the two 32-bit channels of each word swapped
    vis::PackedBits g = packed(s.cpu);
    for (uint64_t& w : g.bits) w = (w << 32) | (w >> 32);
    const check::GpuHiddenCounts c = compare(s, g);
    EXPECT_GT(c.unexplained, c.differing / 2);
  }
  {  // the bit order within each 32-bit channel reversed
    vis::PackedBits g = packed(s.cpu);
    for (uint64_t& w : g.bits) {
      uint64_t r = 0;
      for (int b = 0; b < 64; ++b)
        if ((w >> b) & 1) r |= uint64_t(1) << ((b & 32) + 31 - (b & 31));
      w = r;
    }
    const check::GpuHiddenCounts c = compare(s, g);
    EXPECT_GT(c.unexplained, c.differing / 2);
    EXPECT_GT(c.beyond_samples + c.unexplained, 0u);
  }
  {  // a map of another size is bad input
    vis::PackedBits g = packed(s.cpu);
    g.width = W - 1;
    EXPECT_FALSE(check::compare_gpu_hidden(*s.model, s.cpu, s.exact, g));
  }
}

}  // namespace
