#pragma once
// Disjoint sets over 0..n-1 with path halving; the smaller index is the root,
// so roots (and anything numbered by them) do not depend on union order.

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

namespace geom::detail {

struct UnionFind {
  std::vector<uint32_t> p;
  explicit UnionFind(size_t n) : p(n) { std::iota(p.begin(), p.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (p[x] != x) x = p[x] = p[p[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) p[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace geom::detail
