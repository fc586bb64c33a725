// `viscell bbc IN...`: batch billboard clouds, the original algorithm
// (Décoret et al. 2003, --epsilon) or the view-dependent one of thesis ch. 5
// §5.1 (a viewcell and --theta-deg), each output measured by the independent
// evaluation of check/simplify_check.h.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "batch_input.h"
#include "check/simplify_check.h"
#include "cli.h"
#include "geom/billboard_cloud.h"
#include "geom/io.h"
#include "geom/stopwatch.h"
#include "geom/validity.h"
#include "geom/vec.h"
#include "mesh_input.h"

namespace cli {
namespace {

namespace fs = std::filesystem;

nlohmann::json point_json(const geom::Vec3d& v) { return {v[0], v[1], v[2]}; }

const char* decision_name(geom::BillboardDecision d) {
  switch (d) {
    case geom::BillboardDecision::kEpsilon: return "epsilon";
    case geom::BillboardDecision::kIdentity: return "identity";
    case geom::BillboardDecision::kPlaneDouble: return "plane_closed_form";
    case geom::BillboardDecision::kPlaneExact: return "plane_exact_predicate";
    case geom::BillboardDecision::kDistance: return "distance_bound";
    case geom::BillboardDecision::kHalfspace: return "separating_halfspace";
    case geom::BillboardDecision::kSubdivided: return "subdivided_bound";
  }
  return "?";
}

const char* origin_name(geom::Billboard::Origin o) {
  switch (o) {
    case geom::Billboard::Origin::kCentre: return "bin_centre";
    case geom::Billboard::Origin::kFit: return "least_squares";
    case geom::Billboard::Origin::kFace: return "own_face";
  }
  return "?";
}

class BbcCommand : public Command {
 public:
  const char* name() const override { return "bbc"; }
  const char* summary() const override {
    return "billboard clouds: --epsilon (Decoret et al. 2003) or a viewcell and --theta-deg (view-dependent, "
           "proven within theta)";
  }
  void add_options(CLI::App& app) override {
    app.footer(
        "Each face is moved by the orthogonal projection onto its billboard's plane. Original method\n"
        "(--epsilon E): every vertex within E*R of its plane (R: the bounding-sphere radius). View-dependent\n"
        "(a viewcell and --theta-deg T): every point of every face proven within T of its projection from\n"
        "every viewpoint (planes / half-spaces: exact from the vertices; points / polygons: certified\n"
        "bounds, unproven faces refused). Output: each billboard is its minimal-area rectangle as two\n"
        "triangles with one material of a flat colour (the mean colour of its faces' materials and vertex\n"
        "colours; a distinct hue per billboard when the input has none). Textures, the atlas and the texel\n"
        "size are a later slice: the quads carry uvs but no texture. Every output is measured by the independent "
        "evaluation of `simplify` (sampled viewpoints\n"
        "x face points and their projections): max_error_deg in each asset's JSON row.");
    app.add_option("inputs", inputs_, "meshes or folders of meshes (" + geom::mesh_format_list() + ")")->required();
    add_in_format_option(app, in_format_);
    app.add_option("--out", out_, "output mesh (one input; default NAME.bbc.obj in the working folder)");
    app.add_option("--out-dir", out_dir_, "output folder (several inputs or folders: their structure is kept)");
    app.add_option("--out-format", out_format_, "output format: obj (+mtl), gltf or glb (default obj)")
        ->check(CLI::IsMember({"obj", "gltf", "glb"}));
    app.add_option("--epsilon", epsilon_,
                   "original method: the distance bound, relative to the bounding-sphere radius (0.01 when no bound "
                   "is given)");
    viewcell_.add_options(app);
    app.add_option("--theta-deg", theta_deg_, "view-dependent method: the error bound in degrees, in (0, 90)");
    app.add_option("--bins", bins_, "plane-space bins along theta (2 pi), phi (pi) and rho (R)")
        ->expected(3)
        ->capture_default_str();
    app.add_option("--max-planes", max_planes_,
                   "stop after this many billboards; the faces left stay triangles (0: none)")
        ->capture_default_str();
    app.add_option("--penalty", penalty_,
                   "weight of the penalty of planes that just miss a face (default: 10 original, 0 view-dependent)");
    app.add_option("--refine-levels", opts_.refine_levels, "halvings of the densest bin")
        ->check(CLI::Range(0, 20))
        ->capture_default_str();
    app.add_option("--max-subdivision", opts_.max_subdivision,
                   "view-dependent with points or polygons: subdivisions of a face before it is refused")
        ->check(CLI::Range(0, 8))
        ->capture_default_str();
    app.add_option("--samples", samples_, "evaluation: face points measured (0: no evaluation)")->capture_default_str();
    app.add_option("--viewpoint-density", density_, "evaluation: viewpoints per polygon edge and plane ring")
        ->check(CLI::Range(2, 256))
        ->capture_default_str();
  }

  int execute(Run& run) override {
    if (auto s = build_viewcell(run); !s) return fail(s);
    if (auto s = resolve_method(run); !s) return fail(s);
    BatchJobs jobs;
    if (auto s = collect(jobs); !s) return fail(s);
    if (default_out_) run.warn("default_output", "no --out: writing " + jobs[0].second);
    opts_.progress = run.progress_sink();
    auto& report = run.report();
    report["method"] = geom::to_string(opts_.method);
    report["theta_deg"] =
        opts_.method == geom::BillboardMethod::kViewDependent ? nlohmann::json(theta_deg_) : nlohmann::json(nullptr);
    report["theta_rad"] =
        opts_.method == geom::BillboardMethod::kViewDependent ? nlohmann::json(opts_.theta) : nlohmann::json(nullptr);
    report["epsilon"] =
        opts_.method == geom::BillboardMethod::kOriginal ? nlohmann::json(epsilon_) : nlohmann::json(nullptr);
    report["mapping"] = "orthogonal projection onto the billboard's plane";
    report["penalty_weight"] = opts_.penalty_weight >= 0
                                   ? opts_.penalty_weight
                                   : (opts_.method == geom::BillboardMethod::kViewDependent ? 0.0 : 10.0);
    report["bins"] = {opts_.bins[0], opts_.bins[1], opts_.bins[2]};
    report["textures"] = "none: flat colour per billboard (textures and atlas are a later slice)";
    auto& rows = report["assets"] = nlohmann::json::array();
    size_t failed = 0, violated = 0;
    for (const auto& [in, out] : jobs) {
      nlohmann::json row = {{"input", in}, {"output", out}};
      geom::Status s = one(run, in, out, row, &violated);
      if (!s) {
        ++failed;
        row["error"] = s.to_string();
        const std::string msg = s.to_string();
        print_error(msg.rfind(in, 0) == 0 ? msg : in + ": " + msg);
      }
      rows.push_back(row);
    }
    report["failed"] = failed;
    report["guarantee_violations"] = violated;
    if (!run.common().json && !run.common().quiet) print_table(rows);
    if (violated) print_error(std::to_string(violated) + " output(s) measured above theta");
    // One input that failed: its own status (a bad file is exit 2); batches: 3.
    if (failed && jobs.size() == 1) return exit_code_for(last_status_);
    return failed || violated ? kExitCheckFailed : kExitOk;
  }

 private:
  geom::Status build_viewcell(Run& run) { return viewcell_.build(run, cell_); }

  geom::Status resolve_method(Run& run) {
    if (theta_deg_ != 0 && epsilon_ != 0)
      return geom::Status(geom::Error::kInvalidArgument,
                          "give --theta-deg (view-dependent) or --epsilon (original), not both");
    if (theta_deg_ != 0) {
      if (!(theta_deg_ > 0 && theta_deg_ < 90))
        return geom::Status(geom::Error::kInvalidArgument, "--theta-deg must lie in (0, 90)");
      if (cell_.empty())
        return geom::Status(geom::Error::kInvalidArgument,
                            "--theta-deg needs a viewcell: --viewcell, --halfspace, --plane or --eye");
      opts_.method = geom::BillboardMethod::kViewDependent;
      opts_.theta = geom::deg_to_rad(theta_deg_);
    } else if (epsilon_ != 0) {
      if (!(epsilon_ > 0 && std::isfinite(epsilon_)))
        return geom::Status(geom::Error::kInvalidArgument, "--epsilon must be > 0");
      opts_.method = geom::BillboardMethod::kOriginal;
      opts_.epsilon = epsilon_;
      if (!cell_.empty())
        run.warn("viewcell_measures_only",
                 "--epsilon with a viewcell: the original method, the viewcell only "
                 "measures the angular error of the result");
    } else if (!cell_.empty()) {
      return geom::Status(geom::Error::kInvalidArgument,
                          "a viewcell needs --theta-deg T (view-dependent), or give --epsilon E (original)");
    } else {
      // No bound at all: the original method at 1 % of the bounding-sphere radius, said so.
      opts_.method = geom::BillboardMethod::kOriginal;
      opts_.epsilon = epsilon_ = 0.01;
      run.warn("default_epsilon",
               "no --epsilon or viewcell and --theta-deg: the original method with --epsilon 0.01 (1 % of the "
               "bounding-sphere radius)");
    }
    if (bins_.size() != 3) return geom::Status(geom::Error::kInvalidArgument, "--bins takes 3 numbers");
    for (int b : bins_)
      if (b < 2 || b > 1024) return geom::Status(geom::Error::kInvalidArgument, "--bins: each in [2, 1024]");
    opts_.bins = {bins_[0], bins_[1], bins_[2]};
    if (penalty_ >= 0) opts_.penalty_weight = penalty_;
    else if (penalty_ != -1) return geom::Status(geom::Error::kInvalidArgument, "--penalty must be >= 0");
    opts_.max_planes = max_planes_;
    return {};
  }

  geom::Status collect(BatchJobs& jobs) {
    if (!out_.empty()) {
      const geom::MeshFormat f =
          out_format_.empty() ? geom::format_from_path(out_) : *geom::parse_mesh_format(out_format_);
      if (f != geom::MeshFormat::kObj && f != geom::MeshFormat::kGltf && f != geom::MeshFormat::kGlb)
        return geom::Status(geom::Error::kInvalidArgument,
                            "--out: billboard clouds are written as .obj, .gltf or .glb");
    }
    const std::string ext = "." + (out_format_.empty() ? std::string("obj") : out_format_);
    auto rename = [&](fs::path rel) { return rel.replace_extension(ext); };
    auto default_name = [&](const std::string& in) { return fs::path(in).filename().stem().string() + ".bbc" + ext; };
    return collect_batch_jobs(inputs_, out_, out_dir_, rename, default_name, jobs, &default_out_);
  }

  // Face points and their projections: every face's vertices, then centroids and edge midpoints,
  // evenly thinned to --samples.
  check::PointImages pairs(const geom::Mesh& mesh, const geom::BillboardCloud& c) const {
    check::PointImages verts, extra;
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
      const int32_t b = c.face_billboard[f];
      if (b < 0) continue;
      const auto& bb = c.billboards[size_t(b)];
      const geom::Tri& t = mesh.triangles[f];
      geom::Vec3d cen{0, 0, 0};
      for (int k = 0; k < 3; ++k) {
        const geom::Vec3d& p = mesh.positions[t[size_t(k)]];
        verts.points.push_back(p);
        verts.images.push_back(geom::project_on_billboard(bb, p));
        cen = geom::axpy(cen, 1.0 / 3, p);
        const geom::Vec3d mid = geom::midpoint(p, mesh.positions[t[size_t((k + 1) % 3)]]);
        extra.points.push_back(mid);
        extra.images.push_back(geom::project_on_billboard(bb, mid));
      }
      extra.points.push_back(cen);
      extra.images.push_back(geom::project_on_billboard(bb, cen));
    }
    auto thin = [](check::PointImages& a, size_t n) {
      if (a.points.size() <= n) return;
      check::PointImages k;
      for (size_t i = 0; i < n; ++i) {
        const size_t j = i * a.points.size() / n;
        k.points.push_back(a.points[j]);
        k.images.push_back(a.images[j]);
      }
      a = std::move(k);
    };
    thin(verts, samples_);
    thin(extra, samples_ - verts.points.size());
    verts.points.insert(verts.points.end(), extra.points.begin(), extra.points.end());
    verts.images.insert(verts.images.end(), extra.images.begin(), extra.images.end());
    return verts;
  }

  geom::Status one(Run& run, const std::string& in, const std::string& out, nlohmann::json& row, size_t* violated) {
    last_status_ = run_one(run, in, out, row, violated);
    return last_status_;
  }

  geom::Status run_one(Run& run, const std::string& in, const std::string& out, nlohmann::json& row, size_t* violated) {
    auto mesh = read_input_mesh(run, in, in_format_, false);
    if (!mesh) return mesh.status();
    // Memory: per face its plane-space bin mask and geometry, per bin the densities (said before allocating).
    const uint64_t per_face =
        uint64_t(opts_.bins[0]) * uint64_t((opts_.bins[1] + 63) / 64) * 8 + 256 + (cell_.empty() ? 0 : 64);
    const uint64_t bins = uint64_t(opts_.bins[0]) * uint64_t(opts_.bins[1]) * uint64_t(opts_.bins[2] + 1) * 16;
    if (auto s = run.check_memory(per_face * mesh->num_triangles() + bins, "billboard cloud"); !s) return s;
    geom::BillboardStats st;
    geom::Stopwatch clock;
    auto res = geom::billboard_cloud(*mesh, cell_, opts_, &st);
    const double ms = clock.ms();
    if (!res) return res.status();
    run.add_timing("density", st.density_ms);
    run.add_timing("select", st.select_ms);
    run.add_timing("quads", st.quad_ms);
    const bool vd = opts_.method == geom::BillboardMethod::kViewDependent;
    row["method"] = geom::to_string(opts_.method);
    row["triangles_in"] = st.input_triangles;
    row["planes"] = st.planes;
    row["triangles_out"] = 2 * st.planes + st.kept;
    row["kept_triangles"] = st.kept;
    row["time_ms"] = ms;
    row["timings_ms"] = {{"density", st.density_ms}, {"select", st.select_ms}, {"quads", st.quad_ms}};
    row["radius"] = st.radius;
    row["centre"] = point_json(st.centre);
    if (!vd) {
      row["epsilon"] = epsilon_;
      row["epsilon_abs"] = st.epsilon_abs;
    }
    // The ε achieved: the largest distance of a vertex of an assigned face to its plane.
    row["epsilon_achieved_abs"] = st.max_distance;
    row["epsilon_achieved"] = st.max_distance / st.radius;
    nlohmann::json faces_per_plane = nlohmann::json::array(), boards = nlohmann::json::array();
    double quad_area = 0;
    for (const auto& b : res->billboards) {
      faces_per_plane.push_back(b.faces.size());
      quad_area += b.quad_area;
      boards.push_back(
          {{"normal", point_json(b.normal)},
           {"offset", b.offset},
           {"faces", b.faces.size()},
           {"faces_area", b.faces_area},
           {"quad", {point_json(b.quad[0]), point_json(b.quad[1]), point_json(b.quad[2]), point_json(b.quad[3])}},
           {"quad_area", b.quad_area},
           {"origin", origin_name(b.origin)}});
    }
    row["faces_per_plane"] = faces_per_plane;
    row["quad_area"] = quad_area;
    row["billboards"] = boards;
    nlohmann::json dec = nlohmann::json::object();
    for (size_t k = 0; k < st.decisions.size(); ++k) dec[decision_name(geom::BillboardDecision(k))] = st.decisions[k];
    row["decisions"] = dec;
    row["planes_from"] = {{"bin_centre", st.from_centre}, {"least_squares", st.from_fit}, {"own_face", st.from_face}};
    if (vd)
      row["face_tests"] = {{"certified", st.tests},
                           {"refused_invalid", st.refused_invalid},
                           {"refused_undecided", st.refused_undecided}};
    const geom::Mesh out_mesh = geom::billboard_mesh(*mesh, *res);
    row["max_error_deg"] = nullptr;
    if (samples_ > 0 && !cell_.empty()) {
      StageTimer t(run, "evaluate");
      geom::Stopwatch ec;
      const geom::Box3 box = geom::bounding_box(*mesh);
      const auto viewpoints = check::sample_viewpoints(cell_, box.min, box.max, density_);
      const auto ev = check::evaluate_images(pairs(*mesh, *res), cell_, viewpoints, &out_mesh);
      row["max_error_deg"] = geom::rad_to_deg(ev.max_error);
      row["max_error_rad"] = ev.max_error;
      row["measured_with"] = "sampled viewpoints x face vertices, centroids and edge midpoints, and their projections";
      row["closed_form_error_deg"] = geom::rad_to_deg(ev.closed_form_max_error);
      row["worst_viewpoint"] = point_json(ev.worst_viewpoint);
      row["worst_point"] = point_json(ev.worst_point);
      row["worst_image"] = point_json(ev.worst_image);
      row["max_image_offset"] = ev.max_image_offset;
      row["evaluated_pairs"] = ev.pairs;
      row["viewpoints"] = ev.viewpoints;
      row["evaluate_ms"] = ec.ms();
      if (vd && std::max(ev.max_error, ev.closed_form_max_error) > opts_.theta * (1 + 1e-9)) {
        ++*violated;
        row["guarantee_violated"] = true;
      }
    }
    if (!out.empty()) {
      StageTimer t(run, "write");
      geom::WriteOptions wo;
      wo.format = out_format_.empty() ? geom::format_from_path(out) : *geom::parse_mesh_format(out_format_);
      if (wo.format == geom::MeshFormat::kAuto) wo.format = geom::MeshFormat::kObj;
      if (fs::exists(out) && same_file(in, out))
        return geom::Status(geom::Error::kInvalidArgument, "refusing to overwrite the input");
      std::error_code ec;
      if (fs::path(out).has_parent_path()) fs::create_directories(fs::path(out).parent_path(), ec);
      if (auto s = geom::write_mesh(out, out_mesh, wo); !s) return s;
      run.add_output(out, geom::to_string(wo.format));
      if (wo.format == geom::MeshFormat::kObj) {
        const std::string mtl = (fs::path(out).parent_path() / (fs::path(out).stem().string() + ".mtl")).string();
        if (fs::exists(mtl)) run.add_output(mtl, "mtl");
      }
    }
    return {};
  }

  static void print_table(const nlohmann::json& rows) {
    std::printf("%-40s %10s %8s %12s %14s %10s\n", "asset", "tris in", "planes", "eps achieved", "max error deg", "ms");
    for (const auto& r : rows) {
      if (r.contains("error")) {
        std::printf("%-40s failed: %s\n", r["input"].get<std::string>().c_str(), r["error"].get<std::string>().c_str());
        continue;
      }
      const std::string err = r["max_error_deg"].is_null() ? "-" : std::to_string(r["max_error_deg"].get<double>());
      std::printf("%-40s %10zu %8zu %12.6g %14s %10.1f\n", r["input"].get<std::string>().c_str(),
                  r["triangles_in"].get<size_t>(), r["planes"].get<size_t>(), r["epsilon_achieved"].get<double>(),
                  err.c_str(), r["time_ms"].get<double>());
    }
  }

  std::vector<std::string> inputs_;
  std::string in_format_, out_, out_dir_, out_format_;
  ViewcellInput viewcell_;
  std::vector<int> bins_{32, 16, 32};
  double theta_deg_ = 0, epsilon_ = 0, penalty_ = -1;
  size_t max_planes_ = 0, samples_ = 20000;
  int density_ = 24;
  bool default_out_ = false;
  geom::Status last_status_;
  geom::Viewcell3 cell_;
  geom::BillboardOptions opts_;
};

}  // namespace

std::unique_ptr<Command> make_bbc_command() { return std::make_unique<BbcCommand>(); }

}  // namespace cli
