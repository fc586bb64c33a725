// `viscell shadows SCENE`: sample-based hard and soft shadows seen from a
// camera (thesis ch. 13; SPEC.md "Shadows seen from a camera"): the fraction
// of visible light samples per pixel as .exr (FLOAT V, NaN where the ray hits
// nothing) or .png (8-bit grey).
#include "cmd_shadows.h"

#include <cmath>
#include <cstdio>

#include "cmd_visibility.h"
#include "geom/diagnostics.h"
#include "geom/file_util.h"
#include "geom/vec.h"
#include "mesh_input.h"
#include "shadows_occlusion_textures.h"
#include "vis/image_io.h"

namespace cli {

void add_shadow_options(CLI::App& app, ShadowArgs& a) {
  add_mesh_input(app, "scene", a.mesh_path, a.in_format, "scene (casters and receivers)");
  app.add_option("--eye", a.eye, "camera position X Y Z")->expected(3)->required();
  app.add_option("--target", a.target, "point the camera looks at X Y Z")->expected(3)->required();
  app.add_option("--up", a.up, "up vector X Y Z (default +Z, or +Y when the view is along Z)")->expected(3);
  app.add_option("--fov-deg", a.fov_deg, "vertical field of view in degrees, in (0, 180)")->capture_default_str();
  app.add_option("--res", a.res, "image W H")->expected(2)->capture_default_str();
  add_light_options(app, a.light, /*with_point=*/true);
  app.add_option("--samples", a.samples, "light samples N in [1, 2^20] (a point light has one)")->capture_default_str();
  app.add_option("--pattern", a.pattern,
                 "light sample pattern over the light's (u, v) square: auto (grid when N is a square, else poisson) "
                 "| grid | jitter | poisson | FILE (one \"u v\" per line)")
      ->capture_default_str();
  app.add_option("--method", a.method,
                 "exact (each light sample tested exactly against each triangle: the default) | lut (the thesis' "
                 "lookup table of planes, faster, APPROXIMATE: a light sample within one table cell of an edge plane "
                 "can get the wrong bit; see --lut-res and docs/ACCURACY.md) | occlusion-textures (`viscell shadows` "
                 "only, --light-rect or --light-sun: the thesis ch. 11 plausible soft shadows, K slices of the scene "
                 "seen from the light, box-filtered occlusion textures, fused per slice; APPROXIMATE, see --slices, "
                 "--tex-res, --filter, --fusion, --projection and docs/ACCURACY.md)")
      ->check(CLI::IsMember([] {
        auto m = geom::enum_names(vis::kShadowMethodNames);
        m.push_back("occlusion-textures");
        return m;
      }()))
      ->capture_default_str();
  app.add_option("--lut-res", a.lut_res,
                 "lut: table resolution R (R/2 x R angle cells x R distance cells, even, in [16, 512]; memory "
                 "R^3/2 x N/8 bytes; the cell error is 5.7/R of the light's radius)")
      ->capture_default_str();
  app.add_option("--light-grid", a.light_grid,
                 "light-space grid of view-sample lists: texels along its longer side, or auto (about one texel "
                 "per view sample); never changes a bit")
      ->capture_default_str();
  app.add_option("--bound", a.bound,
                 "influence-region bound for sphere and ellipsoid lights: auto (kgon:8 for them, measured fastest "
                 "overall: half the region time of exact for 3-4% more fragments; exact for polygon lights) | exact "
                 "| kgon:K | hull | aabb; never changes a bit of --method exact")
      ->capture_default_str();
  app.add_option("--backface-culling", a.backface_culling,
                 "only triangles a light sample sees from behind cast (thesis ch. 13 §2.3, no self-shadowing): on "
                 "(refused for casters that are not closed and outward) | off | auto (on for closed, consistently "
                 "outward casters whose bounding box holds neither the light nor the eye)")
      ->check(CLI::IsMember({"on", "off", "auto"}))
      ->capture_default_str();
  app.add_flag("--no-early-out", a.no_early_out, "test view samples whose mask is already full");
  app.add_option("--decorrelate", a.decorrelate,
                 "per-pixel decorrelation (thesis ch. 13 §3.2): P translated copies of the light-sample pattern "
                 "(offsets in [-h, h]^2, h = 0.5/sqrt(N), from --seed), each pixel one of them by a hash of (--seed, "
                 "x, y); 1 = off, in [1, 64]")
      ->capture_default_str();
  app.add_flag("--no-silhouette-marks", a.no_silhouette_marks,
               "test every light sample of every listed view sample (thesis ch. 13 §3.3.2 off): by default only "
               "the view samples in a silhouette edge's influence region get the per-sample test, the others one "
               "exact test from the light's centre; never changes a bit");
}

geom::Status resolve_shadow_args(const ShadowArgs& a, uint64_t seed, ShadowProblem& p, nlohmann::json& auto_report) {
  p.camera.eye = {a.eye[0], a.eye[1], a.eye[2]};
  p.camera.target = {a.target[0], a.target[1], a.target[2]};
  if (!a.up.empty()) p.camera.up = {a.up[0], a.up[1], a.up[2]};
  p.camera.fov_deg = a.fov_deg;
  p.camera.width = a.res[0];
  p.camera.height = a.res[1];
  if (geom::Status s = vis::validate_camera(p.camera); !s) return for_flag("--eye/--target/--up/--fov-deg/--res", s);
  auto light = shadow_light_from_args(a.light);
  if (!light) return light.status();
  p.light = *light;
  std::vector<vis::SourceSample> uv;
  if (p.light.kind == vis::ShadowLightKind::kPoint) {
    p.pattern = "point";
  } else {
    std::string pat = a.pattern;
    if (pat == "auto") {
      const int r = int(std::lround(std::sqrt(double(a.samples))));
      pat = r * r == a.samples ? "grid" : "poisson";
      auto_report["pattern"] = {
          {"chosen", pat}, {"reason", pat == "grid" ? "N is a square" : "N is not a square: grid and jitter need one"}};
    }
    if (auto kind = vis::parse_sample_pattern(pat)) {
      auto s = vis::make_source_samples(*kind, a.samples, seed);
      if (!s) return for_flag("--samples", s.status());
      uv = std::move(*s);
    } else {
      auto s = vis::read_source_samples(pat);
      if (!s) return s.status();
      uv = std::move(*s);
    }
    p.pattern = pat;
  }
  p.samples = vis::light_sample_points(p.light, uv);
  if (a.decorrelate < 1 || a.decorrelate > 64)
    return geom::Status(geom::Error::kInvalidArgument,
                        "--decorrelate: " + std::to_string(a.decorrelate) + " is not an integer in [1, 64]");
  if (a.decorrelate > 1 && p.light.kind != vis::ShadowLightKind::kPoint) {
    p.offsets = vis::decorrelation_offsets(a.decorrelate, uv.size(), seed);
    for (const auto& d : p.offsets)
      p.patterns.push_back(vis::light_sample_points(p.light, vis::translated_pattern(uv, d)));
  }
  auto method = vis::parse_shadow_method(a.method);
  if (!method) return for_flag("--method", method.status());
  p.options.method = *method;
  if (a.lut_res < 16 || a.lut_res > 512 || a.lut_res % 2 != 0)
    return geom::Status(geom::Error::kInvalidArgument,
                        "--lut-res: " + std::to_string(a.lut_res) + " is not an even integer in [16, 512]");
  p.options.lut_res = a.lut_res;
  if (a.light_grid != "auto") {
    size_t used = 0;
    int g = -1;
    try {
      g = std::stoi(a.light_grid, &used);
    } catch (...) {
      used = 0;
    }
    if (used == 0 || used != a.light_grid.size() || g < 1 || g > 16384)
      return geom::Status(geom::Error::kInvalidArgument,
                          "--light-grid: '" + a.light_grid + "' is not an integer in [1, 16384] (or auto)");
    p.options.light_grid = g;
  }
  if (a.bound == "auto") {
    const bool round =
        p.light.kind == vis::ShadowLightKind::kSphere || p.light.kind == vis::ShadowLightKind::kEllipsoid;
    p.options.bound = round ? geom::PenumbraBoundSpec{geom::PenumbraBound::kKgon, 8} : geom::PenumbraBoundSpec{};
    auto_report["bound"] = {
        {"chosen", geom::to_string(p.options.bound)},
        {"reason", round ? "sphere or ellipsoid light: the 8-gon bound costs half the exact region's time for 3-4% "
                           "more fragments (docs/BENCHMARKS.md); the bits do not depend on it"
                         : "polygon light (or point): its exact region is a cheap hull"}};
  } else {
    auto bound = geom::parse_penumbra_bound(a.bound);
    if (!bound) return for_flag("--bound", bound.status());
    p.options.bound = *bound;
  }
  p.options.early_out = !a.no_early_out;
  p.options.silhouette_marks = !a.no_silhouette_marks;
  return geom::Status::ok();
}

namespace {

bool in_box(const geom::Box3& b, const geom::Vec3d& p, double pad) {
  for (int k = 0; k < 3; ++k)
    if (p[k] < b.min[k] - pad || p[k] > b.max[k] + pad) return false;
  return true;
}

}  // namespace

geom::Status resolve_shadow_auto(const geom::Mesh& mesh, const ShadowArgs& a, ShadowProblem& p, Run& run,
                                 nlohmann::json& auto_report) {
  const geom::MeshDiagnostics d = geom::diagnose(mesh);
  std::string unsafe;
  VISCELL_RETURN_IF_ERROR(refuse_unsafe_culling(a.backface_culling, d, unsafe));
  std::string inside;
  if (!mesh.positions.empty()) {
    const double pad = 1e-9 * (geom::dist(d.bbox.min, d.bbox.max) + 1);
    for (const geom::Vec3d& s : p.samples)
      if (in_box(d.bbox, s, pad)) inside = "a light sample lies in the casters' bounding box";
    if (in_box(d.bbox, p.camera.eye, pad)) inside = "the eye lies in the casters' bounding box";
  }
  if (a.backface_culling == "auto") {
    p.options.backface_culling = unsafe.empty() && inside.empty();
    auto_report["backface_culling"] = {
        {"chosen", p.options.backface_culling},
        {"reason", !unsafe.empty()   ? unsafe
                   : !inside.empty() ? inside
                                     : "closed, consistently outward casters; light and eye outside their box"}};
  } else {
    p.options.backface_culling = a.backface_culling == "on";
    if (p.options.backface_culling && !inside.empty())
      run.warn("backface_culling_inside_box",
               inside + ": if it lies inside a solid, culling changes bits (auto would not cull here)");
  }
  return geom::Status::ok();
}

geom::Result<vis::ViewSamples> shadow_view_samples(Run& run, const geom::Mesh& mesh, const ShadowProblem& p,
                                                   uint64_t extra_bytes, const char* what, vis::ViewSampleStats* vst) {
  vis::ViewSamples probe;
  probe.width = p.camera.width, probe.height = p.camera.height;
  const int lut_res = p.options.method == vis::ShadowMethod::kLut ? p.options.lut_res : 0;
  VISCELL_RETURN_IF_ERROR(run.check_memory(
      vis::estimate_shadow_bytes(probe, p.samples.size(), mesh.num_triangles(), lut_res) + extra_bytes, what));
  StageTimer t(run, "view_samples");
  return vis::compute_view_samples(mesh, p.camera, run.progress_sink(), vst);
}

geom::Result<vis::HiddenMap> solve_shadows(const geom::Mesh& mesh, const vis::ViewSamples& views,
                                           const ShadowProblem& p, uint64_t seed, vis::ShadowStats* st) {
  if (p.patterns.size() < 2) return vis::compute_shadows(mesh, views, p.light, p.samples, p.options, st);
  const std::vector<uint32_t> of =
      vis::decorrelation_pattern_of_pixels(views.width, views.height, int(p.patterns.size()), seed);
  return vis::compute_shadows_decorrelated(mesh, views, p.light, p.patterns, of, p.options, st);
}

void report_shadow_problem(const ShadowProblem& p, nlohmann::json& r) {
  auto v = [](const geom::Vec3d& x) { return nlohmann::json::array({x[0], x[1], x[2]}); };
  r["camera"] = {{"eye", v(p.camera.eye)},
                 {"target", v(p.camera.target)},
                 {"up", v(p.camera.up)},
                 {"fov_deg", p.camera.fov_deg},
                 {"fov_rad", geom::deg_to_rad(p.camera.fov_deg)},
                 {"res", {p.camera.width, p.camera.height}}};
  r["light"] = {{"kind", vis::to_string(p.light.kind)}, {"center", v(vis::light_center(p.light))}};
  r["pattern"] = p.pattern;
  r["num_samples"] = p.samples.size();
  if (p.samples.size() <= 4096) {
    nlohmann::json s = nlohmann::json::array();
    for (const geom::Vec3d& x : p.samples) s.push_back(v(x));
    r["light_samples"] = s;
  } else {
    r["light_samples"] = nullptr;
  }
  r["decorrelate"] = std::max<size_t>(1, p.patterns.size());
  nlohmann::json offs = nlohmann::json::array();
  for (const auto& d : p.offsets) offs.push_back({d[0], d[1]});
  r["pattern_offsets"] = offs;
  r["method"] = vis::to_string(p.options.method);
  r["lut_res"] =
      p.options.method == vis::ShadowMethod::kLut ? nlohmann::json(p.options.lut_res) : nlohmann::json(nullptr);
  r["backface_culling"] = p.options.backface_culling;
  r["bound"] = geom::to_string(p.options.bound);
}

nlohmann::json shadow_stats_json(const vis::ViewSampleStats& v, const vis::ShadowStats& s) {
  return {{"view",
           {{"triangles", v.triangles},
            {"culled_degenerate", v.culled_degenerate},
            {"culled_outside", v.culled_outside},
            {"crossing_eye_plane", v.crossing_eye_plane},
            {"pixel_tests", v.pixel_tests},
            {"hits", v.hits}}},
          {"triangles", s.triangles},
          {"culled",
           {{"degenerate", s.culled_degenerate},
            {"backface", s.culled_backface},
            {"empty_region", s.culled_empty_region},
            {"no_list", s.culled_no_list},
            {"no_list_by_box", s.box_dropped_regions}}},
          {"unbounded_regions", s.unbounded_regions},
          {"processed_triangles", s.processed_triangles},
          {"view_samples", s.view_samples},
          {"light_backfacing_samples", s.light_backfacing_samples},
          {"listed_samples", s.listed_samples},
          {"near_samples", s.near_samples},
          {"light_grid", {s.grid_width, s.grid_height}},
          {"nonempty_lists", s.nonempty_lists},
          {"max_list", s.max_list},
          {"region_texels", s.region_texels},
          {"empty_lists_skipped", s.empty_lists_skipped},
          {"fragments", s.fragments},
          {"early_outs", s.early_outs},
          {"umbra_fragments", s.umbra_fragments},
          {"lit_fragments", s.lit_fragments},
          {"sample_tests", s.sample_tests},
          {"exact_fallbacks", s.exact_fallbacks},
          {"hidden_bits", s.hidden_bits},
          {"side_ball_masks", s.side_ball_masks},
          {"restriction", s.restriction},
          {"silhouette_edges", s.silhouette_edges},
          {"edges_total", s.edges_total},
          {"silhouette_region_texels", s.silhouette_region_texels},
          {"penumbra_samples", s.penumbra_samples},
          {"uniform_samples", s.uniform_samples},
          {"uniform_hidden", s.uniform_hidden},
          {"hard_fragments", s.hard_fragments},
          {"cluster_broadcasts", s.cluster_broadcasts},
          {"lut_res", s.lut_res},
          {"lut_bytes", s.lut_bytes},
          {"lut_lookups", s.lut_lookups}};
}

geom::Status write_v_image(const std::string& path, int width, int height, std::vector<float> v, const char* channel) {
  if (geom::lower_extension(path) == "png") {
    vis::PngImage img;
    img.width = width, img.height = height, img.channels = 1, img.pixels = std::move(v);
    return vis::write_png(path, img);
  }
  vis::Image img;
  img.width = width, img.height = height;
  img.add_channel(channel, vis::PixelType::kFloat).f = std::move(v);
  return vis::write_exr(path, img);
}

namespace {

// V, or with --shade lambert|bent / --edge-filter the shaded image (EXR channel "shade").
geom::Status write_shadow_output(const std::string& path, const geom::Mesh& mesh, const vis::HiddenMap& map,
                                 const vis::ViewSamples& views, const vis::ShadowLight& light,
                                 const vis::ShadingOptions& shading) {
  std::vector<float> v = vis::visible_fraction(map, views);
  if (shading.mode == vis::ShadowShading::kVisibility && !shading.edge_filter)
    return write_v_image(path, map.width, map.height, std::move(v));
  return write_v_image(path, map.width, map.height,
                       vis::shade_visible_fraction(mesh, views, v, vis::light_center(light), shading), "shade");
}

class ShadowsCommand : public Command {
 public:
  const char* name() const override { return "shadows"; }
  const char* summary() const override { return "sample-based soft shadows seen from a camera"; }
  void add_options(CLI::App& app) override {
    add_shadow_options(app, args_);
    app.add_option("--out", out_, "the fraction of visible light samples: .exr (FLOAT V, NaN: no hit) or .png (grey)");
    app.add_option("--shade", shade_,
                   "what --out holds: visibility (V, the fraction of visible light samples) | lambert (V times "
                   "max(0, n.l), n interpolated vertex normals, l towards the light's centre) | bent (V times the "
                   "thesis' bent-normal term, ch. 13 §3.3.3: min over the faces around each vertex of l.n_F, "
                   "blended with lambert by alpha = min(1, max(3 l_bend, 0)); no light leaks into light-back-facing "
                   "faces); lambert and bent write EXR channel 'shade'")
        ->check(CLI::IsMember(geom::enum_names(vis::kShadowShadingNames)))
        ->capture_default_str();
    app.add_flag("--edge-filter", edge_filter_,
                 "thesis app. B: pixels whose value differs by more than 0.25 from a neighbour's get the "
                 "(1/4, 1/2, 1/4) x (1/4, 1/2, 1/4) filter of their 3 x 3 neighbourhood (after --shade)");
    add_occlusion_texture_options(app, occlusion_);
  }
  int execute(Run& run) override {
    if (!out_.empty()) {
      const std::string ext = geom::lower_extension(out_);
      if (ext != "exr" && ext != "png")
        return fail(geom::Status(geom::Error::kInvalidArgument, "--out must end in .exr or .png: '" + out_ + "'"));
      if (args_.mesh_path != "-" && same_file(args_.mesh_path, out_))
        return fail(geom::Status(geom::Error::kInvalidArgument, "refusing to overwrite the input '" + out_ + "'"));
    }
    if (args_.method == "occlusion-textures") return run_occlusion_textures(run, args_, occlusion_, out_);
    ShadowProblem p;
    nlohmann::json chosen = nlohmann::json::object();
    if (geom::Status s = resolve_shadow_args(args_, run.common().seed, p, chosen); !s) return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    if (geom::Status s = resolve_shadow_auto(*mesh, args_, p, run, chosen); !s) return fail(s);
    vis::ViewSampleStats vst;
    auto views = shadow_view_samples(run, *mesh, p, 0, "shadows", &vst);
    if (!views) return fail(views.status());
    vis::ShadowStats st;
    p.options.progress = run.progress_sink();
    auto map = solve_shadows(*mesh, *views, p, run.common().seed, &st);
    if (!map) return fail(map.status());
    run.add_timing("lists", st.ms_lists);
    run.add_timing("regions", st.ms_regions);
    run.add_timing("silhouettes", st.ms_silhouettes);
    run.add_timing("uniform", st.ms_uniform);
    run.add_timing("shadows", st.ms_shadows);
    if (st.lut_res > 0) run.add_timing("lut", st.ms_lut);
    if (!out_.empty()) {
      StageTimer t(run, "write");
      vis::ShadingOptions shading;
      shading.mode = *vis::parse_shadow_shading(shade_);
      shading.edge_filter = edge_filter_;
      if (geom::Status s = write_shadow_output(out_, *mesh, *map, *views, p.light, shading); !s) return fail(s);
      run.add_output(out_, geom::lower_extension(out_));
    }
    auto& r = run.report();
    r["auto"] = chosen;
    report_shadow_problem(p, r);
    r["stats"] = shadow_stats_json(vst, st);
    r["shade"] = shade_;
    r["edge_filter"] = edge_filter_;
    const double pairs = double(st.view_samples) * double(p.samples.size());
    r["hidden_fraction"] = pairs > 0 ? nlohmann::json(double(st.hidden_bits) / pairs) : nlohmann::json(nullptr);
    if (!run.common().json && !run.common().quiet)
      std::printf(
          "%d x %d pixels (%llu hit) x %zu light samples: %.4f hidden; %llu triangles processed, %llu early-outs\n",
          p.camera.width, p.camera.height, (unsigned long long)st.view_samples, p.samples.size(),
          pairs > 0 ? double(st.hidden_bits) / pairs : 0.0, (unsigned long long)st.processed_triangles,
          (unsigned long long)st.early_outs);
    return kExitOk;
  }

 private:
  ShadowArgs args_;
  std::string out_;
  OcclusionTextureArgs occlusion_;
  std::string shade_ = "visibility";
  bool edge_filter_ = false;
};

}  // namespace

std::unique_ptr<Command> make_shadows_command() { return std::make_unique<ShadowsCommand>(); }

}  // namespace cli
