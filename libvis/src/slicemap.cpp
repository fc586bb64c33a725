// Slicemap voxelization, the driver: checks and the memory estimate, vertices
// to grid space (perspective: camera space, clipping at the eye), binning of
// the triangles into tiles, and the tiles run in parallel.
// Based on: thesis ch. 7 §3 (slicemap voxelization); the kernels and the tile
// runner are in slicemap_{gpu,exact,conservative,tiles}.cpp.
#include "vis/slicemap.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <new>
#include <optional>

#include "geom/stopwatch.h"
#include "geom/vec.h"
#include "slicemap_internal.h"

namespace vis {
namespace {

using detail::slicemap::is_conservative;
using detail::slicemap::Job;
using detail::slicemap::run_tile;
using detail::slicemap::Tile;
using detail::slicemap::TileCounts;
using detail::slicemap::tri_grid;
using geom::Vec3d;

bool exact_rules_of(const VoxelizeOptions& o) { return o.rules == RasterRules::kExact; }

int auto_tile_size(int words) {
  int t = 256;
  while (t > 8 && uint64_t(t) * t * words * 8 > (256u << 10)) t /= 2;
  return t;
}

}  // namespace

uint64_t estimate_voxelize_bytes(const GridSpec& grid, const VoxelizeOptions& options, size_t vertices,
                                 size_t triangles) {
  const uint64_t cols = uint64_t(grid.width()) * uint64_t(grid.height());
  const uint64_t words = (uint64_t(grid.depth()) + 63) / 64;
  uint64_t b = cols * words * 8;                                                  // the bits
  b += uint64_t(vertices) * 24 * (options.rules == RasterRules::kExact ? 2 : 1);  // grid-space vertices
  if (grid.perspective) b += uint64_t(vertices) * 24;                             // camera coordinates
  b += uint64_t(triangles) * 16;  // (tile, triangle) pairs and ids, a few tiles per triangle
  if (options.slicing == Slicing::kLocal) b += cols * 16;
  const int T = options.tile_size > 0 ? options.tile_size : auto_tile_size(int(words));
  const uint64_t tiles = ((grid.width() + T - 1) / T) * uint64_t((grid.height() + T - 1) / T);
  b += tiles * 16;
  b += uint64_t(4) * T * T * (words * 8 + 1 + 32);  // per-thread tile scratch (a few threads)
  return b;
}

geom::Result<Slicemap> voxelize(const geom::Mesh& mesh, const GridSpec& grid, const VoxelizeOptions& options,
                                VoxelizeStats* stats_out) {
  VISCELL_RETURN_IF_ERROR(validate_grid(grid));
  if (options.slicing == Slicing::kLocal && options.rules == RasterRules::kExact)
    return geom::Status(geom::Error::kInvalidArgument,
                        "local slicing is implemented for the gpu and llvmpipe rules only");
  if (grid.perspective && options.rules == RasterRules::kExact && is_conservative(options.mode))
    return geom::Status(geom::Error::kUnsupported,
                        "the conservative modes with exact rules are implemented for orthographic grids only "
                        "(the gpu rules handle perspective grids)");
  if (options.rules == RasterRules::kLlvmpipe && is_conservative(options.mode))
    return geom::Status(geom::Error::kUnsupported, "the llvmpipe rules are measured for the modes surface and solid");
  static_assert(kMaxViewportSide == 1 << 20, "the message below names the bound");
  if (options.tile_size < 0 || options.tile_size > kMaxViewportSide)
    return geom::Status(geom::Error::kInvalidArgument,
                        "tile size " + std::to_string(options.tile_size) + " must be in [0, 2^20] (0 = automatic)");
  for (const auto& t : mesh.triangles)
    for (uint32_t i : t)
      if (i >= mesh.positions.size()) return geom::Status(geom::Error::kInvalidArgument, "triangle index out of range");
  VoxelizeStats st;
  st.triangles = mesh.triangles.size();
  st.estimated_bytes = estimate_voxelize_bytes(grid, options, mesh.positions.size(), mesh.triangles.size());
  if (options.max_memory > 0 && st.estimated_bytes > options.max_memory)
    return geom::Status(geom::Error::kResourceLimit,
                        "voxelization needs an estimated " + std::to_string(st.estimated_bytes >> 20) +
                            " MiB, over the limit of " + std::to_string(options.max_memory >> 20) + " MiB");

  geom::Stopwatch clock;
  Job job;
  job.grid = &grid;
  job.opt = options;
  job.mesh = &mesh;
  job.W = grid.width();
  job.H = grid.height();
  job.N = grid.depth();
  job.words = (job.N + 63) / 64;
  job.T = options.tile_size > 0 ? options.tile_size : auto_tile_size(job.words);
  job.tiles_x = (job.W + job.T - 1) / job.T;
  job.tiles_y = (job.H + job.T - 1) / job.T;
  const int axes[3] = {grid.u_axis(), grid.v_axis(), grid.axis};
  for (int c = 0; c < 3; ++c) job.ax[c] = ExactAxis{grid.min[axes[c]], grid.max[axes[c]], grid.res[axes[c]]};
  const size_t nv = mesh.positions.size();
  job.g.resize(nv);
  if (options.rules == RasterRules::kExact) job.p.resize(nv);
  job.nt = uint32_t(mesh.triangles.size());
  job.persp = grid.perspective;
  if (job.persp) {
    job.cam = PerspectiveCamera(grid);
    job.ecam = job.cam.exact();
    job.c.resize(nv);
    job.ax[2] = job.ecam.d;
  }
  bool range_ok = true;
  // llvmpipe: the GL harness's viewport (beyond it llvmpipe clips in x / y, making vertices of its own).
  const double lim = options.rules == RasterRules::kLlvmpipe ? kLlvmpipeMaxPixelCoordinate : kMaxPixelCoordinate;
  const double qnan = std::numeric_limits<double>::quiet_NaN();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      if (job.persp) {
        job.c[i] = job.cam.f.to_camera(mesh.positions[i]);
        if (!geom::is_finite(job.c[i])) range_ok = false;
        job.g[i] = job.c[i][2] >= job.cam.clip_z ? job.cam.project(job.c[i]) : Vec3d{qnan, qnan, qnan};
        if (!job.p.empty()) job.p[i] = mesh.positions[i];
        if (job.c[i][2] >= job.cam.clip_z)
          for (int c = 0; c < 2; ++c)
            if (!(std::fabs(job.g[i][c]) <= lim)) range_ok = false;
        continue;
      }
      job.g[i] = grid.to_grid_space(mesh.positions[i]);
      if (!job.p.empty())
        for (int c = 0; c < 3; ++c) job.p[i][c] = mesh.positions[i][axes[c]];
      for (int c = 0; c < 2; ++c)
        if (!(std::fabs(job.g[i][c]) <= lim)) range_ok = false;
      if (!(std::fabs(job.g[i][2]) <= kMaxPixelCoordinate)) range_ok = false;
    }
  });
  if (!range_ok)
    return geom::Status(geom::Error::kInvalidArgument,
                        options.rules == RasterRules::kLlvmpipe
                            ? "llvmpipe rules: a vertex lies (or projects) more than 8192 pixels from the grid's "
                              "origin (the GL harness's viewport; llvmpipe clips there), or is not finite"
                            : "a vertex lies more than 2^52 cells from the grid (or is not finite)");
  if (job.persp) {
    // Triangles crossing the clip plane at the eye: the gpu rules rasterize
    // their clipped pieces (ids nt, nt+1, ...), the exact rules bin them by
    // the pieces' bounds. Few triangles: a sequential pass keeps ids stable.
    for (uint32_t t = 0; t < job.nt; ++t) {
      const auto& tri = mesh.triangles[t];
      if (job.c[tri[0]][2] >= job.cam.clip_z && job.c[tri[1]][2] >= job.cam.clip_z &&
          job.c[tri[2]][2] >= job.cam.clip_z)
        continue;
      std::array<std::array<Vec3d, 3>, 2> pieces;
      const int np = clip_and_project(job.cam, {job.c[tri[0]], job.c[tri[1]], job.c[tri[2]]}, pieces);
      job.clipped.push_back(t);
      std::array<double, 4> box{1e300, -1e300, 1e300, -1e300};
      for (int k = 0; k < np; ++k) {
        for (const Vec3d& q : pieces[k]) {
          if (!(std::fabs(q[0]) <= lim) || !(std::fabs(q[1]) <= lim))
            return geom::Status(geom::Error::kInvalidArgument,
                                "triangle " + std::to_string(t) + " projects more than " +
                                    (lim == kMaxPixelCoordinate ? "2^52" : "8192 (llvmpipe rules)") +
                                    " pixels from the image after clipping at the eye (near plane too small for this "
                                    "mesh)");
          box[0] = std::min(box[0], q[0]), box[1] = std::max(box[1], q[0]);
          box[2] = std::min(box[2], q[1]), box[3] = std::max(box[3], q[1]);
        }
        if (!exact_rules_of(options)) job.extra.push_back(pieces[k]);
      }
      job.clipped_box.push_back(box);
    }
  }
  st.ms_transform = clock.lap_ms();

  // Binning: the pixel range of each triangle, then a counting sort by tile.
  const size_t nt = mesh.triangles.size() + job.extra.size();
  const bool cons = is_conservative(options.mode);
  const bool exact = options.rules == RasterRules::kExact;
  const int64_t ntiles = int64_t(job.tiles_x) * job.tiles_y;
  std::vector<std::atomic<uint64_t>> tile_count(ntiles);
  for (auto& c : tile_count) c.store(0, std::memory_order_relaxed);
  // Each chunk of triangles lists its (tile, triangle) pairs; the shared
  // counters see one atomic add per run of pairs with the same tile (little
  // contention even when a few tiles receive millions of triangles).
  constexpr size_t kChunk = 8192;
  const size_t nchunks = (nt + kChunk - 1) / kChunk;
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> pairs(nchunks);
  std::vector<uint64_t> chunk_rasterized(nchunks, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nchunks, 1), [&](const tbb::blocked_range<size_t>& cr) {
    for (size_t chunk = cr.begin(); chunk < cr.end(); ++chunk) {
      auto& pv = pairs[chunk];
      const size_t tb = chunk * kChunk, te = std::min(nt, tb + kChunk);
      for (size_t t = tb; t < te; ++t) {
        const std::array<Vec3d, 3> tv = tri_grid(job, uint32_t(t));
        const Vec3d& a = tv[0];
        const Vec3d& b = tv[1];
        const Vec3d& c = tv[2];
        int64_t x0, x1, y0, y1;
        if (job.persp && t < job.nt && !job.clipped.empty() &&
            std::binary_search(job.clipped.begin(), job.clipped.end(), uint32_t(t))) {
          if (!exact) continue;  // its clipped pieces are binned instead
          const auto& bx = job.clipped_box[size_t(
              std::lower_bound(job.clipped.begin(), job.clipped.end(), uint32_t(t)) - job.clipped.begin())];
          if (!(bx[0] <= bx[1])) continue;  // entirely behind the clip plane
          x0 = int64_t(std::floor(bx[0])) - 2;
          x1 = int64_t(std::ceil(bx[1])) + 1;
          y0 = int64_t(std::floor(bx[2])) - 2;
          y1 = int64_t(std::ceil(bx[3])) + 1;
        } else if (!exact) {
          const int64_t X[3] = {snap_to_fixed(a[0]), snap_to_fixed(b[0]), snap_to_fixed(c[0])};
          const int64_t Y[3] = {snap_to_fixed(a[1]), snap_to_fixed(b[1]), snap_to_fixed(c[1])};
          const int64_t xmin = std::min({X[0], X[1], X[2]}), xmax = std::max({X[0], X[1], X[2]});
          const int64_t ymin = std::min({Y[0], Y[1], Y[2]}), ymax = std::max({Y[0], Y[1], Y[2]});
          if (cons) {
            x0 = detail::ceil_div(xmin, kSubPixelScale) - 1;
            x1 = detail::floor_div(xmax, kSubPixelScale);
            y0 = detail::ceil_div(ymin, kSubPixelScale) - 1;
            y1 = detail::floor_div(ymax, kSubPixelScale);
          } else {
            const Int128 area = Int128(X[1] - X[0]) * (Y[2] - Y[0]) - Int128(Y[1] - Y[0]) * (X[2] - X[0]);
            x0 = detail::ceil_div(xmin - kSubPixelScale / 2, kSubPixelScale);
            x1 = detail::floor_div(xmax - kSubPixelScale / 2, kSubPixelScale);
            y0 = detail::ceil_div(ymin - kSubPixelScale / 2, kSubPixelScale);
            y1 = detail::floor_div(ymax - kSubPixelScale / 2, kSubPixelScale);
            if (area == 0) x1 = x0 - 1;
          }
        } else {
          x0 = int64_t(std::floor(std::min({a[0], b[0], c[0]}))) - 2;
          x1 = int64_t(std::ceil(std::max({a[0], b[0], c[0]}))) + 1;
          y0 = int64_t(std::floor(std::min({a[1], b[1], c[1]}))) - 2;
          y1 = int64_t(std::ceil(std::max({a[1], b[1], c[1]}))) + 1;
        }
        x0 = std::max<int64_t>(x0, 0);
        y0 = std::max<int64_t>(y0, 0);
        x1 = std::min<int64_t>(x1, job.W - 1);
        y1 = std::min<int64_t>(y1, job.H - 1);
        if (x0 > x1 || y0 > y1) continue;
        ++chunk_rasterized[chunk];
        for (int64_t ty = y0 / job.T; ty <= y1 / job.T; ++ty)
          for (int64_t tx = x0 / job.T; tx <= x1 / job.T; ++tx)
            pv.push_back({uint32_t(ty * job.tiles_x + tx), uint32_t(t)});
      }
      // Runs of one tile (consecutive triangles are usually neighbours) cost one atomic add.
      for (size_t i = 0; i < pv.size();) {
        size_t j = i;
        while (j < pv.size() && pv[j].first == pv[i].first) ++j;
        tile_count[pv[i].first].fetch_add(j - i, std::memory_order_relaxed);
        i = j;
      }
    }
  });
  std::vector<uint64_t> offset(ntiles + 1, 0);
  for (int64_t i = 0; i < ntiles; ++i) offset[i + 1] = offset[i] + tile_count[i].load(std::memory_order_relaxed);
  std::vector<uint32_t> ids(offset[ntiles]);
  std::vector<std::atomic<uint64_t>> cursor(ntiles);
  for (int64_t i = 0; i < ntiles; ++i) cursor[i].store(offset[i], std::memory_order_relaxed);
  // The order of ids inside a tile may depend on scheduling; the bits do not
  // (OR / XOR accumulate, min / max for local depths, counters are sums).
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nchunks, 1), [&](const tbb::blocked_range<size_t>& cr) {
    for (size_t chunk = cr.begin(); chunk < cr.end(); ++chunk) {
      auto& pv = pairs[chunk];
      for (size_t i = 0; i < pv.size();) {
        size_t j = i;
        while (j < pv.size() && pv[j].first == pv[i].first) ++j;
        uint64_t at = cursor[pv[i].first].fetch_add(j - i, std::memory_order_relaxed);
        for (size_t k = i; k < j; ++k) ids[at++] = pv[k].second;
        i = j;
      }
      std::vector<std::pair<uint32_t, uint32_t>>().swap(pv);
    }
  });
  // Every tile received exactly the triangles it was counted for.
  for (int64_t i = 0; i < ntiles; ++i) VISCELL_CHECK_EQ(cursor[i].load(std::memory_order_relaxed), offset[i + 1]);
  for (uint64_t r : chunk_rasterized) st.triangles_rasterized += r;
  st.tiles = uint64_t(ntiles);
  st.ms_bin = clock.lap_ms();

  std::optional<Slicemap> out_storage;
  try {
    out_storage.emplace(grid, options.slicing);
  } catch (const std::bad_alloc&) {
    return geom::Status(geom::Error::kResourceLimit, "out of memory allocating the slicemap (" +
                                                         std::to_string(st.estimated_bytes >> 20) + " MiB estimated)");
  }
  Slicemap& out = *out_storage;
  std::vector<TileCounts> counts(ntiles);
  tbb::enumerable_thread_specific<Tile> tiles;
  // Tiles are independent: in groups when someone watches, with progress
  // and cancellation from this thread between groups.
  const int64_t groups = options.progress ? std::min<int64_t>(ntiles, 32) : 1;
  for (int64_t g = 0; g < groups; ++g) {
    if (options.progress) {
      if (options.progress->cancelled()) return geom::Status(geom::Error::kCancelled, "voxelization cancelled");
      options.progress->report(double(g) / double(groups), "voxelize");
    }
    const int64_t t_begin = ntiles * g / groups, t_end = ntiles * (g + 1) / groups;
    tbb::parallel_for(tbb::blocked_range<int64_t>(t_begin, t_end, 1), [&](const tbb::blocked_range<int64_t>& r) {
      Tile& tile = tiles.local();
      for (int64_t ti = r.begin(); ti < r.end(); ++ti) {
        const size_t cnt = offset[ti + 1] - offset[ti];
        if (cnt == 0) continue;
        const int tx = int(ti % job.tiles_x), ty = int(ti / job.tiles_x);
        tile.x0 = tx * job.T;
        tile.y0 = ty * job.T;
        tile.x1 = std::min(job.W, tile.x0 + job.T) - 1;
        tile.y1 = std::min(job.H, tile.y0 + job.T) - 1;
        tile.tw = tile.x1 - tile.x0 + 1;
        tile.bits = out.data();
        tile.W = job.W;
        tile.words = job.words;
        run_tile(job, tile, ids.data() + offset[ti], cnt, out, counts[ti]);
      }
    });
  }
  if (options.progress) options.progress->report(1.0, "voxelize");
  st.ms_raster = clock.lap_ms();
  for (int64_t i = 0; i < ntiles; ++i) {
    st.fragments += counts[i].fragments;
    st.conservative_fragments += counts[i].cons_fragments;
    st.exact_fallbacks += counts[i].fallbacks;
    st.occupied_columns += counts[i].occupied;
    st.set_voxels += counts[i].set;
    st.tiles_touched += offset[i + 1] > offset[i] ? 1 : 0;
  }
  if (stats_out) *stats_out = st;
  return std::move(out);
}

}  // namespace vis
