#pragma once
// The brute-force reference of the bitmask visibility sampling (eq. 12.1):
// every (sample, texel) pair against every triangle with CGAL's exact
// segment-triangle predicate, on the pair endpoints vis::PairPoints defines
// (decorrelation offsets, height-field texels). Collinear triangles are
// skipped (decided exactly, as documented in vis/bitmask.h). A per-triangle
// bounding-box test in double is the only shortcut: it is exact (a segment
// meeting a triangle meets it inside both boxes), so it changes no answer.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "geom/predicates.h"
#include "vis/bitmask.h"

namespace bitmask_brute_force {

using geom::Vec3d;

/// Whether a, b, c are collinear, exactly: then one of them lies on the
/// segment of the other two, which the exact predicate decides (a triangle
/// with a repeated vertex is that segment).
inline bool collinear(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  return geom::segment_meets_triangle(a, a, b, b, c) || geom::segment_meets_triangle(b, b, a, a, c) ||
         geom::segment_meets_triangle(c, c, a, a, b);
}

/// The map the definition asks for, pair by pair.
inline vis::HiddenMap hidden_map(const geom::Mesh& mesh, const vis::PairPoints& pts, size_t num_samples, int width,
                                 int height) {
  struct Tri {
    Vec3d a, b, c, lo, hi;
  };
  std::vector<Tri> tris;
  for (const geom::Tri& t : mesh.triangles) {
    const Vec3d &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    if (collinear(a, b, c)) continue;
    Tri q{a, b, c, a, a};
    for (int k = 0; k < 3; ++k) {
      q.lo[k] = std::min({a[k], b[k], c[k]});
      q.hi[k] = std::max({a[k], b[k], c[k]});
    }
    tris.push_back(q);
  }
  vis::HiddenMap map;
  map.width = width, map.height = height, map.num_samples = int(num_samples);
  map.words = int((num_samples + 63) / 64);
  map.bits.assign(static_cast<size_t>(width) * static_cast<size_t>(height) * static_cast<size_t>(map.words), 0);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const Vec3d r = pts.texel(x, y);
      for (size_t i = 0; i < num_samples; ++i) {
        const Vec3d s = pts.sample(i, x, y);
        for (const Tri& t : tris) {
          bool apart = false;
          for (int k = 0; k < 3 && !apart; ++k)
            apart = std::max(s[k], r[k]) < t.lo[k] || std::min(s[k], r[k]) > t.hi[k];
          if (!apart && geom::segment_meets_triangle(s, r, t.a, t.b, t.c)) {
            map.texel(x, y)[i >> 6] |= uint64_t(1) << (i & 63);
            break;
          }
        }
      }
    }
  return map;
}

/// The same with the points of compute_hidden_samples' arguments.
inline vis::HiddenMap hidden_map(const geom::Mesh& mesh, const vis::Patch& source,
                                 std::span<const vis::SourceSample> samples, const vis::Patch& receiver, int width,
                                 int height, const vis::VisibilityOptions& options = {}) {
  const vis::PairPoints pts(source, samples, receiver, width, height, options);
  return hidden_map(mesh, pts, samples.size(), width, height);
}

/// Number of hidden (sample, texel) pairs: the set bits.
inline size_t hidden_count(const vis::HiddenMap& h) {
  size_t c = 0;
  for (uint64_t w : h.bits) c += size_t(std::popcount(w));
  return c;
}

/// Number of differing (sample, texel) bits; maps of different shape count as all different.
inline size_t count_differences(const vis::HiddenMap& a, const vis::HiddenMap& b) {
  if (a.width != b.width || a.height != b.height || a.words != b.words || a.bits.size() != b.bits.size())
    return size_t(-1);
  size_t d = 0;
  for (size_t i = 0; i < a.bits.size(); ++i) d += size_t(std::popcount(a.bits[i] ^ b.bits[i]));
  return d;
}

inline std::string point_text(const Vec3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.17g, %.17g, %.17g)", p[0], p[1], p[2]);
  return buf;
}

/// Success when `ours` equals `ref` bit for bit; else the count and the
/// first differing pairs (texel, sample, both bits and, given `pts`, the
/// two end points to rebuild the case).
inline testing::AssertionResult same_bits(const vis::HiddenMap& ours, const vis::HiddenMap& ref,
                                          const vis::PairPoints* pts = nullptr, const char* ours_name = "ours",
                                          const char* ref_name = "brute") {
  const size_t d = count_differences(ours, ref);
  if (d == 0) return testing::AssertionSuccess();
  if (d == size_t(-1))
    return testing::AssertionFailure() << "maps of different shape: " << ours.width << "x" << ours.height << "x"
                                       << ours.words << " vs " << ref.width << "x" << ref.height << "x" << ref.words;
  auto failure = testing::AssertionFailure();
  failure << d << " differing pairs of " << size_t(ref.width) * size_t(ref.height) * size_t(ref.num_samples)
          << "; first:";
  int shown = 0;
  for (int y = 0; y < ref.height && shown < 8; ++y)
    for (int x = 0; x < ref.width && shown < 8; ++x)
      for (int i = 0; i < ref.num_samples && shown < 8; ++i) {
        if (ours.hidden(x, y, i) == ref.hidden(x, y, i)) continue;
        ++shown;
        failure << "\n  texel (" << x << ", " << y << ") sample " << i << ": " << ours_name << " "
                << ours.hidden(x, y, i) << ", " << ref_name << " " << ref.hidden(x, y, i);
        if (pts) failure << "  S " << point_text(pts->sample(size_t(i), x, y)) << " R " << point_text(pts->texel(x, y));
      }
  return failure;
}

/// A mesh of separate triangles.
inline geom::Mesh triangle_soup(const std::vector<std::array<Vec3d, 3>>& tris) {
  geom::Mesh m;
  for (const auto& t : tris) {
    const auto b = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), t.begin(), t.end());
    m.triangles.push_back({b, b + 1, b + 2});
  }
  return m;
}

}  // namespace bitmask_brute_force
