// `viscell validate-gpu --kind slicemap|hidden --gpu F.exr|F.raw [--raw W H C]
// [voxelize or visibility options]`: a GPU output against the CPU (the
// rasterizer with the chosen --rules; the Hough fragments with a fragment
// shader's arithmetic), every differing bit classified
// (check/gpu_slicemap_check.h, check/gpu_hidden_check.h); exit 3 when one is unexplained.
#include <algorithm>
#include <cstdio>

#include "check/gpu_hidden_check.h"
#include "check/gpu_slicemap_check.h"
#include "cmd_visibility.h"
#include "cmd_voxelize.h"
#include "geom/file_util.h"
#include "mesh_input.h"
#include "vis/image_io.h"

namespace cli {
namespace {

class ValidateGpuCommand : public Command {
 public:
  const char* name() const override { return "validate-gpu"; }
  const char* summary() const override {
    return "compare a GPU output with the CPU rasterizer bit for bit; classify every differing bit";
  }
  void add_options(CLI::App& app) override {
    add_voxelize_options(app, args_);
    vargs_.method = "hough";  // the method of GPU implementations (the texture of bitmasks)
    vargs_.bound = "aabb";    // and their region: the thesis' box
    add_visibility_options(app, vargs_, /*with_mesh=*/false, /*patches_required=*/false, /*with_rules=*/false);
    app.add_option("--kind", kind_,
                   "what the GPU output is: slicemap (voxelize options) or hidden (a hidden-samples map; "
                   "visibility options, --source and --receiver required)")
        ->check(CLI::IsMember({"slicemap", "hidden"}))
        ->capture_default_str();
    app.add_option("--gpu", gpu_path_, "the GPU output: .exr (UINT channels S0, S1, ...) or a raw dump with --raw")
        ->required();
    app.add_option("--raw", raw_, "raw little-endian uint32 dump of shape (H, W, CHANNELS): W H CHANNELS")->expected(3);
    app.add_option("--heatmap", heatmap_,
                   "PNG heat map of differing bits per column or texel (row 0 = image row v = 0)");
    app.add_option("--max-listed", options_.max_listed, "differing bits listed in the report")->capture_default_str();
  }
  int execute(Run& run) override {
    if (kind_ == "hidden") return execute_hidden(run);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    vis::GridSpec grid;
    vis::VoxelizeOptions opt;
    if (geom::Status s = resolve_voxelize_args(args_, *mesh, grid, opt); !s) return fail(s);
    if (opt.mode != vis::VoxelMode::kSurface && opt.mode != vis::VoxelMode::kSolid)
      return fail(geom::Status(geom::Error::kInvalidArgument, "validate-gpu compares --mode surface and solid"));
    if (opt.slicing != vis::Slicing::kUniform)
      return fail(geom::Status(geom::Error::kInvalidArgument, "validate-gpu compares --slicing uniform"));
    auto gpu = read_gpu(run);
    if (!gpu) return fail(gpu.status());
    const uint64_t est = vis::estimate_voxelize_bytes(grid, opt, mesh->num_vertices(), mesh->num_triangles()) +
                         uint64_t(grid.width()) * grid.height() * 4 + mesh->num_vertices() * 24;
    if (geom::Status s = run.check_memory(est, "validate-gpu"); !s) return fail(s);
    vis::VoxelizeStats st;
    auto cpu = [&] {
      StageTimer t(run, "voxelize");
      opt.progress = run.progress_sink();
      return vis::voxelize(*mesh, grid, opt, &st);
    }();
    if (!cpu) return fail(cpu.status());
    auto cmp = [&] {
      StageTimer t(run, "compare");
      return check::compare_gpu_slicemap(*mesh, *cpu, *gpu, opt.mode, opt.rules, options_);
    }();
    if (!cmp) return fail(cmp.status());
    const check::GpuSlicemapCounts& c = *cmp;
    if (!heatmap_.empty())
      if (geom::Status s = write_heatmap(run, grid.width(), grid.height(), c.per_column); !s) return fail(s);
    auto& r = run.report();
    r["kind"] = kind_;
    report_voxelization(grid, opt, st, r);
    r["gpu_image"] = {{"width", gpu->width}, {"height", gpu->height}, {"channels", 2 * gpu->words_per_column}};
    r["bits"] = c.bits;
    r["differing"] = c.differing;
    r["classes"] = {{"coverage_tie", c.coverage_tie},
                    {"snapping", c.snapping},
                    {"depth_tie", c.depth_tie},
                    {"unexplained", c.unexplained}};
    r["beyond_depth"] = c.beyond_depth;
    nlohmann::json first = nlohmann::json::array();
    for (const auto& d : c.first)
      first.push_back({{"u", d.u},
                       {"v", d.v},
                       {"s", d.s},
                       {"voxel", d.voxel},
                       {"gpu", d.gpu ? 1 : 0},
                       {"class", check::to_string(d.cls)}});
    r["first_differing"] = first;
    if (!run.common().json && !run.common().quiet)
      std::printf(
          "%s: %llu of %llu bits differ (%s rules): %llu coverage ties, %llu snapping, %llu depth ties, %llu "
          "unexplained\n",
          gpu_path_.c_str(), (unsigned long long)c.differing, (unsigned long long)c.bits, args_.rules.c_str(),
          (unsigned long long)c.coverage_tie, (unsigned long long)c.snapping, (unsigned long long)c.depth_tie,
          (unsigned long long)c.unexplained);
    return c.unexplained > 0 ? kExitCheckFailed : kExitOk;
  }

 private:
  geom::Result<vis::PackedBits> read_gpu(Run& run) {
    StageTimer t(run, "read_gpu");
    auto bytes = geom::map_file(gpu_path_);
    if (!bytes) return bytes.status();
    run.add_input(gpu_path_, bytes->view());
    if (!raw_.empty()) return check::decode_gpu_raw(bytes->view(), gpu_path_, raw_[0], raw_[1], raw_[2]);
    if (geom::lower_extension(gpu_path_) != "exr")
      return geom::Status(geom::Error::kInvalidArgument,
                          "--gpu '" + gpu_path_ + "': expected an .exr file, or --raw W H CHANNELS");
    return vis::decode_slicemap_exr(bytes->view(), gpu_path_);
  }

  geom::Status write_heatmap(Run& run, int width, int height, const std::vector<uint32_t>& counts) {
    StageTimer t(run, "heatmap");
    std::vector<float> values(counts.begin(), counts.end());
    vis::FalseColorOptions fo;
    fo.hi = float(std::max<uint32_t>(1, counts.empty() ? 1 : *std::max_element(counts.begin(), counts.end())));
    if (geom::Status s = vis::write_false_color_png(heatmap_, width, height, values, fo); !s) return s;
    run.add_output(heatmap_, "png");
    return geom::Status::ok();
  }

  // --kind hidden: the GPU map against the CPU's Hough fragments (the GLSL
  // reference's arithmetic), the exact map for the bits the lookup gets wrong.
  int execute_hidden(Run& run) {
    if (vargs_.source.empty() || vargs_.receiver.empty())
      return fail(geom::Status(geom::Error::kInvalidArgument, "--kind hidden needs --source and --receiver"));
    if (vargs_.method != "hough")
      return fail(geom::Status(geom::Error::kInvalidArgument,
                               "--kind hidden compares with the hough method (the texture of bitmasks); the exact "
                               "answer is in the classification (exact_agrees)"));
    vargs_.mesh_path = args_.mesh_path;
    vargs_.in_format = args_.in_format;
    VisibilityProblem p;
    if (geom::Status s = resolve_visibility_args(vargs_, run.common().seed, p); !s) return fail(s);
    p.options.stepped_rows = false;
    auto gpu = read_gpu(run);
    if (!gpu) return fail(gpu.status());
    const uint64_t est = 3 * vis::estimate_visibility_bytes(p.width, p.height, p.samples.size(), p.options);
    if (geom::Status s = run.check_memory(est, "validate-gpu"); !s) return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    nlohmann::json chosen = nlohmann::json::object();
    if (geom::Status s = resolve_visibility_auto(*mesh, vargs_, p, run, chosen); !s) return fail(s);
    auto model = [&] {
      StageTimer t(run, "setup");
      return vis::HoughFragments::create(*mesh, p.sample_patch, p.samples, p.texel_patch, p.width, p.height, p.options);
    }();
    if (!model) return fail(model.status());
    vis::VisibilityStats st;
    const vis::HiddenMap cpu = [&] {
      StageTimer t(run, "visibility");
      return (*model)->compute(&st);
    }();
    auto exact = [&] {
      StageTimer t(run, "exact");
      vis::VisibilityOptions o = p.options;
      o.method = vis::BitmaskMethod::kExact;
      o.bound = o.backface_culling ? vis::RegionBound::kHullOneSided : vis::RegionBound::kHull;
      o.progress = run.progress_sink();
      return vis::compute_hidden_samples(*mesh, p.sample_patch, p.samples, p.texel_patch, p.width, p.height, o);
    }();
    if (!exact) return fail(exact.status());
    auto cmp = [&] {
      StageTimer t(run, "compare");
      check::GpuHiddenOptions o;
      o.max_listed = options_.max_listed;
      return check::compare_gpu_hidden(**model, cpu, *exact, *gpu, o);
    }();
    if (!cmp) return fail(cmp.status());
    const check::GpuHiddenCounts& c = *cmp;
    if (!heatmap_.empty())
      if (geom::Status s = write_heatmap(run, p.width, p.height, c.per_texel); !s) return fail(s);
    auto& r = run.report();
    r["kind"] = kind_;
    r["method"] = "hough";
    r["bound"] = vis::to_string(p.options.bound);
    r["hough_res"] = {p.options.hough_theta, p.options.hough_r};
    r["auto"] = chosen;
    r["backface_culling"] = p.options.backface_culling;
    report_visibility_problem(vargs_, p, r);
    r["stats"] = visibility_stats_json(st);
    r["gpu_image"] = {{"width", gpu->width}, {"height", gpu->height}, {"channels", 2 * gpu->words_per_column}};
    r["bits"] = c.bits;
    r["differing"] = c.differing;
    r["classes"] = {{"bin_tie", c.bin_tie},
                    {"all_words", c.all_words},
                    {"region_edge", c.region_edge},
                    {"exact_agrees", c.exact_agrees},
                    {"unexplained", c.unexplained}};
    r["beyond_samples"] = c.beyond_samples;
    nlohmann::json first = nlohmann::json::array();
    for (const auto& d : c.first)
      first.push_back(
          {{"x", d.x}, {"y", d.y}, {"sample", d.sample}, {"gpu", d.gpu ? 1 : 0}, {"class", check::to_string(d.cls)}});
    r["first_differing"] = first;
    if (!run.common().json && !run.common().quiet)
      std::printf(
          "%s: %llu of %llu bits differ: %llu bin ties, %llu all-words, %llu region edges, %llu where the GPU is "
          "exact, %llu unexplained\n",
          gpu_path_.c_str(), (unsigned long long)c.differing, (unsigned long long)c.bits, (unsigned long long)c.bin_tie,
          (unsigned long long)c.all_words, (unsigned long long)c.region_edge, (unsigned long long)c.exact_agrees,
          (unsigned long long)c.unexplained);
    return c.unexplained > 0 ? kExitCheckFailed : kExitOk;
  }

  VoxelizeArgs args_;
  VisibilityArgs vargs_;
  std::string kind_ = "slicemap";
  std::string gpu_path_, heatmap_;
  std::vector<int> raw_;
  check::GpuCheckOptions options_;
};

}  // namespace

std::unique_ptr<Command> make_validate_gpu_command() { return std::make_unique<ValidateGpuCommand>(); }

}  // namespace cli
