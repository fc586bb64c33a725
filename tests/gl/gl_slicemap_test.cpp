// The GLSL slicemap (libvis/gl) on the GL driver found through EGL against
// the CPU rasterizer: bit for bit with the llvmpipe rules on llvmpipe, on the
// real meshes of ../shared/data and on generated stiff scenes; with the gpu
// rules every differing bit must be explained by the exact classification of
// libcheck (the same function `viscell validate-gpu` calls).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "check/gpu_slicemap_check.h"
#include "geom/vec.h"
#include "gl_context.h"
#include "gl_scenes.h"
#include "vis/gl/slicemap_gl.h"
#include "vis/slicemap.h"

namespace {

using gl_context::context;

uint64_t differing_bits(const vis::Slicemap& a, const vis::Slicemap& b) {
  uint64_t d = 0;
  for (uint64_t i = 0; i < a.word_count(); ++i) d += __builtin_popcountll(a.data()[i] ^ b.data()[i]);
  return d;
}

vis::PackedBits packed(const vis::Slicemap& s) {
  vis::PackedBits p;
  p.width = s.width();
  p.height = s.height();
  p.words_per_column = s.words_per_column();
  p.bits.assign(s.data(), s.data() + s.word_count());
  return p;
}

vis::Slicemap cpu_voxelize(const geom::Mesh& mesh, const vis::GridSpec& grid, vis::VoxelMode mode,
                           vis::RasterRules rules) {
  vis::VoxelizeOptions o;
  o.mode = mode;
  o.rules = rules;
  auto r = vis::voxelize(mesh, grid, o);
  EXPECT_TRUE(r.is_ok()) << r.status().to_string();
  return r ? std::move(*r) : vis::Slicemap();
}

struct Compared {
  uint64_t set = 0, vs_llvmpipe = 0, vs_gpu = 0, vs_exact = 0;
  check::GpuSlicemapCounts gpu_rules, exact_rules;  // the classification against those rules
};

// The GL result against the CPU with the llvmpipe rules (bit for bit), and
// against the gpu and exact rules (every differing bit classified).
Compared compare(const geom::Mesh& mesh, const vis::GridSpec& grid, vis::VoxelMode mode) {
  vis::VoxelizeOptions o;
  o.mode = mode;
  auto gl = vis::gl::voxelize(*context(), mesh, grid, o);
  EXPECT_TRUE(gl.is_ok()) << gl.status().to_string();
  if (!gl) return {};
  const vis::Slicemap lp = cpu_voxelize(mesh, grid, mode, vis::RasterRules::kLlvmpipe);
  const vis::Slicemap d3d = cpu_voxelize(mesh, grid, mode, vis::RasterRules::kGpu);
  const vis::Slicemap ex = cpu_voxelize(mesh, grid, mode, vis::RasterRules::kExact);
  Compared c{gl->count_set(), differing_bits(*gl, lp), differing_bits(*gl, d3d), differing_bits(*gl, ex), {}, {}};
  auto g = check::compare_gpu_slicemap(mesh, d3d, packed(*gl), mode, vis::RasterRules::kGpu);
  auto e = check::compare_gpu_slicemap(mesh, ex, packed(*gl), mode, vis::RasterRules::kExact);
  EXPECT_TRUE(g.is_ok() && e.is_ok());
  if (g) c.gpu_rules = *g;
  if (e) c.exact_rules = *e;
  // The classification's differing count is the plain XOR count.
  EXPECT_EQ(c.gpu_rules.differing, c.vs_gpu);
  EXPECT_EQ(c.exact_rules.differing, c.vs_exact);
  return c;
}

void print(const std::string& name, vis::VoxelMode mode, const Compared& c) {
  auto classes = [](const check::GpuSlicemapCounts& k) {
    return std::to_string(k.coverage_tie) + "/" + std::to_string(k.snapping) + "/" + std::to_string(k.depth_tie) + "/" +
           std::to_string(k.unexplained);
  };
  std::printf("%-28s %-7s set %8llu | differ: llvmpipe %llu, gpu %llu (%s), exact %llu (%s)\n", name.c_str(),
              to_string(mode), (unsigned long long)c.set, (unsigned long long)c.vs_llvmpipe,
              (unsigned long long)c.vs_gpu, classes(c.gpu_rules).c_str(), (unsigned long long)c.vs_exact,
              classes(c.exact_rules).c_str());
}

void expect_matching(const Compared& c) {
  EXPECT_GT(c.set, 0u);
  EXPECT_EQ(c.vs_llvmpipe, 0u) << "llvmpipe differs from the llvmpipe rules";
  EXPECT_EQ(c.gpu_rules.unexplained, 0u) << "a bit differing from the gpu rules is not explained";
  EXPECT_EQ(c.exact_rules.unexplained, 0u) << "a bit differing from the exact rules is not explained";
}

TEST(GlSlicemap, DriverIsLlvmpipe) {
  SKIP_WITHOUT_GL();
  const auto& i = context()->info();
  std::printf("GL: %s | %s | %s; GL_SUBPIXEL_BITS %d, %d draw buffers, viewport %dx%d\n", i.vendor.c_str(),
              i.renderer.c_str(), i.version.c_str(), i.subpixel_bits, i.max_draw_buffers, i.max_viewport_dims[0],
              i.max_viewport_dims[1]);
  if (!i.llvmpipe()) GTEST_SKIP() << "not llvmpipe: the llvmpipe rules do not apply to " << i.renderer;
  EXPECT_EQ(i.subpixel_bits, 8);
}

TEST(GlSlicemap, GeneratedScenesEqualLlvmpipeRules) {
  SKIP_WITHOUT_GL();
  if (!context()->info().llvmpipe()) GTEST_SKIP() << "not llvmpipe";
  for (const auto& s : gl_scenes::generated_scenes())
    for (auto mode : {vis::VoxelMode::kSurface, vis::VoxelMode::kSolid}) {
      SCOPED_TRACE(s.name + " " + to_string(mode));
      const Compared c = compare(s.mesh, s.grid, mode);
      print(s.name, mode, c);
      expect_matching(c);
    }
}

TEST(GlSlicemap, RealMeshesEqualLlvmpipeRules) {
  SKIP_WITHOUT_GL();
  if (!context()->info().llvmpipe()) GTEST_SKIP() << "not llvmpipe";
  int found = 0;
  for (const auto& [rel, res] : gl_scenes::real_meshes()) {
    const std::string path = testing_paths::shared(rel);
    if (!std::filesystem::exists(path)) continue;
    ++found;
    auto mesh = geom::read_mesh(path);
    ASSERT_TRUE(mesh.is_ok()) << mesh.status().to_string();
    const vis::GridSpec grid = vis::grid_around(*mesh, res);
    for (auto mode : {vis::VoxelMode::kSurface, vis::VoxelMode::kSolid}) {
      SCOPED_TRACE(rel + " " + to_string(mode));
      const Compared c = compare(*mesh, grid, mode);
      print(rel, mode, c);
      expect_matching(c);
    }
  }
  if (found == 0) GTEST_SKIP() << "no real mesh under " << testing_paths::shared("");
}

// Local slicing (§3.3): the GL depth-range pass and the binary32 remapping
// against the CPU's llvmpipe rules, bits and per-column near / far.
TEST(GlSlicemap, LocalSlicingEqualsLlvmpipeRules) {
  SKIP_WITHOUT_GL();
  if (!context()->info().llvmpipe()) GTEST_SKIP() << "not llvmpipe";
  std::vector<gl_scenes::Scene> scenes = gl_scenes::generated_scenes();
  for (const auto& [rel, res] : gl_scenes::real_meshes()) {
    auto mesh = geom::read_mesh(testing_paths::shared(rel));
    if (mesh) scenes.push_back({rel, *mesh, vis::grid_around(*mesh, res)});
  }
  for (const auto& s : scenes)
    for (auto mode : {vis::VoxelMode::kSurface, vis::VoxelMode::kSolid}) {
      SCOPED_TRACE(s.name + " " + to_string(mode));
      vis::VoxelizeOptions o;
      o.mode = mode;
      o.slicing = vis::Slicing::kLocal;
      auto gl = vis::gl::voxelize(*context(), s.mesh, s.grid, o);
      ASSERT_TRUE(gl.is_ok()) << gl.status().to_string();
      o.rules = vis::RasterRules::kLlvmpipe;
      auto cpu = vis::voxelize(s.mesh, s.grid, o);
      ASSERT_TRUE(cpu.is_ok()) << cpu.status().to_string();
      uint64_t range_differs = 0, occupied = 0;
      for (size_t i = 0; i < cpu->near_depth().size(); ++i) {
        auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
        range_differs +=
            !same(cpu->near_depth()[i], gl->near_depth()[i]) || !same(cpu->far_depth()[i], gl->far_depth()[i]);
        occupied += !std::isnan(cpu->near_depth()[i]);
      }
      const uint64_t d = differing_bits(*gl, *cpu);
      std::printf("%-28s %-7s local: %llu occupied columns, near/far differ in %llu, bits differ %llu of %llu set\n",
                  s.name.c_str(), to_string(mode), (unsigned long long)occupied, (unsigned long long)range_differs,
                  (unsigned long long)d, (unsigned long long)gl->count_set());
      EXPECT_GT(occupied, 0u);
      EXPECT_EQ(range_differs, 0u);
      EXPECT_EQ(d, 0u);
    }
}

// Perspective grids: projected (px, py, q) and t = (1/q − near)·N/(far − near)
// in the shader against the CPU's llvmpipe rules, uniform and local slicing.
TEST(GlSlicemap, PerspectiveGridsEqualLlvmpipeRules) {
  SKIP_WITHOUT_GL();
  if (!context()->info().llvmpipe()) GTEST_SKIP() << "not llvmpipe";
  std::vector<std::pair<std::string, geom::Mesh>> meshes;
  auto cube = test_meshes::box_between({-1, -1, -1}, {1, 1, 1});
  meshes.push_back({"rotated cube", test_meshes::transformed(cube, test_meshes::rotation(0.3, 0.7, 1.1), {0, 0, 0})});
  for (const char* rel : {"scans/bunny-closed.off", "cad/fandisk.obj"}) {
    auto m = geom::read_mesh(testing_paths::shared(rel));
    if (m) meshes.push_back({rel, *m});
  }
  for (const auto& [name_s, mesh] : meshes) {
    geom::Vec3d lo = mesh.positions[0], hi = lo;
    for (const auto& p : mesh.positions)
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
    const double r = geom::norm(geom::sub(hi, lo));
    const geom::Vec3d c = geom::scale(geom::add(lo, hi), 0.5);
    const geom::Vec3d eye = geom::add(c, {0.4 * r, -1.3 * r, 0.6 * r});
    auto grid = vis::perspective_grid_around(mesh, eye, c, {0, 0, 0}, 40, {96, 80, 160});
    ASSERT_TRUE(grid.is_ok()) << grid.status().to_string();
    for (auto slicing : {vis::Slicing::kUniform, vis::Slicing::kLocal})
      for (auto mode : {vis::VoxelMode::kSurface, vis::VoxelMode::kSolid}) {
        SCOPED_TRACE(name_s + " " + to_string(mode) + " " + to_string(slicing));
        vis::VoxelizeOptions o;
        o.mode = mode;
        o.slicing = slicing;
        auto gl = vis::gl::voxelize(*context(), mesh, *grid, o);
        ASSERT_TRUE(gl.is_ok()) << gl.status().to_string();
        o.rules = vis::RasterRules::kLlvmpipe;
        auto lp = vis::voxelize(mesh, *grid, o);
        o.rules = vis::RasterRules::kGpu;
        auto d3d = vis::voxelize(mesh, *grid, o);
        ASSERT_TRUE(lp.is_ok() && d3d.is_ok());
        const uint64_t d = differing_bits(*gl, *lp);
        std::printf("%-24s %-7s %-7s perspective: set %8llu, differ from llvmpipe rules %llu, from gpu rules %llu\n",
                    name_s.c_str(), to_string(mode), to_string(slicing), (unsigned long long)gl->count_set(),
                    (unsigned long long)d, (unsigned long long)differing_bits(*gl, *d3d));
        EXPECT_GT(gl->count_set(), 0u);
        EXPECT_EQ(d, 0u);
        if (slicing == vis::Slicing::kUniform) {
          // Every bit differing from the gpu and exact rules explained.
          o.rules = vis::RasterRules::kExact;
          auto ex = vis::voxelize(mesh, *grid, o);
          ASSERT_TRUE(ex.is_ok());
          auto cg = check::compare_gpu_slicemap(mesh, *d3d, packed(*gl), mode, vis::RasterRules::kGpu);
          auto ce = check::compare_gpu_slicemap(mesh, *ex, packed(*gl), mode, vis::RasterRules::kExact);
          ASSERT_TRUE(cg.is_ok() && ce.is_ok());
          EXPECT_EQ(cg->unexplained, 0u);
          EXPECT_EQ(ce->unexplained, 0u);
          std::printf("%-24s %-7s         perspective: vs gpu %llu (%llu/%llu/%llu), vs exact %llu (%llu/%llu/%llu)\n",
                      name_s.c_str(), to_string(mode), (unsigned long long)cg->differing,
                      (unsigned long long)cg->coverage_tie, (unsigned long long)cg->snapping,
                      (unsigned long long)cg->depth_tie, (unsigned long long)ce->differing,
                      (unsigned long long)ce->coverage_tie, (unsigned long long)ce->snapping,
                      (unsigned long long)ce->depth_tie);
        }
      }
  }
}

// Deliberately corrupted GPU outputs: each corruption must leave bits that
// no rule difference explains.
enum class Corruption { kFlippedBits, kShiftedSlices, kSwappedChannels, kReversedBitOrder };
const char* name(Corruption c) {
  switch (c) {
    case Corruption::kFlippedBits: return "flipped bits";
    case Corruption::kShiftedSlices: return "shifted slices";
    case Corruption::kSwappedChannels: return "swapped channels";
    case Corruption::kReversedBitOrder: return "reversed bit order";
  }
  return "";
}

// The corruption applied to 32-bit channels (channel 2w: low half of word w).
void corrupt(vis::PackedBits& p, Corruption c, uint64_t seed) {
  const size_t cols = size_t(p.width) * p.height;
  const int wpc = p.words_per_column;
  auto ch = [&](size_t col, int k) -> uint32_t { return uint32_t(p.bits[col * wpc + k / 2] >> (32 * (k & 1))); };
  auto set_ch = [&](size_t col, int k, uint32_t x) {
    uint64_t& w = p.bits[col * wpc + k / 2];
    const int sh = 32 * (k & 1);
    w = (w & ~(uint64_t(0xffffffffu) << sh)) | (uint64_t(x) << sh);
  };
  std::mt19937_64 rng(seed);
  switch (c) {
    case Corruption::kFlippedBits:
      for (int i = 0; i < 5; ++i) {
        const size_t col = rng() % cols;
        p.bits[col * wpc] ^= uint64_t(1) << (rng() % 32);
      }
      break;
    case Corruption::kShiftedSlices:  // every column one cell farther (within the first word)
      for (size_t col = 0; col < cols; ++col) p.bits[col * wpc] <<= 1;
      break;
    case Corruption::kSwappedChannels:  // S0 <-> S1
      for (size_t col = 0; col < cols; ++col) {
        const uint32_t a = ch(col, 0), b = ch(col, 1);
        set_ch(col, 0, b);
        set_ch(col, 1, a);
      }
      break;
    case Corruption::kReversedBitOrder:  // bit 31 nearest
      for (size_t col = 0; col < cols; ++col)
        for (int k = 0; k < 2 * wpc; ++k) {
          uint32_t x = ch(col, k), r = 0;
          for (int b = 0; b < 32; ++b) r |= ((x >> b) & 1u) << (31 - b);
          set_ch(col, k, r);
        }
      break;
  }
}

TEST(GlSlicemap, ValidationCatchesCorruptedOutputs) {
  SKIP_WITHOUT_GL();
  if (!context()->info().llvmpipe()) GTEST_SKIP() << "not llvmpipe";
  auto cube = test_meshes::box_between({-1, -1, -1}, {1, 1, 1});
  const geom::Mesh m = test_meshes::transformed(cube, test_meshes::rotation(0.3, 0.4, 1.1), {0, 0, 0});
  const vis::GridSpec grid = vis::grid_around(m, {48, 40, 64});
  for (auto mode : {vis::VoxelMode::kSurface, vis::VoxelMode::kSolid}) {
    vis::VoxelizeOptions o;
    o.mode = mode;
    auto gl = vis::gl::voxelize(*context(), m, grid, o);
    ASSERT_TRUE(gl.is_ok()) << gl.status().to_string();
    for (auto rules : {vis::RasterRules::kLlvmpipe, vis::RasterRules::kGpu, vis::RasterRules::kExact}) {
      const vis::Slicemap cpu = cpu_voxelize(m, grid, mode, rules);
      auto clean = check::compare_gpu_slicemap(m, cpu, packed(*gl), mode, rules);
      ASSERT_TRUE(clean.is_ok());
      EXPECT_EQ(clean->unexplained, 0u);
      for (auto c : {Corruption::kFlippedBits, Corruption::kShiftedSlices, Corruption::kSwappedChannels,
                     Corruption::kReversedBitOrder}) {
        for (uint64_t seed = 1; seed <= (c == Corruption::kFlippedBits ? 20u : 1u); ++seed) {
          SCOPED_TRACE(std::string(name(c)) + ", " + to_string(mode) + ", rules " + to_string(rules) + ", seed " +
                       std::to_string(seed));
          vis::PackedBits bad = packed(*gl);
          corrupt(bad, c, seed);
          auto r = check::compare_gpu_slicemap(m, cpu, bad, mode, rules);
          ASSERT_TRUE(r.is_ok());
          EXPECT_GT(r->unexplained, 0u) << r->differing << " differing bits, all explained";
          if (c == Corruption::kFlippedBits) {
            EXPECT_GE(r->differing, 1u);
          }
        }
      }
    }
  }
}

TEST(GlSlicemap, RefusesWhatItDoesNotImplement) {
  SKIP_WITHOUT_GL();
  const geom::Mesh m = test_meshes::box_between({0, 0, 0}, {1, 1, 1});
  vis::VoxelizeOptions o;
  o.mode = vis::VoxelMode::kConservativeSurface;
  EXPECT_EQ(vis::gl::voxelize(*context(), m, vis::grid_around(m, {8, 8, 8}), o).status().error(),
            geom::Error::kUnsupported);
  o.mode = vis::VoxelMode::kSolid;
  vis::GridSpec far = vis::grid_around(m, {8, 8, 8});
  far.min = {-3000, -3000, 0};  // the mesh lies ~10^4 pixels from the origin: beyond the viewport
  far.max = {-2999, -2999, 1};
  EXPECT_EQ(vis::gl::voxelize(*context(), m, far, o).status().error(), geom::Error::kInvalidArgument);
  // The eye inside the box: pieces clipped at near/1024 project beyond the viewport, as the CPU's llvmpipe rules say.
  vis::GridSpec inside;
  inside.perspective = true;
  inside.eye = {0.5, 0.5, 0.5};
  inside.target = {0.5, 0.5, 2};
  inside.fov_deg = 60;
  inside.near = 0.1;
  inside.far = 1;
  inside.res = {16, 16, 16};
  EXPECT_EQ(vis::gl::voxelize(*context(), m, inside, o).status().error(), geom::Error::kInvalidArgument);
  o.rules = vis::RasterRules::kLlvmpipe;
  EXPECT_EQ(vis::voxelize(m, inside, o).status().error(), geom::Error::kInvalidArgument);
}

}  // namespace
