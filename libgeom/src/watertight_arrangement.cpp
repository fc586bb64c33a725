// The arrangement fallback of geom::repair_watertight: resolve the
// intersections exactly (internal/repair_arrangement), then keep the pieces
// with winding >= 3/4 on one side and <= 1/4 on the other, oriented towards
// the outside. Input triangles that no intersection splits survive as they
// were, so the surface stays where it was fine; only the pieces inside the
// union (inner walls, overlapping parts), outside it (flaps) and open
// sheets go. Where probe errors near nearly coincident intersection curves
// leave the selection open or with fins, it is mended with the
// arrangement's own pieces (mend_selection) rather than by hole filling,
// whose new triangles can cross the surface there.
// Based on: Zhou, Grinspun, Zorin and Jacobson 2016 ("Mesh arrangements for
// solid geometry"), with the fast winding numbers of Barill et al. 2018
// (geom::WindingTree) in place of their exact cell labelling.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "geom/vec.h"
#include "geom/winding.h"
#include "internal/union_find.h"
#include "internal/watertight_steps.h"

namespace geom::detail {
namespace {

constexpr double kTetgenTolerance = 1e-8;  // TetGen's default -T, relative to the bounding box

// Points at exactly equal coordinates become one (the remeshing
// duplicates each intersection point per sheet), numbered in the order of
// their first occurrence. Sorted rather than mapped: the same numbering
// (equal as std::map<Vec3d> takes them, -0 with 0) in a fraction of the time.
void weld_exact(Soup& s) {
  const size_t n = s.points.size();
  std::vector<uint32_t> order(n);
  for (uint32_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    return s.points[a] < s.points[b] || (!(s.points[b] < s.points[a]) && a < b);
  });
  std::vector<uint32_t> first(n);  // point -> the first occurrence of its position
  for (size_t i = 0; i < n; ++i)
    first[order[i]] = i > 0 && !(s.points[order[i - 1]] < s.points[order[i]]) ? first[order[i - 1]] : order[i];
  std::vector<uint32_t> id(n);
  std::vector<Vec3d> pts;
  for (uint32_t i = 0; i < n; ++i) {
    if (first[i] == i) {
      id[i] = uint32_t(pts.size());
      pts.push_back(s.points[i]);
    } else {
      id[i] = id[first[i]];  // first[i] < i: numbered already
    }
  }
  for (Tri& t : s.tris)
    for (uint32_t& v : t) v = id[v];
  s.points = std::move(pts);
}

// (edge or corner key, triangle) records sorted by key then triangle: the groups of an ordered map
// of vectors (each listing its triangles in increasing order), without a node and a vector per key.
template <class Key>
struct Grouped {
  std::vector<std::pair<Key, uint32_t>> rec;
  void sort() { std::sort(rec.begin(), rec.end()); }
  // Calls fn(key, first, last) per group, in key order.
  template <class Fn>
  void each(Fn&& fn) const {
    for (size_t i = 0; i < rec.size();) {
      size_t j = i + 1;
      while (j < rec.size() && rec[j].first == rec[i].first) ++j;
      fn(rec[i].first, i, j);
      i = j;
    }
  }
  // The group of `key`: [first, last), empty when absent.
  std::pair<size_t, size_t> find(const Key& key) const {
    auto lo = std::lower_bound(rec.begin(), rec.end(), std::make_pair(key, uint32_t(0)));
    auto hi = lo;
    while (hi != rec.end() && hi->first == key) ++hi;
    return {size_t(lo - rec.begin()), size_t(hi - rec.begin())};
  }
};

// Open components (with a boundary edge) of less than 1e-3 of the total
// area: stray slivers of CAD exports that bound nothing and that no
// selection or hole filling can close. Larger open parts stay (for the
// checks to report, or the next fallback).
void drop_open_debris(Soup& s, std::vector<uint32_t>& source, ArrangementStats& a) {
  // Components through shared edges: a stray triangle touching the surface
  // at a vertex is a component of its own.
  UnionFind comp(s.tris.size());
  Grouped<std::pair<uint32_t, uint32_t>> faces_of;
  faces_of.rec.reserve(3 * s.tris.size());
  for (uint32_t f = 0; f < s.tris.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = s.tris[f][size_t(k)], v = s.tris[f][size_t((k + 1) % 3)];
      faces_of.rec.push_back({{std::min(u, v), std::max(u, v)}, f});
    }
  faces_of.sort();
  std::vector<char> open(s.tris.size(), 0);
  faces_of.each([&](const auto&, size_t first, size_t last) {
    for (size_t i = first; i < last; ++i) comp.unite(faces_of.rec[first].second, faces_of.rec[i].second);
    if (last - first == 1) open[faces_of.rec[first].second] = 1;
  });
  std::vector<double> area(s.tris.size(), 0);
  std::vector<char> comp_open(s.tris.size(), 0);
  double total = 0;
  for (uint32_t f = 0; f < s.tris.size(); ++f) {
    const Tri& t = s.tris[f];
    const double ar = 0.5 * norm(cross(sub(s.points[t[1]], s.points[t[0]]), sub(s.points[t[2]], s.points[t[0]])));
    area[comp.find(f)] += ar;
    comp_open[comp.find(f)] |= open[f];
    total += ar;
  }
  Soup kept{s.points, {}};
  std::vector<uint32_t> kept_source;
  for (uint32_t f = 0; f < s.tris.size(); ++f) {
    const uint32_t c = comp.find(f);
    if (comp_open[c] && area[c] < 1e-3 * total) {
      ++a.dropped_debris;
      continue;
    }
    kept.tris.push_back(s.tris[f]);
    kept_source.push_back(source[f]);
  }
  s = std::move(kept);
  source = std::move(kept_source);
}

}  // namespace

// See watertight_steps.h. Edge uses are counted per directed edge.
void mend_selection(const std::vector<Tri>& tri, const std::vector<double>& area, std::vector<int>& emit,
                    size_t* taken_back, size_t* fins) {
  using Edge = std::pair<uint32_t, uint32_t>;
  // Hashed: counted and looked up a few times per piece; the open edges are sorted before use, so
  // they are visited in the order of an ordered map of the edges.
  struct TripleHash {
    size_t operator()(const std::array<uint32_t, 3>& t) const {
      uint64_t h = (uint64_t(t[0]) << 32 | t[1]) * 0x9e3779b97f4a7c15ull;
      h ^= (h >> 29) + t[2] * 0xbf58476d1ce4e5b9ull;
      return size_t(h ^ (h >> 32));
    }
  };
  auto key = [](uint32_t a, uint32_t b) { return uint64_t(a) << 32 | b; };
  std::unordered_map<uint64_t, int> uses;  // directed edge -> selected pieces using it
  std::unordered_set<std::array<uint32_t, 3>, TripleHash> selected_corners;
  auto directed = [&](size_t f, int o) {
    Tri t = tri[f];
    if (o < 0) std::swap(t[1], t[2]);
    return t;
  };
  auto sorted = [](Tri t) {
    std::sort(t.begin(), t.end());
    return std::array<uint32_t, 3>{t[0], t[1], t[2]};
  };
  Grouped<Edge> pieces_of;  // undirected edge -> every piece with area
  uses.reserve(3 * tri.size());
  for (size_t f = 0; f < tri.size(); ++f) {
    if (!(area[f] > 0)) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = tri[f][size_t(k)], v = tri[f][size_t((k + 1) % 3)];
      pieces_of.rec.push_back({{std::min(u, v), std::max(u, v)}, uint32_t(f)});
    }
    if (emit[f] == 0) continue;
    selected_corners.insert(sorted(tri[f]));
    const Tri t = directed(f, emit[f]);
    for (int k = 0; k < 3; ++k) ++uses[key(t[size_t(k)], t[size_t((k + 1) % 3)])];
  }
  pieces_of.sort();
  auto count = [&](uint32_t a, uint32_t b) {
    auto it = uses.find(key(a, b));
    return it == uses.end() ? 0 : it->second;
  };
  size_t added = 0, removed = 0;
  for (bool progress = true; progress;) {
    progress = false;
    // Fins: a selected piece on an edge that three (or five...) pieces use, whose removal mends more
    // edges (back to one use each way, or to none) than it breaks (a closed edge opened, an even
    // count made odd). A piece without such an edge is never removed, so holes do not grow.
    for (size_t f = 0; f < tri.size(); ++f) {
      if (emit[f] == 0) continue;
      const Tri t = directed(f, emit[f]);
      int mends = 0, breaks = 0, odd = 0;
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)];
        const int n = count(a, b) + count(b, a);
        if (n == 1) ++mends;
        else if (n % 2 == 1) ++mends, ++odd;
        else ++breaks;
      }
      if (odd == 0 || mends <= breaks) continue;
      for (int k = 0; k < 3; ++k) --uses[key(t[size_t(k)], t[size_t((k + 1) % 3)])];
      emit[f] = 0;
      ++removed;
      progress = true;
    }
    std::vector<Edge> open;  // boundary edges, as the selected piece uses them
    for (const auto& [e, n] : uses)
      if (n == 1 && count(uint32_t(e & 0xffffffffu), uint32_t(e >> 32)) == 0)
        open.emplace_back(uint32_t(e >> 32), uint32_t(e & 0xffffffffu));
    std::sort(open.begin(), open.end());
    for (const Edge& e : open) {
      if (count(e.first, e.second) != 1 || count(e.second, e.first) != 0) continue;  // closed meanwhile
      int best_gain = 0;
      size_t best = SIZE_MAX;
      int best_o = 0;
      const auto [p0, p1] = pieces_of.find({std::min(e.first, e.second), std::max(e.first, e.second)});
      for (size_t pi = p0; pi < p1; ++pi) {
        const uint32_t f = pieces_of.rec[pi].second;
        if (emit[f] != 0 || selected_corners.count(sorted(tri[f]))) continue;
        for (int o : {1, -1}) {
          const Tri t = directed(f, o);
          int closes = 0, opens = 0;
          bool valid = true, against = false;
          for (int k = 0; k < 3 && valid; ++k) {
            const uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)];
            against |= a == e.second && b == e.first;
            const int same = count(a, b), rev = count(b, a);
            if (same + rev == 0) ++opens;
            else if (same == 0 && rev == 1) ++closes;
            else valid = false;
          }
          if (valid && against && closes - opens > best_gain) best_gain = closes - opens, best = f, best_o = o;
        }
      }
      if (best == SIZE_MAX) continue;
      emit[best] = best_o;
      selected_corners.insert(sorted(tri[best]));
      const Tri t = directed(best, best_o);
      for (int k = 0; k < 3; ++k) ++uses[key(t[size_t(k)], t[size_t((k + 1) % 3)])];
      ++added;
      progress = true;
    }
  }
  *taken_back = added;
  *fins = removed;
}

Status arrangement_select(const Soup& refined_in, const std::vector<uint32_t>& source, ArrangementStats* stats,
                          Soup* out, std::vector<uint32_t>* out_source) {
  Soup refined = refined_in;
  weld_exact(refined);
  ArrangementStats& a = *stats;
  a = {};
  if (!refined.points.empty()) {
    // Points closer than TetGen's tolerance (1e-8 of the box; rounded intersection points of nearly
    // coincident curves) are one point to TetGen, and the slivers between them duplicated facets
    // (cat_01): snapped to one (the smallest index, an input point where one is among them), so that
    // those slivers degenerate here and drop out.
    Vec3d lo = refined.points[0], hi = lo;
    for (const Vec3d& p : refined.points)
      for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], p[d]), hi[d] = std::max(hi[d], p[d]);
    const std::vector<int64_t> rep = merge_close(refined.points, kTetgenTolerance * norm(sub(hi, lo)));
    for (size_t i = 0; i < rep.size(); ++i) a.snapped += rep[i] != int64_t(i);
    for (Tri& t : refined.tris)
      for (uint32_t& v : t) v = uint32_t(rep[v]);
  }
  a.pieces = refined.tris.size();
  // beta 4: worst error 0.016 near the surface (winding_test), far from the 1/2 threshold.
  const WindingTree tree(refined.points, refined.tris, 4.0);
  // Per piece: keep (1), keep flipped (-1), drop (0: outside, 2: inside, 3: sheet-like).
  std::vector<int> keep(refined.tris.size(), 0);
  std::vector<double> area(refined.tris.size(), 0);
  for (size_t f = 0; f < refined.tris.size(); ++f) {
    const Tri& t = refined.tris[f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++a.dropped_degenerate;
      continue;
    }
    const Vec3d &p = refined.points[t[0]], &q = refined.points[t[1]], &r = refined.points[t[2]];
    const double twice_area = norm(cross(sub(q, p), sub(r, p)));
    const double perimeter = norm(sub(q, p)) + norm(sub(r, q)) + norm(sub(p, r));
    if (!(twice_area > 0) || !(perimeter > 0)) {
      ++a.dropped_degenerate;
      continue;
    }
    area[f] = 0.5 * twice_area;
  }
  // A probed piece with winding <= -1/2 on a side: next to a part of inward orientation.
  std::vector<char> negative(refined.tris.size(), 0);
  // The piece's own decision from the winding numbers just in front of and behind it.
  auto probe = [&](size_t f) {
    const Tri& t = refined.tris[f];
    const Vec3d &p = refined.points[t[0]], &q = refined.points[t[1]], &r = refined.points[t[2]];
    const Vec3d n = cross(sub(q, p), sub(r, p));
    const double twice_area = norm(n);
    const double perimeter = norm(sub(q, p)) + norm(sub(r, q)) + norm(sub(p, r));
    // Probe points a hundredth of the inradius off the centroid: the piece's
    // own solid angle makes the jump of 1 between them, nothing else fits.
    const double delta = 0.01 * twice_area / perimeter;
    const Vec3d c{(p[0] + q[0] + r[0]) / 3, (p[1] + q[1] + r[1]) / 3, (p[2] + q[2] + r[2]) / 3};
    const Vec3d u = scale(n, delta / twice_area);
    double front, back;
    tree.at_pair(add(c, u), sub(c, u), &front, &back);
    negative[f] = std::min(front, back) <= -0.5;
    // A piece of a closed surface sees about 1 behind and 0 in front; a fin
    // or a stray sheet sees ±1/2 (its own jump alone) and is dropped, so a
    // clear margin around 1/2 is asked on both sides.
    if (back >= 0.75 && front <= 0.25) return 1;
    if (front >= 0.75 && back <= 0.25) return -1;
    if (std::min(front, back) >= 0.5) return 2;  // inside: dropped
    if (std::max(front, back) > 0.25) return 3;  // sheet-like (an open part): dropped
    return 0;                                    // outside: dropped
  };
  // Patches: pieces joined by edges that exactly two pieces share, in
  // opposite directions. No intersection curve crosses a patch, so the
  // winding numbers on its two sides are the same all over it: one
  // area-weighted vote per patch decides all its pieces, and overrides the
  // probes of slivers near the curves, whose offsets are the least reliable.
  UnionFind patches(refined.tris.size());
  {
    Grouped<std::pair<uint32_t, uint32_t>> directed;
    directed.rec.reserve(3 * refined.tris.size());
    for (uint32_t f = 0; f < refined.tris.size(); ++f)
      for (int k = 0; k < 3; ++k)
        directed.rec.push_back({{refined.tris[f][size_t(k)], refined.tris[f][size_t((k + 1) % 3)]}, f});
    directed.sort();
    directed.each([&](const std::pair<uint32_t, uint32_t>& e, size_t first, size_t last) {
      if (last - first != 1 || e.first > e.second) return;
      const auto [r0, r1] = directed.find({e.second, e.first});
      if (r1 - r0 != 1) return;
      patches.unite(directed.rec[first].second, directed.rec[r0].second);
    });
  }
  {
    // A patch's largest pieces vote first (the probes of an untouched input triangle are the most
    // reliable); the others are probed only where those do not agree: nearly all of a large patch
    // then costs no probe.
    constexpr size_t kFirstVoters = 16;
    constexpr double kAgreement = 0.95;  // share of the voters' area the winner needs
    std::map<uint32_t, std::vector<uint32_t>> members;
    for (size_t f = 0; f < refined.tris.size(); ++f)
      if (area[f] > 0) members[patches.find(uint32_t(f))].push_back(uint32_t(f));
    std::vector<std::vector<uint32_t>*> groups;
    for (auto& [root, fs] : members) {
      std::stable_sort(fs.begin(), fs.end(), [&](uint32_t x, uint32_t y) { return area[x] > area[y]; });
      groups.push_back(&fs);
    }
    std::vector<char> probed(refined.tris.size(), 0);
    auto probe_all = [&](const std::vector<uint32_t>& list) {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, list.size(), 64), [&](const tbb::blocked_range<size_t>& rg) {
        for (size_t i = rg.begin(); i != rg.end(); ++i) keep[list[i]] = probe(list[i]), probed[list[i]] = 1;
      });
    };
    auto vote = [&](const std::vector<uint32_t>& fs, double* share) {
      std::array<double, 5> v{};  // area for keep -1, 0, 1, 2, 3
      double total = 0;
      for (uint32_t f : fs)
        if (probed[f]) v[size_t(keep[f] + 1)] += area[f], total += area[f];
      const size_t best = size_t(std::max_element(v.begin(), v.end()) - v.begin());
      *share = total > 0 ? v[best] / total : 0;
      return int(best) - 1;
    };
    std::vector<uint32_t> first;
    for (const auto* fs : groups)
      first.insert(first.end(), fs->begin(), fs->begin() + std::min(fs->size(), kFirstVoters));
    probe_all(first);
    std::vector<uint32_t> rest;
    for (const auto* fs : groups) {
      double share;
      vote(*fs, &share);
      if (fs->size() > kFirstVoters && share < kAgreement)
        rest.insert(rest.end(), fs->begin() + kFirstVoters, fs->end());
    }
    probe_all(rest);
    for (const auto* fs : groups) {
      double share;
      const int decided = vote(*fs, &share);
      // A dropped patch beside negative winding: its area, in the share its probed pieces see it.
      double probed_area = 0, negative_area = 0, patch_area = 0;
      for (uint32_t f : *fs) {
        patch_area += area[f];
        if (probed[f]) probed_area += area[f], negative_area += negative[f] ? area[f] : 0;
      }
      if (decided == 0 && probed_area > 0) a.negative_area += patch_area * negative_area / probed_area;
      for (uint32_t f : *fs) {
        a.probed += probed[f];
        if (probed[f] && decided != keep[f]) ++a.overruled;
        keep[f] = decided;
      }
    }
  }
  double total_area = 0;
  for (size_t f = 0; f < refined.tris.size(); ++f) {
    if (!(area[f] > 0)) continue;
    total_area += area[f];
    if (keep[f] == 2) ++a.dropped_inside, keep[f] = 0;
    else if (keep[f] == 3) ++a.dropped_sheet, a.sheet_area += area[f], keep[f] = 0;
    else if (keep[f] == 0) ++a.dropped_outside;
  }
  if (total_area > 0) a.sheet_area /= total_area, a.negative_area /= total_area;
  // Coincident pieces (overlapping coplanar triangles, split to the same
  // triangle): one copy where they agree, none where they face each other.
  Grouped<std::array<uint32_t, 3>> by_corners;
  for (uint32_t f = 0; f < refined.tris.size(); ++f)
    if (keep[f] != 0) {
      std::array<uint32_t, 3> k = refined.tris[f];
      std::sort(k.begin(), k.end());
      by_corners.rec.push_back({k, f});
    }
  by_corners.sort();
  auto oriented = [&](size_t f) {
    Tri t = refined.tris[f];
    if (keep[f] < 0) std::swap(t[1], t[2]);
    return t;
  };
  auto same_cycle = [](const Tri& x, const Tri& y) {
    for (int r = 0; r < 3; ++r)
      if (x[0] == y[size_t(r)] && x[1] == y[size_t((r + 1) % 3)] && x[2] == y[size_t((r + 2) % 3)]) return true;
    return false;
  };
  // Each group decided once, emitted at its first piece: the output keeps
  // the input's triangle order.
  std::vector<int> emit(refined.tris.size(), 0);  // 1 as oriented, -1 reversed
  by_corners.each([&](const auto&, size_t lo, size_t hi) {
    const uint32_t f0 = by_corners.rec[lo].second;
    const Tri first = oriented(f0);
    int net = 0;
    for (size_t i = lo; i < hi; ++i) net += same_cycle(oriented(by_corners.rec[i].second), first) ? 1 : -1;
    a.dropped_coincident += (hi - lo) - (net != 0 ? 1 : 0);
    emit[f0] = net > 0 ? 1 : net < 0 ? -1 : 0;
  });
  // From here on emit is relative to the piece as remeshed (not to its probe's orientation).
  for (size_t f = 0; f < refined.tris.size(); ++f)
    if (keep[f] < 0) emit[f] = -emit[f];
  mend_selection(refined.tris, area, emit, &a.hole_pieces, &a.dropped_fins);
  out->points = refined.points;
  out->tris.clear();
  out_source->clear();
  for (size_t f = 0; f < refined.tris.size(); ++f) {
    if (emit[f] == 0) continue;
    Tri t = refined.tris[f];
    if (emit[f] < 0) std::swap(t[1], t[2]), ++a.flipped;
    out->tris.push_back(t);
    out_source->push_back(source[f]);
  }
  drop_open_debris(*out, *out_source, a);
  a.kept = out->tris.size();
  return Status::ok();
}

}  // namespace geom::detail
