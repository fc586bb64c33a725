// WindingTree: fast generalized winding numbers by a dipole expansion over a
// median-split tree of the triangles.
// Based on: Barill et al. 2018, "Fast winding numbers for soups and clouds"
// (first-order term only); Jacobson et al. 2013 (the winding number itself).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "geom/vec.h"
#include "geom/winding.h"

namespace geom {
namespace {

constexpr uint32_t kLeafSize = 8;

// Signed solid angle of triangle (a, b, c) seen from the origin, over 4π.
double solid_angle_fraction(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double la = norm(a), lb = norm(b), lc = norm(c);
  const double num = dot(a, cross(b, c));
  const double den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
  return std::atan2(num, den) / (2 * std::numbers::pi);
}

}  // namespace

WindingTree::WindingTree(std::span<const Vec3d> points, std::span<const Tri> triangles, double beta) : beta_(beta) {
  order_.resize(triangles.size());
  std::vector<Vec3d> centroids(triangles.size());
  for (uint32_t t = 0; t < triangles.size(); ++t) {
    order_[t] = t;
    const Vec3d &a = points[triangles[t][0]], &b = points[triangles[t][1]], &c = points[triangles[t][2]];
    centroids[t] = {(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
  }
  // In input order while the tree is built, then in tree order (leaves read
  // their triangles contiguously).
  tri_points_.resize(3 * triangles.size());
  for (uint32_t t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) tri_points_[3 * t + k] = points[triangles[t][size_t(k)]];
  nodes_.reserve(2 * triangles.size() / kLeafSize + 2);
  if (triangles.empty()) return;
  build(0, uint32_t(triangles.size()), centroids);
  std::vector<Vec3d> ordered(tri_points_.size());
  for (uint32_t i = 0; i < order_.size(); ++i)
    for (int k = 0; k < 3; ++k) ordered[3 * i + k] = tri_points_[3 * order_[i] + k];
  tri_points_ = std::move(ordered);
}

int32_t WindingTree::build(uint32_t first, uint32_t count, std::vector<Vec3d>& centroids) {
  const int32_t id = int32_t(nodes_.size());
  nodes_.emplace_back();
  if (count > kLeafSize) {
    Vec3d lo = centroids[order_[first]], hi = lo;
    for (uint32_t i = first; i < first + count; ++i)
      for (int d = 0; d < 3; ++d)
        lo[d] = std::min(lo[d], centroids[order_[i]][d]), hi[d] = std::max(hi[d], centroids[order_[i]][d]);
    int axis = 0;
    for (int d = 1; d < 3; ++d)
      if (hi[d] - lo[d] > hi[axis] - lo[axis]) axis = d;
    const uint32_t half = count / 2;
    // Ties broken by index: the same tree on every run.
    std::nth_element(order_.begin() + first, order_.begin() + first + half, order_.begin() + first + count,
                     [&](uint32_t a, uint32_t b) {
                       return centroids[a][axis] < centroids[b][axis] ||
                              (centroids[a][axis] == centroids[b][axis] && a < b);
                     });
    const int32_t l = build(first, half, centroids);
    const int32_t r = build(first + half, count - half, centroids);
    nodes_[size_t(id)].left = l, nodes_[size_t(id)].right = r;
  }
  // Area-weighted centroid and radius over the node's own triangles (exact
  // radius; O(T log T) in all).
  Node& n = nodes_[size_t(id)];
  n.first = first, n.count = count;
  double area = 0;
  Vec3d c{0, 0, 0}, N{0, 0, 0};
  for (uint32_t i = first; i < first + count; ++i) {
    const uint32_t t = order_[i];
    const Vec3d &p = tri_points_[3 * t], &q = tri_points_[3 * t + 1], &s = tri_points_[3 * t + 2];
    const Vec3d av = cross(sub(q, p), sub(s, p));
    const double a = 0.5 * norm(av);
    for (int d = 0; d < 3; ++d) N[d] += 0.5 * av[d], c[d] += a * centroids[t][d];
    area += a;
  }
  if (area > 0)
    for (int d = 0; d < 3; ++d) c[d] /= area;
  else c = centroids[order_[first]];
  double r = 0;
  for (uint32_t i = first; i < first + count; ++i)
    for (int k = 0; k < 3; ++k) r = std::max(r, norm(sub(tri_points_[3 * order_[i] + k], c)));
  n.centre = c, n.area_vector = N, n.radius = r;
  return id;
}

double WindingTree::at(const Vec3d& q) const {
  if (nodes_.empty()) return 0;
  double w = 0;
  int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[size_t(stack[--top])];
    const Vec3d d = sub(n.centre, q);
    const double dist = norm(d);
    if (dist > beta_ * n.radius) {
      w += dot(n.area_vector, d) / (4 * std::numbers::pi * dist * dist * dist);
    } else if (n.left < 0 || top + 2 > 128) {
      for (uint32_t i = n.first; i < n.first + n.count; ++i)
        w += solid_angle_fraction(sub(tri_points_[3 * i], q), sub(tri_points_[3 * i + 1], q),
                                  sub(tri_points_[3 * i + 2], q));
    } else {
      stack[top++] = n.right;
      stack[top++] = n.left;
    }
  }
  return w;
}

void WindingTree::at_pair(const Vec3d& a, const Vec3d& b, double* wa, double* wb) const {
  *wa = *wb = 0;
  if (nodes_.empty()) return;
  const Vec3d* q[2] = {&a, &b};
  double w[2] = {0, 0};
  // Entries (node, which points need it: bit 0 a, bit 1 b). The depth-first pre-order, left child
  // first, restricted to one point's bits is at()'s order for that point, so each sum adds the same
  // terms in the same order.
  struct Entry {
    int32_t node;
    int mask;
  };
  Entry stack[128];
  int top = 0;
  stack[top++] = {0, 3};
  while (top > 0) {
    const Entry e = stack[--top];
    const Node& n = nodes_[size_t(e.node)];
    int descend = 0;
    for (int k = 0; k < 2; ++k) {
      if (!(e.mask >> k & 1)) continue;
      const Vec3d d = sub(n.centre, *q[k]);
      const double dist = norm(d);
      if (dist > beta_ * n.radius) {
        w[k] += dot(n.area_vector, d) / (4 * std::numbers::pi * dist * dist * dist);
      } else if (n.left < 0) {
        for (uint32_t i = n.first; i < n.first + n.count; ++i)
          w[k] += solid_angle_fraction(sub(tri_points_[3 * i], *q[k]), sub(tri_points_[3 * i + 1], *q[k]),
                                       sub(tri_points_[3 * i + 2], *q[k]));
      } else {
        descend |= 1 << k;
      }
    }
    if (descend == 0) continue;
    if (top + 2 > 128) {  // deeper than at() itself goes without its exact fallback: walk each point alone
      *wa = at(a), *wb = at(b);
      return;
    }
    stack[top++] = {n.right, descend};
    stack[top++] = {n.left, descend};
  }
  *wa = w[0], *wb = w[1];
}

}  // namespace geom
