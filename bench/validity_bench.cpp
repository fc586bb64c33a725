// Validity throughput (issue 3): 2D point extents with the double closed form
// (the thesis: 290,000 in about 1 s on a 1.5 GHz Pentium), face validity,
// certified 3D triangle extents and exact predicate evaluations, on 1 and 2
// cores (TBB), against the same extents by brute force (1000 viewcell
// samples) and by the 256-bit MPFR path, in the same run.
//
//   validity_bench [n]   (default 290000)
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <thread>
#include <vector>

#include "geom/validity.h"
#include "geom/vec.h"

namespace {

using geom::kPi;
using geom::Vec2d;
using geom::Vec3d;

double seconds(const std::function<void()>& f) {
  auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Runs body(i) for i < n on `threads` cores and returns evaluations/s.
double rate(size_t n, int threads, const std::function<void(size_t)>& body) {
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
  const double s = seconds([&] { tbb::parallel_for(size_t(0), n, [&](size_t i) { body(i); }); });
  return double(n) / s;
}

}  // namespace

int main(int argc, char** argv) {
  const size_t n = argc > 1 ? size_t(std::atol(argv[1])) : 290000;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const double th = 2 * kPi / 180;
  const geom::Viewcell2 seg = geom::Viewcell2::segment({-1, 0}, {1, 0});
  std::vector<Vec2d> ms(n), ds(n), ss(n);
  for (size_t i = 0; i < n; ++i) {
    ms[i] = {u(rng) * 6 - 3, 0.5 + 3 * u(rng)};
    const double g = 2 * kPi * u(rng);
    ds[i] = {std::cos(g), std::sin(g)};
    ss[i] = {ms[i][0] + 0.05 * ds[i][0], ms[i][1] + 0.05 * ds[i][1]};
  }
  std::vector<double> out(n);
  std::printf("validity_bench: n = %zu, Θ = 2°, segment viewcell, %d hardware threads\n", n,
              int(std::thread::hardware_concurrency()));
  auto extent = [&](size_t i) { out[i] = geom::validity_extent(seg, ms[i], ds[i], th)->t; };
  for (int t : {1, 2})
    std::printf("  2D point extents (double closed form), %d core(s): %.3g /s\n", t, rate(n, t, extent));
  std::vector<double> ref(n / 100);
  auto brute = [&](size_t i) {  // the reference: 1000 viewcell samples, law of sines
    double best = INFINITY;
    for (int k = 0; k <= 1000; ++k) {
      const Vec2d v{-1 + 2.0 * k / 1000, 0}, w{ms[i][0] - v[0], ms[i][1] - v[1]};
      const double r = std::hypot(w[0], w[1]);
      const double phi = std::acos((w[0] * ds[i][0] + w[1] * ds[i][1]) / r);
      if (phi > th) best = std::min(best, r * std::sin(th) / std::sin(phi - th));
    }
    ref[i] = best;
  };
  const double rb = rate(ref.size(), 1, brute);
  std::printf("  2D point extents by brute force (1000 samples), 1 core: %.3g /s (closed form is %.0fx faster)\n", rb,
              rate(n, 1, extent) / rb);
  double worst = 0;
  for (size_t i = 0; i < ref.size(); ++i)
    if (std::isfinite(ref[i])) worst = std::max(worst, (ref[i] - out[i]) / out[i]);
  std::printf("    brute force exceeds the closed form by at most %.2e (relative; sampling only overestimates)\n",
              worst);
  geom::ValidityOptions mp;
  mp.max_rel_error = 0;
  std::printf("  2D point extents, 256-bit MPFR path, 1 core: %.3g /s\n",
              rate(n / 20, 1, [&](size_t i) { out[i] = geom::validity_extent(seg, ms[i], ds[i], th, mp)->t; }));
  const Vec2d nrm{0, 1};
  for (int t : {1, 2})
    std::printf("  2D face validity (both offsets), %d core(s): %.3g /s\n", t,
                rate(n / 10, t, [&](size_t i) { out[i] = geom::face_validity(seg, ms[i], ss[i], nrm, th)->upper; }));
  for (int t : {1, 2})
    std::printf("  exact predicate (segment, Gmpq + Sturm), %d core(s): %.3g /s\n", t,
                rate(n / 20, t, [&](size_t i) { out[i] = *geom::is_valid_exact(seg, ms[i], ss[i], th); }));
  geom::Viewcell3 tri;
  tri.polygons.push_back({{-1, -1, 0}, {1, -0.5, 0.1}, {0, 1.2, -0.1}});
  std::vector<Vec3d> m3(n), d3(n);
  std::normal_distribution<double> g;
  for (size_t i = 0; i < n; ++i) {
    m3[i] = {u(rng) * 4 - 2, u(rng) * 4 - 2, 0.5 + u(rng) * 2};
    Vec3d d{g(rng), g(rng), g(rng)};
    const double l = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    d3[i] = {d[0] / l, d[1] / l, d[2] / l};
  }
  geom::ValidityOptions nocert;
  nocert.certify = false;
  for (int t : {1, 2})
    std::printf("  3D triangle extents, search only, %d core(s): %.3g /s\n", t,
                rate(n / 50, t, [&](size_t i) { out[i] = geom::validity_extent(tri, m3[i], d3[i], th, nocert)->t; }));
  for (int t : {1, 2})
    std::printf("  3D triangle extents, certified bracket (1e-12), %d core(s): %.3g /s\n", t,
                rate(n / 200, t, [&](size_t i) { out[i] = geom::validity_extent(tri, m3[i], d3[i], th)->t; }));
  return 0;
}
