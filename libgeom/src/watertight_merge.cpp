// Vertex merge of the repair: vertices within a tolerance of each other
// become one, transitively (grid hashing with cell size = tolerance, union-find).
#include <array>
#include <cmath>
#include <map>
#include <unordered_map>

#include "geom/vec.h"
#include "internal/union_find.h"
#include "internal/watertight_steps.h"

namespace geom::detail {

std::vector<int64_t> merge_close(const std::vector<Vec3d>& p, double tol) {
  const size_t n = p.size();
  UnionFind uf(n);
  if (tol <= 0) {
    std::map<Vec3d, uint32_t> first;
    for (uint32_t i = 0; i < n; ++i) uf.unite(i, first.emplace(p[i], i).first->second);
  } else {
    auto cell = [&](const Vec3d& q) {
      return std::array<int64_t, 3>{int64_t(std::floor(q[0] / tol)), int64_t(std::floor(q[1] / tol)),
                                    int64_t(std::floor(q[2] / tol))};
    };
    // Hashed cells: 27 look-ups per point in constant time. The roots are the smallest index of
    // each cluster whatever the order of the unions, so the order of the cells does not matter.
    struct CellHash {
      size_t operator()(const std::array<int64_t, 3>& c) const {
        uint64_t h = 0x9e3779b97f4a7c15ull;
        for (int64_t x : c) {
          h ^= uint64_t(x) + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
          h *= 0xbf58476d1ce4e5b9ull;
        }
        return size_t(h ^ (h >> 31));
      }
    };
    std::unordered_map<std::array<int64_t, 3>, std::vector<uint32_t>, CellHash> grid;
    grid.reserve(n);
    for (uint32_t i = 0; i < n; ++i) grid[cell(p[i])].push_back(i);
    for (uint32_t i = 0; i < n; ++i) {
      const auto c = cell(p[i]);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
            if (it == grid.end()) continue;
            for (uint32_t j : it->second)
              if (j < i && geom::dist(p[i], p[j]) <= tol) uf.unite(i, j);
          }
    }
  }
  std::vector<int64_t> rep(n);
  for (uint32_t i = 0; i < n; ++i) rep[i] = uf.find(i);
  return rep;
}

}  // namespace geom::detail
