// check::compare_gpu_slicemap without a GL driver: the CPU's llvmpipe rules
// stand in for a GPU output (tests/gl shows they equal llvmpipe bit for
// bit), compared with the gpu and exact rules — every differing bit must be
// explained — and corrupted copies must leave unexplained bits; the raw dump
// decoder against a hand-made dump.
#include "check/gpu_slicemap_check.h"

#include <gtest/gtest.h>

#include <random>

#include "test_meshes.h"
#include "vis/slicemap.h"

namespace {

vis::Slicemap run(const geom::Mesh& m, const vis::GridSpec& g, vis::VoxelMode mode, vis::RasterRules rules) {
  vis::VoxelizeOptions o;
  o.mode = mode;
  o.rules = rules;
  auto r = vis::voxelize(m, g, o);
  EXPECT_TRUE(r.is_ok()) << r.status().to_string();
  return r ? std::move(*r) : vis::Slicemap();
}

vis::PackedBits packed(const vis::Slicemap& s) {
  return {s.width(), s.height(), s.words_per_column(), std::vector<uint64_t>(s.data(), s.data() + s.word_count())};
}

geom::Mesh scene(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> a(0, 6.3);
  auto cube = test_meshes::box_between({-1, -1, -1}, {1, 1, 1});
  geom::Mesh m = test_meshes::transformed(cube, test_meshes::rotation(a(rng), a(rng), a(rng)), {0, 0, 0});
  test_meshes::append(
      m, test_meshes::transformed(cube, test_meshes::rotation(a(rng), a(rng), a(rng)), {1.2, 0.3, 0}, 0.7));
  return m;
}

TEST(GpuSlicemapCheck, LlvmpipeRulesAgainstGpuAndExactAreExplained) {
  uint64_t differing = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const geom::Mesh m = scene(seed);
    const vis::GridSpec g = vis::grid_around(m, {72, 56, 96});
    for (auto mode : {vis::VoxelMode::kSurface, vis::VoxelMode::kSolid}) {
      const vis::PackedBits gpu = packed(run(m, g, mode, vis::RasterRules::kLlvmpipe));
      for (auto rules : {vis::RasterRules::kGpu, vis::RasterRules::kExact, vis::RasterRules::kLlvmpipe}) {
        SCOPED_TRACE("seed " + std::to_string(seed) + " " + to_string(mode) + " vs " + to_string(rules));
        auto c = check::compare_gpu_slicemap(m, run(m, g, mode, rules), gpu, mode, rules);
        ASSERT_TRUE(c.is_ok()) << c.status().to_string();
        EXPECT_EQ(c->unexplained, 0u);
        EXPECT_EQ(c->differing, c->coverage_tie + c->snapping + c->depth_tie);
        if (rules == vis::RasterRules::kLlvmpipe) {
          EXPECT_EQ(c->differing, 0u);
        }
        differing += c->differing;
      }
    }
  }
  EXPECT_GT(differing, 0u) << "the scenes exercise no rule difference";
}

TEST(GpuSlicemapCheck, PerspectiveGridsAreExplained) {
  uint64_t differing = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const geom::Mesh m = scene(seed);
    auto g = vis::perspective_grid_around(m, {1.5, -4.5, 2.5}, {0.4, 0.1, 0}, {0, 0, 0}, 45, {64, 48, 96});
    ASSERT_TRUE(g.is_ok()) << g.status().to_string();
    for (auto mode : {vis::VoxelMode::kSurface, vis::VoxelMode::kSolid}) {
      const vis::PackedBits gpu = packed(run(m, *g, mode, vis::RasterRules::kLlvmpipe));
      for (auto rules : {vis::RasterRules::kGpu, vis::RasterRules::kExact}) {
        SCOPED_TRACE("seed " + std::to_string(seed) + " " + to_string(mode) + " vs " + to_string(rules));
        auto c = check::compare_gpu_slicemap(m, run(m, *g, mode, rules), gpu, mode, rules);
        ASSERT_TRUE(c.is_ok()) << c.status().to_string();
        EXPECT_EQ(c->unexplained, 0u);
        differing += c->differing;
      }
      // A flipped bit far from any crossing of its column is not explained.
      vis::PackedBits bad = gpu;
      const size_t col = size_t(g->height() / 2) * g->width() + g->width() / 2;
      const int s = (bad.bits[col * bad.words_per_column] & 1) ? 1 : 0;
      bad.bits[col * bad.words_per_column] ^= uint64_t(1) << s;
      auto c = check::compare_gpu_slicemap(m, run(m, *g, mode, vis::RasterRules::kLlvmpipe), bad, mode,
                                           vis::RasterRules::kLlvmpipe);
      ASSERT_TRUE(c.is_ok());
      EXPECT_EQ(c->differing, 1u);
      EXPECT_EQ(c->unexplained, 1u);
    }
  }
  EXPECT_GT(differing, 0u) << "the scenes exercise no rule difference";
}

TEST(GpuSlicemapCheck, CorruptionsAreUnexplained) {
  const geom::Mesh m = scene(7);
  const vis::GridSpec g = vis::grid_around(m, {48, 40, 64});
  for (auto mode : {vis::VoxelMode::kSurface, vis::VoxelMode::kSolid}) {
    SCOPED_TRACE(to_string(mode));
    const vis::Slicemap cpu = run(m, g, mode, vis::RasterRules::kGpu);
    const vis::PackedBits good = packed(run(m, g, mode, vis::RasterRules::kLlvmpipe));
    // One flipped bit in a column the surface crosses, away from its crossing cells.
    vis::PackedBits bad = good;
    size_t col = 0;
    while (col < size_t(g.width()) * g.height() && good.bits[col] == 0) ++col;
    ASSERT_LT(col, size_t(g.width()) * g.height());
    const int s = good.bits[col] & 1 ? 40 : 0;  // an empty or full region of the column
    bad.bits[col] ^= uint64_t(1) << s;
    auto c = check::compare_gpu_slicemap(m, cpu, bad, mode, vis::RasterRules::kGpu);
    ASSERT_TRUE(c.is_ok());
    EXPECT_GE(c->unexplained, 1u);
    // A bit beyond the grid's 64 cells (a second word the grid does not have).
    vis::PackedBits wide = good;
    wide.words_per_column = 2;
    wide.bits.assign(good.bits.size() * 2, 0);
    for (size_t i = 0; i < good.bits.size(); ++i) wide.bits[2 * i] = good.bits[i];
    wide.bits[1] = 1;
    c = check::compare_gpu_slicemap(m, run(m, g, mode, vis::RasterRules::kLlvmpipe), wide, mode,
                                    vis::RasterRules::kLlvmpipe);
    ASSERT_TRUE(c.is_ok());
    EXPECT_EQ(c->differing, 1u);
    EXPECT_EQ(c->beyond_depth, 1u);
    EXPECT_EQ(c->unexplained, 1u);
    ASSERT_EQ(c->first.size(), 1u);
    EXPECT_EQ(c->first[0].s, 64);
    // A GPU image of another size is bad input.
    vis::PackedBits small = good;
    small.width -= 1;
    EXPECT_EQ(check::compare_gpu_slicemap(m, cpu, small, mode, vis::RasterRules::kGpu).status().error(),
              geom::Error::kBadInput);
  }
}

TEST(GpuSlicemapCheck, RawDumpLayout) {
  // 2 × 1 pixels, 3 channels: pixel (1, 0) channel 2 = 0x80000001 (cells 64 and 95).
  std::string raw(2 * 1 * 3 * 4, '\0');
  raw[(1 * 3 + 2) * 4 + 0] = 0x01;
  raw[(1 * 3 + 2) * 4 + 3] = char(0x80);
  auto p = check::decode_gpu_raw(raw, "t.raw", 2, 1, 3);
  ASSERT_TRUE(p.is_ok()) << p.status().to_string();
  EXPECT_EQ(p->words_per_column, 2);
  EXPECT_EQ(p->bits[2 * 1 + 1], 0x80000001ull);
  EXPECT_EQ(p->bits[0] | p->bits[1] | p->bits[2], 0u);
  EXPECT_EQ(check::decode_gpu_raw(raw, "t.raw", 2, 2, 3).status().error(), geom::Error::kBadInput);
}

}  // namespace
