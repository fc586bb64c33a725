// `viscell visibility MESH`: bitmask visibility sampling between a source and
// a receiver patch (thesis ch. 12): hidden-samples map (.npy / .exr) and
// shadow (.exr / .png), per SPEC.md "Visibility sampling".
#include "cmd_visibility.h"

#include <cstdio>

#include "geom/file_util.h"
#include "mesh_input.h"
#include "vis/image_io.h"

namespace cli {

void add_visibility_options(CLI::App& app, VisibilityArgs& a) {
  app.add_option("mesh", a.mesh_path, "occluding triangles (obj ply off stl gltf glb drc; - for standard input)")
      ->required();
  add_in_format_option(app, a.in_format);
  app.add_option("--source", a.source, "source parallelogram: corner X Y Z, edge U (3), edge V (3)")
      ->expected(9)
      ->required();
  app.add_option("--receiver", a.receiver, "receiver parallelogram: corner X Y Z, edge U (3), edge V (3)")
      ->expected(9)
      ->required();
  app.add_option("--receiver-res", a.receiver_res, "receiver map W H")->expected(2)->capture_default_str();
  app.add_option("--samples", a.samples, "source samples N (grid, jitter: a square)")->capture_default_str();
  app.add_option("--pattern", a.pattern, "grid | jitter | poisson | FILE (one \"u v\" per line)")
      ->capture_default_str();
  app.add_option("--method", a.method, "exact (exact predicates) | hough (texture of bitmasks)")
      ->check(CLI::IsMember({"exact", "hough"}))
      ->capture_default_str();
  app.add_option("--hough-res", a.hough_res, "hough table resolution T R (θ, r)")->expected(2)->capture_default_str();
  app.add_option("--bound", a.bound, "influence region: aabb (the thesis) | hull")
      ->check(CLI::IsMember({"aabb", "hull"}))
      ->capture_default_str();
  app.add_flag("--no-shaft-culling", a.no_shaft_culling, "rasterize triangles outside the shaft too");
  app.add_flag("--backface-culling", a.backface_culling,
               "skip triangles front-facing for the whole source (closed, outward-oriented casters only)");
  app.add_flag("--no-early-out", a.no_early_out, "evaluate texels whose mask is already full");
}

geom::Status resolve_visibility_args(const VisibilityArgs& a, uint64_t seed, VisibilityProblem& p) {
  auto patch = [](const std::vector<double>& v) {
    return vis::Patch{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}, {v[6], v[7], v[8]}};
  };
  p.source = patch(a.source);
  p.receiver = patch(a.receiver);
  p.width = a.receiver_res[0];
  p.height = a.receiver_res[1];
  vis::SamplePattern pat;
  if (vis::parse_sample_pattern(a.pattern, pat)) {
    auto s = vis::make_source_samples(pat, a.samples, seed);
    if (!s) return s.status();
    p.samples = std::move(*s);
  } else {
    auto s = vis::read_source_samples(a.pattern);
    if (!s) return s.status();
    p.samples = std::move(*s);
  }
  p.options.method = a.method == "hough" ? vis::BitmaskMethod::kHough : vis::BitmaskMethod::kExact;
  p.options.hough_theta = a.hough_res[0];
  p.options.hough_r = a.hough_res[1];
  p.options.bound = a.bound == "hull" ? vis::RegionBound::kHull : vis::RegionBound::kAabb;
  p.options.shaft_culling = !a.no_shaft_culling;
  p.options.backface_culling = a.backface_culling;
  p.options.early_out = !a.no_early_out;
  return geom::Status::ok();
}

nlohmann::json visibility_stats_json(const vis::VisibilityStats& s) {
  return {{"triangles", s.triangles},
          {"culled", {{"degenerate", s.culled_degenerate}, {"shaft", s.culled_shaft}, {"backface", s.culled_backface}}},
          {"unbounded_regions", s.unbounded_regions},
          {"processed_triangles", s.processed},
          {"region_texels", s.region_texels},
          {"early_out_fragments", s.early_out},
          {"fragments", s.fragments},
          {"exact_fallbacks", s.exact_fallbacks},
          {"backprojection_misses", s.bucket_rejects},
          {"hidden_bits", s.hidden_bits}};
}

namespace {

class VisibilityCommand : public Command {
 public:
  const char* name() const override { return "visibility"; }
  const char* summary() const override { return "bitmask visibility sampling between a source and a receiver patch"; }
  void add_options(CLI::App& app) override {
    add_visibility_options(app, args_);
    app.add_option("--out-hidden", out_hidden_, "hidden samples: .npy (uint64 H×W×ceil(N/64)) or .exr (UINT)");
    app.add_option("--out-shadow", out_shadow_, "fraction of visible samples: .exr (FLOAT V) or .png");
  }
  int execute(Run& run) override {
    for (const std::string& o : {out_hidden_, out_shadow_}) {
      if (o.empty()) continue;
      const std::string ext = geom::lower_extension(o);
      const bool ok = o == out_hidden_ ? (ext == "npy" || ext == "exr") : (ext == "exr" || ext == "png");
      if (!ok) return fail(geom::Status(geom::Error::kInvalidArgument, "'" + o + "': unsupported output extension"));
      if (args_.mesh_path != "-" && same_file(args_.mesh_path, o))
        return fail(geom::Status(geom::Error::kInvalidArgument, "refusing to overwrite the input '" + o + "'"));
    }
    VisibilityProblem p;
    if (geom::Status s = resolve_visibility_args(args_, run.common().seed, p); !s) return fail(s);
    const uint64_t words = (p.samples.size() + 63) / 64;
    const uint64_t est = uint64_t(p.width) * p.height * words * 8 * 2 + p.samples.size() * 64 +
                         (p.options.method == vis::BitmaskMethod::kHough
                              ? uint64_t(p.options.hough_theta) * p.options.hough_r * words * 8
                              : 0);
    if (geom::Status s = run.check_memory(est, "visibility"); !s) return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    vis::VisibilityStats st;
    auto map = [&] {
      StageTimer t(run, "visibility");
      return vis::compute_hidden_samples(*mesh, p.source, p.samples, p.receiver, p.width, p.height, p.options, &st);
    }();
    if (!map) return fail(map.status());
    if (!out_hidden_.empty()) {
      StageTimer t(run, "write");
      geom::Status s;
      if (geom::lower_extension(out_hidden_) == "npy") {
        const uint64_t shape[3] = {uint64_t(p.height), uint64_t(p.width), words};
        s = vis::write_npy<uint64_t>(out_hidden_, shape, map->bits);
      } else {
        s = vis::write_slicemap_exr(out_hidden_, p.width, p.height, int(words), map->bits.data());
      }
      if (!s) return fail(s);
      run.add_output(out_hidden_, geom::lower_extension(out_hidden_));
    }
    if (!out_shadow_.empty()) {
      StageTimer t(run, "write");
      std::vector<float> v = vis::shadow_from_hidden(*map);
      geom::Status s;
      if (geom::lower_extension(out_shadow_) == "png") {
        vis::PngImage img;
        img.width = p.width, img.height = p.height, img.channels = 1, img.pixels = std::move(v);
        s = vis::write_png(out_shadow_, img);
      } else {
        vis::Image img;
        img.width = p.width, img.height = p.height;
        img.add_channel("V", vis::PixelType::kFloat).f = std::move(v);
        s = vis::write_exr(out_shadow_, img);
      }
      if (!s) return fail(s);
      run.add_output(out_shadow_, geom::lower_extension(out_shadow_));
    }
    auto& r = run.report();
    r["method"] = args_.method;
    r["num_samples"] = p.samples.size();
    r["words_per_texel"] = words;
    nlohmann::json ss = nlohmann::json::array();
    for (const auto& s : p.samples) ss.push_back({s[0], s[1]});
    r["source_samples"] = ss;
    r["receiver_res"] = {p.width, p.height};
    r["stats"] = visibility_stats_json(st);
    const double total = double(p.width) * p.height * double(p.samples.size());
    r["hidden_fraction"] = double(st.hidden_bits) / total;
    if (!run.common().json && !run.common().quiet)
      std::printf("%d x %d texels x %zu samples: %.4f hidden, %llu fragments, %llu triangles processed\n", p.width,
                  p.height, p.samples.size(), double(st.hidden_bits) / total, (unsigned long long)st.fragments,
                  (unsigned long long)st.processed);
    return kExitOk;
  }

 private:
  VisibilityArgs args_;
  std::string out_hidden_, out_shadow_;
};

}  // namespace

std::unique_ptr<Command> make_visibility_command() { return std::make_unique<VisibilityCommand>(); }

}  // namespace cli
