// bench/shadows: soft shadows seen from a camera (thesis ch. 13 §4 timings,
// issue 20's error-against-time table): ours (vis::compute_shadows, exact and
// lut at several table sizes) against Embree shadow rays
// (check::embree_shadow_map: one filtered any-hit ray per view sample and
// light sample, rtcOccluded16, TBB) on the same view samples and light
// samples, in one run, same threads. The view samples (shared) and file
// reading are not timed; Embree's time is its BVH build plus the rays, ours
// is the whole compute_shadows call (lists, regions, the lut's table, the
// shadow pass).
//
// Error: per hit pixel V = visible fraction of the light samples; mean and
// max |V_ours − V_embree| over the hit pixels, and the fraction of
// (pixel, sample) bits that differ from Embree's (exact: Embree's float
// misses at edges, see `viscell check shadows`; lut: mostly its table).
//
// Scenes (shared/data; culling as `viscell shadows --backface-culling auto`
// picks it: on for closed, consistently outward casters with light and eye
// outside their box):
//  - bunny   scans/bunny-closed.off (75,408 triangles, closed), the docs' view
//  - spot    cad/spot.obj (5,856, closed)
//  - sponza  scenes/sponza_dabrovic.obj (66,454, open), eye inside the atrium
//  - pine    scenes/smallpine/scene.gltf (1,650 foliage cards, open)
// Light: a sphere; samples Poisson (seed 1) on it.
//
// Usage: shadows_bench [--scene bunny|spot|sponza|pine|all|LIST] [--samples 128,256,512,1024]
//          [--res 256] [--lut-res 32,64,128,256] [--reps 1] [--threads N] [--csv FILE] [--data DIR]
//          [--no-exact] [--no-embree]
#include <tbb/global_control.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bench_args.h"
#include "check/embree_reference.h"
#include "check/shadows_check.h"
#include "geom/diagnostics.h"
#include "geom/io.h"
#include "vis/soft_shadows.h"

namespace {

using Clock = std::chrono::steady_clock;
using geom::Vec3d;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

using bench::median;

bool parse_int_list(const std::string& s, std::vector<int>& out) { return bench::parse_int_list(s, 1, 1 << 20, out); }

struct Scene {
  std::string name, file;
  geom::Mesh mesh;
  vis::ShadowCamera cam;
  vis::ShadowLight light;
  bool culling = false;
};

std::optional<Scene> make_scene(const std::string& name, const std::string& data, int res) {
  Scene s;
  s.name = name;
  s.light.kind = vis::ShadowLightKind::kSphere;
  if (name == "bunny") {
    s.file = "scans/bunny-closed.off";
    s.cam = {{0.6, -1.6, 0.9}, {0, 0, 0}, {0, 0, 0}, 35, res, res};
    s.light.origin = {-0.8, -0.6, 1.6}, s.light.radius = 0.1;
  } else if (name == "spot") {
    s.file = "cad/spot.obj";
    s.cam = {{2.2, -2.4, 1.6}, {0, 0.1, 0.2}, {0, 0, 0}, 40, res, res};
    s.light.origin = {-1.5, -1.0, 3.0}, s.light.radius = 0.25;
  } else if (name == "sponza") {
    s.file = "scenes/sponza_dabrovic.obj";
    s.cam = {{-12, -1, 3}, {6, 1, 4}, {0, 0, 0}, 70, res, res};
    s.light.origin = {3, 1.5, 30}, s.light.radius = 1.5;
  } else if (name == "pine") {
    s.file = "scenes/smallpine/scene.gltf";
    s.cam = {{70, 45, 70}, {0, 32, 0}, {0, 1, 0}, 45, res, res};
    s.light.origin = {30, 110, 20}, s.light.radius = 6;
  } else {
    return std::nullopt;
  }
  auto m = geom::read_mesh(data + "/" + s.file);
  if (!m) {
    std::fprintf(stderr, "error: %s: %s\n", s.file.c_str(), m.status().message().c_str());
    return std::nullopt;
  }
  s.mesh = std::move(*m);
  const geom::MeshDiagnostics d = geom::diagnose(s.mesh);
  s.culling = d.closed && d.consistently_oriented && d.volume && *d.volume > 0;
  return s;
}

struct Error {
  double mean = 0, max = 0, bits = 0;  // |ΔV| mean and max over hit pixels; differing bit fraction
};

Error compare(const vis::HiddenMap& a, const vis::HiddenMap& b, const vis::ViewSamples& views) {
  const std::vector<float> va = vis::visible_fraction(a, views), vb = vis::visible_fraction(b, views);
  Error e;
  uint64_t n = 0, diff = 0;
  for (size_t i = 0; i < va.size(); ++i) {
    if (views.triangle[i] == vis::kNoHit) continue;
    const double d = std::fabs(double(va[i]) - double(vb[i]));
    e.mean += d, e.max = std::max(e.max, d), ++n;
  }
  for (size_t w = 0; w < a.bits.size(); ++w) diff += uint64_t(std::popcount(a.bits[w] ^ b.bits[w]));
  e.mean = n ? e.mean / double(n) : 0;
  e.bits = n ? double(diff) / (double(n) * a.num_samples) : 0;
  return e;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenes = "all", data = VISCELL_SHARED_DATA, csv;
  std::vector<int> counts{128, 256, 512, 1024}, luts{32, 64, 128, 256};
  int res = 256, reps = 1, threads = 0;
  bool exact = true, embree = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "error: %s needs a value\n", a.c_str());
        std::exit(1);
      }
      return argv[++i];
    };
    if (a == "--scene") scenes = next();
    else if (a == "--samples") {
      if (!parse_int_list(next(), counts)) return std::fprintf(stderr, "error: bad --samples\n"), 1;
    } else if (a == "--lut-res") {
      if (!parse_int_list(next(), luts)) return std::fprintf(stderr, "error: bad --lut-res\n"), 1;
    } else if (a == "--res") res = std::atoi(next().c_str());
    else if (a == "--reps") reps = std::max(1, std::atoi(next().c_str()));
    else if (a == "--threads") threads = std::atoi(next().c_str());
    else if (a == "--csv") csv = next();
    else if (a == "--data") data = next();
    else if (a == "--no-exact") exact = false;
    else if (a == "--no-embree") embree = false;
    else return std::fprintf(stderr, "error: unknown option %s\n", a.c_str()), 1;
  }
  std::unique_ptr<tbb::global_control> gc;
  if (threads > 0) gc = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  std::vector<std::string> names;
  if (scenes == "all") names = {"bunny", "spot", "sponza", "pine"};
  else
    for (size_t s = 0, c; s <= scenes.size(); s = c + 1) {
      c = scenes.find(',', s);
      if (c == std::string::npos) c = scenes.size();
      names.push_back(scenes.substr(s, c - s));
    }
  FILE* out = csv.empty() ? nullptr : std::fopen(csv.c_str(), "w");
  if (out)
    std::fprintf(out, "scene,triangles,res,samples,method,lut_res,ms,embree_ms,ratio,mean_err,max_err,bit_err\n");
  std::printf("%-7s %5s %-6s %4s %10s %10s %8s %9s %9s %9s\n", "scene", "N", "method", "R", "ours_ms", "embree_ms",
              "emb/ours", "mean|dV|", "max|dV|", "bits");
  for (const std::string& name : names) {
    auto scene = make_scene(name, data, res);
    if (!scene) return std::fprintf(stderr, "error: scene %s\n", name.c_str()), 1;
    auto views = vis::compute_view_samples(scene->mesh, scene->cam);
    if (!views) return std::fprintf(stderr, "error: %s\n", views.status().message().c_str()), 1;
    std::printf("# %s: %s, %zu triangles, %zu view samples of %d², culling %s\n", name.c_str(), scene->file.c_str(),
                scene->mesh.triangles.size(), views->hits(), res, scene->culling ? "on" : "off");
    for (int n : counts) {
      auto uv = vis::make_source_samples(vis::SamplePattern::kPoisson, n, 1);
      if (!uv) return 1;
      const std::vector<Vec3d> samples = vis::light_sample_points(scene->light, *uv);
      // Embree.
      vis::HiddenMap ref;
      double embree_ms = 0;
      if (embree) {
        std::vector<double> t;
        for (int r = 0; r < reps; ++r) {
          const auto t0 = Clock::now();
          check::EmbreeOptions eo;
          eo.recenter = true;
          auto bvh = check::EmbreeReference::build(scene->mesh, eo);
          if (!bvh) return std::fprintf(stderr, "error: %s\n", bvh.status().message().c_str()), 1;
          auto m = check::embree_shadow_map(*bvh, scene->mesh, *views, samples, scene->culling);
          if (!m) return std::fprintf(stderr, "error: %s\n", m.status().message().c_str()), 1;
          t.push_back(ms_since(t0));
          ref = std::move(*m);
        }
        embree_ms = median(t);
      }
      std::vector<std::pair<vis::ShadowMethod, int>> variants;
      if (exact) variants.push_back({vis::ShadowMethod::kExact, 0});
      for (int r : luts) variants.push_back({vis::ShadowMethod::kLut, r});
      for (const auto& [method, lr] : variants) {
        vis::ShadowOptions o;
        o.method = method;
        o.backface_culling = scene->culling;
        if (lr) o.lut_res = lr;
        std::vector<double> t;
        vis::HiddenMap ours;
        for (int r = 0; r < reps; ++r) {
          const auto t0 = Clock::now();
          auto m = vis::compute_shadows(scene->mesh, *views, scene->light, samples, o);
          t.push_back(ms_since(t0));
          if (!m) return std::fprintf(stderr, "error: %s\n", m.status().message().c_str()), 1;
          ours = std::move(*m);
        }
        const double ms = median(t);
        const Error e = embree ? compare(ours, ref, *views) : Error{};
        std::printf("%-7s %5d %-6s %4d %10.0f %10.0f %8.2f %9.5f %9.4f %9.2e\n", name.c_str(), n,
                    vis::to_string(method), lr, ms, embree_ms, embree ? embree_ms / ms : 0.0, e.mean, e.max, e.bits);
        std::fflush(stdout);
        if (out)
          std::fprintf(out, "%s,%zu,%d,%d,%s,%d,%.1f,%.1f,%.3f,%.6g,%.6g,%.6g\n", name.c_str(),
                       scene->mesh.triangles.size(), res, n, vis::to_string(method), lr, ms, embree_ms,
                       embree ? embree_ms / ms : 0.0, e.mean, e.max, e.bits);
      }
    }
  }
  if (out) std::fclose(out);
  return 0;
}
