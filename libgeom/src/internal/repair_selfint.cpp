// CGAL bridge for self-intersections in geom::check_watertight /
// repair_watertight: detection on a triangle soup (box intersection plus
// exact Epick predicates) and PMP::experimental::remove_self_intersections.
#include <CGAL/Box_intersection_d/Box_with_handle_d.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_mesh_to_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_self_intersections.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/box_intersection_d.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <exception>
#include <numeric>
#include <string>
#include <vector>

#include "internal/repair_cgal.h"

namespace geom::detail {
namespace {

using namespace repair_cgal;  // K, P, SM, PMP and the soup conversions
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, uint32_t>;

// True when triangles t (points a) and u (points b), whose welded vertex ids
// are ta and tb, intersect in more than the vertices or edge they share.
bool faces_intersect(const std::array<P, 3>& p, const std::array<uint32_t, 3>& ip, const std::array<P, 3>& q,
                     const std::array<uint32_t, 3>& iq) {
  int shared = 0;
  int sp[3] = {-1, -1, -1};  // sp[i]: index in q of p's corner i, or -1
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (ip[i] == iq[j]) {
        sp[i] = j;
        ++shared;
      }
  if (shared == 0) return CGAL::do_intersect(K::Triangle_3(p[0], p[1], p[2]), K::Triangle_3(q[0], q[1], q[2]));
  if (shared >= 3) return true;  // the same triangle twice
  if (shared == 2) {
    int c = 0;
    while (sp[c] != -1) ++c;  // p's corner not shared
    int d = 0;
    while (d == sp[0] || d == sp[1] || d == sp[2]) ++d;  // q's corner not shared
    const P& a = p[(c + 1) % 3];
    const P& b = p[(c + 2) % 3];
    return CGAL::coplanar(a, b, p[c], q[d]) && CGAL::coplanar_orientation(a, b, p[c], q[d]) == CGAL::POSITIVE;
  }
  // One shared vertex: a = p[i] = q[j].
  int i = 0;
  while (sp[i] == -1) ++i;
  const int j = sp[i];
  const P& a = p[i];
  const P& b = p[(i + 1) % 3];
  const P& c = p[(i + 2) % 3];
  const P& d = q[(j + 1) % 3];
  const P& e = q[(j + 2) % 3];
  if (CGAL::do_intersect(K::Segment_3(b, c), K::Triangle_3(a, d, e))) return true;
  if (CGAL::do_intersect(K::Segment_3(d, e), K::Triangle_3(a, b, c))) return true;
  if (CGAL::coplanar(a, b, c, d) && CGAL::coplanar(a, b, c, e)) {
    auto in_wedge = [](const P& o, const P& u, const P& v, const P& x) {
      return CGAL::coplanar_orientation(o, u, v, x) == CGAL::POSITIVE &&
             CGAL::coplanar_orientation(o, v, u, x) == CGAL::POSITIVE;
    };
    if (in_wedge(a, b, c, d) || in_wedge(a, b, c, e) || in_wedge(a, d, e, b) || in_wedge(a, d, e, c)) return true;
  }
  return false;
}

// Stops CGAL's iterations once the time budget is spent.
struct DeadlineVisitor : PMP::experimental::Remove_self_intersection_default_visitor<SM> {
  std::chrono::steady_clock::time_point end;
  bool* hit;
  bool stop() const {
    if (std::chrono::steady_clock::now() < end) return false;
    *hit = true;
    return true;
  }
};

// The soup's triangles as CGAL points, their corners welded by exact coordinates (two shells
// touching at a vertex through separate copies of it share that vertex, not intersect there),
// and which of them can intersect anything (not degenerate by index, not collinear).
struct WeldedTriangles {
  std::vector<std::array<P, 3>> tp;
  std::vector<std::array<uint32_t, 3>> ti;
  std::vector<char> usable;
  explicit WeldedTriangles(const Soup& soup) : tp(soup.tris.size()), ti(soup.tris.size()), usable(soup.tris.size(), 0) {
    // Equal positions (as operator< takes them: -0 with 0) get one id: sorted, then numbered by group.
    const std::vector<Vec3d>& pt = soup.points;
    std::vector<uint32_t> order(pt.size()), id(pt.size());
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return pt[a] < pt[b]; });
    for (size_t i = 0, group = 0; i < order.size(); ++i) {
      if (i > 0 && pt[order[i - 1]] < pt[order[i]]) ++group;
      id[order[i]] = uint32_t(group);
    }
    for (uint32_t f = 0; f < soup.tris.size(); ++f) {
      const Tri& t = soup.tris[f];
      for (int k = 0; k < 3; ++k) {
        const Vec3d& v = soup.points[t[k]];
        tp[f][k] = P(v[0], v[1], v[2]);
        ti[f][k] = id[t[k]];
      }
      if (ti[f][0] == ti[f][1] || ti[f][1] == ti[f][2] || ti[f][0] == ti[f][2]) continue;  // degenerate: reported apart
      usable[f] = !CGAL::collinear(tp[f][0], tp[f][1], tp[f][2]);
    }
  }
  Box box(uint32_t f) const { return Box(tp[f][0].bbox() + tp[f][1].bbox() + tp[f][2].bbox(), f); }
};

}  // namespace

namespace {

using Pairs = std::vector<std::pair<uint32_t, uint32_t>>;

// Every intersecting pair of the soup, in the order box_self_intersection_d reports them (its
// order decides which pairs a capped request returns).
Result<Pairs> pairs_in_found_order(const Soup& soup, size_t max_pairs, size_t* total) {
  try {
    const WeldedTriangles w(soup);
    const auto& tp = w.tp;
    const auto& ti = w.ti;
    std::vector<Box> boxes;
    for (uint32_t f = 0; f < soup.tris.size(); ++f)
      if (w.usable[f]) boxes.push_back(w.box(f));
    // The sweep collects the pairs whose boxes overlap, in its order; the exact tests of each batch
    // run on threads, each writing its own flag, and the hits are taken in the sweep's order (the
    // order the test reported them in when it ran inside the sweep) for any thread count. Batches
    // bound the memory where most boxes overlap.
    constexpr size_t kBatch = size_t(1) << 18;
    Pairs candidates, pairs;
    std::vector<char> hit;
    size_t count = 0;
    auto flush = [&] {
      hit.assign(candidates.size(), 0);
      tbb::parallel_for(tbb::blocked_range<size_t>(0, candidates.size(), 2048),
                        [&](const tbb::blocked_range<size_t>& r) {
                          for (size_t i = r.begin(); i != r.end(); ++i) {
                            const auto [f, g] = candidates[i];
                            hit[i] = faces_intersect(tp[f], ti[f], tp[g], ti[g]);
                          }
                        });
      for (size_t i = 0; i < candidates.size(); ++i) {
        if (!hit[i]) continue;
        ++count;
        const auto [f, g] = candidates[i];
        if (pairs.size() < max_pairs) pairs.emplace_back(std::min(f, g), std::max(f, g));
      }
      candidates.clear();
    };
    CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&](const Box& a, const Box& b) {
      candidates.emplace_back(a.info(), b.info());
      if (candidates.size() == kBatch) flush();
    });
    flush();
    *total = count;
    return pairs;
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("CGAL self-intersection test failed: ") + e.what());
  }
}

// The memo of SelfIntersectionMemo: the soups tested on this thread while one is alive, by the
// corner positions of their triangles in order (all the test's answer depends on: the corners are
// welded by position), with every pair in found order.
struct MemoEntry {
  std::vector<std::array<Vec3d, 3>> corners;
  size_t total = 0;
  Pairs found;
};
constexpr size_t kMemoEntries = 4;  // the input, the local output, the arrangement's selection and its output
thread_local int memo_depth = 0;
thread_local std::vector<MemoEntry> memo;  // least recently used first
thread_local size_t memo_hits = 0;

std::vector<std::array<Vec3d, 3>> corners_of(const Soup& soup) {
  std::vector<std::array<Vec3d, 3>> c(soup.tris.size());
  for (size_t f = 0; f < soup.tris.size(); ++f)
    for (int k = 0; k < 3; ++k) c[f][size_t(k)] = soup.points[soup.tris[f][size_t(k)]];
  return c;
}

// Bit for bit (stricter than ==, which takes -0 for 0).
bool same_corners(const std::vector<std::array<Vec3d, 3>>& a, const std::vector<std::array<Vec3d, 3>>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
}

// What the unmemoized test returns for `max_pairs`: the first pairs found, sorted.
Pairs answer(const MemoEntry& e, size_t max_pairs, size_t* total) {
  Pairs p(e.found.begin(), e.found.begin() + std::min(max_pairs, e.found.size()));
  std::sort(p.begin(), p.end());
  *total = e.total;
  return p;
}

}  // namespace

SelfIntersectionMemo::SelfIntersectionMemo() { ++memo_depth; }

SelfIntersectionMemo::~SelfIntersectionMemo() {
  if (--memo_depth == 0) memo.clear();
}

size_t SelfIntersectionMemo::hits() { return memo_hits; }

Result<std::vector<std::pair<uint32_t, uint32_t>>> soup_self_intersections(const Soup& soup, size_t max_pairs,
                                                                           size_t* total) {
  if (memo_depth == 0) {
    auto pairs = pairs_in_found_order(soup, max_pairs, total);
    if (pairs) std::sort(pairs->begin(), pairs->end());
    return pairs;
  }
  std::vector<std::array<Vec3d, 3>> corners = corners_of(soup);
  for (size_t i = 0; i < memo.size(); ++i)
    if (same_corners(memo[i].corners, corners)) {
      std::rotate(memo.begin() + i, memo.begin() + i + 1, memo.end());  // most recently used last
      ++memo_hits;
      return answer(memo.back(), max_pairs, total);
    }
  MemoEntry e;
  auto found = pairs_in_found_order(soup, SIZE_MAX, &e.total);
  if (!found) return found.status();
  e.found = std::move(*found);
  e.corners = std::move(corners);
  if (memo.size() == kMemoEntries) memo.erase(memo.begin());
  memo.push_back(std::move(e));
  return answer(memo.back(), max_pairs, total);
}

Result<std::vector<std::pair<uint32_t, uint32_t>>> soup_intersections_of(const Soup& soup,
                                                                         const std::vector<uint32_t>& tested) {
  try {
    const WeldedTriangles w(soup);
    const auto& tp = w.tp;
    const auto& ti = w.ti;
    std::vector<Box> all_boxes, tested_boxes;
    for (uint32_t f = 0; f < soup.tris.size(); ++f)
      if (w.usable[f]) all_boxes.push_back(w.box(f));
    for (uint32_t f : tested)
      if (w.usable[f]) tested_boxes.push_back(w.box(f));
    std::vector<std::pair<uint32_t, uint32_t>> pairs;
    auto cb = [&](const Box& a, const Box& b) {
      const uint32_t f = a.info(), g = b.info();
      if (f != g && faces_intersect(tp[f], ti[f], tp[g], ti[g])) pairs.emplace_back(std::max(f, g), std::min(f, g));
    };
    CGAL::box_intersection_d(tested_boxes.begin(), tested_boxes.end(), all_boxes.begin(), all_boxes.end(), cb);
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    return pairs;
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("CGAL self-intersection test failed: ") + e.what());
  }
}

Status remove_soup_self_intersections(Soup& soup, double time_limit_s, bool* resolved, std::string* detail) {
  try {
    std::vector<P> pts;
    for (const auto& v : soup.points) pts.emplace_back(v[0], v[1], v[2]);
    std::vector<std::vector<std::size_t>> polys;
    for (const auto& t : soup.tris) polys.push_back({t[0], t[1], t[2]});
    if (!PMP::is_polygon_soup_a_polygon_mesh(polys))
      return Status(Error::kInternal, "self-intersection removal needs a polygon mesh");
    SM m;
    PMP::polygon_soup_to_polygon_mesh(pts, polys, m);
    bool hit = false;
    DeadlineVisitor vis;
    vis.end = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                     std::chrono::duration<double>(time_limit_s));
    vis.hit = &hit;
    const bool ok = PMP::experimental::remove_self_intersections(m, PMP::parameters::visitor(vis));
    m.collect_garbage();
    const bool still = PMP::does_self_intersect(m);
    *resolved = ok && !still;
    *detail = std::string("experimental::remove_self_intersections returned ") + (ok ? "true" : "false") +
              (still ? "; intersections remain" : "; none remain") +
              (hit ? "; stopped at the time limit of " + std::to_string(time_limit_s) + " s" : std::string());
    Soup out = from_mesh(m);
    soup = std::move(out);
    return Status::ok();
  } catch (const std::exception& e) {
    return Status(Error::kInternal, std::string("CGAL remove_self_intersections failed: ") + e.what());
  }
}

}  // namespace geom::detail
