// bench/voxelize: our solid slicemap voxelization against a fair Embree
// parity reference in the same run, on the same grid and threads (thesis
// ch. 7 §5.2 timings). File reading is excluded on both sides.
//
// Embree reference (check::EmbreeReference, the verification layer's
// wrapper): BVH build (RTC_BUILD_QUALITY_MEDIUM, robust scene) + one
// multi-hit ray per column (hit_distances: a context filter records every
// hit and rejects it so traversal goes on) + the parity written as packed
// bits (toggle the bit of each hit, suffix XOR per column: the same 64-bit
// layout as ours).
// Floor: allocating and zeroing the same bit grid single-threaded, and one
// pass over it with all threads.
//
// Usage: voxelize_bench [--data DIR] [--res 256,512,1024] [--reps N] [--threads N] [--no-errors]
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "check/embree_reference.h"
#include "geom/io.h"
#include "vis/slicemap.h"

namespace {

using Clock = std::chrono::steady_clock;
double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

// Peak resident memory since the last reset (Linux: clear_refs 5 resets VmHWM).
void reset_peak() {
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
}
double peak_mib() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}

std::optional<geom::Mesh> load(const std::string& path) {
  std::string bytes, name = path;
  if (path.size() > 3 && path.substr(path.size() - 3) == ".gz") {
    gzFile f = gzopen(path.c_str(), "rb");
    if (!f) return std::nullopt;
    char buf[1 << 16];
    int n;
    while ((n = gzread(f, buf, sizeof buf)) > 0) bytes.append(buf, size_t(n));
    gzclose(f);
    name = path.substr(0, path.size() - 3);
  } else {
    std::ifstream f(path, std::ios::binary);
    if (!f) return std::nullopt;
    std::stringstream ss;
    ss << f.rdbuf();
    bytes = ss.str();
  }
  geom::ReadOptions ro;
  auto m = geom::parse_mesh(bytes, name, ro);
  if (!m) {
    std::fprintf(stderr, "warning: %s\n", m.status().to_string().c_str());
    return std::nullopt;
  }
  return std::move(m).value();
}

geom::Mesh placed(const geom::Mesh& m, const geom::Box3& from, geom::Vec3d lo, double size) {
  geom::Mesh o;
  o.positions = m.positions;
  o.triangles = m.triangles;
  double ext = 0;
  for (int a = 0; a < 3; ++a) ext = std::max(ext, from.max[a] - from.min[a]);
  for (auto& p : o.positions)
    for (int a = 0; a < 3; ++a) p[a] = lo[a] + (p[a] - from.min[a]) / ext * size;
  return o;
}

void append(geom::Mesh& a, const geom::Mesh& b) {
  const uint32_t off = uint32_t(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (auto t : b.triangles) a.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
}

// ---------------------------------------------------------------- Embree

struct EmbreeRun {
  double build_ms = 0, rays_ms = 0, total_ms = 0;
  uint64_t hits = 0;
  std::vector<uint64_t> bits;
};

// The verification layer's Embree wrapper on the mesh in grid space (float
// coordinates in the same frame as ours: column axis = w), medium build
// quality (no spatial splits, so every hit is reported once), one
// hit_distances ray per column.
EmbreeRun embree_parity(const geom::Mesh& m, const vis::GridSpec& g) {
  EmbreeRun r;
  const auto t0 = Clock::now();
  geom::Mesh grid_space;
  grid_space.triangles = m.triangles;
  grid_space.positions.resize(m.positions.size());
  tbb::parallel_for(size_t(0), m.positions.size(),
                    [&](size_t i) { grid_space.positions[i] = g.to_grid_space(m.positions[i]); });
  check::EmbreeOptions eo;
  eo.quality = check::EmbreeBuildQuality::kMedium;
  auto ref = check::EmbreeReference::build(grid_space, eo);
  if (!ref) {
    std::fprintf(stderr, "Embree: %s\n", ref.status().to_string().c_str());
    std::exit(1);
  }
  const auto t1 = Clock::now();
  const int W = g.width(), H = g.height(), N = g.depth(), words = (N + 63) / 64;
  r.bits.assign(size_t(W) * H * words, 0);  // zeroed: part of the reference's cost
  std::vector<uint64_t> row_hits(H, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 4), [&](const tbb::blocked_range<int>& rr) {
    std::vector<float> hits;
    for (int v = rr.begin(); v < rr.end(); ++v)
      for (int u = 0; u < W; ++u) {
        hits.clear();
        ref->hit_distances({u + 0.5, v + 0.5, -double(N) * 0.5}, {0, 0, 1}, hits);
        if (hits.empty()) continue;
        row_hits[v] += hits.size();
        uint64_t* col = r.bits.data() + (size_t(v) * W + u) * words;
        for (float t : hits) {
          const double d = double(t) - double(N) * 0.5;  // depth in slice units
          const double f = std::floor(d + 0.5);
          const int64_t mm = f <= 0 ? 0 : f >= N ? N : int64_t(f);
          if (mm > 0) col[(mm - 1) >> 6] ^= uint64_t(1) << ((mm - 1) & 63);
        }
        uint64_t carry = 0;
        for (int w = words - 1; w >= 0; --w) {
          uint64_t x = col[w];
          x ^= x >> 1, x ^= x >> 2, x ^= x >> 4, x ^= x >> 8, x ^= x >> 16, x ^= x >> 32;
          x ^= carry;
          col[w] = x;
          carry = (x & 1) ? ~uint64_t(0) : 0;
        }
      }
  });
  const auto t2 = Clock::now();
  for (auto h : row_hits) r.hits += h;
  r.build_ms = ms(t0, t1);
  r.rays_ms = ms(t1, t2);
  r.total_ms = ms(t0, t2);
  return r;
}

// ---------------------------------------------------------------- floor

struct Floor {
  double alloc_zero_1t_ms = 0, pass_ms = 0;
};
Floor floor_of(const vis::GridSpec& g) {
  const size_t n = size_t(g.width()) * g.height() * ((g.depth() + 63) / 64);
  Floor f;
  auto t0 = Clock::now();
  // Through a volatile pointer: the compiler must not fuse malloc + memset into calloc.
  static void* (*volatile memset_fn)(void*, int, size_t) = std::memset;
  auto* p = static_cast<uint64_t*>(std::malloc(n * 8));
  memset_fn(p, 0, n * 8);
  auto t1 = Clock::now();
  const uint64_t x = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, n, 1 << 16), uint64_t(0),
      [&](const tbb::blocked_range<size_t>& r, uint64_t acc) {
        for (size_t i = r.begin(); i < r.end(); ++i) acc ^= (p[i] += 1);
        return acc;
      },
      [](uint64_t a, uint64_t b) { return a ^ b; });
  auto t2 = Clock::now();
  if (x == 12345) std::printf(" ");
  std::free(p);
  f.alloc_zero_1t_ms = ms(t0, t1);
  f.pass_ms = ms(t1, t2);
  return f;
}

struct OursRun {
  double ms = 0;
  vis::VoxelizeStats st;
  double peak = 0;
};

OursRun ours(const geom::Mesh& m, const vis::GridSpec& g, vis::RasterRules rules, int reps,
             std::optional<vis::Slicemap>* keep = nullptr) {
  OursRun best;
  best.ms = 1e300;
  vis::VoxelizeOptions o;
  o.rules = rules;
  for (int i = 0; i < reps; ++i) {
    reset_peak();
    const auto t0 = Clock::now();
    auto r = vis::voxelize(m, g, o, &best.st);
    const double t = ms(t0, Clock::now());
    if (!r) {
      std::fprintf(stderr, "voxelize failed: %s\n", r.status().to_string().c_str());
      std::exit(1);
    }
    best.peak = std::max(best.peak, peak_mib());
    if (t < best.ms) best.ms = t;
    if (keep && i == reps - 1) *keep = std::move(r).value();
  }
  return best;
}

uint64_t count_diff(const uint64_t* a, const uint64_t* b, size_t n) {
  uint64_t d = 0;
  for (size_t i = 0; i < n; ++i) d += uint64_t(__builtin_popcountll(a[i] ^ b[i]));
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = VISCELL_SHARED_DATA;
  std::vector<int> resolutions{256, 512, 1024};
  int reps = 3, threads = 0;
  bool errors = true;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--res" && i + 1 < argc) {
      resolutions.clear();
      std::stringstream ss(argv[++i]);
      std::string t;
      while (std::getline(ss, t, ',')) resolutions.push_back(std::stoi(t));
    } else if (a == "--reps" && i + 1 < argc) reps = std::stoi(argv[++i]);
    else if (a == "--threads" && i + 1 < argc) threads = std::stoi(argv[++i]);
    else if (a == "--no-errors") errors = false;
    else {
      std::fprintf(stderr,
                   "usage: voxelize_bench [--data DIR] [--res 256,512,1024] [--reps N] [--threads N] [--no-errors]\n");
      return 1;
    }
  }
  std::optional<tbb::global_control> gc;
  if (threads > 0) gc.emplace(tbb::global_control::max_allowed_parallelism, size_t(threads));
  const int nthreads = threads > 0 ? threads : int(std::thread::hardware_concurrency());

  auto bunny = load(data + "/scans/bunny-closed.off");
  auto dragon = load(data + "/scans/dragon_vrip.ply.gz");
  if (!bunny || !dragon) {
    std::fprintf(stderr, "cannot read the meshes under %s\n", data.c_str());
    return 1;
  }
  // Five separated copies, each 1/5 of the grid's side, on the diagonal of a
  // 5x5x5 arrangement: their boxes cover a fifth of the columns. The
  // grid-filling scene of the same triangle count: five copies over the whole grid.
  const geom::Box3 db = geom::bounding_box(*dragon);
  geom::Mesh five, five_full;
  for (int c = 0; c < 5; ++c) {
    append(five, placed(*dragon, db, {c * 1.0, c * 1.0, c * 1.0}, 0.95));
    append(five_full, placed(*dragon, db, {0.01 * c, 0.013 * c, 0.007 * c}, 4.9));
  }
  struct Scene {
    const char* name;
    const geom::Mesh* mesh;
  };
  const Scene scenes[] = {{"bunny-closed", &*bunny},
                          {"dragon", &*dragon},
                          {"5 dragons, 1/5 of grid", &five},
                          {"5 dragons, filling", &five_full}};

  std::printf("threads %d\n\n", nthreads);
  std::printf(
      "| scene | res | triangles | ours ms | fragments/s | voxels/s | peak MiB | occupied cols | Embree ms (build + "
      "rays) | Embree / ours | floor ms (alloc+zero 1t, pass) | ours / floor | parity diff |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::pair<std::string, double>> five_cost;
  for (int res : resolutions) {
    for (const Scene& s : scenes) {
      vis::GridSpec g = vis::grid_around(*s.mesh, {res, res, res}, 2);
      std::optional<vis::Slicemap> sm;
      OursRun o = ours(*s.mesh, g, vis::RasterRules::kGpu, reps, &sm);
      EmbreeRun best;
      best.total_ms = 1e300;
      for (int i = 0; i < std::max(1, reps - 1); ++i) {
        EmbreeRun e = embree_parity(*s.mesh, g);
        if (e.total_ms < best.total_ms) best = std::move(e);
      }
      const uint64_t diff = count_diff(sm->data(), best.bits.data(), sm->word_count());
      Floor f = floor_of(g);
      const double floor_ms = f.alloc_zero_1t_ms + f.pass_ms;
      std::printf(
          "| %s | %d³ | %zu | %.1f | %.3g | %.3g | %.0f | %llu | %.1f (%.1f + %.1f) | %.2f | %.1f (%.1f + %.1f) | %.2f "
          "| %llu |\n",
          s.name, res, s.mesh->num_triangles(), o.ms, double(o.st.fragments) / (o.ms * 1e-3),
          double(g.voxel_count()) / (o.ms * 1e-3), o.peak, (unsigned long long)o.st.occupied_columns, best.total_ms,
          best.build_ms, best.rays_ms, best.total_ms / o.ms, floor_ms, f.alloc_zero_1t_ms, f.pass_ms, o.ms / floor_ms,
          (unsigned long long)diff);
      std::fflush(stdout);
      if (std::string(s.name).rfind("5 dragons", 0) == 0)
        five_cost.push_back({std::to_string(res) + " " + s.name, o.ms});
    }
  }
  std::printf("\n");
  for (size_t i = 0; i + 1 < five_cost.size(); i += 2)
    std::printf("%s: separated / filling = %.2f\n", five_cost[i].first.c_str(),
                five_cost[i].second / five_cost[i + 1].second);

  if (errors) {
    std::printf(
        "\n| mesh | res | gpu ms | gpu voxels ≠ exact | exact ms | exact fallbacks |\n|---|---|---|---|---|---|\n");
    for (const Scene& s : {scenes[0], scenes[1]})
      for (int res : resolutions) {
        vis::GridSpec g = vis::grid_around(*s.mesh, {res, res, res}, 2);
        std::optional<vis::Slicemap> a, b;
        OursRun og = ours(*s.mesh, g, vis::RasterRules::kGpu, 1, &a);
        OursRun oe = ours(*s.mesh, g, vis::RasterRules::kExact, 1, &b);
        std::printf("| %s | %d³ | %.1f | %llu | %.1f | %llu |\n", s.name, res, og.ms,
                    (unsigned long long)count_diff(a->data(), b->data(), a->word_count()), oe.ms,
                    (unsigned long long)oe.st.exact_fallbacks);
        std::fflush(stdout);
      }
  }
  return 0;
}
