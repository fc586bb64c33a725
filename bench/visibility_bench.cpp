// bench/visibility: bitmask visibility sampling (thesis ch. 12 §6 timings)
// against Embree segment occlusion (EmbreeReference::occluded_segments:
// rtcOccluded16 packets, robust scene, recentred, TBB) on the same (sample, texel)
// pairs, in one run, same threads. File reading is excluded on both sides;
// Embree's time is its BVH build plus the occlusion calls (filling the
// segment arrays is not timed), ours is the whole compute_hidden_samples
// call (Hough table, regions, fragments, the map's allocation).
//
// The pairs: the points of vis::PairPoints without decorrelation (sample i
// is source.at(u_i, v_i) for every texel, texel (x, y) its centre), grid
// samples where N is a square, else Poisson (visibility_scenes.h). Scenes,
// with their source and receiver placement: visibility_scenes.h.
//
// Printed per run: median time over --reps (the machine is shared and
// noisy: the median, not the best), equivalent rays/s (pairs / time),
// fragments, Embree time / ours, and the fraction of pairs whose answer
// differs from Embree's (exact: Embree's misses and double hits at edges and
// vertices, see `viscell check visibility`; hough: mostly its lookup error).
//
// Usage: visibility_bench [--scene spot|bunny|pine|office|all|LIST] [--samples 1024,...]
//          [--res 512] [--hough-res 512] [--reps 3] [--threads N] [--csv FILE]
//          [--data DIR] [--no-exact] [--no-hough] [--no-embree] [--defaults-only]
//        visibility_bench --write-office FILE   (the generated office mesh, e.g.
//          for `viscell check visibility`, which classifies each disagreement)
// --threads N caps TBB's threads for both sides (default: all cores, written
// as 0 in the CSV). --csv FILE: one row per (scene, samples, method).
// --defaults-only: per method only the region `viscell visibility` picks with
// its default --bound auto / --backface-culling auto (one-sided + culling for
// closed outward casters, else the hull).
// --hough-kernel auto|scalar|both: the stepped Hough rows' kernel (vis::set_hough_kernel;
// auto = AVX2 where the CPU has it); both: each Hough row twice, scalar then auto, against
// the same Embree run (same bits: the rows' mismatch columns agree).
#include <tbb/global_control.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bench_args.h"
#include "check/embree_reference.h"
#include "vis/hough_fragments.h"
#include "visibility_scenes.h"

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct Timing {
  double median = 0, min = 0, max = 0;
};
Timing summarize(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  const size_t n = t.size();
  return {n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]), t.front(), t.back()};
}

bool parse_int_list(const std::string& s, std::vector<int>& out) { return bench::parse_int_list(s, 1, 1 << 20, out); }

struct Variant {
  std::string name;
  vis::BitmaskMethod method;
  vis::RegionBound bound;
  bool backface;
  bool scalar = false;  ///< the scalar Hough row kernel (--hough-kernel)
};

struct EmbreeRun {
  Timing time;
  std::vector<uint64_t> bits;  // (H, W, words) like vis::HiddenMap
};

// Embree on every pair, in batches of texels (about 16k segments per call,
// so the segment and ray arrays stay in cache: one whole row of a 512²
// receiver, 512k segments, made Embree's calls twice as slow per ray).
geom::Result<EmbreeRun> run_embree(const visbench::VisibilityScene& scene, std::span<const vis::SourceSample> samples,
                                   int res, int reps) {
  const size_t n = samples.size(), words = (n + 63) / 64, w = static_cast<size_t>(res);
  const size_t batch = std::max<size_t>(1, 16384 / n);  // texels per call
  const vis::PairPoints points(scene.source, samples, scene.receiver, res, res, {});
  std::vector<geom::Vec3d> sample_points(n);  // no decorrelation: the same for every texel
  for (size_t i = 0; i < n; ++i) sample_points[i] = points.sample(i, 0, 0);
  EmbreeRun run;
  std::vector<double> times;
  std::vector<check::Segment> segments(batch * n);
  for (int rep = 0; rep < reps; ++rep) {
    run.bits.assign(w * w * words, 0);
    auto t0 = Clock::now();
    check::EmbreeOptions options;
    options.recenter = true;  // as `viscell check visibility`: the float grid centred on the scene
    auto ref = check::EmbreeReference::build(scene.mesh, options);
    double t = ms_since(t0);
    if (!ref) return ref.status();
    for (size_t first = 0; first < w * w; first += batch) {
      const size_t count = std::min(batch, w * w - first);
      for (size_t k = 0; k < count; ++k) {
        const geom::Vec3d r = points.texel(int((first + k) % w), int((first + k) / w));
        for (size_t i = 0; i < n; ++i) segments[k * n + i] = {sample_points[i], r};
      }
      t0 = Clock::now();
      auto occluded = ref->occluded_segments(std::span<const check::Segment>(segments.data(), count * n));
      t += ms_since(t0);
      if (!occluded) return occluded.status();
      for (size_t k = 0; k < count; ++k) {
        uint64_t* texel = run.bits.data() + (first + k) * words;
        for (size_t i = 0; i < n; ++i)
          if ((*occluded)[k * n + i]) texel[i >> 6] |= uint64_t{1} << (i & 63);
      }
    }
    times.push_back(t);
  }
  run.time = summarize(times);
  return run;
}

void usage() {
  std::fprintf(stderr,
               "usage: visibility_bench [--scene spot|bunny|pine|office|all|LIST] [--samples 1024,...]\n"
               "         [--res 512] [--hough-res 512] [--reps 3] [--threads N] [--csv FILE]\n"
               "         [--data DIR] [--no-exact] [--no-hough] [--no-embree] [--defaults-only]\n"
               "         [--hough-kernel auto|scalar|both]\n"
               "       visibility_bench --write-office FILE\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = VISCELL_SHARED_DATA, scene_list = "all", csv_path, office_path, hough_kernel = "auto";
  int res = 512, hough = 512, reps = 3, threads = 0;
  std::vector<int> counts{1024};
  bool exact = true, hough_on = true, embree = true, defaults_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    auto value = [&] { return std::string(argv[++i]); };
    auto int_value = [&](int& out, int lo, int hi) {
      if (!has_value) return false;
      char* end = nullptr;
      const std::string s = value();
      const long v = std::strtol(s.c_str(), &end, 10);
      if (s.empty() || *end != '\0' || v < lo || v > hi) return false;
      out = static_cast<int>(v);
      return true;
    };
    bool ok = true;
    if (a == "--data" && has_value) data = value();
    else if (a == "--scene" && has_value) scene_list = value();
    else if (a == "--csv" && has_value) csv_path = value();
    else if (a == "--write-office" && has_value) office_path = value();
    else if (a == "--hough-kernel" && has_value) {
      hough_kernel = value();
      ok = hough_kernel == "auto" || hough_kernel == "scalar" || hough_kernel == "both";
    } else if (a == "--samples") ok = has_value && parse_int_list(value(), counts);
    else if (a == "--res") ok = int_value(res, 1, 1 << 15);
    else if (a == "--hough-res") ok = int_value(hough, 4, 8192);
    else if (a == "--reps") ok = int_value(reps, 1, 1000);
    else if (a == "--threads") ok = int_value(threads, 1, 1024);
    else if (a == "--no-exact") exact = false;
    else if (a == "--no-hough") hough_on = false;
    else if (a == "--no-embree") embree = false;
    else if (a == "--defaults-only") defaults_only = true;
    else ok = false;
    if (!ok) {
      std::fprintf(stderr, "error: bad or incomplete argument '%s'\n", a.c_str());
      usage();
      return 2;
    }
  }
  if (!office_path.empty()) {
    const geom::Status st = geom::write_mesh(office_path, visbench::make_office_mesh());
    if (!st) {
      std::fprintf(stderr, "error: %s\n", st.to_string().c_str());
      return 2;
    }
    return 0;
  }
  std::optional<tbb::global_control> limit;
  if (threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, threads);
  std::vector<visbench::VisibilityScene> scenes;
  visbench::CsvFile csv(nullptr, &std::fclose);
  if (!visbench::load_scenes_and_csv(
          scene_list, data, csv_path,
          "scene,triangles,samples,pattern,res,hough_res,method,threads,reps,ms_median,ms_mi"
          "n,ms_max,mrays_per_s,fragments,culled_backface,embree_over_ours,mismatch_vs_embree",
          scenes, csv))
    return 2;

  std::printf("receiver %d^2, hough table %d^2, median of %d rep(s), threads %s\n", res, hough, reps,
              threads > 0 ? std::to_string(threads).c_str() : "all");
  for (const visbench::VisibilityScene& scene : scenes) {
    std::printf("\n== %s: %s\n   %zu triangles, back-face culling %s\n", scene.name.c_str(), scene.description.c_str(),
                scene.mesh.num_triangles(),
                scene.backface_valid ? "valid (closed, outward)" : "not valid (not closed): hull only");
    std::printf("%-8s %-22s %11s %9s %12s %9s %11s %10s\n", "samples", "method", "ms", "Mrays/s", "fragments",
                "culled_bf", "embree/ours", "mismatch");
    const char* bf = scene.backface_valid ? " hull+backface" : " hull";
    std::vector<Variant> variants;
    // The one-sided hull needs back-face culling (closed casters).
    // With --defaults-only, the last variant of each method alone: the auto choice.
    const bool all_regions = !defaults_only;
    if (hough_on) {
      if (all_regions) variants.push_back({"hough aabb", vis::BitmaskMethod::kHough, vis::RegionBound::kAabb, false});
      if (all_regions || !scene.backface_valid)
        variants.push_back(
            {std::string("hough") + bf, vis::BitmaskMethod::kHough, vis::RegionBound::kHull, scene.backface_valid});
      if (scene.backface_valid)
        variants.push_back(
            {"hough 1-sided+backface", vis::BitmaskMethod::kHough, vis::RegionBound::kHullOneSided, true});
    }
    if (exact) {
      if (all_regions) variants.push_back({"exact aabb", vis::BitmaskMethod::kExact, vis::RegionBound::kAabb, false});
      if (all_regions || !scene.backface_valid)
        variants.push_back(
            {std::string("exact") + bf, vis::BitmaskMethod::kExact, vis::RegionBound::kHull, scene.backface_valid});
      if (scene.backface_valid)
        variants.push_back(
            {"exact 1-sided+backface", vis::BitmaskMethod::kExact, vis::RegionBound::kHullOneSided, true});
    }
    for (int n : counts) {
      auto samples = visbench::bench_samples(n);
      if (!samples) {
        std::fprintf(stderr, "error: %s\n", samples.status().to_string().c_str());
        return 2;
      }
      const double pairs = static_cast<double>(res) * res * n;
      auto csv_row = [&](const std::string& method, const Timing& t, uint64_t fragments, uint64_t culled,
                         const std::string& ratio, const std::string& mismatch) {
        std::printf("%-8d %-22s %11.1f %9.1f %12llu %9llu %11s %10s\n", n, method.c_str(), t.median,
                    pairs / t.median / 1e3, static_cast<unsigned long long>(fragments),
                    static_cast<unsigned long long>(culled), ratio.c_str(), mismatch.c_str());
        std::fflush(stdout);
        if (csv)
          std::fprintf(csv.get(), "%s,%zu,%d,%s,%d,%d,%s,%d,%d,%.3f,%.3f,%.3f,%.3f,%llu,%llu,%s,%s\n",
                       scene.name.c_str(), scene.mesh.num_triangles(), n, visbench::bench_pattern_name(n), res, hough,
                       method.c_str(), threads, reps, t.median, t.min, t.max, pairs / t.median / 1e3,
                       static_cast<unsigned long long>(fragments), static_cast<unsigned long long>(culled),
                       ratio == "-" ? "" : ratio.c_str(), mismatch == "-" ? "" : mismatch.c_str());
      };
      EmbreeRun ref;
      if (embree) {
        auto r = run_embree(scene, *samples, res, reps);
        if (!r) {
          std::fprintf(stderr, "error: embree: %s\n", r.status().to_string().c_str());
          return 1;
        }
        ref = std::move(*r);
        csv_row("embree rtcOccluded16", ref.time, 0, 0, "1.00", "-");
      }
      std::vector<Variant> runs;  // with --hough-kernel both, each Hough variant scalar first
      for (const Variant& v : variants) {
        if (v.method == vis::BitmaskMethod::kHough && hough_kernel != "auto") {
          Variant s = v;
          s.name += " scalar";
          s.scalar = true;
          runs.push_back(s);
          if (hough_kernel == "scalar") continue;
        }
        runs.push_back(v);
      }
      for (const Variant& v : runs) {
        vis::set_hough_kernel(v.scalar ? vis::HoughKernel::kScalar : vis::HoughKernel::kAuto);
        vis::VisibilityOptions o;
        o.method = v.method;
        o.bound = v.bound;
        o.backface_culling = v.backface;
        o.hough_theta = o.hough_r = hough;
        vis::VisibilityStats stats;
        std::vector<double> times;
        std::vector<uint64_t> bits;
        for (int rep = 0; rep < reps; ++rep) {
          const auto t0 = Clock::now();
          auto hidden =
              vis::compute_hidden_samples(scene.mesh, scene.source, *samples, scene.receiver, res, res, o, &stats);
          times.push_back(ms_since(t0));
          if (!hidden) {
            std::fprintf(stderr, "error: %s: %s\n", v.name.c_str(), hidden.status().to_string().c_str());
            return 1;
          }
          bits = std::move(hidden->bits);
        }
        const Timing t = summarize(times);
        std::string ratio = "-", mismatch = "-";
        if (embree) {
          uint64_t differ = 0;
          for (size_t k = 0; k < bits.size(); ++k)
            differ += static_cast<uint64_t>(std::popcount(bits[k] ^ ref.bits[k]));
          char buf[32];
          std::snprintf(buf, sizeof buf, "%.2f", ref.time.median / t.median);
          ratio = buf;
          std::snprintf(buf, sizeof buf, "%.2e", static_cast<double>(differ) / pairs);
          mismatch = buf;
        }
        csv_row(v.name, t, stats.fragments, stats.culled_backface, ratio, mismatch);
      }
    }
  }
  return 0;
}
