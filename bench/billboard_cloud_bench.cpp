// Billboard clouds (issue 16): planes and time of the view-dependent method
// on a generated city (boxes of seeded random heights on a grid, 10
// triangles each: no bottoms), with a half-space viewcell in front of it
// (y ≤ −gap), against Θ and against the city's size; every result measured
// by the independent evaluation of check/simplify_check.h (sampled
// viewpoints × face vertices, centroids and edge midpoints, and their
// projections). The thesis (ch. 5 §5.1): a 4194-triangle city on 115 quads
// at 0.1° with a half-space viewcell. --forest: the 2D variant (geom/billboard_2d.h) on a generated
// forest around a segment viewcell (thesis Fig. 5.20: under 2.3% of the geometry kept), every face's
// projection checked by the exact predicate geom::is_valid_exact (2D) at its ends and 3 interior
// points and measured from 257 viewpoints of the segment.
//
//   billboard_cloud_bench [--aligned] [--write-city NX NY FILE.obj] [--thetas] [--sizes] [--subdivided]
//                         [--gap G] [--bins NT NP NR] [--forest TREES THETA_DEG] [--forest-svg F.svg]
// --sizes: cities of 10x10, 20x21, 40x42 and 80x84 buildings; --subdivided: the 20x21 city with every
// triangle split in 4, 0 to 3 times (the same surface).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "check/simplify_check.h"
#include "geom/billboard_2d.h"
#include "geom/billboard_cloud.h"
#include "geom/io.h"
#include "geom/stopwatch.h"
#include "geom/vec.h"

namespace {

using geom::Vec3d;

// nx × ny buildings on 10-unit cells: footprints inset by 0.5..1.5 on each side, heights 5..40, no bottom.
// Aligned: every inset 1 (the facades of a street in one plane) and heights in storeys of 3 units.
bool g_aligned = false;
geom::Mesh make_city(int nx, int ny, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> height_d(5, 40), inset_d(0.5, 1.5);
  auto inset = [&](std::mt19937_64& r) { return g_aligned ? (inset_d(r), 1.0) : inset_d(r); };
  auto height = [&](std::mt19937_64& r) { return g_aligned ? 3 * std::round(height_d(r) / 3) : height_d(r); };
  geom::Mesh m;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x0 = 10.0 * i + inset(rng), x1 = 10.0 * (i + 1) - inset(rng);
      const double y0 = 10.0 * j + inset(rng), y1 = 10.0 * (j + 1) - inset(rng), h = height(rng);
      const uint32_t o = uint32_t(m.positions.size());
      for (int k = 0; k < 8; ++k) m.positions.push_back({k & 1 ? x1 : x0, k & 2 ? y1 : y0, k & 4 ? h : 0.0});
      const geom::Tri t[10] = {{4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4}, {2, 6, 3},
                               {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
      for (const geom::Tri& x : t) m.triangles.push_back({x[0] + o, x[1] + o, x[2] + o});
    }
  return m;
}

// Every triangle split in four at its edge midpoints, `levels` times (the same surface, 4^levels times the
// triangles; midpoints of shared edges are not merged, which changes nothing here).
geom::Mesh subdivided(geom::Mesh m, int levels) {
  for (int l = 0; l < levels; ++l) {
    geom::Mesh o;
    o.positions = m.positions;
    for (const geom::Tri& t : m.triangles) {
      const uint32_t a = t[0], b = t[1], c = t[2], ab = uint32_t(o.positions.size());
      o.positions.push_back(geom::midpoint(m.positions[a], m.positions[b]));
      o.positions.push_back(geom::midpoint(m.positions[b], m.positions[c]));
      o.positions.push_back(geom::midpoint(m.positions[c], m.positions[a]));
      const uint32_t bc = ab + 1, ca = ab + 2;
      o.triangles.push_back({a, ab, ca});
      o.triangles.push_back({ab, b, bc});
      o.triangles.push_back({ca, bc, c});
      o.triangles.push_back({ab, bc, ca});
    }
    m = std::move(o);
  }
  return m;
}

struct Row {
  size_t triangles = 0, planes = 0;
  double theta_deg = 0, ms = 0, density_ms = 0, select_ms = 0, measured_deg = 0, closed_deg = 0;
};

Row run(const geom::Mesh& m, const geom::Viewcell3& cell, double theta_deg, std::array<int, 3> bins, bool evaluate) {
  geom::BillboardOptions o;
  o.method = geom::BillboardMethod::kViewDependent;
  o.theta = geom::deg_to_rad(theta_deg);
  o.bins = bins;
  geom::BillboardStats st;
  geom::Stopwatch clock;
  auto r = geom::billboard_cloud(m, cell, o, &st);
  Row row;
  row.ms = clock.ms();
  if (!r) {
    std::fprintf(stderr, "error: %s\n", r.status().to_string().c_str());
    std::exit(2);
  }
  row.triangles = m.triangles.size();
  row.planes = st.planes;
  row.theta_deg = theta_deg;
  row.density_ms = st.density_ms;
  row.select_ms = st.select_ms;
  if (evaluate) {
    check::PointImages pairs;
    for (size_t f = 0; f < m.triangles.size(); ++f) {
      const auto& b = r->billboards[size_t(r->face_billboard[f])];
      const auto& t = m.triangles[f];
      Vec3d c{0, 0, 0};
      for (int k = 0; k < 3; ++k) {
        const Vec3d& p = m.positions[t[size_t(k)]];
        c = geom::axpy(c, 1.0 / 3, p);
        const Vec3d mid = geom::midpoint(p, m.positions[t[size_t((k + 1) % 3)]]);
        for (const Vec3d& x : {p, mid}) {
          pairs.points.push_back(x);
          pairs.images.push_back(geom::project_on_billboard(b, x));
        }
      }
      pairs.points.push_back(c);
      pairs.images.push_back(geom::project_on_billboard(b, c));
    }
    const geom::Box3 box = geom::bounding_box(m);
    const auto ev = check::evaluate_images(pairs, cell, check::sample_viewpoints(cell, box.min, box.max, 24), nullptr);
    row.measured_deg = geom::rad_to_deg(ev.max_error);
    row.closed_deg = geom::rad_to_deg(ev.closed_form_max_error);
  }
  return row;
}

void print(const Row& r, bool measured) {
  char m[64] = "not measured", c[64] = "not measured";
  if (measured) std::snprintf(m, sizeof m, "%.4g", r.measured_deg), std::snprintf(c, sizeof c, "%.4g", r.closed_deg);
  std::printf("| %zu | %g | %zu | %s | %s | %.1f | %.1f | %.1f |\n", r.triangles, r.theta_deg, r.planes, m, c,
              r.density_ms, r.select_ms, r.ms);
  std::fflush(stdout);
}

// A 2D forest: `trees` trees of two crossing segments (length 2, seeded random rotation) uniformly in the
// annulus 15 ≤ r ≤ 300 around the segment viewcell [(−10, 0), (10, 0)].
std::string g_forest_svg;  // --forest-svg: the last forest drawn as in the thesis' Fig. 5.20

// The viewcell (blue), every face (grey), the faces of lines holding more than 100 (green) and those
// lines' billboards (red).
void write_forest_svg(const std::string& path, const std::vector<std::array<geom::Vec2d, 2>>& faces,
                      const std::vector<geom::BillboardLine>& lines) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return;
  std::fprintf(f,
               "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"800\" height=\"800\" viewBox=\"-310 -310 620 "
               "620\">\n<rect x=\"-310\" y=\"-310\" width=\"620\" height=\"620\" fill=\"#fff\"/>\n");
  auto seg = [&](const geom::Vec2d& a, const geom::Vec2d& b, const char* c, double w) {
    std::fprintf(f, "<line x1=\"%.3f\" y1=\"%.3f\" x2=\"%.3f\" y2=\"%.3f\" stroke=\"%s\" stroke-width=\"%g\"/>\n", a[0],
                 -a[1], b[0], -b[1], c, w);
  };
  std::vector<char> big(faces.size(), 0);
  for (const auto& l : lines)
    if (l.faces.size() > 100)
      for (uint32_t i : l.faces) big[i] = 1;
  for (size_t i = 0; i < faces.size(); ++i) seg(faces[i][0], faces[i][1], big[i] ? "#2a2" : "#bbb", 0.8);
  for (const auto& l : lines)
    if (l.faces.size() > 100) seg(l.a, l.b, "#d22", 0.6);
  seg({-10, 0}, {10, 0}, "#22d", 3);
  std::fprintf(f, "</svg>\n");
  std::fclose(f);
}

void forest(int trees, double theta_deg) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::array<geom::Vec2d, 2>> faces;
  for (int t = 0; t < trees; ++t) {
    const double r = std::sqrt(15.0 * 15 + u(rng) * (300.0 * 300 - 15.0 * 15)), a = 2 * geom::kPi * u(rng);
    const double rot = geom::kPi * u(rng);
    const geom::Vec2d c{r * std::cos(a), r * std::sin(a)};
    for (double q : {rot, rot + geom::kPi / 2})
      faces.push_back(
          {geom::Vec2d{c[0] - std::cos(q), c[1] - std::sin(q)}, geom::Vec2d{c[0] + std::cos(q), c[1] + std::sin(q)}});
  }
  const geom::Viewcell2 cell = geom::Viewcell2::segment({-10, 0}, {10, 0});
  geom::Billboard2Options o;
  o.theta = geom::deg_to_rad(theta_deg);
  geom::Billboard2Stats st;
  geom::Stopwatch clock;
  auto r = geom::billboard_cloud_2d(faces, cell, o, &st);
  const double ms = clock.ms();
  if (!r) {
    std::fprintf(stderr, "error: %s\n", r.status().to_string().c_str());
    std::exit(2);
  }
  // The check: every face's ends and 3 interior points, their projections decided exactly, and the angle
  // measured from 257 viewpoints of the segment.
  size_t invalid = 0, points = 0;
  double worst = 0;
  for (const auto& line : *r)
    for (uint32_t f : line.faces)
      for (double l : {0.0, 0.25, 0.5, 0.75, 1.0}) {
        const geom::Vec2d m = geom::lerp(faces[f][0], faces[f][1], l), s = geom::project_on_line(line, m);
        auto ok = geom::is_valid_exact(cell, m, s, o.theta);
        invalid += !ok.is_ok() || !*ok;
        ++points;
        for (int k = 0; k <= 256; ++k) {
          const geom::Vec2d v{-10 + 20.0 * k / 256, 0}, a = geom::sub(m, v), b = geom::sub(s, v);
          worst = std::max(worst, std::atan2(std::fabs(geom::cross(a, b)), geom::dot(a, b)));
        }
      }
  if (!g_forest_svg.empty()) write_forest_svg(g_forest_svg, faces, *r);
  size_t big = 0, in_big = 0;
  for (const auto& line : *r)
    if (line.faces.size() > 200) ++big, in_big += line.faces.size();
  std::printf("| %d | %zu | %g | %zu | %.2f%% | %zu | %zu (%zu faces) | %.4g | %zu of %zu | %.0f | %.0f |\n", trees,
              faces.size(), theta_deg, st.lines, 100.0 * double(st.lines) / double(faces.size()), st.own_lines, big,
              in_big, geom::rad_to_deg(worst), invalid, points, st.validity_ms, ms);
  std::fflush(stdout);
}

geom::Viewcell3 halfspace_in_front(double gap) {
  geom::Viewcell3 cell;
  cell.planes.push_back({{0, -gap, 0}, {0, -1, 0}, true});
  return cell;
}

}  // namespace

int main(int argc, char** argv) {
  double gap = 10;
  std::array<int, 3> bins{32, 16, 32};
  bool sizes = false, thetas = false, subdivisions = false;
  std::vector<std::string> write_city;
  std::vector<std::pair<int, double>> forests;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--write-city" && i + 3 < argc) {
      write_city = {argv[i + 1], argv[i + 2], argv[i + 3]};
      i += 3;
    } else if (a == "--forest" && i + 2 < argc) {
      forests.push_back({std::atoi(argv[i + 1]), std::atof(argv[i + 2])});
      i += 2;
    } else if (a == "--forest-svg" && i + 1 < argc) {
      g_forest_svg = argv[++i];
    } else if (a == "--aligned") {
      g_aligned = true;
    } else if (a == "--gap" && i + 1 < argc) {
      gap = std::atof(argv[++i]);
    } else if (a == "--bins" && i + 3 < argc) {
      bins = {std::atoi(argv[i + 1]), std::atoi(argv[i + 2]), std::atoi(argv[i + 3])};
      i += 3;
    } else if (a == "--sizes") {
      sizes = true;
    } else if (a == "--subdivided") {
      subdivisions = true;
    } else if (a == "--thetas") {
      thetas = true;
    } else {
      std::fprintf(
          stderr,
          "usage: %s [--aligned] [--write-city NX NY FILE] [--thetas] [--sizes] [--subdivided] [--gap G] [--bins NT NP "
          "NR] [--forest TREES THETA_DEG] [--forest-svg F.svg]\n",
          argv[0]);
      return 1;
    }
  }
  if (!write_city.empty()) {
    const geom::Mesh m = make_city(std::atoi(write_city[0].c_str()), std::atoi(write_city[1].c_str()), 1);
    if (auto s = geom::write_mesh(write_city[2], m); !s) {
      std::fprintf(stderr, "error: %s\n", s.to_string().c_str());
      return 2;
    }
    std::printf("wrote %s: %zu triangles%s\n", write_city[2].c_str(), m.triangles.size(),
                g_aligned ? " (aligned)" : "");
  }
  if (!forests.empty())
    std::printf(
        "2D forest around the segment viewcell [(-10,0),(10,0)], trees in 15 <= r <= 300, 180 directions, 256 offset "
        "bins\n| trees | faces | theta deg | lines | lines / faces | own lines | lines > 200 faces | measured deg | "
        "exact invalid | validity ms | total ms |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- "
        "|\n");
  for (const auto& [n, t] : forests) forest(n, t);
  const char* header =
      "| triangles | theta deg | planes | measured deg | closed form deg | density ms | select ms | total ms |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  const geom::Viewcell3 cell = halfspace_in_front(gap);
  if (thetas) {
    std::printf("city 20x21%s, half-space y <= -%g, bins %d %d %d\n%s", g_aligned ? " (aligned)" : "", gap, bins[0],
                bins[1], bins[2], header);
    const geom::Mesh m = make_city(20, 21, 1);
    for (double t : {0.05, 0.1, 0.5, 1.0}) print(run(m, cell, t, bins, true), true);
  }
  if (sizes) {
    std::printf("cities of growing size at 0.1 deg, half-space y <= -%g, bins %d %d %d\n%s", gap, bins[0], bins[1],
                bins[2], header);
    for (int n : {10, 20, 40, 80}) print(run(make_city(n, n + n / 20, 1), cell, 0.1, bins, n <= 40), n <= 40);
  }
  if (subdivisions) {
    std::printf("the city 20x21 subdivided 0..3 times at 0.1 deg, half-space y <= -%g, bins %d %d %d\n%s", gap, bins[0],
                bins[1], bins[2], header);
    const geom::Mesh m = make_city(20, 21, 1);
    for (int l = 0; l <= 3; ++l) print(run(subdivided(m, l), cell, 0.1, bins, l <= 1), l <= 1);
  }
  return 0;
}
