// `viscell repair IN OUT`: watertightness diagnosis, repair, fallback and
// verification (geom/watertight.h), with a JSON report.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cli.h"
#include "geom/io.h"
#include "geom/vec.h"
#include "geom/watertight.h"
#include "mesh_input.h"

namespace cli {
namespace {

nlohmann::json opt(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

class RepairCommand : public Command {
 public:
  const char* name() const override { return "repair"; }
  const char* summary() const override {
    return "make a mesh watertight (closed, manifold, outward, intersection-free) and verify it";
  }
  void add_options(CLI::App& app) override {
    add_mesh_input(app, "input", in_, in_format_);
    app.add_option("output", out_,
                   "output mesh (format from the extension unless --out-format); - writes standard output "
                   "(with --out-format; the report then goes to standard error)")
        ->required();
    app.add_option("--out-format", out_format_, "output format, overriding the extension")
        ->check(CLI::IsMember(geom::enum_names(geom::kMeshFormatNames)));
    app.add_option("--fill-holes", o_.fill_holes_max_edges,
                   "fill holes of at most this many boundary edges; larger ones are refused (0: no filling)")
        ->capture_default_str();
    app.add_option("--merge-tolerance", o_.merge_tolerance,
                   "merge vertices closer than this fraction of the bounding-box diagonal")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_flag("--no-merge", no_merge_, "do not merge near-duplicate vertices");
    app.add_flag("--no-remove-degenerate", no_degenerate_, "keep zero-area and duplicate triangles");
    app.add_flag("--no-soup-repair", no_soup_, "skip CGAL repair_polygon_soup / orient_polygon_soup");
    app.add_flag("--no-stitch", no_stitch_, "skip CGAL stitch_borders");
    app.add_flag("--no-split-non-manifold", no_split_, "skip CGAL duplicate_non_manifold_vertices");
    app.add_flag("--no-remove-self-intersections", no_si_, "skip CGAL experimental::remove_self_intersections");
    app.add_flag("--no-orient", no_orient_, "skip CGAL orient_to_bound_a_volume");
    app.add_option("--fallback", fallback_,
                   "when the locally repaired mesh fails a check: auto (arrangement, then alpha-wrap) | arrangement "
                   "(intersections resolved exactly, pieces kept by winding number: the input's triangles stay) | "
                   "alpha-wrap | vote | winding (voxel fields) | off")
        ->check(CLI::IsMember(geom::enum_names(geom::kRepairFallbackNames)))
        ->capture_default_str();
    app.add_option("--open-surfaces", open_surfaces_,
                   "boundary edges left after stitching: auto (default: a component whose area mostly bounds nothing "
                   "- a range scan, a single-sided sheet - becomes a thin closed shell, holes of the others are "
                   "filled) | shell (every open component becomes a shell: the input's triangles, an offset copy "
                   "behind them, reversed, and quads along the border) | fill (holes filled, the rest left to "
                   "--fallback) | refuse (exit 3 with the boundary-edge count)")
        ->check(CLI::IsMember(geom::enum_names(geom::kOpenSurfacesNames)))
        ->capture_default_str();
    app.add_option("--shell-thickness", o_.shell_thickness_relative,
                   "shell thickness as a fraction of the bounding-box diagonal (0: min(diag/1000, half the median "
                   "edge length of the sheet)); halved locally where the offset side would intersect")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--max-site-reports", o_.max_site_reports,
                   "located defects listed in the report's sites, with what was done there and its deviation")
        ->capture_default_str();
    app.add_option("--resolution", o_.resolution, "voxels along the longest side for the vote / winding fallbacks")
        ->check(CLI::Range(4, 512))
        ->capture_default_str();
    app.add_option("--alpha", o_.alpha_relative,
                   "alpha wrap: alpha as a fraction of the bounding-box diagonal (0: twice the median edge length, "
                   "within diag/100..diag/20)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--arrangement-time-limit", o_.arrangement_time_limit_s,
                   "seconds after which the arrangement's exact remeshing stops (auto then wraps); more than "
                   "2000 intersecting pairs per second of it are not started")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--max-triangles", o_.max_triangles,
                   "alpha wrap: redo with a larger alpha while the wrap has more triangles than this (0: no cap)")
        ->capture_default_str();
    app.add_option("--max-deviation", o_.max_deviation,
                   "fail (exit 3) when the output is farther from the input than this fraction of the diagonal "
                   "(sampled two-sided Hausdorff; 0: no limit)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--offset", o_.offset_relative, "alpha wrap: offset as a fraction of the bounding-box diagonal")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--check-resolution", o_.verify.voxel_resolution,
                   "grid of the three-axis voxel agreement check (0: skip)")
        ->check(CLI::Range(0, 512))
        ->capture_default_str();
    app.add_flag("--no-tetgen", no_tetgen_, "skip the TetGen check (the costliest)");
    app.add_flag("--no-hausdorff", no_hausdorff_, "skip the Hausdorff distance to the input");
    app.add_option("--hausdorff-samples", o_.hausdorff_samples,
                   "area-weighted sample points per side of the Hausdorff distance (plus every vertex)")
        ->capture_default_str();
    app.add_option("--self-intersection-max-pairs", o_.self_intersection_max_pairs,
                   "with a fallback, CGAL's experimental self-intersection removal is not attempted on more "
                   "intersecting pairs than this (0: no limit)")
        ->capture_default_str();
    app.add_option("--self-intersection-time-limit", o_.self_intersection_time_limit_s,
                   "seconds after which CGAL's experimental self-intersection removal is stopped")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_flag("--keep-failed", keep_failed_, "write the output even when it fails a check");
    app.add_flag("--check-only", check_only_, "diagnose only; OUT is not written (pass - as OUT)");
  }

  int execute(Run& run) override {
    if (in_ != "-" && out_ != "-" && same_file(in_, out_))
      return fail(geom::Status(geom::Error::kInvalidArgument, "refusing to overwrite the input '" + in_ + "'"));
    geom::WriteOptions wo;
    if (!check_only_) {
      if (!out_format_.empty()) {
        auto f = geom::parse_mesh_format(out_format_);
        if (!f) return fail(for_flag("--out-format", f.status()));
        wo.format = *f;
      } else {
        wo.format = geom::format_from_path(out_);
      }
      if (wo.format == geom::MeshFormat::kAuto)
        return fail(geom::Status(geom::Error::kInvalidArgument,
                                 "cannot tell the output format of '" + out_ + "' (use --out-format)"));
      // "-": the mesh goes to standard output, the summary or report to standard error.
      if (out_ == "-")
        if (geom::Status s = reserve_stdout_for_data_output(); !s) return fail(s);
    }
    auto mesh = read_input_mesh(run, in_, in_format_, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    auto& r = run.report();
    if (check_only_) {
      StageTimer t(run, "diagnose");
      geom::CheckOptions co;
      co.voxel_resolution = o_.verify.voxel_resolution;
      auto c = geom::check_watertight(*mesh, co);
      if (!c) return fail(c.status());
      r["before"] = report_json(*c);
      r["watertight"] = c->watertight();
      if (!run.common().json && !run.common().quiet) print_defects(*c);
      return c->watertight() ? kExitOk : kExitCheckFailed;
    }
    o_.merge_vertices = !no_merge_;
    o_.remove_degenerate = !no_degenerate_;
    o_.soup_repair = !no_soup_;
    o_.stitch = !no_stitch_;
    o_.split_non_manifold = !no_split_;
    o_.remove_self_intersections = !no_si_;
    o_.orient = !no_orient_;
    o_.verify.tetgen = !no_tetgen_;
    o_.hausdorff = !no_hausdorff_;
    auto fallback = geom::parse_repair_fallback(fallback_);
    if (!fallback) return fail(for_flag("--fallback", fallback.status()));
    o_.fallback = *fallback;
    auto open_surfaces = geom::parse_open_surfaces(open_surfaces_);
    if (!open_surfaces) return fail(for_flag("--open-surfaces", open_surfaces.status()));
    o_.open_surfaces = *open_surfaces;
    o_.progress = run.progress_sink();
    geom::Result<geom::RepairResult> res = geom::Status();
    {
      StageTimer t(run, "repair");
      res = geom::repair_watertight(*mesh, o_);
    }
    if (!res) return fail(res.status());
    r["before"] = report_json(res->before);
    nlohmann::json steps = nlohmann::json::array();
    for (const auto& s : res->steps) {
      steps.push_back({{"name", s.name},
                       {"applied", s.applied},
                       {"changed", s.changed},
                       {"detail", s.detail},
                       {"ms", s.ms},
                       {"vertices_after", s.vertices_after},
                       {"triangles_after", s.triangles_after}});
      run.add_timing(s.name, s.ms);
    }
    run.add_timing("diagnose", res->diagnose_ms);
    run.add_timing("verify", res->verify_total_ms);
    run.add_timing("measure", res->measure_ms);
    r["steps"] = steps;
    r["fallback_used"] = res->fallback_used;
    // A surface rebuilt from scratch is not the input's triangles: say so.
    if (res->fallback_used == "alpha-wrap" || res->fallback_used == "vote" || res->fallback_used == "winding")
      run.warn("repair_surface_replaced",
               "the output is a new surface (" + res->fallback_used +
                   "), not the input's triangles: its attributes (normals, UVs, colours, materials) are dropped");
    r["fallback_attempts"] = res->fallback_attempts;
    nlohmann::json site_list = nlohmann::json::array();
    for (const auto& sr : res->sites)
      site_list.push_back({{"kind", sr.site.kind},
                           {"point", sr.site.point},
                           {"size", sr.site.size},
                           {"radius", sr.site.radius},
                           {"action", sr.action},
                           {"new_triangles", sr.new_triangles},
                           {"removed_triangles", sr.removed_triangles},
                           {"deviation", sr.deviation}});
    r["sites"] = {{"total", res->sites_total},
                  {"located", res->before.sites.size()},
                  {"listed", res->sites.size()},
                  {"cap", o_.max_site_reports},
                  {"list", site_list}};
    const geom::OpenSurfacesReport& os = res->open_surfaces;
    r["open_surfaces"] = {{"policy", os.policy},
                          {"chosen", os.chosen},
                          {"reason", os.reason},
                          {"boundary_edges", os.boundary_edges},
                          {"open_components", os.open_components},
                          {"shelled_components", os.shelled_components},
                          {"shell_triangles", os.shell_triangles},
                          {"thickness", os.thickness},
                          {"min_thickness", os.min_thickness},
                          {"thinned_vertices", os.thinned_vertices},
                          {"shell_intersections", os.shell_intersections},
                          {"refused", os.refused}};
    r["unchanged"] = res->unchanged;
    const auto& v = res->verify;
    r["checks"] = {{"closed", v.closed},
                   {"manifold", v.manifold},
                   {"no_degenerate", v.no_degenerate},
                   {"oriented", v.oriented},
                   {"outward", v.outward},
                   {"self_intersection_free", v.self_intersection_free},
                   {"voxels_agree", v.voxels_agree},
                   {"voxel_disagreements", v.voxel_disagreements},
                   {"winding_violations", v.winding_violations},
                   {"tetgen", v.tetgen_ok},
                   {"tetgen_run", v.tetgen_run},
                   {"tets", v.tets},
                   {"tet_volume", v.tet_volume},
                   {"tetgen_expected_volume", v.tetgen_expected_volume},
                   {"tetgen_message", v.tetgen_message},
                   {"passed", v.passed()},
                   {"failed", v.failures()}};
    r["change"] = {{"hausdorff_in_to_out", opt(res->hausdorff_in_to_out)},
                   {"hausdorff_out_to_in", opt(res->hausdorff_out_to_in)},
                   {"hausdorff", res->hausdorff_in_to_out && res->hausdorff_out_to_in
                                     ? nlohmann::json(std::max(*res->hausdorff_in_to_out, *res->hausdorff_out_to_in))
                                     : nlohmann::json(nullptr)},
                   {"volume_before", opt(res->volume_before)},
                   {"volume_after", opt(res->volume_after)},
                   {"input_area_kept", res->input_area_kept},
                   {"vertices", res->mesh.num_vertices()},
                   {"triangles", res->mesh.num_triangles()},
                   {"max_deviation", o_.max_deviation},
                   {"within_deviation", res->within_deviation}};
    const bool passed = v.passed() && res->within_deviation;
    bool written = false;
    if (passed || keep_failed_) {
      StageTimer t(run, "write");
      geom::Status s = geom::write_mesh(out_, res->mesh, wo);
      if (!s) return fail(s);
      run.add_output(out_, geom::to_string(wo.format));
      written = true;
    }
    r["written"] = written;
    if (!run.common().json && !run.common().quiet) {
      print_defects(res->before);
      for (const auto& s : res->steps)
        if (s.applied) std::printf("  %s: %s\n", s.name.c_str(), s.detail.c_str());
      std::printf("%s -> %s: %zu triangles, %s%s\n", in_.c_str(), out_.c_str(), res->mesh.num_triangles(),
                  passed ? "all checks passed" : "checks failed:", passed ? "" : "");
      for (const auto& f : v.failures()) std::printf("  failed: %s\n", f.c_str());
      if (!res->within_deviation) std::printf("  failed: deviation above --max-deviation\n");
      if (os.chosen != "none") std::printf("  open surfaces: %s (%s)\n", os.chosen.c_str(), os.reason.c_str());
      if (!res->fallback_attempts.empty()) {
        std::printf("  fallbacks:");
        for (const auto& a : res->fallback_attempts) std::printf(" [%s]", a.c_str());
        std::printf("\n");
      }
      if (res->hausdorff_in_to_out && res->hausdorff_out_to_in) {
        const geom::Box3 box = geom::bounding_box(*mesh);
        const double d = std::max(*res->hausdorff_in_to_out, *res->hausdorff_out_to_in);
        std::printf("  distance to the input (sampled Hausdorff): %g, %.2g of the diagonal\n", d,
                    d / geom::dist(box.min, box.max));
      }
    }
    if (os.refused) {
      print_error("the surface is open: " + std::to_string(os.boundary_edges) + " boundary edges in " +
                  std::to_string(os.open_components) +
                  " components after stitching, and --open-surfaces refuse leaves them open (--open-surfaces fill "
                  "fills holes, shell makes a sheet a thin closed shell, auto picks per component)" +
                  (written ? " (written anyway: --keep-failed)" : "; not written"));
      return kExitCheckFailed;
    }
    if (!passed) {
      std::string f;
      for (const auto& x : v.failures()) f += (f.empty() ? "" : ", ") + x;
      if (!res->within_deviation)
        f += std::string(f.empty() ? "" : ", ") + "deviation (Hausdorff above --max-deviation " +
             std::to_string(o_.max_deviation) + " of the diagonal)";
      print_error("the repaired mesh fails: " + f + (written ? " (written anyway: --keep-failed)" : "; not written"));
      return kExitCheckFailed;
    }
    return kExitOk;
  }

 private:
  static nlohmann::json report_json(const geom::WatertightReport& w) {
    const auto& d = w.diag;
    nlohmann::json sites = nlohmann::json::array();
    for (const auto& s : w.sites)
      sites.push_back(
          {{"kind", s.kind}, {"point", s.point}, {"element", s.element}, {"other", s.other}, {"size", s.size}});
    return {{"vertices", d.vertices},
            {"triangles", d.triangles},
            {"components", d.components},
            {"boundary_edges", d.boundary_edges},
            {"boundary_loops", d.boundary_loops},
            {"non_manifold_edges", d.non_manifold_edges},
            {"non_manifold_vertices", d.non_manifold_vertices},
            {"duplicate_vertices", w.duplicate_vertices},
            {"duplicate_triangles", d.duplicate_triangles},
            {"zero_area_triangles", w.zero_area_triangles},
            {"needle_triangles", w.needle_triangles},
            {"cap_triangles", w.cap_triangles},
            {"inconsistent_edges", d.inconsistent_edges},
            {"inward", w.inward},
            {"self_intersections_checked", w.self_intersections_checked},
            {"self_intersecting_pairs", w.self_intersecting_pairs},
            {"voxel_resolution", w.voxel_resolution},
            {"voxel_disagreements", w.voxel_disagreements},
            {"winding_violations", w.winding_violations},
            {"volume", opt(d.volume)},
            {"watertight", w.watertight()},
            {"defects", w.defects()},
            {"sites", sites}};
  }
  static void print_defects(const geom::WatertightReport& w) {
    const auto d = w.defects();
    if (d.empty()) {
      std::printf("input: watertight\n");
      return;
    }
    std::printf("input defects:");
    for (const auto& x : d) std::printf(" %s", x.c_str());
    std::printf("\n");
  }

  std::string out_format_;
  std::string in_, out_, in_format_, fallback_ = "auto", open_surfaces_ = "auto";
  bool no_merge_ = false, no_degenerate_ = false, no_soup_ = false, no_stitch_ = false, no_split_ = false;
  bool no_si_ = false, no_orient_ = false, no_tetgen_ = false, no_hausdorff_ = false, keep_failed_ = false;
  bool check_only_ = false;
  geom::RepairOptions o_;
};

}  // namespace

std::unique_ptr<Command> make_repair_command() { return std::make_unique<RepairCommand>(); }

}  // namespace cli
