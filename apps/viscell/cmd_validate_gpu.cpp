// `viscell validate-gpu --kind slicemap --gpu F.exr|F.raw [--raw W H C]
// [voxelize options]`: a GPU output against the CPU rasterizer with the
// chosen --rules, every differing bit classified (check/gpu_slicemap_check.h);
// exit 3 when one is unexplained.
#include <algorithm>
#include <cstdio>

#include "check/gpu_slicemap_check.h"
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
    app.add_option("--kind", kind_, "what the GPU output is: slicemap (hidden: not yet)")
        ->check(CLI::IsMember({"slicemap", "hidden"}))
        ->capture_default_str();
    app.add_option("--gpu", gpu_path_, "the GPU output: .exr (UINT channels S0, S1, ...) or a raw dump with --raw")
        ->required();
    app.add_option("--raw", raw_, "raw little-endian uint32 dump of shape (H, W, CHANNELS): W H CHANNELS")->expected(3);
    app.add_option("--heatmap", heatmap_, "PNG heat map of differing bits per column (row 0 = image row v = 0)");
    app.add_option("--max-listed", options_.max_listed, "differing bits listed in the report")->capture_default_str();
  }
  int execute(Run& run) override {
    if (kind_ == "hidden")
      return fail(geom::Status(geom::Error::kUnsupported,
                               "--kind hidden: the GLSL bitmask visibility is not implemented yet (issue 17)"));
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    vis::GridSpec grid;
    vis::VoxelizeOptions opt;
    if (geom::Status s = resolve_voxelize_args(args_, *mesh, grid, opt); !s) return fail(s);
    if (opt.mode != vis::VoxelMode::kSurface && opt.mode != vis::VoxelMode::kSolid)
      return fail(geom::Status(geom::Error::kInvalidArgument, "validate-gpu compares --mode surface and solid"));
    if (opt.slicing != vis::Slicing::kUniform)
      return fail(geom::Status(geom::Error::kInvalidArgument, "validate-gpu compares --slicing uniform"));
    auto gpu = [&]() -> geom::Result<vis::PackedBits> {
      StageTimer t(run, "read_gpu");
      auto bytes = geom::read_file(gpu_path_);
      if (!bytes) return bytes.status();
      run.add_input(gpu_path_, *bytes);
      if (!raw_.empty()) return check::decode_gpu_raw(*bytes, gpu_path_, raw_[0], raw_[1], raw_[2]);
      if (geom::lower_extension(gpu_path_) != "exr")
        return geom::Status(geom::Error::kInvalidArgument,
                            "--gpu '" + gpu_path_ + "': expected an .exr file, or --raw W H CHANNELS");
      return vis::decode_slicemap_exr(*bytes, gpu_path_);
    }();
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
    if (!heatmap_.empty()) {
      StageTimer t(run, "heatmap");
      std::vector<float> values(c.per_column.begin(), c.per_column.end());
      vis::FalseColorOptions fo;
      fo.hi = float(
          std::max<uint32_t>(1, values.empty() ? 1 : *std::max_element(c.per_column.begin(), c.per_column.end())));
      if (geom::Status s = vis::write_false_color_png(heatmap_, grid.width(), grid.height(), values, fo); !s)
        return fail(s);
      run.add_output(heatmap_, "png");
    }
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
  VoxelizeArgs args_;
  std::string kind_ = "slicemap";
  std::string gpu_path_, heatmap_;
  std::vector<int> raw_;
  check::GpuCheckOptions options_;
};

}  // namespace

std::unique_ptr<Command> make_validate_gpu_command() { return std::make_unique<ValidateGpuCommand>(); }

}  // namespace cli
