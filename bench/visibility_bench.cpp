// bench/visibility: bitmask visibility sampling (thesis ch. 12 §5 timings)
// against Embree segment occlusion (rtcOccluded16 packets, robust scene) on
// the same (sample, texel) pairs, in one run, same threads; file reading
// excluded on both sides (Embree: the BVH build and the occlusion calls are
// timed, building the segment arrays is not).
//
// Scene: spot (closed, 5,856 triangles) between a 1.3 × 1.1 source at z = 2
// and a 3 × 3 receiver at z = -1.5.
// Usage: visibility_bench [--data DIR] [--res 512] [--samples 1024,...]
//                         [--hough-res 512] [--no-exact] [--no-embree] [--reps N]
#include <tbb/global_control.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "embree_reference.h"
#include "geom/io.h"
#include "vis/bitmask.h"

namespace {
using Clock = std::chrono::steady_clock;
double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
std::vector<int> ints(const std::string& s) {
  std::vector<int> v;
  std::stringstream ss(s);
  std::string t;
  while (std::getline(ss, t, ',')) v.push_back(std::atoi(t.c_str()));
  return v;
}
}  // namespace

int main(int argc, char** argv) {
  std::string data = VISCELL_SHARED_DATA;
  int res = 512, hough = 512, reps = 1;
  std::vector<int> counts{1024};
  bool exact = true, embree = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--data") data = next();
    else if (a == "--res") res = std::atoi(next().c_str());
    else if (a == "--samples") counts = ints(next());
    else if (a == "--hough-res") hough = std::atoi(next().c_str());
    else if (a == "--reps") reps = std::atoi(next().c_str());
    else if (a == "--no-exact") exact = false;
    else if (a == "--no-embree") embree = false;
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 1;
    }
  }
  auto mesh = geom::read_mesh(data + "/cad/spot.obj");
  if (!mesh) {
    std::fprintf(stderr, "error: %s\n", mesh.status().message().c_str());
    return 2;
  }
  const vis::Patch src{{-0.65, -0.55, 2}, {1.3, 0, 0}, {0, 1.1, 0}};
  const vis::Patch rec{{-1.5, -1.5, -1.5}, {3, 0, 0}, {0, 3, 0}};
  std::printf("scene spot.obj (%zu triangles), receiver %d^2, hough table %d^2, reps %d (best of)\n",
              mesh->num_triangles(), res, hough, reps);
  std::printf("%-8s %-26s %10s %12s %12s %10s %12s\n", "samples", "method", "ms", "Mrays/s", "fragments",
              "vs_embree", "mismatch");
  for (int n : counts) {
    const int side = int(std::lround(std::sqrt(double(n))));
    auto smp = *vis::make_source_samples(side * side == n ? vis::SamplePattern::kGrid : vis::SamplePattern::kPoisson,
                                         n, 1);  // grid for squares, else poisson
    const double pairs = double(res) * res * n;
    // Embree: the same pairs, row by row.
    double t_embree = 0;
    std::vector<uint64_t> ebits;
    if (embree) {
      t_embree = 1e300;
      for (int r = 0; r < reps; ++r) {
        const auto t0 = Clock::now();
        auto ref = vis::EmbreeReference::build(*mesh, {});
        double t = ms(t0, Clock::now());
        if (!ref) return 3;
        const int words = (n + 63) / 64;
        ebits.assign(size_t(res) * res * words, 0);
        std::vector<vis::Segment> segs(static_cast<size_t>(res) * n);
        for (int y = 0; y < res; ++y) {
          for (int x = 0; x < res; ++x) {
            const geom::Vec3d R = rec.at((x + 0.5) / res, (y + 0.5) / res);
            for (int i = 0; i < n; ++i) segs[size_t(x) * n + i] = {src.at(smp[size_t(i)][0], smp[size_t(i)][1]), R};
          }
          const auto t1 = Clock::now();
          auto occ = ref->occluded_segments(segs);
          t += ms(t1, Clock::now());
          if (!occ) return 3;
          for (int x = 0; x < res; ++x)
            for (int i = 0; i < n; ++i)
              if ((*occ)[size_t(x) * n + i])
                ebits[(size_t(y) * res + x) * words + size_t(i >> 6)] |= uint64_t(1) << (i & 63);
        }
        t_embree = std::min(t_embree, t);
      }
      std::printf("%-8d %-26s %10.1f %12.1f %12s %10s %12s\n", n, "embree rtcOccluded16", t_embree,
                  pairs / t_embree / 1e3, "-", "1.00", "-");
    }
    struct Variant {
      const char* name;
      vis::BitmaskMethod m;
      vis::RegionBound b;
      bool backface;
    };
    std::vector<Variant> vars = {{"hough aabb", vis::BitmaskMethod::kHough, vis::RegionBound::kAabb, false},
                                 {"hough hull+backface", vis::BitmaskMethod::kHough, vis::RegionBound::kHull, true}};
    if (exact) {
      vars.push_back({"exact aabb", vis::BitmaskMethod::kExact, vis::RegionBound::kAabb, false});
      vars.push_back({"exact hull+backface", vis::BitmaskMethod::kExact, vis::RegionBound::kHull, true});
    }
    for (const Variant& v : vars) {
      vis::VisibilityOptions o;
      o.method = v.m;
      o.bound = v.b;
      o.backface_culling = v.backface;
      o.hough_theta = o.hough_r = hough;
      double best = 1e300;
      vis::VisibilityStats st;
      std::vector<uint64_t> bits;
      for (int r = 0; r < reps; ++r) {
        const auto t0 = Clock::now();
        auto h = vis::compute_hidden_samples(*mesh, src, smp, rec, res, res, o, &st);
        best = std::min(best, ms(t0, Clock::now()));
        if (!h) return 4;
        bits = std::move(h->bits);
      }
      uint64_t mism = 0;
      if (embree)
        for (size_t k = 0; k < bits.size(); ++k) mism += uint64_t(std::popcount(bits[k] ^ ebits[k]));
      char ratio[32] = "-", mm[32] = "-";
      if (embree) std::snprintf(ratio, sizeof ratio, "%.2f", t_embree / best);
      if (embree) std::snprintf(mm, sizeof mm, "%.2e", double(mism) / pairs);
      std::printf("%-8d %-26s %10.1f %12.1f %12llu %10s %12s\n", n, v.name, best, pairs / best / 1e3,
                  (unsigned long long)st.fragments, ratio, mm);
    }
  }
  return 0;
}
