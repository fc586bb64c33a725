// `viscell simplify IN...`: batch simplification, the view-dependent method
// with its proven angular error beside QEM, OpenMesh and meshoptimizer, each
// output measured by the same independent evaluation (check/simplify_check.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "batch_input.h"
#include "check/simplify_check.h"
#include "cli.h"
#include "geom/file_util.h"
#include "geom/io.h"
#include "geom/simplify.h"
#include "geom/stopwatch.h"
#include "geom/validity.h"
#include "geom/vec.h"
#include "mesh_input.h"

namespace cli {
namespace {

namespace fs = std::filesystem;

nlohmann::json deg_or_null(double rad) {
  return std::isfinite(rad) ? nlohmann::json(geom::rad_to_deg(rad)) : nlohmann::json(nullptr);
}
nlohmann::json point_json(const geom::Vec3d& v) { return {v[0], v[1], v[2]}; }

// The smallest angle one pixel subtends in a W×H image of vertical field of view F (at the image border).
double pixel_angle(double fov_rad, int w, int h) {
  const double tv = std::tan(fov_rad / 2), th = tv * double(w) / double(h);
  const double av = std::atan(tv) - std::atan(tv * (1 - 2.0 / h));
  const double ah = std::atan(th) - std::atan(th * (1 - 2.0 / w));
  return std::min(av, ah);
}

class SimplifyCommand : public Command {
 public:
  const char* name() const override { return "simplify"; }
  const char* summary() const override {
    return "batch simplification; --method vd proves the angular error seen from a viewcell <= theta";
  }
  void add_options(CLI::App& app) override {
    app.footer(
        "Boundaries, UV/normal seams and material borders never move; per-vertex attributes are\n"
        "interpolated along the mapping; materials are kept. Every output is measured by the same\n"
        "independent evaluation (sampled viewpoints x surface points; vd: its own mapping, the others:\n"
        "closest points): measured_error_deg beside proven_error_deg in each asset's JSON row.");
    app.add_option("inputs", inputs_, "meshes or folders of meshes (" + geom::mesh_format_list() + ")")->required();
    add_in_format_option(app, in_format_);
    app.add_option("--out", out_,
                   "output mesh (one input; default NAME.simplified.EXT in the working folder); - writes standard "
                   "output (with --out-format; the report then goes to standard error)");
    app.add_option("--out-dir", out_dir_, "output folder (several inputs or folders: their structure is kept)");
    app.add_option("--out-format", out_format_, "output format (default: each input's own)")
        ->check(CLI::IsMember(geom::enum_names(geom::kMeshFormatNames)));
    app.add_option("--method", method_name_,
                   "vd (proven angular error from the viewcell), qem (the same collapses, no view test), "
                   "openmesh (OpenMesh's decimater), meshopt (meshoptimizer); default: vd with a viewcell, else qem")
        ->check(CLI::IsMember(geom::enum_names(geom::kSimplifyMethodNames)));
    viewcell_.add_options(app);
    app.add_option("--theta-deg", theta_deg_, "the error bound in degrees, in (0, 90)");
    app.add_option("--pixels", pixels_, "the bound in pixels of a --fov-deg/--res camera (instead of --theta-deg)");
    app.add_option("--fov-deg", fov_deg_, "vertical field of view for --pixels");
    app.add_option("--res", res_, "image size W H for --pixels")->expected(2);
    app.add_option("--target-triangles", target_, "stop at this many triangles");
    app.add_option("--ratio", ratio_,
                   "stop at this fraction of each input's triangles, in (0, 1]; 0.5 when no other stop rule is given");
    app.add_option("--out-mapping", mapping_out_,
                   "vd, one input: the image of each input vertex, 'mx my mz sx sy sz' per line in input order");
    app.add_option("--max-subdivision", opts_.max_subdivision,
                   "vd with points or polygons: subdivisions of a piece before a collapse counts as undecided")
        ->check(CLI::Range(0, 8))
        ->capture_default_str();
    app.add_flag("--closest-images", opts_.closest_images,
                 "vd with a bound: map pieces by orthogonal projection onto their triangle where that is proven "
                 "(no drift along the surface), else by the star's projection");
    app.add_option("--function", function_name_,
                   "vd: pieces (the simplification function piece by piece: closed-form bounds, the whole mapping "
                   "evaluated) or bound (one displacement bound per triangle: much faster and smaller, a looser "
                   "proof; evaluated at the vertices)")
        ->check(CLI::IsMember(geom::enum_names(geom::kSimplifyFunctionNames)))
        ->capture_default_str();
    app.add_option("--passes", opts_.passes, "vd with a bound: passes at theta/2^(passes-1), ..., theta/2, theta")
        ->check(CLI::Range(1, 8))
        ->capture_default_str();
    app.add_option("--order", order_name_,
                   "vd and qem: batched (passes over the edges sorted by cost, as meshoptimizer; fast) or greedy "
                   "(strict quadric order through a priority queue)")
        ->check(CLI::IsMember(geom::enum_names(geom::kCollapseOrderNames)))
        ->capture_default_str();
    app.add_option("--samples", samples_, "evaluation: original surface points measured (0: no evaluation)")
        ->capture_default_str();
    app.add_option("--viewpoint-density", density_, "evaluation: viewpoints per polygon edge and plane ring")
        ->check(CLI::Range(2, 256))
        ->capture_default_str();
    app.add_flag("--evaluate", evaluate_,
                 "measure a given simplification instead: inputs ORIG SIMPLIFIED, with a viewcell");
    app.add_option("--mapping", mapping_in_,
                   "with --evaluate: measure the pairs of this mapping file ('mx my mz sx sy sz' per line, as "
                   "--out-mapping writes) instead of closest points; the bound vd proves is over its mapping");
  }

  int execute(Run& run) override {
    if (auto s = build_viewcell(run); !s) return fail(s);
    if (auto s = resolve_theta(); !s) return fail(s);
    if (!mapping_in_.empty() && !evaluate_)
      return fail(geom::Status(geom::Error::kInvalidArgument, "--mapping needs --evaluate ORIG SIMPLIFIED"));
    if (evaluate_) return execute_evaluate(run);
    return execute_batch(run);
  }

 private:
  geom::Status build_viewcell(Run& run) { return viewcell_.build(run, cell_); }

  geom::Status resolve_theta() {
    if (pixels_ > 0) {
      if (theta_deg_ > 0) return geom::Status(geom::Error::kInvalidArgument, "give --theta-deg or --pixels, not both");
      if (!(fov_deg_ > 0 && fov_deg_ < 180) || res_.size() != 2 || res_[0] < 2 || res_[1] < 2)
        return geom::Status(geom::Error::kInvalidArgument, "--pixels needs --fov-deg in (0, 180) and --res W H (>= 2)");
      opts_.theta = pixels_ * pixel_angle(geom::deg_to_rad(fov_deg_), res_[0], res_[1]);
      theta_deg_ = geom::rad_to_deg(opts_.theta);
    } else if (theta_deg_ != 0) {
      if (!(theta_deg_ > 0 && theta_deg_ < 90))
        return geom::Status(geom::Error::kInvalidArgument, "--theta-deg must lie in (0, 90)");
      opts_.theta = geom::deg_to_rad(theta_deg_);
    }
    if (opts_.theta >= geom::kPi / 2)
      return geom::Status(geom::Error::kInvalidArgument, "the bound must be < 90 degrees");
    return {};
  }

  // Files to simplify, each with the path of its output (relative structure kept under --out-dir).
  geom::Status collect(BatchJobs& jobs) {
    auto rename = [&](fs::path rel) {
      if (!out_format_.empty()) rel.replace_extension("." + out_format_);
      return rel;
    };
    // One input and no --out: NAME.simplified.EXT in the working folder (inputs may be read-only).
    auto default_name = [&](const std::string& in) {
      const fs::path name = fs::path(in).filename();
      std::string ext = out_format_.empty() ? name.extension().string() : "." + out_format_;
      if (geom::format_from_path(in) == geom::MeshFormat::kAuto) ext = ".ply";
      return name.stem().string() + ".simplified" + ext;
    };
    return collect_batch_jobs(inputs_, out_, out_dir_, rename, default_name, jobs, &default_out_);
  }

  int execute_batch(Run& run) {
    if (auto o = geom::parse_collapse_order(order_name_); !o) return fail(for_flag("--order", o.status()));
    else opts_.order = *o;
    if (auto f = geom::parse_simplify_function(function_name_); !f) return fail(for_flag("--function", f.status()));
    else opts_.function = *f;
    if (!method_name_.empty()) {
      auto m = geom::parse_simplify_method(method_name_);
      if (!m) return fail(for_flag("--method", m.status()));
      opts_.method = *m;
    } else {
      opts_.method = cell_.empty() ? geom::SimplifyMethod::kQem : geom::SimplifyMethod::kVd;
      if (cell_.empty())
        run.warn("no_viewcell", "no viewcell given: method qem, no angular error is proven or measured");
    }
    if (opts_.method == geom::SimplifyMethod::kVd && cell_.empty())
      return fail(geom::Status(geom::Error::kInvalidArgument,
                               "method vd needs a viewcell: --viewcell, --halfspace, --plane or --eye"));
    if (ratio_ != 0 && !(ratio_ > 0 && ratio_ <= 1))
      return fail(geom::Status(geom::Error::kInvalidArgument, "--ratio must lie in (0, 1]"));
    if (ratio_ != 0 && target_ != 0)
      return fail(geom::Status(geom::Error::kInvalidArgument, "give --target-triangles or --ratio, not both"));
    if (opts_.theta == 0 && target_ == 0 && ratio_ == 0) {
      // No stop rule at all: halve every input, as other simplifiers' defaults do.
      ratio_ = 0.5;
      run.warn("default_ratio",
               "no --theta-deg, --target-triangles or --ratio: simplifying to half the triangles (--ratio 0.5)");
    }
    if (opts_.theta > 0 && opts_.method != geom::SimplifyMethod::kVd && target_ == 0 && ratio_ == 0)
      return fail(geom::Status(geom::Error::kInvalidArgument,
                               std::string("method ") + geom::to_string(opts_.method) +
                                   " cannot stop at an angle: give --target-triangles or --ratio"));
    BatchJobs jobs;
    if (auto s = collect(jobs); !s) return fail(s);
    if (default_out_) run.warn("default_output", "no --out: writing " + jobs[0].second);
    if (out_ == "-") {  // the mesh goes to standard output, the summary or report to standard error
      if (out_format_.empty())
        return fail(geom::Status(geom::Error::kInvalidArgument, "--out -: standard output needs --out-format"));
      if (geom::Status s = reserve_stdout_for_data_output(); !s) return fail(s);
    }
    if (!mapping_out_.empty() && (jobs.size() != 1 || opts_.method != geom::SimplifyMethod::kVd))
      return fail(geom::Status(geom::Error::kInvalidArgument, "--out-mapping needs method vd and one input"));
    opts_.progress = run.progress_sink();
    // The mapping is what grows: give it half of --max-memory (the rest is the meshes and the evaluation).
    opts_.max_mapping_bytes = run.memory_limit() / 2;
    // The whole mapping is only sampled by the evaluation (the mapping file is per vertex).
    opts_.keep_pieces = samples_ > 0 && !cell_.empty();
    auto& rows = run.report()["assets"] = nlohmann::json::array();
    run.report()["method"] = geom::to_string(opts_.method);
    run.report()["theta_deg"] = opts_.theta > 0 ? nlohmann::json(theta_deg_) : nlohmann::json(nullptr);
    size_t failed = 0, violated = 0;
    for (const auto& [in, out] : jobs) {
      nlohmann::json row = {{"input", in}, {"output", out.empty() ? nlohmann::json(nullptr) : nlohmann::json(out)}};
      geom::Status s = simplify_one(run, in, out, row, &violated);
      if (!s) {
        ++failed;
        row["error"] = s.to_string();
        const std::string msg = s.to_string();
        print_error(msg.rfind(in, 0) == 0 ? msg : in + ": " + msg);
      }
      rows.push_back(row);
    }
    run.report()["failed"] = failed;
    run.report()["guarantee_violations"] = violated;
    if (!run.common().json && !run.common().quiet) print_table(rows);
    if (violated) print_error(std::to_string(violated) + " output(s) measured above the proven bound");
    return failed || violated ? kExitCheckFailed : kExitOk;
  }

  geom::Status simplify_one(Run& run, const std::string& in, const std::string& out, nlohmann::json& row,
                            size_t* violated) {
    auto mesh = read_input_mesh(run, in, in_format_, false);
    if (!mesh) return mesh.status();
    geom::SimplifyOptions o = opts_;
    if (ratio_ > 0) o.target_triangles = std::max<size_t>(1, size_t(std::ceil(ratio_ * double(mesh->num_triangles()))));
    else o.target_triangles = target_;
    geom::SimplifyStats st;
    geom::Stopwatch clock;
    auto res = geom::simplify(*mesh, cell_, o, &st);
    const double ms = clock.ms();
    if (!res) return res.status();
    run.add_timing("simplify", ms);
    row["triangles_in"] = st.input_triangles;
    row["triangles_out"] = st.output_triangles;
    row["time_ms"] = ms;
    row["proven_error_deg"] = deg_or_null(st.proven_error);
    row["reached_target"] = st.reached_target;
    row["stats"] = {{"collapses", st.collapses},
                    {"evaluated", st.evaluated},
                    {"refused_topology", st.refused_topology},
                    {"refused_fold", st.refused_fold},
                    {"refused_error", st.refused_error},
                    {"refused_undecided", st.refused_undecided},
                    {"corners_double", st.corners_double},
                    {"corners_exact", st.corners_exact},
                    {"pieces_distance", st.pieces_distance},
                    {"pieces_halfspace", st.pieces_halfspace},
                    {"pieces_subdivided", st.pieces_subdivided},
                    {"pieces_relaxed", st.pieces_relaxed},
                    {"triangles_bounded", st.triangles_bounded},
                    {"pieces", st.pieces}};
    row["stopped_by_memory"] = st.stopped_by_memory;
    row["mapping_bytes"] = st.mapping_bytes;
    if (st.stopped_by_memory)
      run.warn("stopped_by_memory", in + ": stopped at " + std::to_string(st.output_triangles) +
                                        " triangles: the simplification function reached half of --max-memory (" +
                                        std::to_string(st.mapping_bytes >> 20) +
                                        " MiB); the output is proven, but not as far as theta allows (--function "
                                        "bound keeps one displacement ball per triangle instead of the pieces: far "
                                        "less memory, a looser proof)");
    if (o.target_triangles && !st.reached_target && !st.stopped_by_memory) {
      // Say what stopped it: the bound (vd), or the collapses the rules allow.
      const std::string why =
          opts_.method == geom::SimplifyMethod::kVd
              ? "no further collapse is proven within theta: " + std::to_string(st.refused_error) +
                    " refused by the bound, " + std::to_string(st.refused_undecided) + " undecided, " +
                    std::to_string(st.refused_fold) + " folding the star's projection, " +
                    std::to_string(st.refused_topology) + " by topology"
              : "no collapse left that keeps the mesh manifold and unfolded (boundaries, non-manifold edges and seam "
                "junctions stay)";
      run.warn("target_not_reached", in + ": stopped at " + std::to_string(st.output_triangles) +
                                         " triangles, above the target " + std::to_string(o.target_triangles) + " (" +
                                         why + ")");
    }
    if (samples_ > 0 && !cell_.empty()) {
      StageTimer t(run, "evaluate");
      geom::Stopwatch ec;
      const geom::Box3 box = geom::bounding_box(*mesh);
      const auto viewpoints = check::sample_viewpoints(cell_, box.min, box.max, density_);
      auto closest = check::closest_point_images(*mesh, res->mesh, samples_, run.common().seed);
      if (!closest) return closest.status();
      const auto ev_closest = check::evaluate_images(*closest, cell_, viewpoints, nullptr);
      check::SimplifyEvaluation ev = ev_closest;
      const char* with = "closest point";
      if (!res->pieces.empty()) {
        ev = check::evaluate_images(mapping_samples(*res), cell_, viewpoints, &res->mesh);
        row["max_image_offset"] = ev.max_image_offset;
        with = "the simplification function";
      } else if (!res->vertex_images.empty()) {
        // Function bound keeps no pieces: the function at the input vertices.
        ev = check::evaluate_images(vertex_samples(*mesh, *res), cell_, viewpoints, &res->mesh);
        row["max_image_offset"] = ev.max_image_offset;
        with = "the simplification function at the vertices";
      }
      row["measured_error_deg"] = geom::rad_to_deg(ev.max_error);
      row["measured_with"] = with;
      row["worst_viewpoint"] = point_json(ev.worst_viewpoint);
      row["worst_point"] = point_json(ev.worst_point);
      row["worst_image"] = point_json(ev.worst_image);
      row["closed_form_error_deg"] = geom::rad_to_deg(ev.closed_form_max_error);
      row["measured_error_closest_deg"] = geom::rad_to_deg(ev_closest.max_error);
      row["evaluated_pairs"] = ev.pairs;
      row["viewpoints"] = ev.viewpoints;
      row["evaluate_ms"] = ec.ms();
      if (opts_.method == geom::SimplifyMethod::kVd && opts_.theta > 0 &&
          std::max(ev.max_error, ev.closed_form_max_error) > opts_.theta * (1 + 1e-9)) {
        ++*violated;
        row["guarantee_violated"] = true;
      }
    } else {
      row["measured_error_deg"] = nullptr;
      row["worst_viewpoint"] = nullptr;
    }
    if (!out.empty()) {
      StageTimer t(run, "write");
      geom::WriteOptions wo;
      wo.format = out_format_.empty() ? geom::format_from_path(out) : *geom::parse_mesh_format(out_format_);
      if (wo.format == geom::MeshFormat::kAuto)
        return geom::Status(geom::Error::kInvalidArgument, "cannot tell the output format of '" + out + "'");
      if (same_file(in, out)) return geom::Status(geom::Error::kInvalidArgument, "refusing to overwrite the input");
      std::error_code ec;
      if (fs::path(out).has_parent_path()) fs::create_directories(fs::path(out).parent_path(), ec);
      if (auto s = geom::write_mesh(out, res->mesh, wo); !s) return s;
      run.add_output(out, geom::to_string(wo.format));
    }
    if (!mapping_out_.empty()) return write_mapping(run, *mesh, *res);
    return {};
  }

  // The simplification function sampled at every piece's corners and centroid (evenly thinned to --samples).
  check::PointImages mapping_samples(const geom::SimplifyResult& r) const {
    size_t total = 0;
    for (const auto& p : r.pieces) total += p.points.size() + 1;
    // Sample k of the sequence is its (k·total/samples)-th pair: picked while walking, without
    // building the whole sequence (tens of millions of pairs on a large mesh).
    const size_t n = std::min(total, samples_);
    check::PointImages kept;
    kept.points.reserve(n);
    kept.images.reserve(n);
    size_t at = 0, k = 0;
    auto take = [&](const geom::Vec3d& m, const geom::Vec3d& s) {
      if (k < n && at == (n == total ? k : k * total / samples_))
        kept.points.push_back(m), kept.images.push_back(s), ++k;
      ++at;
    };
    for (const auto& p : r.pieces) {
      geom::Vec3d cp{0, 0, 0}, cq{0, 0, 0};
      for (size_t i = 0; i < p.points.size(); ++i) {
        take(p.points[i], p.images[i]);
        cp = geom::axpy(cp, 1.0 / double(p.points.size()), p.points[i]);
        cq = geom::axpy(cq, 1.0 / double(p.points.size()), p.images[i]);
      }
      take(cp, cq);
    }
    return kept;
  }

  // The input vertices used by a triangle and their images, evenly thinned to --samples.
  check::PointImages vertex_samples(const geom::Mesh& input, const geom::SimplifyResult& r) const {
    std::vector<char> used(input.positions.size(), 0);
    for (const geom::Tri& t : input.triangles)
      for (uint32_t v : t) used[v] = 1;
    std::vector<uint32_t> ids;
    for (uint32_t v = 0; v < used.size(); ++v)
      if (used[v] && v < r.vertex_images.size()) ids.push_back(v);
    const size_t n = std::min(ids.size(), samples_);
    check::PointImages kept;
    for (size_t k = 0; k < n; ++k) {
      const uint32_t v = ids[k * ids.size() / n];
      kept.points.push_back(input.positions[v]);
      kept.images.push_back(r.vertex_images[v]);
    }
    return kept;
  }

  geom::Status write_mapping(Run& run, const geom::Mesh& input, const geom::SimplifyResult& r) {
    std::FILE* f = std::fopen(mapping_out_.c_str(), "w");
    if (!f) return geom::Status(geom::Error::kIo, "cannot write '" + mapping_out_ + "'");
    std::fprintf(f, "# viscell simplify: image of each input vertex on the simplified surface\n# mx my mz sx sy sz\n");
    for (size_t v = 0; v < input.positions.size(); ++v) {
      // Vertices no triangle uses keep their place.
      const geom::Vec3d& p = input.positions[v];
      const geom::Vec3d s = v < r.vertex_images.size() ? r.vertex_images[v] : p;
      std::fprintf(f, "%.17g %.17g %.17g %.17g %.17g %.17g\n", p[0], p[1], p[2], s[0], s[1], s[2]);
    }
    if (std::fclose(f) != 0) return geom::Status(geom::Error::kIo, "cannot write '" + mapping_out_ + "'");
    run.add_output(mapping_out_, "mapping");
    return {};
  }

  int execute_evaluate(Run& run) {
    if (inputs_.size() != 2)
      return fail(geom::Status(geom::Error::kInvalidArgument, "--evaluate takes ORIG SIMPLIFIED"));
    if (cell_.empty())
      return fail(geom::Status(geom::Error::kInvalidArgument,
                               "--evaluate needs a viewcell (--viewcell, --halfspace, --plane, --eye)"));
    auto orig = read_input_mesh(run, inputs_[0], in_format_, false);
    if (!orig) return fail(orig.status());
    auto simp = read_input_mesh(run, inputs_[1], in_format_, false);
    if (!simp) return fail(simp.status());
    StageTimer t(run, "evaluate");
    const geom::Box3 box = geom::bounding_box(*orig);
    const auto viewpoints = check::sample_viewpoints(cell_, box.min, box.max, density_);
    geom::Result<check::PointImages> pairs =
        mapping_in_.empty()
            ? check::closest_point_images(*orig, *simp, std::max<size_t>(samples_, 1), run.common().seed)
            : read_mapping_pairs(run);
    if (!pairs) return fail(pairs.status());
    // With a mapping, also how far its images lie from the simplified surface (a wrong file shows there).
    const auto ev = check::evaluate_images(*pairs, cell_, viewpoints, mapping_in_.empty() ? nullptr : &*simp);
    auto& r = run.report();
    r["triangles_in"] = orig->num_triangles();
    r["triangles_out"] = simp->num_triangles();
    r["measured_error_deg"] = geom::rad_to_deg(ev.max_error);
    r["measured_with"] = mapping_in_.empty() ? "closest point" : "mapping";
    if (!mapping_in_.empty()) r["max_image_offset"] = ev.max_image_offset;
    r["worst_viewpoint"] = point_json(ev.worst_viewpoint);
    r["worst_point"] = point_json(ev.worst_point);
    r["worst_image"] = point_json(ev.worst_image);
    r["closed_form_error_deg"] = geom::rad_to_deg(ev.closed_form_max_error);
    r["evaluated_pairs"] = ev.pairs;
    r["viewpoints"] = ev.viewpoints;
    const bool over = opts_.theta > 0 && ev.max_error > opts_.theta;
    if (opts_.theta > 0) r["within_theta"] = !over;
    if (!run.common().json && !run.common().quiet)
      std::printf(
          "measured error %.6g deg (closed form over the same pairs %.6g deg) over %zu points x %zu viewpoints\n",
          geom::rad_to_deg(ev.max_error), geom::rad_to_deg(ev.closed_form_max_error), ev.pairs, ev.viewpoints);
    return over ? kExitCheckFailed : kExitOk;
  }

  geom::Result<check::PointImages> read_mapping_pairs(Run& run) const {
    auto bytes = geom::read_file(mapping_in_, uint64_t(4) << 30);
    if (!bytes) return bytes.status();
    run.add_input(mapping_in_, *bytes);
    auto pp = geom::parse_point_pairs3(*bytes, mapping_in_);
    if (!pp) return pp.status();
    check::PointImages pairs;
    pairs.points = std::move(pp->m);
    pairs.images = std::move(pp->s);
    return pairs;
  }

  static void print_table(const nlohmann::json& rows) {
    std::printf("%-40s %10s %10s %12s %12s %10s\n", "asset", "tris in", "tris out", "proven deg", "measured deg", "ms");
    for (const auto& r : rows) {
      if (r.contains("error")) {
        std::printf("%-40s failed: %s\n", r["input"].get<std::string>().c_str(), r["error"].get<std::string>().c_str());
        continue;
      }
      auto num = [](const nlohmann::json& j) {
        return j.is_null() ? std::string("-") : std::to_string(j.get<double>());
      };
      std::printf("%-40s %10zu %10zu %12s %12s %10.1f\n", r["input"].get<std::string>().c_str(),
                  r["triangles_in"].get<size_t>(), r["triangles_out"].get<size_t>(), num(r["proven_error_deg"]).c_str(),
                  num(r["measured_error_deg"]).c_str(), r["time_ms"].get<double>());
    }
  }

  std::vector<std::string> inputs_;
  std::string in_format_, out_, out_dir_, out_format_, method_name_, mapping_out_, mapping_in_;
  std::string order_name_ = "batched", function_name_ = "pieces";
  ViewcellInput viewcell_;
  std::vector<int> res_;
  double theta_deg_ = 0, pixels_ = 0, fov_deg_ = 0, ratio_ = 0;
  size_t target_ = 0, samples_ = 10000;
  int density_ = 24;
  bool evaluate_ = false, default_out_ = false;
  geom::Viewcell3 cell_;
  geom::SimplifyOptions opts_;
};

}  // namespace

std::unique_ptr<Command> make_simplify_command() { return std::make_unique<SimplifyCommand>(); }

}  // namespace cli
