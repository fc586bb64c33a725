// Error against run time of bitmask visibility sampling (issue 7, docs/ACCURACY.md):
// per scene and sample count, the exact method (the reference: every bit
// decided exactly for the double inputs, see vis/bitmask.h) and the Hough
// lookup at several table resolutions, each timed (median of --reps) and
// compared bit by bit with the exact answer: mismatch rate = differing bits
// / (sample, texel) pairs. Scenes and samples as bench/visibility
// (visibility_scenes.h): grid samples where N is a square, else Poisson.
// Both methods run with the same culling, the tightest valid: one-sided
// hulls with back-face culling where the scene allows it (closed, outward),
// hulls otherwise. For the Hough rows the
// time of building the vis::HoughTable alone is reported too ("table"): it is
// part of the Hough time, depends only on the samples and the resolution, and
// could be built once per sample pattern.
//
// The receiver defaults to 128² texels (--res): 4096 samples × exact on the
// foliage scene is the costliest cell and must stay affordable on a 2-core
// machine; the mismatch rate is a per-pair fraction, so the receiver
// resolution changes its noise, not its expectation.
//
// Writes a table to stdout and, with --csv FILE, one row per (scene,
// samples, method) for scripts/plot_error_vs_time.py.
//
// Usage: visibility_accuracy [--scene LIST|all] [--samples 32,128,1024,4096]
//          [--hough-res 64,128,256,512,1024] [--res 128] [--reps 3] [--threads N]
//          [--csv FILE] [--data DIR]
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
#include "visibility_scenes.h"

namespace {

using Clock = std::chrono::steady_clock;

using bench::parse_int_list;

using bench::median;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct Run {
  double ms_median = 0, ms_min = 0, ms_max = 0;
  vis::HiddenMap map;
  vis::VisibilityStats stats;
};

// Median time of building the Hough table alone, over `reps`.
double table_ms(std::span<const vis::SourceSample> samples, int res, int reps) {
  std::vector<double> times;
  for (int rep = 0; rep < reps; ++rep) {
    const auto t0 = Clock::now();
    const vis::HoughTable table(samples, res, res);
    times.push_back(ms_since(t0));
    VISCELL_CHECK(table.words() > 0);
  }
  return median(times);
}

// compute_hidden_samples `reps` times; the median, fastest and slowest time.
geom::Result<Run> timed(const visbench::VisibilityScene& scene, std::span<const vis::SourceSample> samples, int res,
                        const vis::VisibilityOptions& options, int reps) {
  Run run;
  std::vector<double> times;
  for (int rep = 0; rep < reps; ++rep) {
    const auto t0 = Clock::now();
    auto map =
        vis::compute_hidden_samples(scene.mesh, scene.source, samples, scene.receiver, res, res, options, &run.stats);
    times.push_back(ms_since(t0));
    if (!map) return map.status();
    run.map = std::move(*map);
  }
  run.ms_median = median(times);
  run.ms_min = *std::min_element(times.begin(), times.end());
  run.ms_max = *std::max_element(times.begin(), times.end());
  return run;
}

void usage() {
  std::fprintf(stderr,
               "usage: visibility_accuracy [--scene LIST|all] [--samples 32,128,1024,4096]\n"
               "         [--hough-res 64,128,256,512,1024] [--res 128] [--reps 3] [--threads N]\n"
               "         [--csv FILE] [--data DIR]\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = VISCELL_SHARED_DATA, scene_list = "spot,pine,office", csv_path;
  std::vector<int> counts{32, 128, 1024, 4096}, tables{64, 128, 256, 512, 1024};
  int res = 128, reps = 3, threads = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    auto value = [&] { return std::string(argv[++i]); };
    auto int_value = [&](int& out, int lo, int hi) {
      std::vector<int> one;
      if (!has_value || !parse_int_list(value(), lo, hi, one) || one.size() != 1) return false;
      out = one[0];
      return true;
    };
    bool ok = true;
    if (a == "--data" && has_value) data = value();
    else if (a == "--scene" && has_value) scene_list = value();
    else if (a == "--csv" && has_value) csv_path = value();
    else if (a == "--samples") ok = has_value && parse_int_list(value(), 1, 1 << 20, counts);
    else if (a == "--hough-res") ok = has_value && parse_int_list(value(), 4, 8192, tables);
    else if (a == "--res") ok = int_value(res, 1, 1 << 15);
    else if (a == "--reps") ok = int_value(reps, 1, 1000);
    else if (a == "--threads") ok = int_value(threads, 1, 1024);
    else ok = false;
    if (!ok) {
      std::fprintf(stderr, "error: bad or incomplete argument '%s'\n", a.c_str());
      usage();
      return 2;
    }
  }
  std::optional<tbb::global_control> limit;
  if (threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, threads);
  std::vector<visbench::VisibilityScene> scenes;
  visbench::CsvFile csv(nullptr, &std::fclose);
  if (!visbench::load_scenes_and_csv(
          scene_list, data, csv_path,
          "scene,triangles,samples,pattern,res,method,hough_res,bound,backface,reps,ms_media"
          "n,ms_min,ms_max,table_ms,fragments,hidden_fraction,mismatches,pairs,mismatch_rate",
          scenes, csv))
    return 2;

  std::printf(
      "receiver %d^2, one-sided hulls + back-face culling on closed scenes, hulls otherwise, "
      "median of %d rep(s), threads %s\n",
      res, reps, threads > 0 ? std::to_string(threads).c_str() : "all");
  std::printf("%-7s %7s %-8s %-12s %10s %9s %12s %8s %12s %10s\n", "scene", "samples", "pattern", "method", "ms",
              "table_ms", "fragments", "hidden", "mismatches", "rate");
  for (const visbench::VisibilityScene& scene : scenes) {
    for (int n : counts) {
      auto samples = visbench::bench_samples(n);
      if (!samples) {
        std::fprintf(stderr, "error: %s\n", samples.status().to_string().c_str());
        return 2;
      }
      vis::VisibilityOptions options;
      // The tightest valid regions: one-sided hulls on closed casters, hulls otherwise.
      options.bound = scene.backface_valid ? vis::RegionBound::kHullOneSided : vis::RegionBound::kHull;
      options.backface_culling = scene.backface_valid;
      options.method = vis::BitmaskMethod::kExact;
      auto exact = timed(scene, *samples, res, options, reps);
      if (!exact) {
        std::fprintf(stderr, "error: %s exact: %s\n", scene.name.c_str(), exact.status().to_string().c_str());
        return 1;
      }
      const uint64_t pairs = static_cast<uint64_t>(res) * static_cast<uint64_t>(res) * static_cast<uint64_t>(n);
      const double hidden = static_cast<double>(exact->stats.hidden_bits) / static_cast<double>(pairs);
      auto row = [&](const char* method, int table, double table_time, const Run& run, uint64_t mismatches) {
        char label[32];
        if (table > 0) std::snprintf(label, sizeof label, "%s %d^2", method, table);
        else std::snprintf(label, sizeof label, "%s", method);
        const double rate = static_cast<double>(mismatches) / static_cast<double>(pairs);
        char table_label[32] = "-";
        if (table > 0) std::snprintf(table_label, sizeof table_label, "%.1f", table_time);
        std::printf("%-7s %7d %-8s %-12s %10.1f %9s %12llu %8.4f %12llu %10.2e\n", scene.name.c_str(), n,
                    visbench::bench_pattern_name(n), label, run.ms_median, table_label,
                    static_cast<unsigned long long>(run.stats.fragments), hidden,
                    static_cast<unsigned long long>(mismatches), rate);
        std::fflush(stdout);
        if (csv)
          std::fprintf(csv.get(), "%s,%zu,%d,%s,%d,%s,%d,%s,%d,%d,%.3f,%.3f,%.3f,%.3f,%llu,%.6f,%llu,%llu,%.6e\n",
                       scene.name.c_str(), scene.mesh.num_triangles(), n, visbench::bench_pattern_name(n), res, method,
                       table, scene.backface_valid ? "hull-one-sided" : "hull", scene.backface_valid ? 1 : 0, reps,
                       run.ms_median, run.ms_min, run.ms_max, table_time,
                       static_cast<unsigned long long>(run.stats.fragments), hidden,
                       static_cast<unsigned long long>(mismatches), static_cast<unsigned long long>(pairs), rate);
      };
      row("exact", 0, 0.0, *exact, 0);
      for (int table : tables) {
        options.method = vis::BitmaskMethod::kHough;
        options.hough_theta = options.hough_r = table;
        auto hough = timed(scene, *samples, res, options, reps);
        if (!hough) {
          std::fprintf(stderr, "error: %s hough: %s\n", scene.name.c_str(), hough.status().to_string().c_str());
          return 1;
        }
        uint64_t mismatches = 0;
        const std::vector<uint64_t>&a = exact->map.bits, &b = hough->map.bits;
        for (size_t k = 0; k < a.size(); ++k) mismatches += static_cast<uint64_t>(std::popcount(a[k] ^ b[k]));
        row("hough", table, table_ms(*samples, table, reps), *hough, mismatches);
      }
    }
  }
  return 0;
}
