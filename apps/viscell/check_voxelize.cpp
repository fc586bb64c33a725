// `viscell check voxelize`: our voxelization against Embree column rays,
// every differing voxel classified exactly (check/voxelize_check.h); the
// command parses, calls and reports.
#include <cstdio>

#include "check/voxelize_check.h"
#include "cmd_voxelize.h"
#include "mesh_input.h"

namespace cli {
namespace {

class VoxelizeCheckCommand : public Command {
 public:
  const char* name() const override { return "voxelize"; }
  const char* summary() const override {
    return "voxelize with our rules and with Embree rays; classify every differing voxel exactly";
  }
  void add_options(CLI::App& app) override {
    add_voxelize_options(app, args_);
    app.add_option("--tolerance", options_.reference_tolerance,
                   "Embree float tolerance in world units (0 = 1e-5 of the grid's size)")
        ->capture_default_str();
  }
  int execute(Run& run) override {
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/false);
    if (!mesh) return fail(mesh.status());
    vis::GridSpec grid;
    vis::VoxelizeOptions opt;
    if (geom::Status s = resolve_voxelize_args(args_, *mesh, grid, opt); !s) return fail(s);
    if (opt.mode != vis::VoxelMode::kSolid && opt.mode != vis::VoxelMode::kSurface)
      return fail(geom::Status(geom::Error::kInvalidArgument, "check voxelize supports --mode solid and surface"));
    if (opt.slicing != vis::Slicing::kUniform)
      return fail(geom::Status(geom::Error::kInvalidArgument, "check voxelize supports --slicing uniform"));
    const uint64_t est = vis::estimate_voxelize_bytes(grid, opt, mesh->num_vertices(), mesh->num_triangles()) +
                         check::estimate_voxelize_check_bytes(mesh->num_triangles());
    if (geom::Status s = run.check_memory(est, "check voxelize"); !s) return fail(s);
    vis::VoxelizeStats st;
    auto ours = [&] {
      StageTimer t(run, "voxelize");
      opt.progress = run.progress_sink();
      return vis::voxelize(*mesh, grid, opt, &st);
    }();
    if (!ours) return fail(ours.status());
    auto checked = check::check_voxelize_with_embree(*mesh, *ours, opt.mode, opt.rules, options_);
    if (!checked) return fail(checked.status());
    run.add_timing("embree_build", checked->ms_build);
    run.add_timing("compare", checked->ms_compare);
    const check::VoxelCheckCounts& c = checked->counts;
    warn_if_solid_of_open_mesh(*mesh, opt.mode, run);
    auto& r = run.report();
    r["check"] = "voxelize";
    report_voxelization(grid, opt, st, r);
    r["disagreements"] = c.disagreements;
    r["classes"] = {{"embree_wrong_at_edge_or_vertex", c.embree_wrong_at_edge_or_vertex},
                    {"tie_at_voxel_center", c.tie_at_voxel_center},
                    {"embree_wrong_elsewhere", c.embree_wrong_elsewhere},
                    {"gpu_snapping", c.gpu_snapping},
                    {"ours_wrong", c.ours_wrong}};
    r["exact_vs_embree"] = c.exact_vs_embree;
    r["ours_wrong_examples"] = c.ours_wrong_examples;
    if (c.embree_wrong_elsewhere > 0)
      run.warn("embree_wrong_elsewhere",
               std::to_string(c.embree_wrong_elsewhere) +
                   " voxels where Embree disagrees away from edges and ties: the exact truth sides with ours, but a "
                   "reference that errs there is suspect (report it with the input)");
    if (!run.common().json && !run.common().quiet)
      std::printf(
          "%s: %llu voxels, %llu differ from Embree: %llu Embree wrong at an edge/vertex, %llu ties at a voxel "
          "centre, %llu Embree wrong elsewhere, %llu gpu snapping, %llu ours wrong\n",
          args_.mesh_path.c_str(), (unsigned long long)c.voxels, (unsigned long long)c.disagreements,
          (unsigned long long)c.embree_wrong_at_edge_or_vertex, (unsigned long long)c.tie_at_voxel_center,
          (unsigned long long)c.embree_wrong_elsewhere, (unsigned long long)c.gpu_snapping,
          (unsigned long long)c.ours_wrong);
    return c.ours_wrong > 0 ? kExitCheckFailed : kExitOk;
  }

 private:
  VoxelizeArgs args_;
  check::VoxelCheckOptions options_;
};

}  // namespace

std::unique_ptr<Command> make_voxelize_check() { return std::make_unique<VoxelizeCheckCommand>(); }

}  // namespace cli
