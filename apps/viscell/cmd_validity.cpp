// `viscell validity`: validity regions, max viewpoints, face offsets and the
// exact angular error of a simplification (thesis ch. 5 §2-4; SPEC.md
// "Validity regions").
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "cli.h"
#include "geom/file_util.h"
#include "geom/io.h"
#include "geom/validity.h"
#include "geom/vec.h"
#include "mesh_input.h"
#include "svg_canvas.h"

namespace cli {
namespace {

using nlohmann::json;

json num_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json angle_json(double rad) { return {{"deg", geom::rad_to_deg(rad)}, {"rad", rad}}; }

bool is_mesh_path(const std::string& p) { return geom::format_from_path(p) != geom::MeshFormat::kAuto; }

struct Region2 {
  geom::Vec2d m;
  std::vector<geom::Vec2d> boundary;
};

/// The viewcell and the regions as an SVG, y up, like the thesis' fig. 5.3/5.8.
std::string region_svg(const geom::Viewcell2& cell, const std::vector<Region2>& regions) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  auto grow = [&](const geom::Vec2d& p) {
    x0 = std::min(x0, p[0]), y0 = std::min(y0, p[1]), x1 = std::max(x1, p[0]), y1 = std::max(y1, p[1]);
  };
  for (const auto& p : cell.points) grow(p);
  for (const auto& s : cell.segments) grow(s[0]), grow(s[1]);
  for (const auto& poly : cell.polygons)
    for (const auto& p : poly) grow(p);
  for (const auto& r : regions) {
    grow(r.m);
    for (const auto& p : r.boundary) grow(p);
  }
  SvgCanvas svg(x0, y0, x1, y1, 800, 800, 0.025);
  for (size_t i = 0; i < regions.size(); ++i) {
    const std::string col = series_color(i);
    svg.polygon(regions[i].boundary, SvgStyle().fill(col, 0.25).stroke(col, 1.5));
    svg.dot(regions[i].m, 3, col);
  }
  for (const auto& poly : cell.polygons) svg.polygon(poly, SvgStyle().fill("#999").stroke("black", 2));
  for (const auto& s : cell.segments) svg.line(s[0], s[1], SvgStyle().stroke("black", 3));
  for (const auto& p : cell.points) svg.square(p, 4, "black");
  return svg.str();
}

class ValidityCommand : public Command {
 public:
  const char* name() const override { return "validity"; }
  const char* summary() const override {
    return "validity regions, max viewpoints, face offsets, angular error of a simplification";
  }
  void add_options(CLI::App& app) override {
    app.add_option("--point", point_, "mesh point M: X Y (2D) or X Y Z (3D); repeat for several")->expected(-2);
    app.add_option("--viewcell-segment", segs_, "2D segment viewcell X0 Y0 X1 Y1 (repeatable)")->expected(-4);
    app.add_option(
        "--viewcell", viewcell_path_,
        "viewcell file: a 2D closed polygon ('x y' per line) or a 3D mesh (" + geom::mesh_format_list() + ")");
    app.add_option("--viewpoint", viewpoints_, "a single viewpoint X Y [Z] (repeatable)")->expected(-2);
    app.add_option("--halfspace", halfspaces_,
                   "3D half-space viewcell PX PY PZ NX NY NZ (the side n points to, repeatable)")
        ->expected(-6);
    app.add_option("--plane", planes_, "3D plane viewcell PX PY PZ NX NY NZ (repeatable)")->expected(-6);
    add_in_format_option(app, in_format_);
    app.add_option("--theta-deg", theta_deg_, "error bound Θ in degrees, in (0, 90)")->required();
    app.add_option("--direction", dir_, "report the extent along DX DY [DZ]")->expected(2, 3);
    app.add_option("--test", test_, "is S = SX SY [SZ] valid? (decided exactly)")->expected(2, 3);
    app.add_option("--region", region_n_, "sample the region boundary in N directions (3D: N latitudes)")
        ->check(CLI::Range(3, 100000));
    app.add_option("--svg", svg_, "2D: draw the viewcell and the regions (needs --region)");
    app.add_option("--out", out_, "3D: the region boundary as a mesh (needs --region)");
    app.add_option("--clip-radius", clip_, "clip unbounded or longer extents at this distance (default: 4x the scene)");
    app.add_option("--face", face_, "2D face validity for the face X0 Y0 X1 Y1 (with --normal)")->expected(4);
    app.add_option("--normal", normal_, "normal NX NY of the simplification line (projection direction)")->expected(2);
    app.add_option("--mapping", mapping_, "file of pairs 'mx my sx sy' (3D: 6 numbers): maximal error and worst pair");
    app.add_option("--max-rel-error", opts_.max_rel_error,
                   "estimated relative error above which the double closed form is redone in 256-bit MPFR")
        ->capture_default_str();
  }

  int execute(Run& run) override {
    if (!(theta_deg_ > 0 && theta_deg_ < 90))
      return fail(geom::Status(geom::Error::kInvalidArgument, "--theta-deg must lie in (0, 90)"));
    theta_ = geom::deg_to_rad(theta_deg_);
    opts_.progress = run.progress_sink();
    dim3_ = !halfspaces_.empty() || !planes_.empty() || (!viewcell_path_.empty() && is_mesh_path(viewcell_path_));
    const size_t dim = dim3_ ? 3 : 2;
    if (segs_.size() % 4 || halfspaces_.size() % 6 || planes_.size() % 6)
      return usage("--viewcell-segment takes 4 numbers each, --halfspace and --plane 6");
    if (point_.size() % dim || viewpoints_.size() % dim)
      return usage("--point and --viewpoint need " + std::to_string(dim) + " numbers each in " + (dim3_ ? "3D" : "2D"));
    if ((!dir_.empty() && dir_.size() != dim) || (!test_.empty() && test_.size() != dim))
      return usage("--direction and --test need " + std::to_string(dim) + " numbers");
    if (dir_.empty() && test_.empty() && !region_n_ && face_.empty() && mapping_.empty())
      return usage("give at least one of --direction, --test, --region, --face, --mapping");
    if (point_.empty() && (!dir_.empty() || !test_.empty() || region_n_))
      return usage("--direction, --test and --region need --point");
    if (!svg_.empty() && (!region_n_ || dim3_))
      return usage("--svg draws 2D regions: it needs --region N and a 2D viewcell");
    if (!out_.empty() && (!region_n_ || !dim3_))
      return usage("--out writes a 3D region mesh: it needs --region N and a 3D viewcell");
    if (!face_.empty() && (dim3_ || normal_.size() != 2)) return usage("--face is 2D and needs --normal NX NY");
    {
      StageTimer t(run, "viewcell");
      int code = dim3_ ? build3(run) : build2(run);
      if (code) return code;
    }
    auto& r = run.report();
    r["dimension"] = dim;
    r["theta"] = angle_json(theta_);
    int code = kExitOk;
    StageTimer t(run, "validity");
    code = dim3_ ? run3(run) : run2(run);
    (void)r;
    return code;
  }

 private:
  int usage(const std::string& m) {
    print_error(m + " (see viscell validity --help)");
    return kExitUsage;
  }

  int build2(Run& run) {
    for (size_t i = 0; i < segs_.size(); i += 4)
      cell2_.segments.push_back({geom::Vec2d{segs_[i], segs_[i + 1]}, geom::Vec2d{segs_[i + 2], segs_[i + 3]}});
    for (size_t i = 0; i < viewpoints_.size(); i += 2) cell2_.points.push_back({viewpoints_[i], viewpoints_[i + 1]});
    if (!viewcell_path_.empty()) {
      auto bytes = geom::read_file(viewcell_path_, uint64_t(1) << 30);
      if (!bytes) return fail(bytes.status());
      run.add_input(viewcell_path_, *bytes);
      auto poly = geom::parse_viewcell2(*bytes, viewcell_path_);
      if (!poly) return fail(poly.status());
      cell2_.polygons.push_back(poly->polygons[0]);
    }
    if (cell2_.empty()) return usage("no viewcell: give --viewcell-segment, --viewcell or --viewpoint");
    run.report()["viewcell"] = {
        {"points", cell2_.points.size()}, {"segments", cell2_.segments.size()}, {"polygons", cell2_.polygons.size()}};
    return 0;
  }

  int build3(Run& run) {
    if (!segs_.empty()) return usage("--viewcell-segment is 2D; in 3D use --viewcell FILE, --halfspace or --plane");
    for (size_t i = 0; i < viewpoints_.size(); i += 3)
      cell3_.points.push_back({viewpoints_[i], viewpoints_[i + 1], viewpoints_[i + 2]});
    for (size_t i = 0; i < halfspaces_.size(); i += 6)
      cell3_.planes.push_back({{halfspaces_[i], halfspaces_[i + 1], halfspaces_[i + 2]},
                               {halfspaces_[i + 3], halfspaces_[i + 4], halfspaces_[i + 5]},
                               true});
    for (size_t i = 0; i < planes_.size(); i += 6)
      cell3_.planes.push_back(
          {{planes_[i], planes_[i + 1], planes_[i + 2]}, {planes_[i + 3], planes_[i + 4], planes_[i + 5]}, false});
    if (!viewcell_path_.empty()) {
      auto mesh = read_input_mesh(run, viewcell_path_, in_format_, false);
      if (!mesh) return fail(mesh.status());
      auto c = geom::viewcell_from_mesh(*mesh);
      if (!c) return fail(c.status());
      cell3_.polygons = c->polygons;
      cell3_.closed = c->closed;
    }
    run.report()["viewcell"] = {{"points", cell3_.points.size()},
                                {"planes", cell3_.planes.size()},
                                {"polygons", cell3_.polygons.size()},
                                {"closed", cell3_.closed}};
    return 0;
  }

  /// Default clip radius: 4x the size of everything given.
  template <class V>
  double auto_clip(const std::vector<V>& pts) const {
    if (clip_ > 0) return clip_;
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (const V& p : pts)
      for (size_t k = 0; k < p.size(); ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
    double d = 0;
    for (size_t k = 0; k < (pts.empty() ? 0 : pts[0].size()); ++k) d = std::max(d, hi[k] - lo[k]);
    return 4 * std::max(d, 1.0);
  }

  int run2(Run& run) {
    auto& r = run.report();
    std::vector<geom::Vec2d> ms;
    for (size_t i = 0; i < point_.size(); i += 2) ms.push_back({point_[i], point_[i + 1]});
    int code = kExitOk;
    if (!dir_.empty()) {
      json list = json::array();
      for (const auto& m : ms) {
        auto e = geom::validity_extent(cell2_, m, {dir_[0], dir_[1]}, theta_, opts_);
        if (!e) return fail(e.status());
        list.push_back({{"point", m},
                        {"extent", e->bounded ? json(e->t) : json(nullptr)},
                        {"max_viewpoint", e->bounded ? json(e->max_viewpoint) : json(nullptr)},
                        {"precision_bits", e->precision_bits}});
      }
      const double n = std::hypot(dir_[0], dir_[1]);
      r["direction"] = {dir_[0] / n, dir_[1] / n};
      r["extent"] = list[0]["extent"];
      r["max_viewpoint"] = list[0]["max_viewpoint"];
      r["precision_bits"] = list[0]["precision_bits"];
      if (ms.size() > 1) r["points"] = list;
      if (!run.common().json) {
        for (const auto& x : list)
          std::printf("M = (%s): extent %s, max viewpoint %s\n", join(x["point"]).c_str(), x["extent"].dump().c_str(),
                      x["max_viewpoint"].dump().c_str());
      }
    }
    if (!test_.empty()) {
      const geom::Vec2d s{test_[0], test_[1]};
      auto v = geom::is_valid_exact(cell2_, ms[0], s, theta_);
      if (!v) return fail(v.status());
      auto e = geom::simplification_error(cell2_, ms[0], s);
      if (!e) return fail(e.status());
      r["test"] = {{"s", s}, {"valid", *v}, {"error", angle_json(e->angle)}, {"max_viewpoint", e->max_viewpoint}};
      if (!run.common().json)
        std::printf("S = (%g, %g) is %s: error %.12g deg (%.12g rad), seen from (%.12g, %.12g)\n", s[0], s[1],
                    *v ? "valid" : "NOT valid", geom::rad_to_deg(e->angle), e->angle, e->max_viewpoint[0],
                    e->max_viewpoint[1]);
      if (!*v) code = kExitCheckFailed;
    }
    if (region_n_) {
      std::vector<geom::Vec2d> all = ms;
      for (const auto& p : cell2_.points) all.push_back(p);
      for (const auto& sg : cell2_.segments) all.push_back(sg[0]), all.push_back(sg[1]);
      for (const auto& poly : cell2_.polygons) all.insert(all.end(), poly.begin(), poly.end());
      const double clip = auto_clip(all);
      std::vector<Region2> regions;
      json list = json::array();
      for (const auto& m : ms) {
        auto smp = geom::sample_region(cell2_, m, theta_, region_n_, opts_);
        if (!smp) return fail(smp.status());
        Region2 reg{m, {}};
        size_t unbounded = 0, clipped = 0;
        json bnd = json::array();
        for (const auto& x : *smp) {
          const double t = std::min(x.extent.t, clip);
          unbounded += !x.extent.bounded;
          clipped += x.extent.t > clip;
          reg.boundary.push_back({m[0] + t * std::cos(x.angle), m[1] + t * std::sin(x.angle)});
          bnd.push_back(num_or_null(x.extent.bounded ? x.extent.t : INFINITY));
        }
        list.push_back({{"point", m}, {"extents", bnd}, {"unbounded_directions", unbounded}, {"clipped", clipped}});
        regions.push_back(std::move(reg));
      }
      r["region"] = {{"directions", region_n_}, {"clip_radius", clip}, {"regions", list}};
      if (!svg_.empty()) {
        geom::Status st = geom::write_file_atomic(svg_, region_svg(cell2_, regions));
        if (!st) return fail(st);
        run.add_output(svg_, "svg");
      }
      if (!run.common().json)
        std::printf("region of %zu point(s) sampled in %d directions%s\n", ms.size(), region_n_,
                    svg_.empty() ? "" : (", drawn to " + svg_).c_str());
    }
    if (!face_.empty()) {
      const geom::Vec2d a{face_[0], face_[1]}, b{face_[2], face_[3]}, n{normal_[0], normal_[1]};
      auto f = geom::face_validity(cell2_, a, b, n, theta_, opts_);
      if (!f) return fail(f.status());
      const double nn = std::hypot(n[0], n[1]);
      r["face"] = {{"a", a},
                   {"b", b},
                   {"normal", {n[0] / nn, n[1] / nn}},
                   {"lower", num_or_null(f->lower)},
                   {"upper", num_or_null(f->upper)},
                   {"empty", f->empty()},
                   {"lower_alpha", f->lower_alpha},
                   {"upper_alpha", f->upper_alpha},
                   {"lower_viewpoint", f->lower_viewpoint},
                   {"upper_viewpoint", f->upper_viewpoint}};
      if (!run.common().json)
        std::printf("face validity: offsets <X, n> in [%.12g, %.12g]%s\n", f->lower, f->upper,
                    f->empty() ? " (empty: no valid simplification line)" : "");
    }
    if (!mapping_.empty()) {
      int c = run_mapping<geom::Vec2d>(run, [&](const geom::Vec2d& m, const geom::Vec2d& s) {
        auto e = geom::simplification_error(cell2_, m, s);
        auto v = geom::is_valid_exact(cell2_, m, s, theta_);
        return std::tuple{e ? e->angle : NAN, e ? e->max_viewpoint : geom::Vec2d{}, v && *v};
      });
      if (c == kExitBadInput || c == kExitUsage) return c;
      code = std::max(code, c);
    }
    return code;
  }

  int run3(Run& run) {
    auto& r = run.report();
    std::vector<geom::Vec3d> ms;
    for (size_t i = 0; i < point_.size(); i += 3) ms.push_back({point_[i], point_[i + 1], point_[i + 2]});
    int code = kExitOk;
    if (!dir_.empty()) {
      json list = json::array();
      for (const auto& m : ms) {
        auto e = geom::validity_extent(cell3_, m, {dir_[0], dir_[1], dir_[2]}, theta_, opts_);
        if (!e) return fail(e.status());
        list.push_back({{"point", m},
                        {"extent", e->bounded ? json(e->t) : json(nullptr)},
                        {"max_viewpoint", e->bounded ? json(e->max_viewpoint) : json(nullptr)},
                        {"extent_bracket", {num_or_null(e->t_lower), num_or_null(e->t_upper)}},
                        {"certified", e->certified},
                        {"precision_bits", e->precision_bits}});
      }
      const double n = std::sqrt(dir_[0] * dir_[0] + dir_[1] * dir_[1] + dir_[2] * dir_[2]);
      r["direction"] = {dir_[0] / n, dir_[1] / n, dir_[2] / n};
      for (const char* k : {"extent", "max_viewpoint", "extent_bracket", "certified", "precision_bits"})
        r[k] = list[0][k];
      if (ms.size() > 1) r["points"] = list;
      if (!run.common().json)
        for (const auto& x : list)
          std::printf("M = (%s): extent %s in %s%s, max viewpoint %s\n", join(x["point"]).c_str(),
                      x["extent"].dump().c_str(), x["extent_bracket"].dump().c_str(),
                      x["certified"].get<bool>() ? " (certified)" : "", x["max_viewpoint"].dump().c_str());
    }
    if (!test_.empty()) {
      const geom::Vec3d s{test_[0], test_[1], test_[2]};
      auto v = geom::is_valid_exact(cell3_, ms[0], s, theta_);
      if (!v) return fail(v.status());
      auto e = geom::simplification_error(cell3_, ms[0], s);
      if (!e) return fail(e.status());
      r["test"] = {{"s", s}, {"valid", *v}, {"error", angle_json(e->angle)}, {"max_viewpoint", e->max_viewpoint}};
      if (!run.common().json)
        std::printf("S is %s: error %.12g deg (%.12g rad)\n", *v ? "valid" : "NOT valid", geom::rad_to_deg(e->angle),
                    e->angle);
      if (!*v) code = kExitCheckFailed;
    }
    if (region_n_) {
      std::vector<geom::Vec3d> all = ms;
      for (const auto& p : cell3_.points) all.push_back(p);
      for (const auto& poly : cell3_.polygons) all.insert(all.end(), poly.begin(), poly.end());
      for (const auto& pl : cell3_.planes) all.push_back(pl.point);
      const double clip = auto_clip(all);
      auto mesh = geom::region_mesh(cell3_, ms[0], theta_, region_n_, clip, opts_);
      if (!mesh) return fail(mesh.status());
      r["region"] = {{"latitudes", region_n_},
                     {"clip_radius", clip},
                     {"vertices", mesh->num_vertices()},
                     {"triangles", mesh->num_triangles()}};
      if (!out_.empty()) {
        geom::WriteOptions wo;
        geom::Status st = geom::write_mesh(out_, *mesh, wo);
        if (!st) return fail(st);
        run.add_output(out_, geom::to_string(geom::format_from_path(out_)));
      }
      if (!run.common().json) std::printf("region mesh: %zu triangles\n", mesh->num_triangles());
    }
    if (!mapping_.empty()) {
      int c = run_mapping<geom::Vec3d>(run, [&](const geom::Vec3d& m, const geom::Vec3d& s) {
        auto e = geom::simplification_error(cell3_, m, s);
        auto v = geom::is_valid_exact(cell3_, m, s, theta_);
        return std::tuple{e ? e->angle : NAN, e ? e->max_viewpoint : geom::Vec3d{}, v && *v};
      });
      if (c == kExitBadInput || c == kExitUsage) return c;
      code = std::max(code, c);
    }
    return code;
  }

  /// `--mapping`: each line holds M then S. The error is the closed form's,
  /// the verdict the exact predicate's; pairs run in parallel, results are
  /// reduced in file order (identical for any thread count).
  template <class V, class F>
  int run_mapping(Run& run, F eval) {
    auto bytes = geom::read_file(mapping_, uint64_t(4) << 30);
    if (!bytes) return fail(bytes.status());
    run.add_input(mapping_, *bytes);
    geom::Result<geom::PointPairs<V>> pairs = geom::Status();
    if constexpr (std::tuple_size_v<V> == 2) pairs = geom::parse_point_pairs2(*bytes, mapping_);
    else pairs = geom::parse_point_pairs3(*bytes, mapping_);
    if (!pairs) return fail(pairs.status());
    const std::vector<V>&ms = pairs->m, &ss = pairs->s;
    const std::vector<int64_t>& lines = pairs->lines;
    std::vector<double> err(ms.size());
    std::vector<V> vp(ms.size());
    std::vector<char> ok(ms.size());
    tbb::parallel_for(size_t(0), ms.size(), [&](size_t i) {
      auto [a, v, valid] = eval(ms[i], ss[i]);
      err[i] = a, vp[i] = v, ok[i] = valid;
    });
    size_t worst = 0, invalid = 0;
    json bad = json::array();
    for (size_t i = 0; i < ms.size(); ++i) {
      if (err[i] > err[worst]) worst = i;
      if (!ok[i]) {
        ++invalid;
        if (bad.size() < 20) bad.push_back(lines[i]);
      }
    }
    json rep = {{"pairs", ms.size()}, {"invalid_pairs", invalid}, {"invalid_lines", bad}};
    if (!ms.empty()) {
      rep["max_error"] = angle_json(err[worst]);
      rep["worst_pair"] = {{"index", worst}, {"line", lines[worst]}, {"m", ms[worst]}, {"s", ss[worst]}};
      rep["max_viewpoint"] = vp[worst];
    }
    run.report()["mapping"] = rep;
    if (!run.common().json) {
      if (ms.empty()) std::printf("mapping: no pairs\n");
      else
        std::printf("mapping: %zu pairs, max error %.12g deg at line %lld, %zu invalid under %g deg\n", ms.size(),
                    geom::rad_to_deg(err[worst]), static_cast<long long>(lines[worst]), invalid, theta_deg_);
    }
    return invalid ? kExitCheckFailed : kExitOk;
  }

  static std::string join(const json& a) {
    std::string s;
    for (const auto& x : a) s += (s.empty() ? "" : ", ") + x.dump();
    return s;
  }

  std::vector<double> point_, segs_, viewpoints_, halfspaces_, planes_, dir_, test_, face_, normal_;
  std::string viewcell_path_, in_format_, svg_, out_, mapping_;
  double theta_deg_ = 0, theta_ = 0, clip_ = 0;
  int region_n_ = 0;
  bool dim3_ = false;
  geom::ValidityOptions opts_;
  geom::Viewcell2 cell2_;
  geom::Viewcell3 cell3_;
};

}  // namespace

std::unique_ptr<Command> make_validity_command() { return std::make_unique<ValidityCommand>(); }

}  // namespace cli
