// Edge collapses in quadric order, with the successive mapping and its proof
// for method vd (geom/simplify.h describes the rules).

#include "internal/simplify_collapse.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "geom/vec.h"
#include "internal/quad_heap.h"
#include "internal/simplify_certify.h"
#include "internal/simplify_drift.h"

namespace geom::detail {
namespace {

// Relative tolerances of the star's projection: folds (times its 2D extent squared) and the
// bounding-box pruning of pieces (times its extent; pruning only, the cut itself is exact-consistent).
constexpr double kFoldTolerance = 1e-12;
constexpr double kPruneMargin = 1e-9;
constexpr double kSideMargin = 1e-9;  // times the extent squared: see map_star
constexpr double kRelaxedArea = 0.01;
constexpr double kDriftSlack = 1e-10;  // function bound: times the extent, per unit slope (the clip's rounding)  //
                                       // closest_images: the least image area, relative to the star map's
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kInfF = std::numeric_limits<float>::infinity();

struct Quadric {
  // Symmetric 3x3 A (xx xy xz yy yz zz), b, c: q(v) = vᵀAv + 2bᵀv + c.
  double a[6] = {0, 0, 0, 0, 0, 0}, b[3] = {0, 0, 0}, c = 0;
  void add_plane(const Vec3d& n, double d, double w) {
    a[0] += w * n[0] * n[0], a[1] += w * n[0] * n[1], a[2] += w * n[0] * n[2];
    a[3] += w * n[1] * n[1], a[4] += w * n[1] * n[2], a[5] += w * n[2] * n[2];
    for (int i = 0; i < 3; ++i) b[i] += w * d * n[size_t(i)];
    c += w * d * d;
  }
  Quadric& operator+=(const Quadric& o) {
    for (int i = 0; i < 6; ++i) a[i] += o.a[i];
    for (int i = 0; i < 3; ++i) b[i] += o.b[i];
    c += o.c;
    return *this;
  }
  double eval(const Vec3d& v) const {
    const double x = v[0], y = v[1], z = v[2];
    return a[0] * x * x + 2 * a[1] * x * y + 2 * a[2] * x * z + a[3] * y * y + 2 * a[4] * y * z + a[5] * z * z +
           2 * (b[0] * x + b[1] * y + b[2] * z) + c;
  }
  // The minimiser, when A is well conditioned.
  bool minimiser(Vec3d* v) const {
    const double m00 = a[0], m01 = a[1], m02 = a[2], m11 = a[3], m12 = a[4], m22 = a[5];
    const double c00 = m11 * m22 - m12 * m12, c01 = m02 * m12 - m01 * m22, c02 = m01 * m12 - m02 * m11;
    const double det = m00 * c00 + m01 * c01 + m02 * c02;
    const double scale = std::fabs(m00) + std::fabs(m11) + std::fabs(m22);
    if (!(std::fabs(det) > 1e-9 * scale * scale * scale)) return false;
    const double c11 = m00 * m22 - m02 * m02, c12 = m01 * m02 - m00 * m12, c22 = m00 * m11 - m01 * m01;
    const double r0 = -b[0], r1 = -b[1], r2 = -b[2];
    *v = {(c00 * r0 + c01 * r1 + c02 * r2) / det, (c01 * r0 + c11 * r1 + c12 * r2) / det,
          (c02 * r0 + c12 * r1 + c22 * r2) / det};
    return is_finite(*v);
  }
};

struct Corner {
  Vec3d p;  // on the original surface
  Vec3d q;  // its image, on the current triangle
};
// The pieces on one triangle, flat: a head per piece, their corners one after the other (two
// allocations per triangle instead of one per piece: the pieces are most of the memory and of the
// allocator's time).
struct PieceHead {
  uint32_t original = 0;
  uint32_t size : 31 = 0;  // corners
  // bound is the distance bound (or +inf with no Θ, nothing decided yet): the reported one is computed
  // at the output, for the final pieces only.
  uint32_t loose : 1 = 0;
  double bound = 0;
};
struct PieceList {
  std::vector<PieceHead> heads;
  std::vector<Corner> corners;
  void clear() { heads.clear(), corners.clear(); }
  size_t bytes() const { return heads.capacity() * sizeof(PieceHead) + corners.capacity() * sizeof(Corner); }
  // Copies into exactly the room it needs (the lists live long; the scratch it comes from is reused).
  void store(const PieceList& from) {
    heads.assign(from.heads.begin(), from.heads.end());
    heads.shrink_to_fit();
    corners.assign(from.corners.begin(), from.corners.end());
    corners.shrink_to_fit();
  }
  void release() { *this = PieceList(); }
};

struct Candidate {
  uint32_t a, b;  // a is kept (the locked end when there is one)
  uint32_t version_a, version_b;
  Vec3d c;
};
// The queue holds only the cost and a slot of the candidate array: sifting a 16-byte entry
// instead of the whole candidate is what keeps the queue's cache misses affordable.
struct QueueEntry {
  double cost;
  uint32_t slot;
  bool operator<(const QueueEntry& o) const { return cost < o.cost; }
};

// A corner of an old piece in the star's projection, and an old piece there.
struct Vert {
  Vec3d p;
  Vec2d x;
};
struct SrcPiece {
  uint32_t original, begin, size;
  Vec2d lo, hi;
};

// An old triangle of a star (function bound): its corners, their projection, its displacement bound.
// The displacement f(p) − p of every original point mapped onto a triangle lies in ball(c, rho).
struct Drift {
  Vec3d c{0, 0, 0};
  double rho = 0;
  double bound() const { return (norm(c) + rho) * (1 + 1e-12); }  // ≥ |f(p) − p|
};
struct StarTri {
  LiftTri t;
  Drift drift;
};

// 2D frame of a star's projection.
struct Frame {
  Vec3d o, u, w;
  Vec2d to2(const Vec3d& x) const { return {dot(sub(x, o), u), dot(sub(x, o), w)}; }
};
double orient2(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

// Clamped barycentric coordinates of x in (a, b, c) (ccw, non-degenerate; area = orient2(a, b, c)).
inline std::array<double, 3> barycentric(const Vec2d& a, const Vec2d& b, const Vec2d& c, const Vec2d& x, double area) {
  std::array<double, 3> l = {orient2(b, c, x) / area, orient2(c, a, x) / area, orient2(a, b, x) / area};
  for (double& v : l) v = std::max(v, 0.0);
  const double s = l[0] + l[1] + l[2];
  if (s > 0)
    for (double& v : l) v /= s;
  else l = {1.0 / 3, 1.0 / 3, 1.0 / 3};
  return l;
}
std::array<double, 3> barycentric(const Vec2d& a, const Vec2d& b, const Vec2d& c, const Vec2d& x) {
  return barycentric(a, b, c, x, orient2(a, b, c));
}
double min_barycentric(const Vec2d& a, const Vec2d& b, const Vec2d& c, const Vec2d& x) {
  const double area = orient2(a, b, c);
  return std::min({orient2(b, c, x) / area, orient2(c, a, x) / area, orient2(a, b, x) / area});
}

class Collapser {
 public:
  Collapser(const Mesh& mesh, const CollapseOptions& o, SimplifyStats& st)
      : in_(mesh),
        o_(o),
        st_(st),
        bound_(o.cell && o.bound_only),
        track_pieces_(o.cell && (!o.bound_only || o.audit_pieces)) {}

  Result<SimplifyResult> run() {
    setup();
    start_ = alive_tris_;
    if (bound_) drift_cert_.emplace(*o_.cell);
    // vd with a bound: passes at Θ/2^(k-1), ..., Θ/2, Θ, so that the error spreads over the mesh
    // instead of the first collapses in quadric order spending all of it.
    const int passes = (o_.cell && o_.theta > 0) ? std::max(1, o_.passes) : 1;
    for (int pass = 0; pass < passes; ++pass) {
      theta_ = o_.theta * std::ldexp(1.0, pass - (passes - 1));
      if (o_.cell) certifier_.emplace(*o_.cell, theta_, o_.max_subdivision);
      const Status s = o_.order == CollapseOrder::kGreedy ? collapse_greedy() : collapse_batched();
      if (!s.is_ok()) return s;
    }
    st_.reached_target = o_.target_triangles > 0 && alive_tris_ <= o_.target_triangles;
    st_.stopped_by_memory = memory_stop_;
    st_.mapping_bytes = mapping_bytes_;
    return output();
  }

 private:
  bool want_more() const { return !memory_stop_ && (o_.target_triangles == 0 || alive_tris_ > o_.target_triangles); }

  // Progress every 4096 evaluations; false when cancelled.
  bool report_progress() {
    if (++since_report_ < 4096) return true;
    since_report_ = 0;
    if (!o_.progress) return true;
    if (o_.progress->cancelled()) return false;
    // Without a size target the end is unknown: the fraction of triangles removed so far.
    const double goal = o_.target_triangles ? double(start_ - std::min(start_, o_.target_triangles)) : double(start_);
    o_.progress->report(goal > 0 ? std::min(1.0, double(start_ - alive_tris_) / goal) : 0, "simplify");
    return true;
  }

  // Strict quadric order: one queue, re-queued around every collapse.
  Status collapse_greedy() {
    greedy_ = true;
    queue_all_edges();
    while (want_more() && !heap_.empty()) {
      const uint32_t slot = heap_.top().slot;
      heap_.pop();
      const Candidate e = slots_[slot];
      free_slots_.push_back(slot);
      if (!vertex_alive_[e.a] || !vertex_alive_[e.b] || version_[e.a] != e.version_a || version_[e.b] != e.version_b)
        continue;
      ++st_.evaluated;
      if (!try_collapse(e) && !memory_stop_) refused_[e.a] = refused_[e.b] = 1;
      if (!report_progress()) return Status(Error::kCancelled, "simplify cancelled");
    }
    heap_.clear();
    slots_.clear();
    free_slots_.clear();
    return Status();
  }

  // Batched order: each pass sorts every edge by cost once, then collapses cheapest first the
  // edges whose ends this pass has not touched (their costs are still exact), up to 1.5× the
  // cost of the pass's goal-th edge. An edge refused before is not tried again until a collapse
  // changes the star of one of its ends.
  Status collapse_batched() {
    greedy_ = false;
    refused_at_.clear();
    std::vector<BatchEdge> edges;
    std::vector<uint64_t> order, scratch;
    std::vector<uint32_t> touched;
    std::vector<char> pass_locked(pos_.size(), 0);
    while (want_more()) {
      edges.clear();
      for (uint32_t t = 0; t < tris_.size(); ++t) {
        if (!tri_alive_[t]) continue;
        const Tri& f = tris_[t];
        for (int k = 0; k < 3; ++k) {
          // An edge with a free end is regular (two triangles, opposite directions): once as a < b.
          const uint32_t a = f[size_t(k)], b = f[size_t((k + 1) % 3)];
          if (a > b || !may_collapse(a, b) || still_refused(a, b)) continue;
          edges.push_back({a, b, {0, 0, 0}, 0});
        }
      }
      if (edges.empty()) break;
      tbb::parallel_for(tbb::blocked_range<size_t>(0, edges.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
          BatchEdge& e = edges[i];
          e.cost = float(evaluate(e.a, e.b, &e.c));
        }
      });
      sort_by_cost(edges, order, scratch);
      const size_t goal = o_.target_triangles ? (alive_tris_ - o_.target_triangles + 1) / 2 : edges.size();
      const float cost_goal = goal < edges.size() ? 1.5f * edges[uint32_t(order[goal])].cost : kInfF;
      size_t done = 0;
      for (const uint64_t key : order) {
        if (!want_more()) break;
        const BatchEdge& be = edges[uint32_t(key)];
        if (be.cost == kInfF || (done > 0 && be.cost > cost_goal)) break;
        if (pass_locked[be.a] || pass_locked[be.b] || !vertex_alive_[be.a] || !vertex_alive_[be.b]) continue;
        ++st_.evaluated;
        const Candidate e{be.a, be.b, 0, 0, be.c};
        if (try_collapse(e)) {
          ++done;
          pass_locked[be.a] = pass_locked[be.b] = 1;
          touched.push_back(be.a), touched.push_back(be.b);
        } else if (!memory_stop_) {
          refused_at_[edge_key(be.a, be.b)] = clock_;
        }
        if (!report_progress()) return Status(Error::kCancelled, "simplify cancelled");
      }
      for (uint32_t v : touched) pass_locked[v] = 0;
      touched.clear();
      if (done == 0) break;  // every edge was tried and refused
    }
    return Status();
  }

  struct BatchEdge {
    uint32_t a, b;  // a is kept
    Vec3d c;
    float cost;
  };
  static uint64_t edge_key(uint32_t a, uint32_t b) { return (uint64_t(std::min(a, b)) << 32) | std::max(a, b); }
  // Refused, and no collapse has changed the star of either end since.
  bool still_refused(uint32_t a, uint32_t b) const {
    if (refused_at_.empty()) return false;
    const auto it = refused_at_.find(edge_key(a, b));
    return it != refused_at_.end() && star_changed_[a] <= it->second && star_changed_[b] <= it->second;
  }

  // order = edge indices by (cost, index): a stable radix sort on the cost's float bits
  // (non-negative floats order as their bit patterns), 11 bits at a time.
  static void sort_by_cost(const std::vector<BatchEdge>& edges, std::vector<uint64_t>& order,
                           std::vector<uint64_t>& scratch) {
    order.resize(edges.size());
    scratch.resize(edges.size());
    for (size_t i = 0; i < edges.size(); ++i) {
      uint32_t bits;
      std::memcpy(&bits, &edges[i].cost, 4);
      order[i] = (uint64_t(bits) << 32) | uint32_t(i);
    }
    for (int shift = 32; shift < 64; shift += 11) {
      size_t count[2049] = {};
      for (uint64_t k : order) ++count[((k >> shift) & 2047) + 1];
      for (int d = 0; d < 2048; ++d) count[d + 1] += count[d];
      for (uint64_t k : order) scratch[count[(k >> shift) & 2047]++] = k;
      std::swap(order, scratch);
    }
  }

  void queue_all_edges() {
    heap_.clear();
    slots_.clear();
    free_slots_.clear();
    std::fill(refused_.begin(), refused_.end(), 0);
    for (uint32_t v = 0; v < pos_.size(); ++v) {
      if (!vertex_alive_[v]) continue;
      ++version_[v];
    }
    // Collected first, then heapified in linear time.
    std::vector<QueueEntry> entries;
    bulk_ = &entries;
    std::vector<uint32_t> ring;
    for (uint32_t v = 0; v < pos_.size(); ++v)
      if (vertex_alive_[v])
        for (uint32_t w : neighbours(v, ring))
          if (w > v) push_candidate(v, w);
    bulk_ = nullptr;
    heap_.assign(std::move(entries));
  }

  void setup() {
    pos_ = in_.positions;
    tris_ = in_.triangles;
    {
      // Attributes live on corners: each names a vertex of the per-vertex view (one per distinct
      // position and attributes), so that a seam splits attributes, not the geometry.
      Mesh storage;
      const Mesh& split = per_vertex_view(in_, storage);
      cattr_ = split.triangles;
      attr_count_ = split.positions.size();
      uvs_ = split.uvs, normals_ = split.normals, colors_ = split.colors;
    }
    const size_t nv = pos_.size(), nt = tris_.size();
    seams_.assign(nv, 0);
    tri_alive_.assign(nt, 1);
    touched_.assign(nt, 0);
    vertex_alive_.assign(nv, 1);
    locked_.assign(nv, 0);
    version_.assign(nv, 0);
    refused_.assign(nv, 0);
    vtris_.assign(nv, {});
    quadric_.assign(nv, {});
    alive_tris_ = 0;
    std::vector<uint32_t> degree(nv, 0);
    for (uint32_t t = 0; t < nt; ++t) {
      const Tri& f = tris_[t];
      if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) {
        tri_alive_[t] = 0;  // no area by its indices: nothing to map
        continue;
      }
      ++alive_tris_;
      for (uint32_t v : f) ++degree[v];
    }
    // Room for a few collapses into each vertex before its list moves.
    for (uint32_t v = 0; v < nv; ++v)
      if (degree[v]) vtris_[v].reserve(degree[v] + 4);
    for (uint32_t t = 0; t < nt; ++t)
      if (tri_alive_[t])
        for (uint32_t v : tris_[t]) vtris_[v].push_back(t);
    // Each vertex sums its triangles' planes in triangle order (vtris_ is sorted), in parallel.
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, uint32_t(nv), 1024), [&](const tbb::blocked_range<uint32_t>& r) {
      for (uint32_t v = r.begin(); v != r.end(); ++v)
        for (uint32_t t : vtris_[v]) {
          const Tri& f = tris_[t];
          const Vec3d n = cross(sub(pos_[f[1]], pos_[f[0]]), sub(pos_[f[2]], pos_[f[0]]));
          const double l = norm(n);
          if (l > 0) {
            const Vec3d un = axpy({0, 0, 0}, 1 / l, n);
            quadric_[v].add_plane(un, -dot(un, pos_[f[0]]), 0.5 * l);
          }
        }
    });
    for (uint32_t v = 0; v < nv; ++v)
      if (vtris_[v].empty()) vertex_alive_[v] = 0;
    lock_irregular_vertices();
    if (o_.cell) {
      if (track_pieces_) pieces_.assign(nt, {});
      if (bound_) drift_.assign(nt, Drift{}), mapping_bytes_ = nt * sizeof(Drift);
      tri_images_.assign(nt, {});
      image_.resize(nv);
      for (uint32_t v = 0; v < nv; ++v) {
        image_[v] = pos_[v];
        if (!vtris_[v].empty()) tri_images_[vtris_[v][0]].push_back(v);
      }
    }
    star_changed_.assign(nv, 0);
    mark_.assign(nv, 0);
    st_.input_triangles = alive_tris_;
  }

  // Boundaries, non-manifold or inconsistently oriented edges and vertices whose triangles do not
  // form one fan never move; seams (edges whose two triangles differ in material or in the
  // attributes at an end) are counted per vertex.
  void lock_irregular_vertices() {
    // Every triangle at edge (v, w) is in v's fan, so each vertex decides alone (in parallel,
    // each writing only its own flags).
    const bool materials = !in_.triangle_materials.empty();
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, uint32_t(vtris_.size()), 1024),
                      [&](const tbb::blocked_range<uint32_t>& r) {
                        std::vector<uint32_t> next, prev;
                        for (uint32_t v = r.begin(); v != r.end(); ++v) {
                          if (vtris_[v].empty()) continue;
                          const int seams = fan_seams(v, materials, next, prev);
                          locked_[v] = seams < 0;
                          seams_[v] = uint8_t(std::clamp(seams, 0, 255));
                        }
                      });
  }

  // -1 unless each edge at v is regular (exactly two triangles, opposite directions) and v's
  // triangles are one fan; else the number of seams at v.
  int fan_seams(uint32_t v, bool materials, std::vector<uint32_t>& next, std::vector<uint32_t>& prev) const {
    const std::vector<uint32_t>& f = vtris_[v];
    next.clear(), prev.clear();
    for (uint32_t t : f) {
      const Tri& g = tris_[t];
      const int k = g[0] == v ? 0 : g[1] == v ? 1 : 2;
      next.push_back(g[size_t((k + 1) % 3)]);
      prev.push_back(g[size_t((k + 2) % 3)]);
    }
    int seams = 0;
    for (size_t x = 0; x < f.size(); ++x) {
      // Edge v → next[x] of triangle x: no other triangle of the fan may run v → w, exactly one w → v.
      const uint32_t w = next[x];
      size_t forward = 0, backward = 0, partner = 0;
      for (size_t y = 0; y < f.size(); ++y) {
        forward += next[y] == w;
        if (prev[y] == w) ++backward, partner = y;
      }
      if (forward != 1 || backward != 1) return -1;
      // Edge prev[x] → v: its partner is counted from the other side (as next of some triangle)
      // unless no triangle runs v → prev[x].
      size_t out = 0;
      for (size_t y = 0; y < f.size(); ++y) out += next[y] == prev[x];
      if (out != 1) return -1;
      const uint32_t t = f[x], u = f[partner];
      if ((materials && in_.triangle_materials[t] != in_.triangle_materials[u]) || attr_at(t, v) != attr_at(u, v) ||
          attr_at(t, w) != attr_at(u, w))
        ++seams;
    }
    // One fan: walking the successors (the triangle whose previous vertex is this one's next)
    // visits every triangle before coming back.
    size_t at = 0, steps = 0;
    do {
      const size_t from = at;
      at = f.size();
      for (size_t x = 0; x < f.size(); ++x)
        if (prev[x] == next[from]) at = x;
      ++steps;
    } while (at < f.size() && at != 0 && steps <= f.size());
    return at == 0 && steps == f.size() ? seams : -1;
  }

  // The attributes (per-vertex-view vertex) of triangle t's corner at v.
  uint32_t attr_at(uint32_t t, uint32_t v) const {
    const Tri& f = tris_[t];
    return cattr_[t][f[0] == v ? 0 : f[1] == v ? 1 : 2];
  }
  // Fixed vertices stay where they are; a seam vertex with two seams may slide along one onto
  // its neighbour (a half-edge collapse: the seam keeps its other vertices where they were).
  bool fixed(uint32_t v) const { return locked_[v] || seams_[v] > 0; }
  bool slides(uint32_t v) const { return !locked_[v] && seams_[v] == 2; }
  bool may_collapse(uint32_t a, uint32_t b) const { return !fixed(a) || !fixed(b) || slides(a) || slides(b); }
  bool seam_edge(uint32_t a, uint32_t b) const {
    uint32_t t[2];
    size_t n = 0;
    for (uint32_t x : vtris_[a])
      if (std::find(tris_[x].begin(), tris_[x].end(), b) != tris_[x].end()) {
        if (n == 2) return false;
        t[n++] = x;
      }
    if (n != 2) return false;
    const bool materials = !in_.triangle_materials.empty();
    return (materials && in_.triangle_materials[t[0]] != in_.triangle_materials[t[1]]) ||
           attr_at(t[0], a) != attr_at(t[1], a) || attr_at(t[0], b) != attr_at(t[1], b);
  }

  // The cost of collapsing edge (a, b) and the kept vertex's new position c, +inf when the edge
  // may not collapse; swaps a and b so that a is the kept end (the fixed one when there is one).
  double evaluate(uint32_t& a, uint32_t& b, Vec3d* at) const {
    Quadric q = quadric_[a];
    q += quadric_[b];
    if (fixed(a) && fixed(b)) {
      // Both fixed: only a slide along a seam, onto the other end.
      if ((!slides(a) && !slides(b)) || !seam_edge(a, b)) return kInf;
      const double into_a = slides(b) ? q.eval(pos_[a]) : kInf, into_b = slides(a) ? q.eval(pos_[b]) : kInf;
      if (into_b < into_a) std::swap(a, b);
      *at = pos_[a];
      return std::max(std::min(into_a, into_b), 0.0);
    }
    if (fixed(b)) std::swap(a, b);
    Vec3d c = pos_[a];
    double cost = q.eval(c);
    if (!fixed(a)) {
      auto consider = [&](const Vec3d& x) {
        const double k = q.eval(x);
        if (k < cost) cost = k, c = x;
      };
      Vec3d opt;
      if (q.minimiser(&opt)) consider(opt);
      consider(pos_[b]);
      consider(lerp(pos_[a], pos_[b], 0.5));
    }
    *at = c;
    return std::max(cost, 0.0);
  }

  void push_candidate(uint32_t a, uint32_t b) {
    if (!may_collapse(a, b)) return;
    Vec3d c;
    const double cost = evaluate(a, b, &c);
    if (cost == kInf) return;
    uint32_t slot;
    if (!free_slots_.empty()) {
      slot = free_slots_.back();
      free_slots_.pop_back();
      slots_[slot] = {a, b, version_[a], version_[b], c};
    } else {
      slot = uint32_t(slots_.size());
      slots_.push_back({a, b, version_[a], version_[b], c});
    }
    const QueueEntry entry{cost, slot};
    if (bulk_) bulk_->push_back(entry);
    else heap_.push(entry);
  }

  // The vertices sharing a triangle with v, sorted, in n (returned for range loops).
  const std::vector<uint32_t>& neighbours(uint32_t v, std::vector<uint32_t>& n) const {
    n.clear();
    for (uint32_t t : vtris_[v])
      for (uint32_t w : tris_[t])
        if (w != v) n.push_back(w);
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    return n;
  }

  bool link_condition(uint32_t a, uint32_t b, std::vector<uint32_t>& shared) const {
    shared.clear();
    for (uint32_t t : vtris_[a])
      if (std::find(tris_[t].begin(), tris_[t].end(), b) != tris_[t].end()) shared.push_back(t);
    if (shared.size() != 2) return false;
    std::array<uint32_t, 2> opposite{};
    size_t k = 0;
    for (uint32_t t : shared)
      for (uint32_t w : tris_[t])
        if (w != a && w != b && k < 2) opposite[k++] = w;
    if (k != 2 || opposite[0] == opposite[1]) return false;
    // The common neighbours must be exactly the two opposite vertices: a's neighbours are marked,
    // then each of b's that is marked is counted once (its mark moves on).
    const uint32_t mine = next_mark(), counted = next_mark();
    for (uint32_t t : vtris_[a])
      for (uint32_t w : tris_[t])
        if (w != a) mark_[w] = mine;
    size_t common = 0;
    for (uint32_t t : vtris_[b])
      for (uint32_t w : tris_[t])
        if (w != b && mark_[w] == mine) {
          if (w != opposite[0] && w != opposite[1]) return false;
          mark_[w] = counted;
          ++common;
        }
    return common == 2;
  }
  uint32_t next_mark() const {
    if (++mark_clock_ == 0) std::fill(mark_.begin(), mark_.end(), 0), mark_clock_ = 1;
    return mark_clock_;
  }

  // True when the edge collapsed.
  bool try_collapse(const Candidate& e) {
    const uint32_t a = e.a, b = e.b;
    std::vector<uint32_t>& shared = scratch_shared_;
    if (alive_tris_ <= 4 || !link_condition(a, b, shared)) {
      ++st_.refused_topology;
      return false;
    }
    // Each of b's corners takes a's attributes from the shared triangle on its side of any seam
    // (the one whose corner at b has the same attributes); none, or two that disagree: refused.
    const uint32_t from0 = attr_at(shared[0], b), from1 = attr_at(shared[1], b);
    const uint32_t to0 = attr_at(shared[0], a), to1 = attr_at(shared[1], a);
    auto attr_for = [&](uint32_t id) { return id == from0 ? to0 : id == from1 ? to1 : UINT32_MAX; };
    bool attributes_follow = !(from0 == from1 && to0 != to1);
    for (uint32_t t : vtris_[b])
      if (t != shared[0] && t != shared[1] && attr_for(attr_at(t, b)) == UINT32_MAX) attributes_follow = false;
    if (!attributes_follow) {
      ++st_.refused_topology;
      return false;
    }
    // The star: old triangles, and the new ones (b → a, a at c).
    // The two shared triangles are in both fans, the others in one.
    std::vector<uint32_t>& old = scratch_old_;
    std::vector<uint32_t>& kept = scratch_kept_;
    old = vtris_[a];
    kept.clear();
    for (uint32_t t : vtris_[a])
      if (t != shared[0] && t != shared[1]) kept.push_back(t);
    for (uint32_t t : vtris_[b])
      if (t != shared[0] && t != shared[1]) old.push_back(t), kept.push_back(t);
    auto new_corner = [&](uint32_t v) { return (v == a || v == b) ? e.c : pos_[v]; };
    auto new_tri = [&](uint32_t t) {
      Tri f = tris_[t];
      for (uint32_t& v : f)
        if (v == b) v = a;
      return f;
    };
    // Projection onto a plane where the old and the new star are both one-to-one: tried with the
    // old star's area-weighted normal, the new star's, and their sum.
    Vec3d n_old{0, 0, 0}, n_new{0, 0, 0};
    if (o_.cell) {
      for (uint32_t t : old) {
        const Tri& f = tris_[t];
        n_old = add(n_old, cross(sub(pos_[f[1]], pos_[f[0]]), sub(pos_[f[2]], pos_[f[0]])));
      }
      for (uint32_t t : kept) {
        const Tri f = new_tri(t);
        const Vec3d p0 = new_corner(f[0]), p1 = new_corner(f[1]), p2 = new_corner(f[2]);
        n_new = add(n_new, cross(sub(p1, p0), sub(p2, p0)));
      }
    }
    double extent = norm(sub(e.c, pos_[a]));
    for (uint32_t t : old)
      for (uint32_t v : tris_[t]) extent = std::max(extent, norm(sub(pos_[v], pos_[a])));
    const double area_tol = kFoldTolerance * extent * extent;
    Frame fr;
    std::vector<std::array<Vec2d, 3>>& new2 = scratch_new2_;
    new2.resize(kept.size());
    auto one_to_one = [&](Vec3d n) {
      const double nl = norm(n);
      if (!(nl > 0)) return false;
      n = axpy({0, 0, 0}, 1 / nl, n);
      fr.o = pos_[a];
      fr.u = cross(n, std::fabs(n[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0});
      fr.u = axpy({0, 0, 0}, 1 / norm(fr.u), fr.u);
      fr.w = cross(n, fr.u);
      for (uint32_t t : old) {
        const Tri& f = tris_[t];
        if (orient2(fr.to2(pos_[f[0]]), fr.to2(pos_[f[1]]), fr.to2(pos_[f[2]])) < -area_tol) return false;
      }
      for (size_t i = 0; i < kept.size(); ++i) {
        const Tri f = new_tri(kept[i]);
        for (int k = 0; k < 3; ++k) new2[i][size_t(k)] = fr.to2(new_corner(f[size_t(k)]));
        if (!(orient2(new2[i][0], new2[i][1], new2[i][2]) > area_tol)) return false;
      }
      return true;
    };
    // Failing those, a direction seeing every old and new triangle from its front side, found by
    // perceptron steps (Cohen et al. solve the same feasibility problem as a linear program).
    auto perceptron = [&]() {
      std::vector<Vec3d> normals;
      auto unit_normal = [&](const Vec3d& p0, const Vec3d& p1, const Vec3d& p2) {
        const Vec3d c = cross(sub(p1, p0), sub(p2, p0));
        const double l = norm(c);
        if (l > 0) normals.push_back(axpy({0, 0, 0}, 1 / l, c));
      };
      for (uint32_t t : old) unit_normal(pos_[tris_[t][0]], pos_[tris_[t][1]], pos_[tris_[t][2]]);
      for (uint32_t t : kept) {
        const Tri f = new_tri(t);
        unit_normal(new_corner(f[0]), new_corner(f[1]), new_corner(f[2]));
      }
      Vec3d n = add(n_old, n_new);
      const double l = norm(n);
      n = l > 0 ? axpy({0, 0, 0}, 1 / l, n) : normals.front();
      for (int it = 0; it < 64; ++it) {
        const Vec3d* worst = nullptr;
        double worst_dot = 1e-3;
        for (const Vec3d& m : normals)
          if (dot(m, n) < worst_dot) worst_dot = dot(m, n), worst = &m;
        if (!worst) return one_to_one(n);
        n = add(n, axpy({0, 0, 0}, 0.5, *worst));
        n = axpy({0, 0, 0}, 1 / norm(n), n);
      }
      return false;
    };
    if (!o_.cell) {
      // No mapping to keep (qem): only refuse triangles that flip or vanish.
      for (uint32_t t : kept) {
        const Tri& f = tris_[t];
        const Tri g = new_tri(t);
        const Vec3d n0 = cross(sub(pos_[f[1]], pos_[f[0]]), sub(pos_[f[2]], pos_[f[0]]));
        const Vec3d n1 = cross(sub(new_corner(g[1]), new_corner(g[0])), sub(new_corner(g[2]), new_corner(g[0])));
        if (!(dot(n0, n1) > 0) || !(norm(n1) > area_tol)) {
          ++st_.refused_fold;
          return false;
        }
      }
    } else if (!one_to_one(n_old) && !one_to_one(n_new) && !one_to_one(add(n_old, n_new)) && !perceptron()) {
      ++st_.refused_fold;
      return false;
    }
    std::vector<PieceList>& new_pieces = scratch_pieces_;
    if (new_pieces.size() < kept.size()) new_pieces.resize(kept.size());
    std::vector<Drift>& new_drift = scratch_drift_;
    if (bound_ && !bound_star(old, kept, new_tri, new_corner, new2, fr, extent, new_drift)) return false;
    if (track_pieces_) {
      if (!bound_) {
        if (!map_star(old, kept, new_tri, new_corner, new2, fr, extent, new_pieces)) return false;
      } else {
        // Audit: the same pieces, mapped without proofs (their closed forms are computed at the output).
        const double theta = theta_;
        theta_ = 0;
        map_star(old, kept, new_tri, new_corner, new2, fr, extent, new_pieces);
        theta_ = theta;
      }
    }

    if (track_pieces_ && o_.max_mapping_bytes) {
      // The mapping grows with every collapse: stop (the result so far is proven) before it outgrows the limit.
      size_t freed = 0, added = 0;
      for (uint32_t t : old) freed += touched_[t] ? pieces_[t].bytes() : 0;
      for (size_t i = 0; i < kept.size(); ++i)
        added += new_pieces[i].heads.size() * sizeof(PieceHead) + new_pieces[i].corners.size() * sizeof(Corner);
      if (mapping_bytes_ - std::min(mapping_bytes_, freed) + added > o_.max_mapping_bytes) {
        memory_stop_ = true;
        return false;
      }
    }
    // Attributes of the moved vertex: interpolated on the old surface at its projection.
    if (!fixed(a) && o_.cell) interpolate_attributes(a, old, e.c, fr);
    else if (!fixed(a)) interpolate_attributes_nearest(a, old, e.c);
    if (o_.cell) move_images(old, kept, new2, new_tri, new_corner, fr);
    // Commit.
    pos_[a] = e.c;
    for (uint32_t t : shared) {
      tri_alive_[t] = 0;
      --alive_tris_;
      for (uint32_t v : tris_[t]) {
        auto& l = vtris_[v];
        l.erase(std::remove(l.begin(), l.end(), t), l.end());
      }
      if (track_pieces_) {
        mapping_bytes_ -= std::min(mapping_bytes_, pieces_[t].bytes());
        pieces_[t].release();
      }
    }
    for (uint32_t t : vtris_[b]) {
      for (int k = 0; k < 3; ++k)
        if (tris_[t][size_t(k)] == b) tris_[t][size_t(k)] = a, cattr_[t][size_t(k)] = attr_for(cattr_[t][size_t(k)]);
      vtris_[a].push_back(t);
    }
    vtris_[b].clear();
    vertex_alive_[b] = 0;
    quadric_[a] += quadric_[b];
    ++version_[a];
    if (track_pieces_)
      for (size_t i = 0; i < kept.size(); ++i) {
        if (touched_[kept[i]]) mapping_bytes_ -= std::min(mapping_bytes_, pieces_[kept[i]].bytes());
        pieces_[kept[i]].store(new_pieces[i]);
        mapping_bytes_ += pieces_[kept[i]].bytes();
        touched_[kept[i]] = 1;
      }
    if (bound_)
      for (size_t i = 0; i < kept.size(); ++i) drift_[kept[i]] = new_drift[i], touched_[kept[i]] = 1;
    ++st_.collapses;
    if (!greedy_) {
      // Batched: the stars of a and its ring changed (refusals at them are stale now).
      ++clock_;
      for (uint32_t t : vtris_[a])
        for (uint32_t w : tris_[t]) star_changed_[w] = clock_;
      return true;
    }
    const auto& ring = neighbours(a, scratch_ring_);
    // The edges at a have new costs. The other edges of the ring keep theirs (their quadrics and
    // positions did not change) and are rechecked when popped; only those refused before, whose
    // stars just changed, go back into the queue.
    std::vector<uint32_t>& retry = scratch_retry_;
    retry.clear();
    for (uint32_t w : ring)
      if (refused_[w]) refused_[w] = 0, ++version_[w], retry.push_back(w);
    refused_[a] = 0;
    for (uint32_t w : ring) push_candidate(a, w);
    for (uint32_t w : retry)
      for (uint32_t x : neighbours(w, scratch_na_))
        if (x != a) push_candidate(w, x);
    return true;
  }

  // The pieces on triangle t: its own list once touched, else the identity on the input triangle.
  const PieceList& pieces_of(uint32_t t) {
    if (touched_[t]) return pieces_[t];
    identity_.clear();
    PieceHead h;
    h.original = t;
    h.size = 3;
    identity_.heads.push_back(h);
    for (uint32_t v : in_.triangles[t]) identity_.corners.push_back({in_.positions[v], in_.positions[v]});
    return identity_;
  }

  // Is (a, b) an edge of another new triangle of the star than the i-th?
  template <class NewTri>
  static bool inner_edge(const std::vector<uint32_t>& kept, NewTri new_tri, size_t i, uint32_t a, uint32_t b) {
    for (size_t j = 0; j < kept.size(); ++j) {
      if (j == i) continue;
      const Tri g = new_tri(kept[j]);
      const bool has_a = g[0] == a || g[1] == a || g[2] == a, has_b = g[0] == b || g[1] == b || g[2] == b;
      if (has_a && has_b) return true;
    }
    return false;
  }

  // Function bound: each new triangle's displacement bound R (see simplify_drift.h) into out, proven
  // within Θ when there is one; false when refused (as undecided: the bound is not tight).
  template <class NewTri, class NewCorner>
  bool bound_star(const std::vector<uint32_t>& old, const std::vector<uint32_t>& kept, NewTri new_tri,
                  NewCorner new_corner, const std::vector<std::array<Vec2d, 3>>& new2, const Frame& fr, double extent,
                  std::vector<Drift>& out) {
    // The projection's direction: the kernel of (x ↦ (x·u, x·w)).
    Vec3d n = cross(fr.u, fr.w);
    n = scale(n, 1 / norm(n));
    // Overlap in projection is decided with a margin far above the rounding of the 2D corners.
    const double margin = kSideMargin * extent * extent;
    const double box_margin = kPruneMargin * extent;
    old_tris_.clear();
    for (uint32_t t : old) {
      std::array<Vec3d, 3> p;
      std::array<Vec2d, 3> x;
      for (size_t k = 0; k < 3; ++k) p[k] = pos_[tris_[t][k]], x[k] = fr.to2(p[k]);
      old_tris_.push_back({make_lift_tri(p, x, n), drift_[t]});
    }
    out.assign(kept.size(), Drift{});
    for (size_t i = 0; i < kept.size(); ++i) {
      const Tri f = new_tri(kept[i]);
      const std::array<Vec3d, 3> w = {new_corner(f[0]), new_corner(f[1]), new_corner(f[2])};
      const LiftTri lw = make_lift_tri(w, new2[i], n);
      // Each old triangle that may meet it: f(p) − p ∈ ball(c, rho) there, and the lift adds s·n with
      // s in [lo, hi]: ball(c + mid·n, rho + half). The new ball holds all of them.
      cand_.clear();
      for (const StarTri& o : old_tris_) {
        if (!may_overlap(o.t, lw, margin, box_margin)) continue;
        double lo, hi;
        lift_step_range(o.t, lw, n, margin, kDriftSlack * extent, &lo, &hi);
        cand_.push_back({axpy(o.drift.c, 0.5 * (lo + hi), n), o.drift.rho + 0.5 * (hi - lo)});
      }
      Drift d;
      if (!cand_.empty()) {
        for (const Drift& c : cand_) d.c = axpy(d.c, 1.0 / double(cand_.size()), c.c);
        double rho = 0, cmax = 0;
        for (const Drift& c : cand_) rho = std::max(rho, norm(sub(c.c, d.c)) + c.rho), cmax = std::max(cmax, norm(c.c));
        // Rounded up: relative to the sizes involved, far above a few roundings.
        d.rho = rho * (1 + 1e-12) + 1e-12 * cmax;
      }
      out[i] = d;
      if (theta_ > 0) {
        if (!(drift_cert_->error(w, d.bound()) <= theta_)) {
          ++st_.refused_undecided;
          return false;
        }
        ++st_.triangles_bounded;
      }
    }
    return true;
  }

  // Cuts the old star's pieces along the new triangles and proves them; false when refused.
  // Every old piece is projected once; then, triangle by triangle, only the pieces that reach it
  // are clipped (its bounding box, then its inner edges: a piece wholly on the outer side of one
  // gives nothing, a piece on the inner side of all is taken whole, as the clip would), and each
  // new piece is proven as it is made, so that a refused collapse stops at its first unproven piece.
  // The pieces, their order and their proofs are those of clipping every piece against every
  // triangle and proving afterwards (Simplify.StarIndexClipsWhatBruteForceClips).
  template <class NewTri, class NewCorner>
  bool map_star(const std::vector<uint32_t>& old, const std::vector<uint32_t>& kept, NewTri new_tri,
                NewCorner new_corner, const std::vector<std::array<Vec2d, 3>>& new2, const Frame& fr, double extent,
                std::vector<PieceList>& out) {
    // Bounding-box pruning margin (pruning only, the cut itself is exact-consistent), and the margin
    // beyond which a piece is on the outer side of an inner edge even after earlier cuts rounded
    // (sides are ≤ 4·extent² in the frame; the cuts' roundings are ~1e-15 of that).
    const double margin = kPruneMargin * extent, side_margin = kSideMargin * extent * extent;
    std::vector<SrcPiece>& src = scratch_src_;
    std::vector<Vert>& verts = scratch_verts_;
    src.clear(), verts.clear();
    for (uint32_t t : old) {
      const PieceList& l = pieces_of(t);
      size_t c = 0;
      for (const PieceHead& h : l.heads) {
        SrcPiece sp{h.original, uint32_t(verts.size()), h.size, {kInf, kInf}, {-kInf, -kInf}};
        for (size_t j = 0; j < h.size; ++j, ++c) {
          const Corner& cr = l.corners[c];
          const Vec2d x = fr.to2(cr.q);
          verts.push_back({cr.p, x});
          for (int k = 0; k < 2; ++k)
            sp.lo[size_t(k)] = std::min(sp.lo[size_t(k)], x[size_t(k)]),
            sp.hi[size_t(k)] = std::max(sp.hi[size_t(k)], x[size_t(k)]);
        }
        src.push_back(sp);
      }
    }
    std::vector<Vert>& poly = scratch_poly_;
    std::vector<Vert>& next = scratch_next_;
    for (size_t i = 0; i < kept.size(); ++i) {
      out[i].clear();
      const auto& tri = new2[i];
      const Tri f = new_tri(kept[i]);
      // The inner edges (the outline is the old star's too), each with its ends in one order from
      // both sides, so that the two triangles split a piece at bitwise the same points.
      struct Edge {
        Vec2d A, B;
        bool forward;
      };
      Edge edges[3];
      int n_edges = 0;
      for (int k = 0; k < 3; ++k) {
        const uint32_t ia = f[size_t(k)], ib = f[size_t((k + 1) % 3)];
        if (!inner_edge(kept, new_tri, i, ia, ib)) continue;
        const bool forward = ia < ib;
        edges[n_edges++] = {forward ? tri[size_t(k)] : tri[size_t((k + 1) % 3)],
                            forward ? tri[size_t((k + 1) % 3)] : tri[size_t(k)], forward};
      }
      auto side = [](const Edge& e, const Vec2d& x) {
        return e.forward ? orient2(e.A, e.B, x) : -orient2(e.A, e.B, x);
      };
      Vec2d tlo, thi;
      for (int k = 0; k < 2; ++k) {
        tlo[size_t(k)] = std::min({tri[0][size_t(k)], tri[1][size_t(k)], tri[2][size_t(k)]});
        thi[size_t(k)] = std::max({tri[0][size_t(k)], tri[1][size_t(k)], tri[2][size_t(k)]});
      }
      const Vec3d v0 = new_corner(f[0]), v1 = new_corner(f[1]), v2 = new_corner(f[2]);
      const double area = orient2(tri[0], tri[1], tri[2]);
      const bool brute = o_.brute_force_star;
      for (const SrcPiece& sp : src) {
        bool apart = false;
        for (int k = 0; k < 2 && !apart && !brute; ++k)
          apart = sp.hi[size_t(k)] < tlo[size_t(k)] - margin || sp.lo[size_t(k)] > thi[size_t(k)] + margin;
        if (apart) continue;
        const Vert* base = &verts[sp.begin];
        // Wholly outside one inner edge: the first cut keeps nothing (strictly outside), a later one
        // nothing either (outside by more than the earlier cuts' rounding).
        bool outside = false, whole = !brute;
        for (int e = 0; e < n_edges && !outside && !brute; ++e) {
          double lo = kInf, hi = -kInf;
          for (size_t j = 0; j < sp.size; ++j) {
            const double sd = side(edges[e], base[j].x);
            lo = std::min(lo, sd), hi = std::max(hi, sd);
          }
          outside = e == 0 ? hi < 0 : hi < -side_margin;
          whole = whole && lo >= 0;
        }
        if (outside) continue;
        poly.assign(base, base + sp.size);
        if (!whole) {
          // Sutherland–Hodgman against the inner edges.
          for (int e = 0; e < n_edges && poly.size() >= 3; ++e) {
            next.clear();
            for (size_t j = 0; j < poly.size(); ++j) {
              const Vert& P = poly[j];
              const Vert& Q = poly[(j + 1) % poly.size()];
              const double s0 = side(edges[e], P.x), s1 = side(edges[e], Q.x);
              if (s0 >= 0) next.push_back(P);
              if ((s0 > 0 && s1 < 0) || (s0 < 0 && s1 > 0)) {
                // From either side the same s: the values only change sign.
                const double s = s0 / (s0 - s1);
                next.push_back({lerp(P.p, Q.p, s), {P.x[0] + s * (Q.x[0] - P.x[0]), P.x[1] + s * (Q.x[1] - P.x[1])}});
              }
            }
            std::swap(poly, next);
          }
        }
        if (poly.size() < 3) continue;
        double area2 = 0;
        for (size_t j = 0; j < poly.size(); ++j) {
          const Vec2d& P = poly[j].x;
          const Vec2d& Q = poly[(j + 1) % poly.size()].x;
          area2 += P[0] * Q[1] - P[1] * Q[0];
        }
        if (!(area2 > 0)) continue;  // measure zero: its points are on the neighbours' closed pieces
        PieceList& l = out[i];
        const size_t first = l.corners.size();
        for (const Vert& vv : poly) {
          const auto w = barycentric(tri[0], tri[1], tri[2], vv.x, area);
          const Vec3d q = {w[0] * v0[0] + w[1] * v1[0] + w[2] * v2[0], w[0] * v0[1] + w[1] * v1[1] + w[2] * v2[1],
                           w[0] * v0[2] + w[1] * v1[2] + w[2] * v2[2]};
          if (l.corners.size() > first && l.corners.back().p == vv.p) continue;
          l.corners.push_back({vv.p, q});
        }
        if (l.corners.size() - first >= 2 && l.corners[first].p == l.corners.back().p) l.corners.pop_back();
        if (l.corners.size() - first < 3) {
          l.corners.resize(first);
          continue;
        }
        PieceHead h;
        h.original = sp.original;
        h.size = uint32_t(l.corners.size() - first) & 0x7fffffffu;
        if (o_.closest_images && !brute && relax(l.corners.data() + first, h, fr, tri, area, area2, v0, v1, v2)) {
          l.heads.push_back(h);
          continue;
        }
        if (!brute && !prove(l.corners.data() + first, h)) return false;
        l.heads.push_back(h);
      }
    }
    if (o_.brute_force_star)
      for (size_t i = 0; i < kept.size(); ++i) {
        size_t c = 0;
        for (PieceHead& h : out[i].heads) {
          if (!prove(out[i].corners.data() + c, h)) return false;
          c += h.size;
        }
      }
    return true;
  }

  // closest_images: the piece mapped instead by the orthogonal projection of its original points onto
  // the new triangle's plane (affine, so its corners define it), when all of them land inside the
  // triangle and that map is proven; then true, with the images replaced. The successive map drifts
  // along the surface with every collapse, and a drift across the view counts fully.
  // Its image must keep the orientation and a fair share of the star projection's area: later stars
  // drop pieces whose image has no area (true of the star projections, one-to-one, not of this map).
  bool relax(Corner* c, PieceHead& h, const Frame& fr, const std::array<Vec2d, 3>& tri, double area, double star_area2,
             const Vec3d& v0, const Vec3d& v1, const Vec3d& v2) {
    if (!(theta_ > 0)) return false;
    const Vec3d nn = cross(sub(v1, v0), sub(v2, v0));
    const double nl = norm(nn);
    if (!(nl > 0)) return false;
    const Vec3d un = axpy({0, 0, 0}, 1 / nl, nn);
    scratch_p_.clear(), scratch_q_.clear();
    scratch_x_.clear();
    for (size_t j = 0; j < h.size; ++j) {
      const Vec3d& p = c[j].p;
      const Vec2d x = fr.to2(axpy(p, -dot(sub(p, v0), un), un));
      if (!(min_barycentric(tri[0], tri[1], tri[2], x) >= 0)) return false;
      scratch_x_.push_back(x);
      const auto w = barycentric(tri[0], tri[1], tri[2], x, area);
      scratch_p_.push_back(p);
      scratch_q_.push_back({w[0] * v0[0] + w[1] * v1[0] + w[2] * v2[0], w[0] * v0[1] + w[1] * v1[1] + w[2] * v2[1],
                            w[0] * v0[2] + w[1] * v1[2] + w[2] * v2[2]});
    }
    double area2 = 0;
    for (size_t j = 0; j < scratch_x_.size(); ++j) {
      const Vec2d& P = scratch_x_[j];
      const Vec2d& Q = scratch_x_[(j + 1) % scratch_x_.size()];
      area2 += P[0] * Q[1] - P[1] * Q[0];
    }
    if (!(area2 > kRelaxedArea * star_area2)) return false;
    SimplifyStats trial;  // a refusal here is no refusal: the successive map is tried next
    const auto v = certifier_->certify(scratch_p_, scratch_q_, trial);
    if (!v.proven) return false;
    st_.corners_double += trial.corners_double, st_.corners_exact += trial.corners_exact;
    st_.pieces_distance += trial.pieces_distance, st_.pieces_halfspace += trial.pieces_halfspace;
    st_.pieces_subdivided += trial.pieces_subdivided;
    for (size_t j = 0; j < h.size; ++j) c[j].q = scratch_q_[j];
    h.bound = v.bound;
    h.loose = v.loose ? 1 : 0;
    ++st_.pieces_relaxed;
    return true;
  }

  // Proves one new piece (its bound into h); false when the collapse is refused. Without Θ nothing
  // is decided: the bound is computed at the output, for the final pieces only.
  bool prove(const Corner* c, PieceHead& h) {
    if (!(theta_ > 0)) {
      h.bound = kInf, h.loose = 1;
      return true;
    }
    scratch_p_.clear();
    scratch_q_.clear();
    for (size_t j = 0; j < h.size; ++j) scratch_p_.push_back(c[j].p), scratch_q_.push_back(c[j].q);
    const auto v = certifier_->certify(scratch_p_, scratch_q_, st_, !o_.brute_force_star);
    if (!v.proven) {
      if (v.invalid) ++st_.refused_error;
      else ++st_.refused_undecided;
      return false;
    }
    h.bound = v.bound;
    h.loose = v.loose ? 1 : 0;
    return true;
  }

  template <class NewTri, class NewCorner>
  void move_images(const std::vector<uint32_t>& old, const std::vector<uint32_t>& kept,
                   const std::vector<std::array<Vec2d, 3>>& new2, NewTri new_tri, NewCorner new_corner,
                   const Frame& fr) {
    std::vector<uint32_t> moving;
    for (uint32_t t : old) {
      moving.insert(moving.end(), tri_images_[t].begin(), tri_images_[t].end());
      tri_images_[t].clear();
    }
    for (uint32_t v : moving) {
      const Vec2d x = fr.to2(image_[v]);
      size_t best = 0;
      double best_l = -kInf;
      for (size_t i = 0; i < kept.size(); ++i) {
        const double l = min_barycentric(new2[i][0], new2[i][1], new2[i][2], x);
        if (l > best_l) best_l = l, best = i;
      }
      const auto l = barycentric(new2[best][0], new2[best][1], new2[best][2], x);
      const Tri f = new_tri(kept[best]);
      Vec3d q{0, 0, 0};
      for (int k = 0; k < 3; ++k) q = axpy(q, l[size_t(k)], new_corner(f[size_t(k)]));
      image_[v] = q;
      tri_images_[kept[best]].push_back(v);
    }
  }

  // a is free (no seam at it): all its corners share one set of attributes.
  void interpolate_attributes(uint32_t a, const std::vector<uint32_t>& old, const Vec3d& c, const Frame& fr) {
    if (uvs_.empty() && normals_.empty() && colors_.empty()) return;
    const uint32_t id = attr_at(vtris_[a][0], a);
    const Vec2d x = fr.to2(c);
    uint32_t best = old[0];
    double best_l = -kInf;
    for (uint32_t t : old) {
      const Tri& f = tris_[t];
      const Vec2d a2 = fr.to2(pos_[f[0]]), b2 = fr.to2(pos_[f[1]]), c2 = fr.to2(pos_[f[2]]);
      if (!(orient2(a2, b2, c2) > 0)) continue;
      const double l = min_barycentric(a2, b2, c2, x);
      if (l > best_l) best_l = l, best = t;
    }
    const Tri& f = tris_[best];
    const Tri& g = cattr_[best];
    const auto l = barycentric(fr.to2(pos_[f[0]]), fr.to2(pos_[f[1]]), fr.to2(pos_[f[2]]), x);
    if (!uvs_.empty()) {
      Vec2d u{0, 0};
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 2; ++j) u[size_t(j)] += l[size_t(k)] * uvs_[g[size_t(k)]][size_t(j)];
      uvs_[id] = u;
    }
    if (!normals_.empty()) {
      Vec3d nn{0, 0, 0};
      for (int k = 0; k < 3; ++k) nn = axpy(nn, l[size_t(k)], normals_[g[size_t(k)]]);
      const double len = norm(nn);
      if (len > 0) normals_[id] = axpy({0, 0, 0}, 1 / len, nn);
    }
    if (!colors_.empty()) {
      Vec4f col{0, 0, 0, 0};
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 4; ++j) col[size_t(j)] += float(l[size_t(k)]) * colors_[g[size_t(k)]][size_t(j)];
      colors_[id] = col;
    }
  }

  // qem has no projection frame: the attributes of the old star's corner nearest to c.
  void interpolate_attributes_nearest(uint32_t a, const std::vector<uint32_t>& old, const Vec3d& c) {
    if (uvs_.empty() && normals_.empty() && colors_.empty()) return;
    const uint32_t id = attr_at(vtris_[a][0], a);
    uint32_t best = id;
    double best_d = kInf;
    for (uint32_t t : old)
      for (int k = 0; k < 3; ++k) {
        const double d = norm(sub(pos_[tris_[t][size_t(k)]], c));
        if (d < best_d) best_d = d, best = cattr_[t][size_t(k)];
      }
    if (!uvs_.empty()) uvs_[id] = uvs_[best];
    if (!normals_.empty()) normals_[id] = normals_[best];
    if (!colors_.empty()) colors_[id] = colors_[best];
  }

  SimplifyResult output() {
    SimplifyResult r;
    Mesh& m = r.mesh;
    m.materials = in_.materials;
    m.material_library = in_.material_library;
    std::vector<uint32_t> tri_remap(tris_.size(), UINT32_MAX);
    if (in_.has_corner_attributes()) {
      // As the input: positions shared by index, the attributes it had per corner per corner
      // again (a closed mesh stays closed by index), the others per vertex.
      const bool cuv = !in_.corner_uvs.empty(), cn = !in_.corner_normals.empty();
      std::vector<uint32_t> remap(pos_.size(), UINT32_MAX);
      for (uint32_t t = 0; t < tris_.size(); ++t) {
        if (!tri_alive_[t]) continue;
        Tri f = tris_[t];
        for (int k = 0; k < 3; ++k) {
          const uint32_t id = cattr_[t][size_t(k)];
          uint32_t& v = f[size_t(k)];
          if (remap[v] == UINT32_MAX) {
            remap[v] = uint32_t(m.positions.size());
            m.positions.push_back(pos_[v]);
            if (!uvs_.empty() && !cuv) m.uvs.push_back(uvs_[id]);
            if (!normals_.empty() && !cn) m.normals.push_back(normals_[id]);
            if (!colors_.empty()) m.colors.push_back(colors_[id]);
          }
          v = remap[v];
          if (cuv) m.corner_uvs.push_back(uvs_[id]);
          if (cn) m.corner_normals.push_back(normals_[id]);
        }
        tri_remap[t] = uint32_t(m.triangles.size());
        m.triangles.push_back(f);
        if (!in_.triangle_materials.empty()) m.triangle_materials.push_back(in_.triangle_materials[t]);
      }
    } else {
      // One output vertex per set of attributes in use (per position when there are none).
      std::vector<uint32_t> remap(attr_count_, UINT32_MAX);
      for (uint32_t t = 0; t < tris_.size(); ++t) {
        if (!tri_alive_[t]) continue;
        Tri f = cattr_[t];
        for (int k = 0; k < 3; ++k) {
          uint32_t& v = f[size_t(k)];
          if (remap[v] == UINT32_MAX) {
            remap[v] = uint32_t(m.positions.size());
            m.positions.push_back(pos_[tris_[t][size_t(k)]]);
            if (!uvs_.empty()) m.uvs.push_back(uvs_[v]);
            if (!normals_.empty()) m.normals.push_back(normals_[v]);
            if (!colors_.empty()) m.colors.push_back(colors_[v]);
          }
          v = remap[v];
        }
        tri_remap[t] = uint32_t(m.triangles.size());
        m.triangles.push_back(f);
        if (!in_.triangle_materials.empty()) m.triangle_materials.push_back(in_.triangle_materials[t]);
      }
    }
    st_.output_triangles = m.triangles.size();
    if (bound_) {
      // Function bound: the proven error is the largest triangle bound.
      double proven = 0;
      r.triangle_drift.assign(m.triangles.size(), 0.0);
      for (uint32_t t = 0; t < tris_.size(); ++t) {
        if (!tri_alive_[t]) continue;
        const std::array<Vec3d, 3> w = {pos_[tris_[t][0]], pos_[tris_[t][1]], pos_[tris_[t][2]]};
        proven = std::max(proven, drift_cert_->error(w, drift_[t].bound()));
        r.triangle_drift[tri_remap[t]] = drift_[t].bound();
      }
      st_.proven_error = proven;
      r.vertex_images = image_;
    }
    if (track_pieces_) {
      // The bounds left to the output (no Θ, or the distance shortcut): the final pieces' closed forms,
      // on threads (each triangle's own; the maximum below does not depend on the order).
      tbb::parallel_for(tbb::blocked_range<uint32_t>(0, uint32_t(tris_.size()), 256),
                        [&](const tbb::blocked_range<uint32_t>& range) {
                          SimplifyStats unused;
                          std::vector<Vec3d> p, q;
                          for (uint32_t t = range.begin(); t != range.end(); ++t) {
                            if (!tri_alive_[t] || !touched_[t]) continue;
                            PieceList& l = pieces_[t];
                            size_t c = 0;
                            for (PieceHead& h : l.heads) {
                              if (h.loose) {
                                p.clear(), q.clear();
                                for (size_t j = 0; j < h.size; ++j)
                                  p.push_back(l.corners[c + j].p), q.push_back(l.corners[c + j].q);
                                h.bound = std::min(h.bound, certifier_->tight_bound(p, q, unused));
                                h.loose = 0;
                              }
                              c += h.size;
                            }
                          }
                        });
      double proven = 0;
      size_t count = 0;
      for (uint32_t t = 0; t < tris_.size(); ++t) {
        if (!tri_alive_[t]) continue;
        const PieceList& l = pieces_of(t);
        size_t c = 0;
        for (const PieceHead& h : l.heads) {
          proven = std::max(proven, h.bound);
          ++count;
          if (o_.keep_pieces) {
            MappedPiece mp;
            mp.original_triangle = h.original;
            mp.triangle = tri_remap[t];
            for (size_t j = 0; j < h.size; ++j)
              mp.points.push_back(l.corners[c + j].p), mp.images.push_back(l.corners[c + j].q);
            r.pieces.push_back(std::move(mp));
          }
          c += h.size;
        }
      }
      st_.pieces = count;
      if (!bound_) st_.proven_error = proven;
      r.vertex_images = image_;
      if (o_.closest_images) {
        // The pieces' maps are no longer the star projections the vertex images follow: each input
        // vertex takes the image of a final piece corner at it (proven with that piece).
        for (uint32_t t = 0; t < tris_.size(); ++t) {
          if (!tri_alive_[t] || !touched_[t]) continue;
          const PieceList& l = pieces_[t];
          size_t c = 0;
          for (const PieceHead& h : l.heads) {
            for (size_t j = 0; j < h.size; ++j)
              for (uint32_t v : in_.triangles[h.original])
                if (l.corners[c + j].p == in_.positions[v]) r.vertex_images[v] = l.corners[c + j].q;
            c += h.size;
          }
        }
      }
    }
    return r;
  }

  const Mesh& in_;
  const CollapseOptions& o_;
  SimplifyStats& st_;
  std::optional<PieceCertifier> certifier_;
  double theta_ = 0;          // this pass's bound
  size_t mapping_bytes_ = 0;  // pieces_ in memory
  bool memory_stop_ = false;
  bool greedy_ = false;  // this pass's order
  size_t start_ = 0, since_report_ = 0;
  // Batched order: when each vertex's star last changed (collapse clock), and when each refused edge was refused.
  uint32_t clock_ = 0;
  std::vector<uint32_t> star_changed_;
  std::unordered_map<uint64_t, uint32_t> refused_at_;
  std::vector<Vec3d> pos_;
  std::vector<Tri> tris_;
  std::vector<char> tri_alive_, touched_, vertex_alive_, locked_;
  std::vector<uint8_t> seams_;  // seams at each vertex (clamped at 255)
  std::vector<Tri> cattr_;      // per corner: its vertex of the per-vertex view (attributes)
  size_t attr_count_ = 0;
  std::vector<uint32_t> version_;
  std::vector<char> refused_;  // vertices with an edge refused since their star last changed
  std::vector<std::vector<uint32_t>> vtris_;
  std::vector<Quadric> quadric_;
  QuadHeap<QueueEntry> heap_;
  std::vector<Candidate> slots_;
  mutable std::vector<uint32_t> scratch_na_;  // retries
  mutable std::vector<uint32_t> mark_;        // link_condition
  mutable uint32_t mark_clock_ = 0;
  std::vector<std::array<Vec2d, 3>> scratch_new2_;  // the new star in its projection
  std::vector<uint32_t> scratch_ring_, scratch_retry_, scratch_shared_, scratch_old_, scratch_kept_;
  std::vector<uint32_t> free_slots_;
  std::vector<QueueEntry>* bulk_ = nullptr;  // where queue_all_edges collects the first entries
  size_t alive_tris_ = 0;
  const bool bound_;         // function bound: drift_ instead of the pieces
  const bool track_pieces_;  // pieces_ kept (function pieces, or bound with audit_pieces)
  std::optional<DriftCertifier> drift_cert_;
  std::vector<Drift> drift_, scratch_drift_, cand_;  // function bound: per triangle, the new star's, scratch
  std::vector<StarTri> old_tris_;                    // scratch of bound_star
  std::vector<PieceList> pieces_;
  PieceList identity_;                     // scratch of pieces_of
  std::vector<PieceList> scratch_pieces_;  // the new star's pieces, before they are kept
  std::vector<SrcPiece> scratch_src_;      // scratch of map_star
  std::vector<Vert> scratch_verts_, scratch_poly_, scratch_next_;
  std::vector<Vec3d> scratch_p_, scratch_q_;       // scratch of the certification
  std::vector<Vec2d> scratch_x_;                   // scratch of relax
  std::vector<std::vector<uint32_t>> tri_images_;  // input vertices whose image lies on the triangle
  std::vector<Vec3d> image_;
  std::vector<Vec2d> uvs_;
  std::vector<Vec3d> normals_;
  std::vector<Vec4f> colors_;
};

}  // namespace

Result<SimplifyResult> collapse_simplify(const Mesh& mesh, const CollapseOptions& options, SimplifyStats& stats) {
  Collapser c(mesh, options, stats);
  return c.run();
}

}  // namespace geom::detail
