// bench/slicemap_ops: the slicemap applications against their naive
// references and the exact CGAL volume, in one run (docs/BENCHMARKS.md,
// docs/ACCURACY.md).
//  1. Density map of 512³ and 1024³ solid grids (thesis Table 7.8: 0.9 ms and
//     6.5 ms on a 2008 GPU): the bit-parallel sums against the naive sum of 8
//     voxels (Slicemap::voxel), which runs on the smaller grids only.
//  2. Morphology (erosion ±1 and ±4) against the naive kernel at 128³.
//  3. CSG: spot ∩ bunny volume error against CGAL's exact corefinement,
//     against resolution, with the time of both.
// Usage: slicemap_ops [--reps N]   (medians of N runs, default 5)
#include "vis/slicemap_ops.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "check/slicemap_ops_check.h"
#include "geom/io.h"
#include "geom/stopwatch.h"

namespace {

template <class F>
double median_ms(int reps, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    geom::Stopwatch c;
    f();
    t.push_back(c.ms());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

geom::Mesh load(const char* rel) {
  auto m = geom::read_mesh(std::string(VISCELL_SHARED_DATA) + "/" + rel);
  if (!m) {
    std::fprintf(stderr, "%s: %s\n", rel, m.status().message().c_str());
    std::exit(2);
  }
  return *m;
}

vis::Slicemap voxelize_or_exit(const geom::Mesh& m, const vis::GridSpec& g) {
  auto s = vis::voxelize(m, g);
  if (!s) {
    std::fprintf(stderr, "voxelize: %s\n", s.status().message().c_str());
    std::exit(2);
  }
  return std::move(*s);
}

uint64_t naive_density_sum(const vis::Slicemap& s) {
  const auto& r = s.grid().res;
  uint64_t total = 0;
  for (int i = 0; i < r[0]; i += 2)
    for (int j = 0; j < r[1]; j += 2)
      for (int k = 0; k < r[2]; k += 2) {
        int sum = 0;
        for (int l = 0; l < 2; ++l)
          for (int m = 0; m < 2; ++m)
            for (int n = 0; n < 2; ++n)
              if (i + l < r[0] && j + m < r[1] && k + n < r[2]) sum += s.voxel(i + l, j + m, k + n);
        total += sum;
      }
  return total;
}

uint64_t naive_erode_count(const vis::Slicemap& s, int rad) {
  const auto& r = s.grid().res;
  uint64_t count = 0;
  for (int i = 0; i < r[0]; ++i)
    for (int j = 0; j < r[1]; ++j)
      for (int k = 0; k < r[2]; ++k) {
        bool all = true;
        for (int a = i - rad; a <= i + rad && all; ++a)
          for (int b = j - rad; b <= j + rad && all; ++b)
            for (int c = k - rad; c <= k + rad && all; ++c)
              all = a >= 0 && b >= 0 && c >= 0 && a < r[0] && b < r[1] && c < r[2] && s.voxel(a, b, c);
        count += all;
      }
  return count;
}

}  // namespace

int main(int argc, char** argv) {
  int reps = 5;
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::atoi(argv[++i]);
  const geom::Mesh dragon = load("scans/dragon_vrip_res2.ply");
  const geom::Mesh spot = load("cad/spot.obj"), bunny = load("scans/bunny-closed.off");

  std::printf("## Density map (dragon_vrip_res2, solid, axis z), median of %d\n\n", reps);
  std::printf(
      "| grid | bit-parallel ms | baseline x86-64 ms | AVX2 / baseline | naive ms | naive / ours | thesis GPU 2008 "
      "|\n|---|---|---|---|---|---|---|\n");
  const bool have_avx2 = vis::detail::use_avx2_density(true);
  for (int n : {128, 512, 1024}) {
    const vis::Slicemap s = voxelize_or_exit(dragon, vis::grid_around(dragon, {n, n, n}));
    // Timed: the density map alone, into fresh memory (freed after the timing, as a caller keeps it);
    // the two builds alternate, so that neither gets the colder memory.
    std::vector<double> base_ms, avx2_ms;
    uint64_t sum = 0, base_sum = 0;
    for (int rep = 0; rep < reps; ++rep)
      for (bool avx2 : {false, true}) {
        if (avx2 && !have_avx2) continue;
        vis::detail::use_avx2_density(avx2);
        geom::Stopwatch clock;
        auto d = vis::density_map(s);
        (avx2 ? avx2_ms : base_ms).push_back(clock.ms());
        (avx2 ? sum : base_sum) = d->sum();
      }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    const double base = median(base_ms), ours = have_avx2 ? median(avx2_ms) : base;
    if (!have_avx2) sum = base_sum;
    if (sum != s.count_set() || base_sum != sum) {
      std::fprintf(stderr, "density sum %llu (baseline %llu) != set voxels\n", (unsigned long long)sum,
                   (unsigned long long)base_sum);
      return 3;
    }
    double naive = -1;
    if (n <= 512) {
      uint64_t nsum = 0;
      naive = median_ms(n <= 128 ? reps : 1, [&] { nsum = naive_density_sum(s); });
      if (nsum != sum) return 3;
    }
    const char* thesis = n == 512 ? "0.9 ms" : n == 1024 ? "6.5 ms" : "—";
    std::printf("| %d³ | %.2f | %.2f | %s | ", n, ours, base,
                have_avx2 ? (std::to_string(base / ours).substr(0, 4) + "×").c_str() : "no AVX2");
    if (naive > 0) std::printf("%.1f | %.0f× | %s |\n", naive, naive / ours, thesis);
    else std::printf("(not run) | — | %s |\n", thesis);
  }
  vis::detail::use_avx2_density(have_avx2);

  std::printf(
      "\n## Erosion (spot, solid), median of %d\n\n| grid | radius | ours ms | naive ms | naive / ours "
      "|\n|---|---|---|---|---|\n",
      reps);
  for (int n : {128, 512}) {
    const vis::Slicemap s = voxelize_or_exit(spot, vis::grid_around(spot, {n, n, n}));
    for (int rad : {1, 4}) {
      uint64_t count = 0;
      const double ours = median_ms(reps, [&] {
        count = vis::morphology(s, vis::MorphOp::kErode, {rad, rad, rad})->count_set();
      });
      if (n == 128) {
        uint64_t want = 0;
        const double naive = median_ms(1, [&] { want = naive_erode_count(s, rad); });
        if (want != count) return 3;
        std::printf("| %d³ | %d | %.2f | %.1f | %.0f× |\n", n, rad, ours, naive, naive / ours);
      } else std::printf("| %d³ | %d | %.2f | (not run) | — |\n", n, rad, ours);
    }
  }

  std::printf("\n## CSG volume: spot ∩ bunny-closed against CGAL's exact corefinement\n\n");
  double exact = 0;
  const double cgal_ms =
      median_ms(1, [&] { exact = *check::exact_boolean_volume(spot, bunny, vis::CsgOp::kIntersection); });
  std::printf("exact volume %.9g, CGAL Epeck corefinement %.0f ms\n\n", exact, cgal_ms);
  std::printf(
      "| grid | voxelize both + combine + count ms | volume | relative error | CGAL / ours time "
      "|\n|---|---|---|---|---|\n");
  geom::Mesh both = spot;
  both.positions.insert(both.positions.end(), bunny.positions.begin(), bunny.positions.end());
  both.triangles.clear();
  for (int n : {32, 64, 128, 256, 512, 1024}) {
    const vis::GridSpec g = vis::grid_around(both, {n, n, n});
    double vol = 0;
    const double ms = median_ms(reps, [&] {
      const vis::Slicemap a = voxelize_or_exit(spot, g), b = voxelize_or_exit(bunny, g);
      vol = vis::slicemap_volume(*vis::combine(a, b, vis::CsgOp::kIntersection));
    });
    std::printf("| %d³ | %.1f | %.6f | %.2e | %.0f× |\n", n, ms, vol, (vol - exact) / exact, cgal_ms / ms);
  }
  return 0;
}
