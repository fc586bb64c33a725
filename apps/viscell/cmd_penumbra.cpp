// `viscell penumbra MESH`: influence (penumbra) regions of a mesh's triangles
// for an area, spherical or ellipsoidal light on a receiver plane (SPEC.md
// "Penumbra regions"), as JSON, SVG (like the thesis' fig. A.4) or OBJ.
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "cli.h"
#include "geom/file_util.h"
#include "geom/penumbra.h"
#include "mesh_input.h"

namespace cli {
namespace {

using nlohmann::json;

json vec_json(const geom::Vec3d& v) { return json::array({v[0], v[1], v[2]}); }

geom::Vec3d lin3(const geom::PlaneFrame& f, const geom::Vec2d& d) {
  return {f.u[0] * d[0] + f.v[0] * d[1], f.u[1] * d[0] + f.v[1] * d[1], f.u[2] * d[0] + f.v[2] * d[1]};
}

json region_json(const geom::PenumbraRegion& r, const geom::PlaneFrame& f, bool flipped) {
  json j;
  j["triangle"] = r.triangle;
  j["unbounded"] = r.unbounded;
  j["area"] = std::isfinite(r.area) ? json(r.area) : json(nullptr);
  json poly = json::array();
  for (const geom::Vec3d& p : r.polygon) poly.push_back(vec_json(p));
  j["polygon"] = poly;
  if (!r.arcs.empty()) {
    json inner = json::array();
    for (const geom::Vec2d& p : r.inner) inner.push_back(vec_json(f.to_3d(p)));
    if (flipped) std::reverse(inner.begin(), inner.end());
    j["inner"] = inner;
    json arcs = json::array();
    for (const geom::EllipticArc& a : r.arcs) {
      const geom::Ellipse2& e = r.ellipses[a.ellipse];
      arcs.push_back({{"center", vec_json(f.to_3d(e.center))},
                      {"axis1", vec_json(lin3(f, e.axis1))},
                      {"axis2", vec_json(lin3(f, e.axis2))},
                      {"t0", a.t0},
                      {"t1", a.t1},
                      {"vertex", a.ellipse}});
    }
    j["arcs"] = arcs;  // points center + cos t axis1 + sin t axis2, t from t0 to t1
  }
  if (r.cut) j["cut"] = {{"a", r.cut->a}, {"b", r.cut->b}, {"c", r.cut->c}};
  if (!r.umbra2.empty() || r.umbra_area != 0) {
    json u = json::array();
    for (const geom::Vec2d& p : r.umbra2) u.push_back(vec_json(f.to_3d(p)));
    if (flipped) std::reverse(u.begin(), u.end());
    j["umbra"] = u;
    j["umbra_area"] = r.umbra_area;
  }
  return j;
}

// SVG of the first regions, in the frame's (x, y) with y upwards.
std::string make_svg(const geom::PenumbraRegions& res, size_t max_regions) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  std::vector<const geom::PenumbraRegion*> drawn;
  for (const auto& r : res.regions) {
    if (drawn.size() >= max_regions) break;
    if (r.unbounded) continue;
    drawn.push_back(&r);
    for (const geom::Vec2d& p : r.polygon2) {
      x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]);
      y0 = std::min(y0, p[1]), y1 = std::max(y1, p[1]);
    }
  }
  std::ostringstream s;
  s.precision(9);
  if (drawn.empty()) x0 = y0 = 0, x1 = y1 = 1;
  const double pad = 0.05 * std::max({x1 - x0, y1 - y0, 1e-300});
  x0 -= pad, x1 += pad, y0 -= pad, y1 += pad;
  // One scale for both axes, so ellipses and their rotations stay exact.
  double sc = 800 / (x1 - x0);
  if ((y1 - y0) * sc > 4000) sc = 4000 / (y1 - y0);
  const double w = (x1 - x0) * sc, h = (y1 - y0) * sc, scy = sc;
  auto X = [&](double x) { return (x - x0) * sc; };
  auto Y = [&](double y) { return (y1 - y) * scy; };
  const double stroke = 1.0;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"0 0 " << w
    << " " << h << "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};
  size_t ci = 0;
  for (const geom::PenumbraRegion* r : drawn) {
    const char* col = colors[ci++ % 8];
    s << "<g id=\"triangle-" << r->triangle << "\">\n";
    // The (conservative) polygon, dashed.
    s << "<polygon fill=\"none\" stroke=\"" << col << "\" stroke-dasharray=\"4 3\" stroke-width=\"" << stroke
      << "\" points=\"";
    for (const geom::Vec2d& p : r->polygon2) s << X(p[0]) << "," << Y(p[1]) << " ";
    s << "\"/>\n";
    if (!r->arcs.empty()) {
      // The exact region: bitangent segments and elliptic arcs (fig. A.4).
      for (const geom::Ellipse2& e : r->ellipses) {
        const double rx = std::hypot(e.axis1[0], e.axis1[1]) * sc, ry = std::hypot(e.axis2[0], e.axis2[1]) * scy;
        const double rot = -std::atan2(e.axis1[1], e.axis1[0]) * 180 / M_PI;
        s << "<ellipse cx=\"" << X(e.center[0]) << "\" cy=\"" << Y(e.center[1]) << "\" rx=\"" << rx << "\" ry=\"" << ry
          << "\" transform=\"rotate(" << rot << " " << X(e.center[0]) << " " << Y(e.center[1])
          << ")\" fill=\"none\" stroke=\"" << col << "\" stroke-opacity=\"0.5\" stroke-width=\"0.6\"/>\n";
      }
      s << "<path fill=\"" << col << "\" fill-opacity=\"0.25\" stroke=\"" << col << "\" stroke-width=\"" << 1.5 * stroke
        << "\" d=\"";
      bool first = true;
      for (const geom::EllipticArc& a : r->arcs) {
        const geom::Ellipse2& e = r->ellipses[a.ellipse];
        auto pt = [&](double t) {
          return geom::Vec2d{e.center[0] + std::cos(t) * e.axis1[0] + std::sin(t) * e.axis2[0],
                             e.center[1] + std::cos(t) * e.axis1[1] + std::sin(t) * e.axis2[1]};
        };
        const geom::Vec2d p0 = pt(a.t0);
        s << (first ? "M " : "L ") << X(p0[0]) << " " << Y(p0[1]) << " ";
        first = false;
        const int m = std::max(1, int(std::ceil((a.t1 - a.t0) / (M_PI / 2))));
        const double rx = std::hypot(e.axis1[0], e.axis1[1]) * sc, ry = std::hypot(e.axis2[0], e.axis2[1]) * scy;
        const double rot = -std::atan2(e.axis1[1], e.axis1[0]) * 180 / M_PI;
        for (int k = 1; k <= m; ++k) {
          const geom::Vec2d q = pt(a.t0 + (a.t1 - a.t0) * k / m);
          s << "A " << rx << " " << ry << " " << rot << " 0 0 " << X(q[0]) << " " << Y(q[1]) << " ";
        }
      }
      s << "Z\"/>\n";
    } else {
      s << "<polygon fill=\"" << col << "\" fill-opacity=\"0.25\" stroke=\"" << col << "\" stroke-width=\""
        << 1.5 * stroke << "\" points=\"";
      for (const geom::Vec2d& p : r->polygon2) s << X(p[0]) << "," << Y(p[1]) << " ";
      s << "\"/>\n";
    }
    if (r->umbra2.size() >= 3) {
      s << "<polygon fill=\"" << col << "\" fill-opacity=\"0.6\" stroke=\"none\" points=\"";
      for (const geom::Vec2d& p : r->umbra2) s << X(p[0]) << "," << Y(p[1]) << " ";
      s << "\"/>\n";
    }
    s << "</g>\n";
  }
  s << "</svg>\n";
  return s.str();
}

std::string make_obj(const geom::PenumbraRegions& res) {
  std::ostringstream s;
  s.precision(17);
  s << "# viscell penumbra: one face per bounded region (its polygon)\n";
  size_t base = 1;
  for (const auto& r : res.regions) {
    if (r.unbounded || r.polygon.size() < 3) continue;
    s << "g triangle_" << r.triangle << "\n";
    for (const geom::Vec3d& p : r.polygon) s << "v " << p[0] << " " << p[1] << " " << p[2] << "\n";
    s << "f";
    for (size_t i = 0; i < r.polygon.size(); ++i) s << " " << base + i;
    s << "\n";
    base += r.polygon.size();
  }
  return s.str();
}

class PenumbraCommand : public Command {
 public:
  const char* name() const override { return "penumbra"; }
  const char* summary() const override { return "influence (penumbra) regions of triangles for a light"; }
  void add_options(CLI::App& app) override {
    app.add_option("mesh", path_, "input mesh (obj ply off stl gltf glb drc; - for standard input)")->required();
    add_in_format_option(app, in_format_);
    auto* g = app.add_option_group("light", "exactly one light");
    g->add_option("--light-rect", rect_, "parallelogram light: corner CX CY CZ, edges UX UY UZ VX VY VZ")->expected(9);
    g->add_option("--light-disc", disc_, "disc light CX CY CZ NX NY NZ R (as its circumscribed polygon)")->expected(7);
    g->add_option("--light-sphere", sphere_, "spherical light CX CY CZ R")->expected(4);
    g->add_option("--light-ellipsoid", ellipsoid_, "ellipsoidal light: center, then three semi-axis vectors")
        ->expected(12);
    g->require_option(1);
    app.add_option("--disc-segments", disc_segments_, "sides of the polygon circumscribing a disc light")
        ->check(CLI::Range(3, 4096))
        ->capture_default_str();
    app.add_option("--receiver-plane", plane_, "receiver plane: point PX PY PZ and normal NX NY NZ")
        ->expected(6)
        ->required();
    app.add_option("--bound", bound_, "exact | hull | kgon:K | aabb")->capture_default_str();
    app.add_flag("--one-sided", one_sided_, "cut each region by its triangle's plane (front faces only cast)");
    app.add_flag("--umbra", umbra_, "also compute each triangle's umbra region");
    app.add_option("--arc-step-deg", arc_step_deg_, "largest arc piece of the exact bound's outer polygon (degrees)")
        ->check(CLI::Range(0.001, 90.0))
        ->capture_default_str();
    app.add_option("--triangles", triangles_, "only these triangle indices (default: all)")->delimiter(',');
    app.add_option("--svg-max", svg_max_, "regions drawn in an SVG output")->capture_default_str();
    app.add_option("--out", out_, "output: .json (regions), .svg (drawing) or .obj (region polygons)");
  }

  int execute(Run& run) override {
    std::string kind;
    if (!out_.empty()) {
      kind = geom::lower_extension(out_);
      if (kind != "json" && kind != "svg" && kind != "obj")
        return fail(geom::Status(geom::Error::kInvalidArgument, "--out must end in .json, .svg or .obj: '" + out_ + "'"));
      if (path_ != "-" && same_file(path_, out_))
        return fail(geom::Status(geom::Error::kInvalidArgument, "refusing to overwrite the input '" + path_ + "'"));
    }
    auto bound = geom::parse_penumbra_bound(bound_);
    if (!bound) return fail(bound.status());
    geom::Light light;
    if (!rect_.empty()) {
      light = geom::rect_light({rect_[0], rect_[1], rect_[2]}, {rect_[3], rect_[4], rect_[5]},
                               {rect_[6], rect_[7], rect_[8]});
    } else if (!disc_.empty()) {
      if (!(disc_[6] > 0) || !(std::hypot(disc_[3], disc_[4], disc_[5]) > 0))
        return fail(geom::Status(geom::Error::kInvalidArgument, "--light-disc needs R > 0 and a non-zero normal"));
      light = geom::disc_light({disc_[0], disc_[1], disc_[2]}, {disc_[3], disc_[4], disc_[5]}, disc_[6], disc_segments_);
    } else if (!sphere_.empty()) {
      light = geom::SphereLight{{sphere_[0], sphere_[1], sphere_[2]}, sphere_[3]};
    } else {
      const auto& e = ellipsoid_;
      light = geom::EllipsoidLight{{e[0], e[1], e[2]}, {geom::Vec3d{e[3], e[4], e[5]}, geom::Vec3d{e[6], e[7], e[8]},
                                                         geom::Vec3d{e[9], e[10], e[11]}}};
    }
    auto mesh = read_input_mesh(run, path_, in_format_, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    if (!triangles_.empty()) {
      geom::Mesh sub;
      sub.positions = mesh->positions;
      for (int64_t t : triangles_) {
        if (t < 0 || size_t(t) >= mesh->triangles.size())
          return fail(geom::Status(geom::Error::kInvalidArgument, "--triangles: index " + std::to_string(t) +
                                                                      " out of range (mesh has " +
                                                                      std::to_string(mesh->triangles.size()) + ")"));
        sub.triangles.push_back(mesh->triangles[size_t(t)]);
      }
      *mesh = std::move(sub);
    }
    geom::PenumbraOptions opt;
    opt.bound = bound->bound;
    opt.kgon_sides = bound->kgon_sides;
    opt.one_sided = one_sided_;
    opt.umbra = umbra_;
    opt.arc_step = arc_step_deg_ * M_PI / 180;
    const geom::ReceiverPlane rp{{plane_[0], plane_[1], plane_[2]}, {plane_[3], plane_[4], plane_[5]}};
    geom::Result<geom::PenumbraRegions> res = geom::Status();
    {
      StageTimer t(run, "penumbra");
      res = geom::compute_penumbra(*mesh, light, rp, opt, run.progress_sink());
    }
    if (!res) return fail(res.status());
    // Triangle indices refer to the input mesh even with --triangles.
    if (!triangles_.empty())
      for (auto& r : res->regions) r.triangle = static_cast<uint32_t>(triangles_[r.triangle]);

    json regions = json::array();
    double total = 0;
    {
      StageTimer t(run, "report");
      for (const auto& r : res->regions) {
        regions.push_back(region_json(r, res->frame, res->normal_flipped));
        if (std::isfinite(r.area)) total += r.area;
      }
    }
    auto& rep = run.report();
    rep["light"] = geom::light_kind(light);
    rep["bound"] = geom::to_string(*bound);
    rep["triangles"] = mesh->num_triangles();
    rep["region_count"] = res->regions.size();
    rep["unbounded_regions"] = res->unbounded_regions;
    rep["empty_triangles"] = res->empty_triangles;
    rep["total_area"] = total;
    rep["frame"] = {{"origin", vec_json(res->frame.origin)},
                    {"u", vec_json(res->frame.u)},
                    {"v", vec_json(res->frame.v)},
                    {"normal", vec_json(res->frame.normal)},
                    {"normal_flipped", res->normal_flipped}};
    if (!out_.empty()) {
      StageTimer t(run, "write");
      std::string bytes;
      if (kind == "json") {
        json file = {{"regions", regions}, {"frame", rep["frame"]}, {"bound", rep["bound"]}, {"light", rep["light"]}};
        bytes = file.dump(1) + "\n";
      } else if (kind == "svg") {
        bytes = make_svg(*res, svg_max_);
      } else {
        bytes = make_obj(*res);
      }
      geom::Status s = geom::write_file_atomic(out_, bytes);
      if (!s) return fail(s);
      run.add_output(out_, kind);
    } else {
      rep["regions"] = regions;
    }
    if (!run.common().json && !run.common().quiet)
      std::printf("%s: %zu regions (%zu unbounded, %zu triangles with none), total area %.10g\n", path_.c_str(),
                  res->regions.size(), res->unbounded_regions, res->empty_triangles, total);
    return kExitOk;
  }

 private:
  std::string path_, in_format_, out_;
  std::vector<double> rect_, disc_, sphere_, ellipsoid_, plane_;
  int disc_segments_ = 32;
  std::string bound_ = "exact";
  bool one_sided_ = false, umbra_ = false;
  double arc_step_deg_ = 22.5;
  std::vector<int64_t> triangles_;
  size_t svg_max_ = 12;
};

}  // namespace

std::unique_ptr<Command> make_penumbra_command() { return std::make_unique<PenumbraCommand>(); }

}  // namespace cli
