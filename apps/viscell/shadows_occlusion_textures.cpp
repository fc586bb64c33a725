// `viscell shadows --method occlusion-textures`: the thesis' ch. 11 plausible
// soft shadows, with the camera, light and outputs of `shadows`; V from the
// occlusion textures instead of light samples (--samples / --pattern are not used).
#include "shadows_occlusion_textures.h"

#include <cmath>
#include <cstdio>

#include "geom/file_util.h"
#include "geom/vec.h"
#include "mesh_input.h"
#include "vis/occlusion_textures.h"

namespace cli {

void add_occlusion_texture_options(CLI::App& app, OcclusionTextureArgs& ot) {
  add_sun_light_option(app, ot.sun);
  app.add_option("--slices", ot.slices,
                 "occlusion-textures: slices K in [1, 64] of the scene's depth range along the light normal "
                 "(the error falls about as 1/K; cost about linear in K)")
      ->capture_default_str();
  app.add_option("--tex-res", ot.tex_res,
                 "occlusion-textures: occlusion texture resolution R (R x R per slice) in [16, 4096]")
      ->capture_default_str();
  app.add_option("--filter", ot.filter,
                 "occlusion-textures: box filter of each slice (thesis §1.2): sat (summed-area tables, the exact box "
                 "mean) | nbuffers (Decoret's N-buffers of means: exact at kernel sides 2^l, blended between) | "
                 "mipmap (trilinear, the GPU's approximation: blocky)")
      ->check(CLI::IsMember(geom::enum_names(vis::kOcclusionFilterNames)))
      ->capture_default_str();
  app.add_option("--fusion", ot.fusion,
                 "occlusion-textures: how the slices' occlusions o_k combine (thesis §1.3): probabilistic "
                 "(V = prod(1 - o_k), eq. 11.5) | sum (V = 1 - sum o_k, too dark) | max (V = 1 - max o_k, too bright)")
      ->check(CLI::IsMember(geom::enum_names(vis::kOcclusionFusionNames)))
      ->capture_default_str();
  app.add_option("--projection", ot.projection,
                 "occlusion-textures: slicing projection (thesis §1.4): orthographic (along the light normal) | "
                 "perspective (rect lights: from a centre of projection behind the light, the near plane fitted to "
                 "it; a smaller kernel bias; leaks are closed by --project-successor) | auto (perspective for a rect "
                 "light, orthographic for --light-sun: the "
                 "smaller error on every scene measured, docs/ACCURACY.md)")
      ->check(CLI::IsMember([] {
        auto m = geom::enum_names(vis::kOcclusionProjectionNames);
        m.push_back("auto");
        return m;
      }()))
      ->capture_default_str();
  app.add_flag("--project-successor", ot.successor_projection,
               "occlusion-textures: also project each slice onto its successor, farther from the light (thesis §1.4 "
               "'light leaks': closes gaps of thin tilted geometry, umbrae slightly larger)");
  app.add_flag("--no-receiver-plane", ot.no_receiver_plane,
               "occlusion-textures: do not count the light behind the plane of the shaded triangle as hidden (by "
               "default it is, as for the light-sample methods)");
  app.parse_complete_callback([&app, &ot] {
    const CLI::Option* m = app.get_option("--method");
    if (!ot.sun.empty() && (m->count() == 0 || m->as<std::string>() != "occlusion-textures"))
      throw CLI::ValidationError("--light-sun", "a distant light needs --method occlusion-textures");
  });
}

namespace {

nlohmann::json ot_vec_json(const geom::Vec3d& x) { return nlohmann::json::array({x[0], x[1], x[2]}); }

}  // namespace

int run_occlusion_textures(Run& run, const ShadowArgs& args, const OcclusionTextureArgs& ot, const std::string& out) {
  const bool sun = !ot.sun.empty();
  if (args.light.rect.empty() && !sun)
    return fail(geom::Status(geom::Error::kInvalidArgument,
                             "--method occlusion-textures needs --light-rect or --light-sun (the lights it supports)"));
  if (ot.slices < 1 || ot.slices > 64)
    return fail(geom::Status(geom::Error::kInvalidArgument,
                             "--slices: " + std::to_string(ot.slices) + " is not an integer in [1, 64]"));
  if (ot.tex_res < 16 || ot.tex_res > 4096)
    return fail(geom::Status(geom::Error::kInvalidArgument,
                             "--tex-res: " + std::to_string(ot.tex_res) + " is not an integer in [16, 4096]"));
  vis::OcclusionTextureOptions o;
  o.slices = ot.slices, o.tex_res = ot.tex_res, o.progress = run.progress_sink();
  o.filter = *vis::parse_occlusion_filter(ot.filter);  // CLI11 checked the names
  o.fusion = *vis::parse_occlusion_fusion(ot.fusion);
  nlohmann::json chosen_projection;
  if (ot.projection == "auto") {
    o.projection = sun ? vis::OcclusionProjection::kOrthographic : vis::OcclusionProjection::kPerspective;
    chosen_projection = {
        {"chosen", vis::to_string(o.projection)},
        {"reason", sun ? "a distant light has no centre of projection"
                       : "rect light: perspective slicing had the smaller error on every scene measured"}};
  } else {
    o.projection = *vis::parse_occlusion_projection(ot.projection);
  }
  o.successor_projection = ot.successor_projection;
  o.receiver_plane = !ot.no_receiver_plane;
  vis::OcclusionSun sun_light;
  if (sun) {
    sun_light.direction = {ot.sun[0], ot.sun[1], ot.sun[2]};
    sun_light.angle_rad = geom::deg_to_rad(ot.sun[3]);
    if (!(ot.sun[3] > 0 && ot.sun[3] < 90) || !(geom::dot(sun_light.direction, sun_light.direction) > 0))
      return fail(geom::Status(geom::Error::kInvalidArgument,
                               "--light-sun: needs a non-zero direction and ANGLE_DEG in (0, 90)"));
    if (o.projection != vis::OcclusionProjection::kOrthographic)
      return fail(
          geom::Status(geom::Error::kInvalidArgument,
                       "--projection perspective needs --light-rect (a distant light slices orthographically)"));
  }
  ShadowArgs a = args;
  a.method = "exact";  // the camera and options of the exact method; its light samples are not used
  a.samples = 1;
  a.pattern = "grid";
  if (sun) a.light.point = {0, 0, 0};  // resolve_shadow_args needs some light; the sun replaces it below
  ShadowProblem p;
  nlohmann::json chosen = nlohmann::json::object();  // the light-sample method's choices are not used
  if (geom::Status s = resolve_shadow_args(a, run.common().seed, p, chosen); !s) return fail(s);
  if (geom::Status s = run.check_memory(vis::estimate_occlusion_texture_bytes(ot.slices, ot.tex_res, o.filter),
                                        "occlusion textures");
      !s)
    return fail(s);
  auto mesh = read_input_mesh(run, args.mesh_path, args.in_format, /*allow_empty=*/true);
  if (!mesh) return fail(mesh.status());
  vis::ViewSampleStats vst;
  auto views = [&] {
    StageTimer t(run, "view_samples");
    return vis::compute_view_samples(*mesh, p.camera, run.progress_sink(), &vst);
  }();
  if (!views) return fail(views.status());
  vis::OcclusionTextureStats st;
  auto v = sun ? vis::occlusion_texture_visibility(*mesh, *views, sun_light, o, &st)
               : vis::occlusion_texture_visibility(*mesh, *views, p.light, o, &st);
  if (!v) return fail(v.status());
  run.add_timing("slices", st.ms_slices);
  run.add_timing("filter", st.ms_filter);
  run.add_timing("shade", st.ms_shade);
  double sum = 0;
  for (float x : *v)
    if (!std::isnan(x)) sum += 1 - x;
  if (!out.empty()) {
    StageTimer t(run, "write");
    if (geom::Status s = write_v_image(out, p.camera.width, p.camera.height, std::move(*v)); !s) return fail(s);
    run.add_output(out, geom::lower_extension(out));
  }
  auto& r = run.report();
  r["camera"] = {{"eye", ot_vec_json(p.camera.eye)},
                 {"target", ot_vec_json(p.camera.target)},
                 {"up", ot_vec_json(p.camera.up)},
                 {"fov_deg", p.camera.fov_deg},
                 {"fov_rad", geom::deg_to_rad(p.camera.fov_deg)},
                 {"res", {p.camera.width, p.camera.height}}};
  if (sun)
    r["light"] = {{"kind", "sun"},
                  {"direction", ot_vec_json(geom::normalized(sun_light.direction))},
                  {"angle_deg", ot.sun[3]},
                  {"angle_rad", sun_light.angle_rad}};
  else r["light"] = {{"kind", vis::to_string(p.light.kind)}, {"center", ot_vec_json(vis::light_center(p.light))}};
  r["method"] = "occlusion-textures";
  r["auto"] = nlohmann::json::object();
  if (!chosen_projection.is_null()) r["auto"]["projection"] = chosen_projection;
  r["occlusion_textures"] = {{"slices", st.slices},
                             {"tex_res", st.tex_res},
                             {"filter", vis::to_string(o.filter)},
                             {"fusion", vis::to_string(o.fusion)},
                             {"projection", vis::to_string(o.projection)},
                             {"successor_projection", o.successor_projection},
                             {"receiver_plane", o.receiver_plane},
                             {"cop_distance", st.cop_distance > 0 ? nlohmann::json(st.cop_distance) : nullptr},
                             {"levels", st.levels},
                             {"depth_range", {st.depth_min, st.depth_max}},
                             {"texel", st.texel},
                             {"clipped_polygons", st.clipped_polygons},
                             {"covered_texels", st.covered_texels},
                             {"lookups", st.lookups},
                             {"empty_lookups", st.empty_lookups},
                             {"bytes", st.bytes}};
  r["stats"] = {{"view",
                 {{"triangles", vst.triangles},
                  {"culled_degenerate", vst.culled_degenerate},
                  {"culled_outside", vst.culled_outside},
                  {"crossing_eye_plane", vst.crossing_eye_plane},
                  {"pixel_tests", vst.pixel_tests},
                  {"hits", vst.hits}}},
                {"view_samples", vst.hits}};
  r["hidden_fraction"] = vst.hits > 0 ? nlohmann::json(sum / double(vst.hits)) : nlohmann::json(nullptr);
  if (!run.common().json && !run.common().quiet)
    std::printf("%d x %d pixels (%llu hit), %d slices of %d^2 (%s, %s): %.4f mean occlusion\n", p.camera.width,
                p.camera.height, (unsigned long long)vst.hits, st.slices, st.tex_res, vis::to_string(o.filter),
                vis::to_string(o.fusion), vst.hits > 0 ? sum / double(vst.hits) : 0.0);
  return kExitOk;
}

}  // namespace cli
