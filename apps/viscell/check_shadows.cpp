// `viscell check shadows`: the exact soft-shadow masks against Embree shadow
// rays (the same view samples and light samples), every differing bit
// classified exactly (check/shadows_check.h); exit 3 when ours is wrong.
#include <cstdio>

#include "check/shadows_check.h"
#include "cmd_shadows.h"
#include "mesh_input.h"

namespace cli {
namespace {

// Each pattern copy's pixels against Embree with that copy's samples (--decorrelate), the counts summed.
geom::Result<check::ShadowCheckCounts> check_copies(const geom::Mesh& mesh, const vis::ViewSamples& views,
                                                    const ShadowProblem& p, const vis::HiddenMap& ours, uint64_t seed,
                                                    const check::ShadowCheckOptions& options) {
  if (p.patterns.size() < 2) return check::check_shadows_with_embree(mesh, views, p.samples, ours, options);
  const std::vector<uint32_t> of =
      vis::decorrelation_pattern_of_pixels(views.width, views.height, int(p.patterns.size()), seed);
  check::ShadowCheckCounts sum;
  for (uint32_t k = 0; k < p.patterns.size(); ++k) {
    auto c = check::check_shadows_with_embree(mesh, vis::views_of_pattern(views, of, k), p.patterns[k], ours, options);
    if (!c) return c.status();
    sum.view_samples += c->view_samples, sum.pairs += c->pairs, sum.ours_hidden += c->ours_hidden;
    sum.embree_hidden += c->embree_hidden, sum.disagreements += c->disagreements;
    sum.embree_wrong_at_edge_or_vertex += c->embree_wrong_at_edge_or_vertex, sum.tie += c->tie;
    sum.embree_wrong_elsewhere += c->embree_wrong_elsewhere, sum.ours_wrong += c->ours_wrong;
    sum.pixels_differing += c->pixels_differing, sum.tolerance = c->tolerance;
    for (const auto& e : c->ours_wrong_examples)
      if (int(sum.ours_wrong_examples.size()) < options.max_examples) sum.ours_wrong_examples.push_back(e);
    sum.ms_build += c->ms_build, sum.ms_rays += c->ms_rays, sum.ms_classify += c->ms_classify;
  }
  return sum;
}

class ShadowsCheckCommand : public Command {
 public:
  const char* name() const override { return "shadows"; }
  const char* summary() const override {
    return "soft shadows (exact) against Embree shadow rays; classify every differing bit exactly";
  }
  void add_options(CLI::App& app) override {
    add_shadow_options(app, args_);
    app.add_option("--tolerance", options_.tolerance,
                   "Embree float tolerance in world units (0 = 1e-5 of the scene's size)")
        ->capture_default_str();
    app.add_option("--max-examples", options_.max_examples, "ours-wrong pairs listed in the report")
        ->capture_default_str();
  }
  int execute(Run& run) override {
    ShadowProblem p;
    nlohmann::json chosen = nlohmann::json::object();
    if (geom::Status s = resolve_shadow_args(args_, run.common().seed, p, chosen); !s) return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    if (geom::Status s = resolve_shadow_auto(*mesh, args_, p, run, chosen); !s) return fail(s);
    vis::ViewSampleStats vst;
    auto views = shadow_view_samples(
        run, *mesh, p,
        check::estimate_shadow_check_bytes(p.camera.width, p.camera.height, p.samples.size(), mesh->num_triangles()),
        "check shadows", &vst);
    if (!views) return fail(views.status());
    vis::ShadowStats st;
    auto ours = solve_shadows(*mesh, *views, p, run.common().seed, &st);
    if (!ours) return fail(ours.status());
    run.add_timing("shadows_total",
                   st.ms_lists + st.ms_silhouettes + st.ms_uniform + st.ms_regions + st.ms_lut + st.ms_shadows);
    options_.backface_culling = p.options.backface_culling;
    auto c = check_copies(*mesh, *views, p, *ours, run.common().seed, options_);
    if (!c) return fail(c.status());
    run.add_timing("embree_build", c->ms_build);
    run.add_timing("embree_rays", c->ms_rays);
    run.add_timing("classify", c->ms_classify);
    auto& r = run.report();
    r["check"] = "shadows";
    r["auto"] = chosen;
    report_shadow_problem(p, r);
    r["stats"] = shadow_stats_json(vst, st);
    r["view_samples"] = c->view_samples;
    r["pairs"] = c->pairs;
    r["ours_hidden"] = c->ours_hidden;
    r["embree_hidden"] = c->embree_hidden;
    r["disagreements"] = c->disagreements;
    r["pixels_differing"] = c->pixels_differing;
    r["tolerance"] = c->tolerance;
    r["classes"] = {{"embree_wrong_at_edge_or_vertex", c->embree_wrong_at_edge_or_vertex},
                    {"tie", c->tie},
                    {"embree_wrong_elsewhere", c->embree_wrong_elsewhere},
                    {"ours_wrong", c->ours_wrong}};
    nlohmann::json ex = nlohmann::json::array();
    for (const auto& e : c->ours_wrong_examples)
      ex.push_back({{"pixel", {e.x, e.y}}, {"sample", e.sample}, {"ours", e.ours}, {"embree", e.embree}});
    r["ours_wrong_examples"] = ex;
    if (c->embree_wrong_elsewhere > 0)
      run.warn("embree_wrong_elsewhere", std::to_string(c->embree_wrong_elsewhere) +
                                             " pairs where Embree disagrees away from edges and ties: the exact "
                                             "truth sides with ours, but a reference that errs there is suspect");
    if (!run.common().json && !run.common().quiet)
      std::printf(
          "%llu pairs, %llu differ from Embree: %llu Embree wrong at an edge/vertex, %llu ties, %llu Embree wrong "
          "elsewhere, %llu ours wrong\n",
          (unsigned long long)c->pairs, (unsigned long long)c->disagreements,
          (unsigned long long)c->embree_wrong_at_edge_or_vertex, (unsigned long long)c->tie,
          (unsigned long long)c->embree_wrong_elsewhere, (unsigned long long)c->ours_wrong);
    return c->ours_wrong > 0 ? kExitCheckFailed : kExitOk;
  }

 private:
  ShadowArgs args_;
  check::ShadowCheckOptions options_;
};

}  // namespace

std::unique_ptr<Command> make_shadows_check() { return std::make_unique<ShadowsCheckCommand>(); }

}  // namespace cli
