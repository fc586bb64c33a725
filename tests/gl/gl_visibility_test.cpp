// The GLSL bitmask visibility (libvis/gl, Hough method) on the GL driver
// found through EGL against the CPU: on llvmpipe bit for bit equal to the
// unstepped Hough fragments (vis::HoughFragments, the same culling and
// arithmetic), on the real meshes of ../shared/data and on generated stiff
// scenes (triangles crossing and touching the planes, far from the origin,
// sample counts that are not multiples of 64, more than one draw); and the
// CPU model itself within the Hough method's rate of the brute-force exact answer.
#include <gtest/gtest.h>

#include <random>

#include "bitmask_brute_force.h"
#include "geom/io.h"
#include "gl_context.h"
#include "test_meshes.h"
#include "test_paths.h"
#include "vis/gl/visibility_gl.h"
#include "visibility_scenes.h"

namespace {

using geom::Vec3d;
using vis::Patch;

using gl_context::context;

struct Scene {
  std::string name;
  geom::Mesh mesh;
  Patch src, rec;
  std::vector<vis::SourceSample> samples;
  int w, h;
  bool backface = false;  // closed outward casters apart from the patches
};

uint64_t differing(const vis::HiddenMap& a, const vis::HiddenMap& b) {
  uint64_t d = 0;
  for (size_t i = 0; i < a.bits.size(); ++i) d += uint64_t(__builtin_popcountll(a.bits[i] ^ b.bits[i]));
  return d;
}

// GL against the CPU model; returns the GL map.
vis::HiddenMap check_scene(const Scene& s, int hough, uint64_t* set_bits = nullptr) {
  vis::VisibilityOptions o;
  o.method = vis::BitmaskMethod::kHough;
  o.bound = vis::RegionBound::kAabb;
  o.hough_theta = o.hough_r = hough;
  o.backface_culling = s.backface;
  auto model = vis::HoughFragments::create(s.mesh, s.src, s.samples, s.rec, s.w, s.h, o);
  EXPECT_TRUE(model.is_ok()) << model.status().to_string();
  if (!model) return {};
  vis::gl::GlVisibilityStats st;
  auto gl = vis::gl::compute_hidden_samples(*context(), **model, &st);
  EXPECT_TRUE(gl.is_ok()) << gl.status().to_string();
  if (!gl) return {};
  const vis::HiddenMap cpu = (*model)->compute();
  EXPECT_EQ(gl->bits.size(), cpu.bits.size());
  EXPECT_EQ(differing(*gl, cpu), 0u) << s.name << ": " << st.triangles << " triangles, " << st.draws << " draws";
  std::printf("%s: %llu triangles, %d draws, GL draw %.0f ms\n", s.name.c_str(), (unsigned long long)st.triangles,
              st.draws, st.ms_draw);
  uint64_t set = 0;
  for (uint64_t w : cpu.bits) set += uint64_t(__builtin_popcountll(w));
  if (set_bits) *set_bits = set;
  return std::move(*gl);
}

std::vector<Scene> generated() {
  using visibility_scenes::grid;
  using visibility_scenes::kRec;
  using visibility_scenes::kSrc;
  std::vector<Scene> v;
  v.push_back({"box", test_meshes::box_between({0.2, 0.3, 0.8}, {0.7, 0.6, 1.3}), kSrc, kRec, grid(64), 24, 20});
  const geom::Mesh planes = visibility_scenes::planes_mesh();
  v.push_back({"planes", planes, kSrc, kRec, *vis::make_source_samples(vis::SamplePattern::kPoisson, 100, 3), 17, 9});
  for (int it = 0; it < 4; ++it) {
    auto [src, rec, m] = visibility_scenes::random_tilted_scene(300 + it, it % 2, 40);
    const bool off = it % 2;
    // 1500 samples: 24 words, two draws of up to 16.
    const int n = it == 3 ? 1500 : 144;
    v.push_back({"random " + std::to_string(it) + (off ? " far" : ""), m, src, rec,
                 *vis::make_source_samples(vis::SamplePattern::kPoisson, n, uint64_t(it)), 32, 24});
  }
  return v;
}

TEST(GlVisibility, GeneratedScenesEqualTheCpuFragments) {
  SKIP_WITHOUT_GL();
  if (!context()->info().llvmpipe()) GTEST_SKIP() << "not llvmpipe: scripts/gpu_check.sh classifies the bits";
  for (const Scene& s : generated()) {
    SCOPED_TRACE(s.name);
    uint64_t set = 0;
    const vis::HiddenMap gl = check_scene(s, 128, &set);
    EXPECT_GT(set, 0u);
    // Against eq. 12.1 by brute force, the GLSL result is as close as the CPU's stepped Hough kernel.
    const vis::HiddenMap exact = bitmask_brute_force::hidden_map(s.mesh, s.src, s.samples, s.rec, s.w, s.h);
    vis::VisibilityOptions o;
    o.method = vis::BitmaskMethod::kHough;
    o.bound = vis::RegionBound::kAabb;
    o.hough_theta = o.hough_r = 128;
    auto stepped = vis::compute_hidden_samples(s.mesh, s.src, s.samples, s.rec, s.w, s.h, o);
    ASSERT_TRUE(stepped);
    const double bits = double(s.w) * s.h * double(s.samples.size());
    const double gl_rate = bitmask_brute_force::count_differences(gl, exact) / bits;
    const double cpu_rate = bitmask_brute_force::count_differences(*stepped, exact) / bits;
    EXPECT_NEAR(gl_rate, cpu_rate, 1e-3);
    EXPECT_LT(gl_rate, 4.0 / 128);
  }
}

TEST(GlVisibility, RealMeshesEqualTheCpuFragments) {
  SKIP_WITHOUT_GL();
  if (!context()->info().llvmpipe()) GTEST_SKIP() << "not llvmpipe: scripts/gpu_check.sh classifies the bits";
  auto spot = geom::read_mesh(testing_paths::shared("cad/spot.obj"));
  ASSERT_TRUE(spot) << spot.status().to_string();
  // The bench configuration (bench/visibility_scenes.h), 1024 grid samples, 48² texels, with culling.
  const Patch src{{-0.65, -0.55, 2}, {1.3, 0, 0}, {0, 1.1, 0}};
  const Patch rec{{-1.5, -1.5, -1.5}, {3, 0, 0}, {0, 3, 0}};
  check_scene({"spot", *spot, src, rec, visibility_scenes::grid(1024), 32, 32, true}, 512);
  // The same far from the origin, 256 samples, no culling.
  auto far = visibility_scenes::far_spot();
  ASSERT_TRUE(far);
  check_scene({"far spot", *far, visibility_scenes::kFarSpotSrc, visibility_scenes::kFarSpotRec,
               visibility_scenes::grid(256), 40, 36},
              256);
  // Open foliage cards (pine): small triangles near a large source.
  auto pine = geom::read_mesh(testing_paths::shared("scenes/smallpine/scene.gltf"));
  ASSERT_TRUE(pine) << pine.status().to_string();
  check_scene({"pine",
               *pine,
               {{-15, 80, -15}, {30, 0, 0}, {0, 0, 30}},
               {{-60, 0, -60}, {120, 0, 0}, {0, 0, 120}},
               visibility_scenes::grid(256),
               32,
               32},
              512);
}

TEST(GlVisibility, RefusesWhatItDoesNotImplement) {
  SKIP_WITHOUT_GL();
  const Scene s = generated()[0];
  vis::VisibilityOptions o;
  o.method = vis::BitmaskMethod::kHough;
  o.bound = vis::RegionBound::kHull;
  auto model = vis::HoughFragments::create(s.mesh, s.src, s.samples, s.rec, s.w, s.h, o);
  ASSERT_TRUE(model);
  auto gl = vis::gl::compute_hidden_samples(*context(), **model);
  ASSERT_FALSE(gl);
  EXPECT_EQ(gl.status().error(), geom::Error::kUnsupported);
}

}  // namespace
