// Penumbra regions (issue 4): regions per second for each bound on a real
// mesh, next to each bound's tightness (area ratio to the exact region,
// per triangle), for a spherical and a rectangular light. Prints the
// markdown tables of docs/BENCHMARKS.md and docs/ACCURACY.md.
//
//   penumbra_bench [MESH] [THREADS] [REPEATS]
//   (defaults: ../shared/data/scans/nefertiti.obj, 2, 3)
//
// Scene: the receiver is the plane z = zmin - 0.5 E below the mesh (E its
// largest extent), the light is centred above it at z = zmax + 1.5 E: a
// sphere of radius 0.15 E, or a 0.3 E x 0.3 E square.
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "geom/io.h"
#include "geom/penumbra.h"

namespace {

struct Row {
  std::string bound;
  double seconds = 0;
  size_t regions = 0, unbounded = 0;
  double mean_ratio = 0, max_ratio = 0, total_ratio = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : std::string(VISCELL_SHARED_DATA) + "/scans/nefertiti.obj";
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 3;
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(std::max(1, threads)));
  auto mesh = geom::read_mesh(path);
  if (!mesh) {
    std::fprintf(stderr, "error: %s\n", mesh.status().to_string().c_str());
    return 2;
  }
  const geom::Box3 b = geom::bounding_box(*mesh);
  const double ext = std::max({b.max[0] - b.min[0], b.max[1] - b.min[1], b.max[2] - b.min[2]});
  const geom::Vec3d c{0.5 * (b.min[0] + b.max[0]), 0.5 * (b.min[1] + b.max[1]), b.max[2] + 1.5 * ext};
  const geom::ReceiverPlane rp{{c[0], c[1], b.min[2] - 0.5 * ext}, {0, 0, 1}};
  std::printf("mesh %s: %zu triangles, %d thread(s), best of %d\n\n", path.c_str(), mesh->num_triangles(), threads,
              repeats);

  struct LightCase {
    const char* name;
    geom::Light light;
    std::vector<std::string> bounds;
  };
  const std::vector<LightCase> cases = {
      {"sphere r = 0.15 E",
       geom::SphereLight{c, 0.15 * ext},
       {"exact", "hull", "kgon:4", "kgon:6", "kgon:8", "kgon:16", "kgon:32", "aabb"}},
      {"square 0.3 E",
       geom::rect_light({c[0] - 0.15 * ext, c[1] - 0.15 * ext, c[2]}, {0.3 * ext, 0, 0}, {0, 0.3 * ext, 0}),
       {"exact", "aabb"}},
  };
  for (const LightCase& lc : cases) {
    std::vector<double> exact_area;
    std::vector<Row> rows;
    for (const std::string& bs : lc.bounds) {
      const auto pb = geom::parse_penumbra_bound(bs);
      geom::PenumbraOptions opt;
      opt.bound = pb->bound;
      opt.kgon_sides = pb->kgon_sides;
      Row row;
      row.bound = bs;
      row.seconds = 1e300;
      geom::Result<geom::PenumbraRegions> res = geom::Status();
      for (int r = 0; r < repeats; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        res = geom::compute_penumbra(*mesh, lc.light, rp, opt);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!res) {
          std::fprintf(stderr, "error: %s\n", res.status().to_string().c_str());
          return 2;
        }
        row.seconds = std::min(row.seconds, s);
      }
      row.regions = res->regions.size();
      row.unbounded = res->unbounded_regions;
      std::vector<double> area(mesh->num_triangles(), -1);
      for (const auto& g : res->regions)
        if (!g.unbounded) area[g.triangle] = g.area;
      if (bs == "exact") exact_area = area;
      double sum = 0, sum_e = 0, sum_b = 0;
      size_t n = 0;
      for (size_t i = 0; i < area.size(); ++i) {
        if (!(exact_area[i] > 0) || !(area[i] >= 0)) continue;
        const double q = area[i] / exact_area[i];
        sum += q;
        row.max_ratio = std::max(row.max_ratio, q);
        sum_e += exact_area[i];
        sum_b += area[i];
        ++n;
      }
      row.mean_ratio = n ? sum / n : 0;
      row.total_ratio = sum_e > 0 ? sum_b / sum_e : 0;
      rows.push_back(row);
    }
    std::printf("light: %s\n\n", lc.name);
    std::printf("| bound | time (s) | regions / s | mean area ratio | max area ratio | total area ratio |\n");
    std::printf("| --- | --- | --- | --- | --- | --- |\n");
    for (const Row& r : rows)
      std::printf("| %s | %.3f | %.3g | %.4f | %.4f | %.4f |\n", r.bound.c_str(), r.seconds,
                  double(mesh->num_triangles()) / r.seconds, r.mean_ratio, r.max_ratio, r.total_ratio);
    std::printf("\n");
  }
  return 0;
}
