// `viscell check visibility`: every (sample, texel) pair of the exact bitmask
// visibility recomputed with Embree segment occlusion (rtcOccluded16, robust
// scene); each disagreement classified exactly (brute force, CGAL predicates).
// The pairs' ends come from vis::PairPoints, so --decorrelate,
// --receiver-height, --swap and --source-mask are checked as computed.
// With --method hough, the Hough answer's disagreement rate with the exact
// one is reported too (approximate by design: it does not fail the check).
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdio>

#include "cmd_visibility.h"
#include "embree_reference.h"
#include "mesh_input.h"

namespace cli {
namespace {

class VisibilityCheck : public Command {
 public:
  const char* name() const override { return "visibility"; }
  const char* summary() const override {
    return "bitmask visibility (exact) against Embree segment occlusion; classify every differing pair exactly";
  }
  void add_options(CLI::App& app) override {
    add_visibility_options(app, args_);
    app.add_option("--tolerance", tolerance_, "Embree float tolerance in world units (0 = 1e-5 of the scene's size)")
        ->capture_default_str();
    app.add_option("--max-examples", max_examples_, "ours-wrong pairs listed in the report")->capture_default_str();
  }
  int execute(Run& run) override {
    VisibilityProblem p;
    if (geom::Status s = resolve_visibility_args(args_, run.common().seed, p); !s) return fail(s);
    const uint64_t N = p.samples.size(), words = (N + 63) / 64;
    const uint64_t pairs = uint64_t(p.width) * p.height * N;
    if (geom::Status s = run.check_memory(uint64_t(p.width) * p.height * words * 16 + uint64_t(p.width) * N * 60,
                                          "check visibility");
        !s)
      return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    vis::VisibilityOptions exact_opt = p.options;
    exact_opt.method = vis::BitmaskMethod::kExact;
    vis::VisibilityStats st;
    auto ours = [&] {
      StageTimer t(run, "visibility_exact");
      return vis::compute_hidden_samples(*mesh, p.sample_patch, p.samples, p.texel_patch, p.width, p.height, exact_opt,
                                         &st);
    }();
    if (!ours) return fail(ours.status());
    vis::EmbreeOptions eo;
    eo.recenter = true;
    auto ref = [&] {
      StageTimer t(run, "embree_build");
      return vis::EmbreeReference::build(*mesh, eo);
    }();
    if (!ref) return fail(ref.status());
    double scale = 0;
    for (const vis::Patch* q : {&p.sample_patch, &p.texel_patch})
      for (int k = 0; k < 3; ++k)
        scale = std::max({scale, std::fabs(q->corner[k]) * 1e-3, std::fabs(q->u[k]), std::fabs(q->v[k])});
    for (double h : p.heights) scale = std::max(scale, std::fabs(h));
    if (mesh->num_vertices()) {
      const geom::Box3 bb = geom::bounding_box(*mesh);
      for (int k = 0; k < 3; ++k) scale = std::max(scale, bb.max[k] - bb.min[k]);
    }
    const double tol = tolerance_ > 0 ? tolerance_ : 1e-5 * scale;
    // Both ends from PairPoints, so decorrelation and height fields are checked too.
    const vis::PairPoints points = p.pair_points();
    uint64_t embree_hidden = 0, disagree = 0, edge = 0, tie = 0, elsewhere = 0, wrong = 0;
    nlohmann::json examples = nlohmann::json::array();
    {
      StageTimer t(run, "embree_and_classify");
      std::vector<vis::Segment> segs(static_cast<size_t>(p.width) * N);
      for (int y = 0; y < p.height; ++y) {  // one row of texels per batch
        for (int x = 0; x < p.width; ++x) {
          const geom::Vec3d R = points.texel(x, y);
          for (size_t i = 0; i < N; ++i) segs[size_t(x) * N + i] = {points.sample(i, x, y), R};
        }
        auto occ = ref->occluded_segments(segs);
        if (!occ) return fail(occ.status());
        for (int x = 0; x < p.width; ++x)
          for (size_t i = 0; i < N; ++i) {
            const bool e = (*occ)[size_t(x) * N + i] != 0, o = ours->hidden(x, y, int(i));
            embree_hidden += e;
            if (e == o) continue;
            ++disagree;
            const vis::Segment& seg = segs[size_t(x) * N + i];
            switch (vis::classify_pair(*mesh, seg.a, seg.b, o, tol)) {
              case vis::PairClass::kReferenceWrongAtEdge: ++edge; break;
              case vis::PairClass::kTie: ++tie; break;
              case vis::PairClass::kReferenceWrongElsewhere: ++elsewhere; break;
              case vis::PairClass::kOursWrong:
                ++wrong;
                if (int(examples.size()) < max_examples_)
                  examples.push_back({{"texel", {x, y}}, {"sample", i}, {"ours", o}, {"embree", e}});
                break;
            }
          }
      }
    }
    auto& r = run.report();
    r["check"] = "visibility";
    report_visibility_problem(args_, p, r);
    r["pairs"] = pairs;
    r["stats"] = visibility_stats_json(st);
    r["ours_hidden"] = st.hidden_bits;
    r["embree_hidden"] = embree_hidden;
    r["disagreements"] = disagree;
    r["tolerance"] = tol;
    r["classes"] = {{"embree_wrong_at_edge_or_vertex", edge},
                    {"tie", tie},
                    {"embree_wrong_elsewhere", elsewhere},
                    {"ours_wrong", wrong}};
    r["ours_wrong_examples"] = examples;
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
                    {"mismatch_rate", double(d) / double(pairs)},
                    {"stats", visibility_stats_json(hs)}};
    }
    if (!run.common().json && !run.common().quiet)
      std::printf(
          "%llu pairs, %llu differ from Embree: %llu Embree wrong at an edge/vertex, %llu ties, %llu Embree wrong "
          "elsewhere, %llu ours wrong\n",
          (unsigned long long)pairs, (unsigned long long)disagree, (unsigned long long)edge, (unsigned long long)tie,
          (unsigned long long)elsewhere, (unsigned long long)wrong);
    return wrong > 0 ? kExitCheckFailed : kExitOk;
  }

 private:
  VisibilityArgs args_;
  double tolerance_ = 0;
  int max_examples_ = 10;
};

}  // namespace

std::unique_ptr<Command> make_visibility_check() { return std::make_unique<VisibilityCheck>(); }

}  // namespace cli
