// Accuracy study of the penumbra regions on stiff and extreme cases (issue
// 4): the double-precision exact bound against a 256-bit MPFR evaluation by
// a different construction (the projected ellipses as conic sections of the
// tangent cone, from the plane-restricted quadratic form; the projections of
// polygon lights by ray-plane intersection). The error is the Hausdorff
// distance of the two convex regions, max over 1440 directions of the
// difference of their support functions, relative to the region's diameter.
// Prints the markdown table of docs/ACCURACY.md.
//
//   penumbra_accuracy [samples_per_case]   (default 200)
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "geom/mpfr.h"
#include "geom/penumbra.h"
#include "geom/vec.h"

namespace {

using geom::Mp;
using geom::Vec2d;
using geom::Vec3d;
using Mp3 = std::array<Mp, 3>;
constexpr int kDirs = 1440;

Mp3 mp3(const Vec3d& v) { return {Mp(v[0]), Mp(v[1]), Mp(v[2])}; }
Mp3 msub(const Mp3& a, const Mp3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Mp mdot(const Mp3& a, const Mp3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

struct Case {
  std::array<Vec3d, 3> tri;
  geom::Light light;
  geom::ReceiverPlane recv;
};

// MPFR support function of the region, sampled at kDirs directions.
std::vector<Mp> mp_support(const Case& c, const geom::PlaneFrame& f) {
  const Mp3 o = mp3(f.origin), u = mp3(f.u), v = mp3(f.v), n = mp3(f.normal);
  std::vector<std::array<Mp, 2>> pts;  // polygon light projections
  struct El {
    Mp cx, cy, i11, i12, i22;
  };  // center, inverse form matrix
  std::vector<El> els;
  if (const auto* pl = std::get_if<geom::PolygonLight>(&c.light)) {
    for (const Vec3d& l : pl->vertices)
      for (const Vec3d& p : c.tri) {
        const Mp3 L = mp3(l), P = mp3(p);
        const Mp hl = mdot(msub(L, o), n), hp = mdot(msub(P, o), n);
        const Mp t = hl / (hl - hp);  // X = L + t (P - L)
        const Mp3 d = msub(P, L);
        const Mp3 X = {L[0] + t * d[0] - o[0], L[1] + t * d[1] - o[1], L[2] + t * d[2] - o[2]};
        pts.push_back({mdot(X, u), mdot(X, v)});
      }
  } else {
    const auto& s = std::get<geom::SphereLight>(c.light);
    const Mp3 C = mp3(s.center);
    const Mp r(s.radius);
    for (const Vec3d& p : c.tri) {
      const Mp3 M = mp3(p);
      const Mp3 D = msub(M, C);
      const Mp d2 = mdot(D, D);
      const Mp dl = sqrt(d2);
      const Mp3 a = {D[0] / dl, D[1] / dl, D[2] / dl};
      const Mp k = (d2 - r * r) / d2;  // cos^2 beta
      const Mp3 q = msub(o, M);
      const Mp qa = mdot(q, a), ua = mdot(u, a), va = mdot(v, a), qu = mdot(q, u), qv = mdot(q, v);
      // (qa + x ua + y va)^2 - k (|q|^2 + 2 x qu + 2 y qv + x^2 + y^2) = 0.
      const Mp q11 = ua * ua - k, q12 = ua * va, q22 = va * va - k;
      const Mp b1 = qa * ua - k * qu, b2 = qa * va - k * qv;
      const Mp c0 = qa * qa - k * mdot(q, q);
      const Mp det = q11 * q22 - q12 * q12;
      const Mp cx = -(q22 * b1 - q12 * b2) / det, cy = -(q11 * b2 - q12 * b1) / det;
      const Mp fc = c0 + b1 * cx + b2 * cy;
      // Ellipse (x-c)^T (-Q / fc) (x-c) <= 1; its support needs fc (-Q)^-1.
      const Mp s11 = fc * (-q22) / det, s12 = fc * q12 / det, s22 = fc * (-q11) / det;
      els.push_back({cx, cy, s11, s12, s22});
    }
  }
  std::vector<Mp> h(kDirs);
  for (int k = 0; k < kDirs; ++k) {
    const Mp th = Mp(2) * Mp(geom::kPi) * Mp(k) / Mp(kDirs);
    const Mp cx = cos(th), sy = sin(th);
    bool first = true;
    Mp best;
    for (const auto& p : pts) {
      const Mp val = p[0] * cx + p[1] * sy;
      if (first || val > best) best = val, first = false;
    }
    for (const El& e : els) {
      const Mp val = e.cx * cx + e.cy * sy + sqrt(e.i11 * cx * cx + Mp(2) * e.i12 * cx * sy + e.i22 * sy * sy);
      if (first || val > best) best = val, first = false;
    }
    h[k] = best;
  }
  return h;
}

// The library region's support function (long double from its output).
long double lib_support(const geom::PenumbraRegion& r, double th) {
  const long double ux = std::cos((long double)th), uy = std::sin((long double)th);
  long double best = -1e300L;
  const auto& pts = r.ellipses.empty() ? r.polygon2 : r.inner;
  for (const Vec2d& p : pts) best = std::max(best, p[0] * ux + p[1] * uy);
  for (const geom::Ellipse2& e : r.ellipses)
    best = std::max(best, e.center[0] * ux + e.center[1] * uy +
                              std::hypot(e.axis1[0] * ux + e.axis1[1] * uy, e.axis2[0] * ux + e.axis2[1] * uy));
  return best;
}

struct Row {
  std::string name;
  int samples = 0, skipped = 0;
  double worst = 0, sum = 0;
};

Row run(const std::string& name, int n, const std::function<Case(std::mt19937_64&)>& gen) {
  Row row;
  row.name = name;
  for (int i = 0; i < n; ++i) {
    std::mt19937_64 rng(1000 + i);
    const Case c = gen(rng);
    geom::Mesh m;
    m.positions = {c.tri[0], c.tri[1], c.tri[2]};
    m.triangles = {{0, 1, 2}};
    auto res = geom::compute_penumbra(m, c.light, c.recv);
    if (!res || res->regions.empty() || res->regions[0].unbounded) {
      ++row.skipped;
      continue;
    }
    const auto& r = res->regions[0];
    const std::vector<Mp> h = mp_support(c, res->frame);
    double diam = 0, err = 0;
    for (int k = 0; k < kDirs / 2; ++k) diam = std::max(diam, (h[k] + h[k + kDirs / 2]).to_double());
    for (int k = 0; k < kDirs; ++k) {
      const double th = 2 * geom::kPi * k / kDirs;
      const Mp diff = Mp(double(lib_support(r, th))) - h[k];
      err = std::max(err, std::abs(diff.to_double()));
    }
    const double rel = diam > 0 ? err / diam : err;
    row.worst = std::max(row.worst, rel);
    row.sum += rel;
    ++row.samples;
  }
  return row;
}

double U(std::mt19937_64& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

std::array<Vec3d, 3> random_tri(std::mt19937_64& rng, double s, const Vec3d& off) {
  std::array<Vec3d, 3> t;
  for (auto& p : t) p = {off[0] + s * U(rng, -1, 1), off[1] + s * U(rng, -1, 1), off[2] + 4 + U(rng, -1, 1)};
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 200;
  std::vector<Row> rows;
  const Vec3d z0{0, 0, 0};
  auto sphere = [](const Vec3d& c, double r) { return geom::Light(geom::SphereLight{c, r}); };
  auto square = [](const Vec3d& c, double s) {
    return geom::Light(geom::rect_light({c[0] - s / 2, c[1] - s / 2, c[2]}, {s, 0, 0}, {0, s, 0}));
  };
  for (int lk = 0; lk < 2; ++lk) {
    const char* ln = lk == 0 ? "sphere" : "square";
    auto light = [&](const Vec3d& c, double size) { return lk == 0 ? sphere(c, size) : square(c, 2 * size); };
    auto name = [&](const std::string& s) { return std::string(ln) + ": " + s; };
    rows.push_back(run(name("baseline"), n, [&](std::mt19937_64& g) {
      return Case{random_tri(g, 1.5, z0), light({0, 0, 9}, 1), {{0, 0, 0}, {U(g, -.3, .3), U(g, -.3, .3), 1}}};
    }));
    if (lk == 0)
      for (double gap : {1e-3, 1e-6, 1e-9}) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "d -> 1+ (vertex %.0e r below the sphere)", gap);
        rows.push_back(run(name(buf), n, [&, gap](std::mt19937_64& g) {
          Case c{random_tri(g, 1.5, z0), light({0, 0, 9}, 1), {{0, 0, 0}, {0, 0, 1}}};
          c.tri[0] = {U(g, -1e-3, 1e-3), U(g, -1e-3, 1e-3), 8 - gap};
          return c;
        }));
      }
    rows.push_back(run(name("triangle's plane through the light's center"), n, [&](std::mt19937_64& g) {
      const double a = U(g, 0, geom::kPi);
      const Vec3d d{std::cos(a), std::sin(a), 0};
      std::array<Vec3d, 3> t;
      for (auto& p : t) {
        const double s = U(g, -2, 2), z = U(g, 2, 6);
        p = {d[0] * s, d[1] * s, z};
      }
      return Case{t, light({0, 0, 9}, 1), {{0, 0, 0}, {0, 0, 1}}};
    }));
    for (double deg : {80.0, 89.0, 89.9}) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "receiver at %.1f deg (grazing)", deg);
      rows.push_back(run(name(buf), n, [&, deg](std::mt19937_64& g) {
        // Light straight above the triangle, receiver tilted by deg about x:
        // the geometry is squeezed along the receiver's normal by cos(deg)
        // so that the region stays bounded; the rays meet the receiver at
        // 90 - deg degrees and the regions stretch by 1 / cos(deg).
        const double a = deg * geom::kPi / 180, ca = std::cos(a);
        std::array<Vec3d, 3> t;
        for (auto& p : t) p = {1.5 * U(g, -1, 1), 1.5 * ca * U(g, -1, 1), 4 + U(g, -1, 1)};
        return Case{t, light({0, 0, 9}, 0.5 * ca), {{0, 0, 0}, {0, std::sin(a), ca}}};
      }));
    }
    rows.push_back(run(name("light size 1e-9"), n, [&](std::mt19937_64& g) {
      return Case{random_tri(g, 1.5, z0), light({0, 0, 9}, 1e-9), {{0, 0, 0}, {0, 0, 1}}};
    }));
    rows.push_back(run(name("light size 1e9"), n, [&](std::mt19937_64& g) {
      return Case{random_tri(g, 1.5, z0), light({0, 0, 1e9 + 10}, 1e9), {{0, 0, 0}, {0, 0, 1}}};
    }));
    rows.push_back(run(name("segment triangle (collinear)"), n, [&](std::mt19937_64& g) {
      Case c{random_tri(g, 1.5, z0), light({0, 0, 9}, 1), {{0, 0, 0}, {0, 0, 1}}};
      for (int k = 0; k < 3; ++k) c.tri[2][k] = 0.5 * (c.tri[0][k] + c.tri[1][k]);
      return c;
    }));
    rows.push_back(run(name("point triangle"), n, [&](std::mt19937_64& g) {
      Case c{random_tri(g, 1.5, z0), light({0, 0, 9}, 1), {{0, 0, 0}, {0, 0, 1}}};
      c.tri[1] = c.tri[2] = c.tri[0];
      return c;
    }));
    rows.push_back(run(name("offset 1e7"), n, [&](std::mt19937_64& g) {
      const Vec3d off{1e7, -1e7, 1e7};
      return Case{
          random_tri(g, 1.5, off), light({off[0], off[1], off[2] + 9}, 1), {off, {U(g, -.3, .3), U(g, -.3, .3), 1}}};
    }));
  }
  std::printf("| case | samples | unbounded / skipped | worst rel. error | mean rel. error |\n");
  std::printf("| --- | --- | --- | --- | --- |\n");
  for (const Row& r : rows)
    std::printf("| %s | %d | %d | %.2e | %.2e |\n", r.name.c_str(), r.samples, r.skipped, r.worst,
                r.samples ? r.sum / r.samples : 0.0);
  return 0;
}
