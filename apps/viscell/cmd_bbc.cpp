// `viscell bbc IN...`: batch billboard clouds, the original algorithm
// (Décoret et al. 2003, --epsilon) or the view-dependent one of thesis ch. 5
// §5.1 (a viewcell and --theta-deg), each output measured by the independent
// evaluation of check/simplify_check.h; textured billboards in an atlas
// (geom/billboard_texture.h) and side-by-side renders (bbc_render.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "batch_input.h"
#include "bbc_render.h"
#include "check/simplify_check.h"
#include "cli.h"
#include "geom/billboard_cloud.h"
#include "geom/billboard_texture.h"
#include "geom/file_util.h"
#include "geom/io.h"
#include "geom/stopwatch.h"
#include "geom/validity.h"
#include "geom/vec.h"
#include "mesh_input.h"
#include "vis/image_io.h"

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
        "triangles. --textures atlas (default): an RGBA chart per billboard, rasterized from its faces\n"
        "projected on it (material colour x vertex colour x PNG texture through the uvs, shading baked\n"
        "from --light-dir; alpha 0 where no face projects), packed into atlas pages NAME_atlasK.png beside\n"
        "the mesh (embedded in a .glb); OBJ+MTL carry map_Kd and map_d (the page's alpha is the mask), glTF\n"
        "alphaMode MASK and doubleSided. Texel size: --texel-size, else per billboard 2 d tan(A/2) with d\n"
        "its distance to the viewcell and A = --texel-deg (default theta/2; no viewcell: eps*R/2), scaled\n"
        "up alike when the charts exceed --max-texels. --textures none: one flat colour per billboard.\n"
        "Every output is\n"
        "measured by the independent evaluation of `simplify` (sampled viewpoints x face points and their\n"
        "projections): max_error_deg and worst_viewpoint in each asset's JSON row; --render-worst writes\n"
        "NAME.worst.png, the original and the cloud seen from that viewpoint side by side.");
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
    app.add_option("--textures", textures_,
                   "atlas: textured billboards (RGBA atlas pages); none: one flat colour per billboard")
        ->check(CLI::IsMember({"atlas", "none"}))
        ->capture_default_str();
    app.add_option("--texel-size", tex_.texel_size,
                   "world size of a texel for every billboard (0: from the viewcell and --texel-deg)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--texel-deg", texel_deg_,
                   "the angle a texel may subtend from the nearest viewpoint (0, the default: theta/2 for the "
                   "view-dependent method, so colour detail down to the error bound survives; the original "
                   "method with a viewcell: 60/1024, one pixel of a 60 deg, 1024-row camera)")
        ->check(CLI::Range(0.0, 45.0))
        ->capture_default_str();
    app.add_option("--max-texels", tex_.max_texels,
                   "cap on all charts' texels (4 bytes each); above it every texel grows alike")
        ->check(CLI::Range(uint64_t(256), uint64_t(1) << 30))
        ->capture_default_str();
    app.add_option("--page-side", tex_.max_page_side, "largest atlas page side in texels")
        ->check(CLI::Range(16, 16384))
        ->capture_default_str();
    app.add_option("--light-dir", light_,
                   "direction of the light baked into the textures (two-sided Lambert, ambient 0.35); default: "
                   "toward the viewcell's viewpoint nearest the scene, raised by 0.8 toward the up axis of "
                   "--render-up (no viewcell: mostly from above)")
        ->expected(3);
    app.add_flag("--no-shading", no_shading_, "textures hold the faces' colours only (no baked light)");
    app.add_flag("--draco", draco_, "glTF / GLB: KHR_draco_mesh_compression primitives");
    app.add_flag("--out-mapping", mapping_,
                 "write NAME.mapping.txt beside each output: every vertex of every assigned face and its projection "
                 "('mx my mz sx sy sz' per line, once per vertex and billboard), for `viscell validity --mapping` "
                 "(for plane and half-space viewcells the vertices decide the whole face)");
    app.add_flag("--render-worst", render_,
                 "write NAME.worst.png beside each output: the original and the billboard cloud seen from the "
                 "evaluation's worst viewpoint, side by side (the worst point marked)");
    app.add_option("--render-res", render_res_, "size of each of the two renders")->expected(2)->capture_default_str();
    app.add_option("--render-up", render_up_,
                   "the renders' up direction (default +Y for glTF inputs, which are Y-up, else +Z)")
        ->expected(3);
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
    report["textures"] = textures_;
    report["texel_deg"] = texel_deg_;
    report["texel_size"] = tex_.texel_size;
    report["max_texels"] = tex_.max_texels;
    report["page_side"] = tex_.max_page_side;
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
    // The texel angle: given, or half the error bound (the view-dependent method), or one pixel.
    texel_deg_rule_ = texel_deg_ > 0 ? "--texel-deg"
                      : opts_.method == geom::BillboardMethod::kViewDependent
                          ? "theta/2"
                          : "60/1024 (one pixel of a 60 deg, 1024-row camera)";
    if (texel_deg_ <= 0)
      texel_deg_ = opts_.method == geom::BillboardMethod::kViewDependent ? theta_deg_ / 2 : 60.0 / 1024;
    tex_.texel_angle = geom::deg_to_rad(texel_deg_);
    if (render_res_.size() != 2 || render_res_[0] < 16 || render_res_[1] < 16 || render_res_[0] > 8192 ||
        render_res_[1] > 8192)
      return geom::Status(geom::Error::kInvalidArgument, "--render-res: two sizes in [16, 8192]");
    if (render_ && (cell_.empty() || samples_ == 0))
      return geom::Status(geom::Error::kInvalidArgument,
                          "--render-worst needs the evaluation's worst viewpoint: a viewcell and --samples > 0");
    if (!light_.empty() && no_shading_)
      return geom::Status(geom::Error::kInvalidArgument, "give --light-dir or --no-shading, not both");
    if (!light_.empty() && !(geom::norm(geom::Vec3d{light_[0], light_[1], light_[2]}) > 0))
      return geom::Status(geom::Error::kInvalidArgument, "--light-dir must not be zero");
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
    // Textures: the input's PNG textures, then the atlas and the textured quads.
    std::vector<geom::RgbaImage> input_textures;
    geom::BillboardTextureOptions tex = tex_;
    tex.epsilon_abs = st.epsilon_abs;
    tex.light = light_direction(st, up_axis(in));
    tex.progress = opts_.progress;
    read_textures(run, in, *mesh, input_textures, tex.material_textures, row);
    geom::BillboardAtlas atlas;
    std::vector<std::string> page_names, pngs;
    geom::Mesh out_mesh;
    if (textures_ == "atlas") {
      StageTimer t(run, "textures");
      geom::BillboardTextureStats ts;
      auto a = geom::billboard_atlas(*mesh, *res, cell_, tex, &ts);
      if (!a) return a.status();
      atlas = std::move(*a);
      const std::string stem = out.empty() ? fs::path(in).stem().string() : fs::path(out).stem().string();
      for (size_t k = 0; k < atlas.pages.size(); ++k) {
        page_names.push_back(stem + "_atlas" + std::to_string(k) + ".png");
        auto png = vis::encode_png(to_png(atlas.pages[k]));
        if (!png) return png.status();
        pngs.push_back(std::move(*png));
      }
      out_mesh = geom::billboard_textured_mesh(*mesh, *res, atlas, page_names);
      nlohmann::json sizes = nlohmann::json::array();
      for (const auto& pg : atlas.pages) sizes.push_back({pg.width, pg.height});
      size_t png_bytes = 0;
      for (const auto& b : pngs) png_bytes += b.size();
      row["texture"] = {{"pages", atlas.pages.size()},
                        {"page_sizes", sizes},
                        {"chart_texels", ts.chart_texels},
                        {"texels", ts.page_texels},
                        {"bytes_rgba8", ts.bytes},
                        {"png_bytes", png_bytes},
                        {"covered_texels", ts.covered_texels},
                        {"texel_min", ts.texel_min},
                        {"texel_max", ts.texel_max},
                        {"texel_scale", ts.texel_scale},
                        {"texel_rule", tex_.texel_size > 0 ? "--texel-size"
                                       : cell_.empty()     ? "epsilon*R/2"
                                                           : "2 d tan(texel_deg/2), d the distance to the viewcell"},
                        {"texel_deg", texel_deg_},
                        {"texel_deg_rule", texel_deg_rule_},
                        {"light_dir", tex.light[0] == 0 && tex.light[1] == 0 && tex.light[2] == 0
                                          ? nlohmann::json(nullptr)
                                          : point_json(geom::normalized(tex.light))},
                        {"textured_faces", ts.textured_faces},
                        {"ms", ts.raster_ms}};
      if (ts.texel_scale > 1)
        run.warn("texel_size_capped", in + ": the charts exceeded --max-texels; every texel is " +
                                          std::to_string(ts.texel_scale) + " times the size asked for");
    } else {
      out_mesh = geom::billboard_mesh(*mesh, *res);
      row["texture"] = nullptr;
    }
    row["output_size"] = {
        {"triangles", 2 * st.planes + st.kept},
        {"texture_bytes_rgba8", row["texture"].is_null() ? 0 : row["texture"]["bytes_rgba8"].get<uint64_t>()}};
    row["max_error_deg"] = nullptr;
    geom::Vec3d worst_viewpoint{0, 0, 0}, worst_point{0, 0, 0};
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
      worst_viewpoint = ev.worst_viewpoint;
      worst_point = ev.worst_point;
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
      auto files = geom::encode_billboard_files(out_mesh, out, geom::to_string(wo.format), page_names, pngs, draco_);
      if (!files) return files.status();
      // The pages and the MTL first: the mesh appears last, once what it names is there.
      for (size_t k = files->size(); k-- > 0;) {
        const auto& f = (*files)[k];
        if (auto s = geom::write_file_atomic(f.path, f.bytes); !s) return s;
        run.add_output(f.path, f.kind);
      }
    }
    if (mapping_ && !out.empty()) {
      StageTimer t(run, "mapping");
      const std::string path = sibling(out, ".mapping.txt");
      std::string text = "# viscell bbc: each vertex of an assigned face and its projection on the face's billboard\n";
      // (billboard, vertex) once each, in that order.
      std::vector<uint64_t> keys;
      for (size_t f = 0; f < mesh->triangles.size(); ++f)
        if (res->face_billboard[f] >= 0)
          for (uint32_t v : mesh->triangles[f]) keys.push_back(uint64_t(res->face_billboard[f]) << 32 | v);
      std::sort(keys.begin(), keys.end());
      keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
      char line[160];
      for (uint64_t k : keys) {
        const geom::Vec3d& p = mesh->positions[uint32_t(k)];
        const geom::Vec3d q = geom::project_on_billboard(res->billboards[size_t(k >> 32)], p);
        std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g %.17g %.17g\n", p[0], p[1], p[2], q[0], q[1], q[2]);
        text += line;
      }
      const size_t pairs = keys.size();
      if (auto st2 = geom::write_file_atomic(path, text); !st2) return st2;
      run.add_output(path, "mapping");
      row["mapping"] = {{"path", path}, {"pairs", pairs}};
    }
    if (render_ && !row["max_error_deg"].is_null()) {
      StageTimer t(run, "render");
      const std::string png = render_path(in, out);
      const geom::Box3 box = geom::bounding_box(*mesh);
      const geom::Vec3d up = up_axis(in);
      RenderView view = view_of_box(worst_viewpoint, box.min, box.max, up, render_res_[0], render_res_[1]);
      view.marker = worst_point;
      view.mark = true;
      geom::BillboardTextureOptions cloud_colour = tex;
      if (textures_ == "atlas") {
        // The cloud's materials: the pages, then the kept faces' (the input's from index 0 on).
        std::vector<const geom::RgbaImage*> m;
        for (const auto& pg : atlas.pages) m.push_back(&pg);
        if (!mesh->materials.empty()) m.insert(m.end(), tex.material_textures.begin(), tex.material_textures.end());
        cloud_colour.material_textures = m;
      } else {
        cloud_colour.material_textures.clear();
      }
      const auto a = render_mesh(*mesh, tex, 0, view);
      const auto b = render_mesh(out_mesh, cloud_colour, textures_ == "atlas" ? 2 * res->billboards.size() : 0, view);
      if (auto s = vis::write_png(png, side_by_side(a, b)); !s) return s;
      run.add_output(png, "png");
      row["render"] = {{"path", png},          {"eye", point_json(view.eye)}, {"target", point_json(view.target)},
                       {"up", point_json(up)}, {"fov_deg", view.fov_deg},     {"size", {view.width, view.height}},
                       {"left", "original"},   {"right", "billboard cloud"},  {"marked", "the worst point"}};
    }
    return {};
  }

  // NAME.worst.png beside the output (or the input's name in the working folder).
  static std::string render_path(const std::string& in, const std::string& out) {
    if (out.empty()) return fs::path(in).stem().string() + ".worst.png";
    return sibling(out, ".worst.png");
  }
  // The file beside `out` with its extension replaced by `suffix`.
  static std::string sibling(const std::string& out, const std::string& suffix) {
    return (fs::path(out).parent_path() / (fs::path(out).stem().string() + suffix)).string();
  }

  static vis::PngImage to_png(const geom::RgbaImage& im) {
    vis::PngImage p;
    p.width = im.width, p.height = im.height, p.channels = 4;
    p.pixels.resize(im.rgba.size());
    for (size_t k = 0; k < im.rgba.size(); ++k) p.pixels[k] = float(im.rgba[k]) / 255.f;
    return p;
  }

  // The up axis of the renders and of the default light: --render-up, +Y for glTF (Y-up), else +Z.
  geom::Vec3d up_axis(const std::string& in) const {
    if (render_up_.size() == 3) return {render_up_[0], render_up_[1], render_up_[2]};
    const geom::MeshFormat f = in_format_.empty() ? geom::format_from_path(in) : *geom::parse_mesh_format(in_format_);
    return f == geom::MeshFormat::kGltf || f == geom::MeshFormat::kGlb ? geom::Vec3d{0, 1, 0} : geom::Vec3d{0, 0, 1};
  }

  // The baked light: --light-dir, none, or from the viewcell's viewpoint nearest the scene centre,
  // raised toward the up axis (a light from straight behind the viewer shows little relief).
  geom::Vec3d light_direction(const geom::BillboardStats& st, const geom::Vec3d& up) const {
    if (no_shading_) return {0, 0, 0};
    if (light_.size() == 3) return {light_[0], light_[1], light_[2]};
    const geom::Vec3d c = st.centre;
    double best = std::numeric_limits<double>::infinity();
    geom::Vec3d ref{0, 0, 0};
    auto offer = [&](const geom::Vec3d& v) {
      if (geom::dist(v, c) < best) best = geom::dist(v, c), ref = v;
    };
    for (const auto& p : cell_.points) offer(p);
    for (const auto& pl : cell_.planes)
      if (geom::norm(pl.normal) > 0) {
        const geom::Vec3d u = geom::normalized(pl.normal);
        offer(geom::axpy(c, -geom::dot(geom::sub(c, pl.point), u), u));
      }
    for (const auto& poly : cell_.polygons)
      for (const auto& v : poly) offer(v);
    const geom::Vec3d u = geom::norm(up) > 0 ? geom::normalized(up) : geom::Vec3d{0, 0, 1};
    if (best < std::numeric_limits<double>::infinity() && best > 0)
      return geom::axpy(geom::normalized(geom::sub(ref, c)), 0.8, u);
    return geom::axpy(geom::normalized(geom::Vec3d{0.5, 0.3, 0}), 1.2, u);
  }

  // The input's base-colour textures that are PNG files (relative to the input); the others are named.
  static void read_textures(Run& run, const std::string& in, const geom::Mesh& mesh,
                            std::vector<geom::RgbaImage>& storage, std::vector<const geom::RgbaImage*>& per_material,
                            nlohmann::json& row) {
    storage.assign(mesh.materials.size(), geom::RgbaImage{});
    per_material.assign(mesh.materials.size(), nullptr);
    nlohmann::json missing = nlohmann::json::array(), unread = nlohmann::json::array();
    size_t read = 0;
    for (size_t m = 0; m < mesh.materials.size(); ++m) {
      const std::string& t = mesh.materials[m].base_color_texture;
      if (t.empty()) continue;
      const fs::path p = fs::path(in).parent_path() / t;
      if (!fs::exists(p)) {
        missing.push_back(t);
        continue;
      }
      if (geom::lower_extension(p.string()) != "png") {
        unread.push_back(t);
        continue;
      }
      auto png = vis::read_png(p.string());
      if (!png) {
        unread.push_back(t);
        continue;
      }
      geom::RgbaImage& im = storage[m];
      im.width = png->width, im.height = png->height;
      im.rgba.resize(size_t(im.width) * size_t(im.height) * 4);
      for (size_t q = 0; q < size_t(im.width) * size_t(im.height); ++q)
        for (int k = 0; k < 4; ++k) {
          const int c = png->channels;
          const float v =
              c >= 3 ? (k < 3 ? png->pixels[q * size_t(c) + size_t(k)] : (c == 4 ? png->pixels[q * 4 + 3] : 1.f))
                     : (k < 3 ? png->pixels[q * size_t(c)] : (c == 2 ? png->pixels[q * 2 + 1] : 1.f));
          im.rgba[4 * q + size_t(k)] = uint8_t(std::lround(std::clamp(v, 0.f, 1.f) * 255.f));
        }
      per_material[m] = &im;
      ++read;
    }
    row["input_textures"] = {{"read", read}, {"missing", missing}, {"not_png", unread}};
    if (!missing.empty())
      run.warn("texture_missing", in + ": " + std::to_string(missing.size()) +
                                      " texture file(s) not found; those faces use their base colour");
    if (!unread.empty())
      run.warn("texture_not_read", in + ": " + std::to_string(unread.size()) +
                                       " texture(s) not PNG or unreadable; those faces use their base colour");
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
  geom::BillboardTextureOptions tex_;
  std::string textures_ = "atlas";
  double texel_deg_ = 0;
  std::string texel_deg_rule_;
  std::vector<double> light_, render_up_;
  std::vector<int> render_res_{512, 384};
  bool no_shading_ = false, draco_ = false, render_ = false, mapping_ = false;
};

}  // namespace

std::unique_ptr<Command> make_bbc_command() { return std::make_unique<BbcCommand>(); }

}  // namespace cli
