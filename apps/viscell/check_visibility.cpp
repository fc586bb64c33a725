// `viscell check visibility`: the exact bitmask visibility against Embree
// segment occlusion, every differing pair classified exactly
// (check/visibility_check.h); the command parses, calls and reports. With
// --method hough, the Hough answer's disagreement rate with the exact one is
// reported too (approximate by design: it does not fail the check).
#include <bit>
#include <cstdio>

#include "check/visibility_check.h"
#include "cmd_visibility.h"
#include "mesh_input.h"

namespace cli {
namespace {

class VisibilityCheckCommand : public Command {
 public:
  const char* name() const override { return "visibility"; }
  const char* summary() const override {
    return "bitmask visibility (exact) against Embree segment occlusion; classify every differing pair exactly";
  }
  void add_options(CLI::App& app) override {
    add_visibility_options(app, args_);
    app.add_option("--tolerance", options_.tolerance,
                   "Embree float tolerance in world units (0 = 1e-5 of the scene's size)")
        ->capture_default_str();
    app.add_option("--max-examples", options_.max_examples, "ours-wrong pairs listed in the report")
        ->capture_default_str();
  }
  int execute(Run& run) override {
    VisibilityProblem p;
    if (geom::Status s = resolve_visibility_args(args_, run.common().seed, p); !s) return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    nlohmann::json chosen = nlohmann::json::object();
    if (geom::Status s = resolve_visibility_auto(*mesh, args_, p, run, chosen); !s) return fail(s);
    vis::VisibilityOptions exact_opt = p.options;
    exact_opt.method = vis::BitmaskMethod::kExact;
    const uint64_t est = vis::estimate_visibility_bytes(p.width, p.height, p.samples.size(), exact_opt) +
                         check::estimate_visibility_check_bytes(p.width, p.samples.size(), mesh->num_triangles());
    if (geom::Status s = run.check_memory(est, "check visibility"); !s) return fail(s);
    vis::VisibilityStats st;
    auto ours = [&] {
      StageTimer t(run, "visibility_exact");
      return vis::compute_hidden_samples(*mesh, p.sample_patch, p.samples, p.texel_patch, p.width, p.height, exact_opt,
                                         &st);
    }();
    if (!ours) return fail(ours.status());
    auto checked = check::check_hidden_samples_with_embree(*mesh, *ours, p.pair_points(), options_);
    if (!checked) return fail(checked.status());
    run.add_timing("embree_build", checked->ms_build);
    run.add_timing("embree_and_classify", checked->ms_compare);
    const check::VisibilityCheckCounts& c = *checked;
    auto& r = run.report();
    r["check"] = "visibility";
    r["auto"] = chosen;
    r["backface_culling"] = p.options.backface_culling;
    r["bound"] = vis::to_string(p.options.bound);
    report_visibility_problem(args_, p, r);
    r["pairs"] = c.pairs;
    r["stats"] = visibility_stats_json(st);
    r["ours_hidden"] = st.hidden_bits;
    r["embree_hidden"] = c.embree_hidden;
    r["disagreements"] = c.disagreements;
    r["tolerance"] = c.tolerance;
    r["classes"] = {{"embree_wrong_at_edge_or_vertex", c.embree_wrong_at_edge_or_vertex},
                    {"tie", c.tie},
                    {"embree_wrong_elsewhere", c.embree_wrong_elsewhere},
                    {"ours_wrong", c.ours_wrong}};
    nlohmann::json examples = nlohmann::json::array();
    for (const check::PairExample& e : c.ours_wrong_examples)
      examples.push_back({{"texel", {e.x, e.y}}, {"sample", e.sample}, {"ours", e.ours}, {"embree", e.embree}});
    r["ours_wrong_examples"] = examples;
    if (c.embree_wrong_elsewhere > 0)
      run.warn("embree_wrong_elsewhere",
               std::to_string(c.embree_wrong_elsewhere) +
                   " pairs where Embree disagrees away from edges and ties: the exact truth sides with ours, but a "
                   "reference that errs there is suspect (report it with the input)");
    if (p.options.method == vis::BitmaskMethod::kHough) {
      vis::VisibilityStats hs;
      auto h = [&] {
        StageTimer t(run, "visibility_hough");
        return vis::compute_hidden_samples(*mesh, p.sample_patch, p.samples, p.texel_patch, p.width, p.height,
                                           p.options, &hs);
      }();
      if (!h) return fail(h.status());
      uint64_t d = 0;
      for (size_t k = 0; k < h->bits.size(); ++k) d += uint64_t(std::popcount(h->bits[k] ^ ours->bits[k]));
      r["hough"] = {{"hough_res", {p.options.hough_theta, p.options.hough_r}},
                    {"mismatches_vs_exact", d},
                    {"mismatch_rate", double(d) / double(c.pairs)},
                    {"stats", visibility_stats_json(hs)}};
    }
    if (!run.common().json && !run.common().quiet)
      std::printf(
          "%llu pairs, %llu differ from Embree: %llu Embree wrong at an edge/vertex, %llu ties, %llu Embree wrong "
          "elsewhere, %llu ours wrong\n",
          (unsigned long long)c.pairs, (unsigned long long)c.disagreements,
          (unsigned long long)c.embree_wrong_at_edge_or_vertex, (unsigned long long)c.tie,
          (unsigned long long)c.embree_wrong_elsewhere, (unsigned long long)c.ours_wrong);
    return c.ours_wrong > 0 ? kExitCheckFailed : kExitOk;
  }

 private:
  VisibilityArgs args_;
  check::VisibilityCheckOptions options_;
};

}  // namespace

std::unique_ptr<Command> make_visibility_check() { return std::make_unique<VisibilityCheckCommand>(); }

}  // namespace cli
