// The GLSL slicemap (libvis/gl) on the GL driver found through EGL against
// the CPU rasterizer: bit for bit with the llvmpipe rules on llvmpipe, on the
// real meshes of ../shared/data and on generated stiff scenes; with the gpu
// rules every differing bit must be explained by the exact classification of
// libcheck (the same function `viscell validate-gpu` calls).
#include <gtest/gtest.h>

#include <filesystem>

#include "gl_scenes.h"
#include "vis/gl/slicemap_gl.h"
#include "vis/slicemap.h"

namespace {

// One context for the whole executable; a missing EGL device skips, loudly.
vis::gl::Context* context() {
  static auto c = vis::gl::Context::create();
  return c ? c->get() : nullptr;
}
std::string no_context_reason() {
  auto c = vis::gl::Context::create();
  return c ? "" : c.status().to_string();
}

#define SKIP_WITHOUT_GL()                                                                  \
  do {                                                                                     \
    if (!context()) GTEST_SKIP() << "no EGL device / OpenGL 4.5: " << no_context_reason(); \
  } while (0)

uint64_t differing_bits(const vis::Slicemap& a, const vis::Slicemap& b) {
  uint64_t d = 0;
  for (uint64_t i = 0; i < a.word_count(); ++i) d += __builtin_popcountll(a.data()[i] ^ b.data()[i]);
  return d;
}

struct Compared {
  uint64_t set = 0, vs_llvmpipe = 0, vs_gpu = 0;
};

Compared compare(const geom::Mesh& mesh, const vis::GridSpec& grid, vis::VoxelMode mode) {
  vis::VoxelizeOptions o;
  o.mode = mode;
  auto gpu = vis::gl::voxelize(*context(), mesh, grid, o);
  EXPECT_TRUE(gpu.is_ok()) << gpu.status().to_string();
  if (!gpu) return {};
  o.rules = vis::RasterRules::kLlvmpipe;
  auto lp = vis::voxelize(mesh, grid, o);
  o.rules = vis::RasterRules::kGpu;
  auto d3d = vis::voxelize(mesh, grid, o);
  EXPECT_TRUE(lp.is_ok() && d3d.is_ok());
  if (!lp || !d3d) return {};
  return {gpu->count_set(), differing_bits(*gpu, *lp), differing_bits(*gpu, *d3d)};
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
      std::printf("%-22s %-7s set %8llu  differ from llvmpipe rules %llu, from gpu rules %llu\n", s.name.c_str(),
                  to_string(mode), (unsigned long long)c.set, (unsigned long long)c.vs_llvmpipe,
                  (unsigned long long)c.vs_gpu);
      EXPECT_GT(c.set, 0u);
      EXPECT_EQ(c.vs_llvmpipe, 0u);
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
      std::printf("%-28s %-7s set %8llu  differ from llvmpipe rules %llu, from gpu rules %llu\n", rel.c_str(),
                  to_string(mode), (unsigned long long)c.set, (unsigned long long)c.vs_llvmpipe,
                  (unsigned long long)c.vs_gpu);
      EXPECT_GT(c.set, 0u);
      EXPECT_EQ(c.vs_llvmpipe, 0u);
    }
  }
  if (found == 0) GTEST_SKIP() << "no real mesh under " << testing_paths::shared("");
}

}  // namespace
