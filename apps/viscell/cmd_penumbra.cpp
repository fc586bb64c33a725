// `viscell penumbra MESH`: influence (penumbra) regions of a mesh's triangles
// for an area, spherical or ellipsoidal light on a receiver plane (SPEC.md
// "Penumbra regions"), as JSON, SVG (like the thesis' fig. A.4) or a mesh.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cli.h"
#include "geom/file_util.h"
#include "geom/io.h"
#include "geom/penumbra.h"
#include "geom/vec.h"
#include "light_input.h"
#include "mesh_input.h"
#include "svg_canvas.h"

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

// SVG of the first regions, in the frame's (x, y) with y upwards (like the
// thesis' fig. A.4): the conservative polygon dashed, the exact region
// (bitangent segments and elliptic arcs) or the bound filled, the umbra darker.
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
  SvgCanvas svg(x0, y0, x1, y1);
  size_t ci = 0;
  for (const geom::PenumbraRegion* r : drawn) {
    const std::string col = series_color(ci++);
    svg.begin_group("triangle-" + std::to_string(r->triangle));
    svg.polygon(r->polygon2, SvgStyle().stroke(col).dashed("4 3"));
    const SvgStyle region = SvgStyle().fill(col, 0.25).stroke(col, 1.5);
    if (!r->arcs.empty()) {
      for (const geom::Ellipse2& e : r->ellipses)
        svg.ellipse(e.center, e.axis1, e.axis2, SvgStyle().stroke(col, 0.6, 0.5));
      bool first = true;
      for (const geom::EllipticArc& a : r->arcs) {
        const geom::Ellipse2& e = r->ellipses[a.ellipse];
        auto pt = [&](double t) {
          return geom::Vec2d{e.center[0] + std::cos(t) * e.axis1[0] + std::sin(t) * e.axis2[0],
                             e.center[1] + std::cos(t) * e.axis1[1] + std::sin(t) * e.axis2[1]};
        };
        if (first) svg.path_start(pt(a.t0));
        else svg.path_line(pt(a.t0));
        first = false;
        const int m = std::max(1, int(std::ceil((a.t1 - a.t0) / (geom::kPi / 2))));
        for (int k = 1; k <= m; ++k) svg.path_arc(e.axis1, e.axis2, pt(a.t0 + (a.t1 - a.t0) * k / m));
      }
      svg.path_close(region);
    } else {
      svg.polygon(r->polygon2, region);
    }
    if (r->umbra2.size() >= 3) svg.polygon(r->umbra2, SvgStyle().fill(col, 0.6));
    svg.end_group();
  }
  return svg.str();
}

// The bounded regions' polygons as one mesh (convex, so fan-triangulated
// counter-clockwise), for any mesh format.
geom::Mesh regions_mesh(const geom::PenumbraRegions& res) {
  geom::Mesh m;
  for (const auto& r : res.regions) {
    if (r.unbounded || r.polygon.size() < 3) continue;
    const uint32_t base = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), r.polygon.begin(), r.polygon.end());
    for (uint32_t i = 1; i + 1 < r.polygon.size(); ++i) m.triangles.push_back({base, base + i, base + i + 1});
  }
  return m;
}

class PenumbraCommand : public Command {
 public:
  const char* name() const override { return "penumbra"; }
  const char* summary() const override { return "influence (penumbra) regions of triangles for a light"; }
  void add_options(CLI::App& app) override {
    add_mesh_input(app, "mesh", path_, in_format_);
    add_light_options(app, light_args_, /*with_point=*/false);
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
    app.add_option("--out", out_,
                   "output: .json (regions), .svg (drawing) or a mesh (.obj, .ply, ...: the region polygons, "
                   "fan-triangulated; the JSON names each region's triangle)");
  }

  int execute(Run& run) override {
    std::string kind;
    if (!out_.empty()) {
      kind = geom::lower_extension(out_);
      if (kind != "json" && kind != "svg" && geom::format_from_path(out_) == geom::MeshFormat::kAuto)
        return fail(geom::Status(geom::Error::kInvalidArgument, "--out must end in .json, .svg or a mesh format (" +
                                                                    geom::mesh_format_list() + "): '" + out_ + "'"));
      if (path_ != "-" && same_file(path_, out_))
        return fail(geom::Status(geom::Error::kInvalidArgument, "refusing to overwrite the input '" + path_ + "'"));
    }
    auto bound = geom::parse_penumbra_bound(bound_);
    if (!bound) return fail(bound.status());
    auto area = area_light_from_args(light_args_);
    if (!area) return fail(area.status());
    const geom::Light light = *area;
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
    opt.arc_step = geom::deg_to_rad(arc_step_deg_);
    const geom::ReceiverPlane rp{{plane_[0], plane_[1], plane_[2]}, {plane_[3], plane_[4], plane_[5]}};
    geom::Result<geom::PenumbraRegions> res = geom::Status();
    {
      StageTimer t(run, "penumbra");
      opt.progress = run.progress_sink();
      res = geom::compute_penumbra(*mesh, light, rp, opt);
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
      geom::Status s;
      if (kind == "json") {
        json file = {{"regions", regions}, {"frame", rep["frame"]}, {"bound", rep["bound"]}, {"light", rep["light"]}};
        s = geom::write_file_atomic(out_, file.dump(1) + "\n");
      } else if (kind == "svg") {
        s = geom::write_file_atomic(out_, make_svg(*res, svg_max_));
      } else {
        s = geom::write_mesh(out_, regions_mesh(*res));
      }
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
  LightArgs light_args_;
  std::vector<double> plane_;
  std::string bound_ = "exact";
  bool one_sided_ = false, umbra_ = false;
  double arc_step_deg_ = 22.5;
  std::vector<int64_t> triangles_;
  size_t svg_max_ = 12;
};

}  // namespace

std::unique_ptr<Command> make_penumbra_command() { return std::make_unique<PenumbraCommand>(); }

}  // namespace cli
