// `viscell morph MESH --erode|--dilate RX RY RZ`: mathematical morphology
// on the solid slicemap (thesis ch. 8 §6), written like `voxelize`.
#include <cstdio>

#include "cmd_voxelize.h"
#include "geom/file_util.h"
#include "mesh_input.h"
#include "vis/slicemap_ops.h"

namespace cli {
namespace {

class MorphCommand : public Command {
 public:
  const char* name() const override { return "morph"; }
  const char* summary() const override { return "erosion or dilation of the voxelization by a box kernel"; }
  void add_options(CLI::App& app) override {
    add_voxelize_options(app, args_);
    auto* e = app.add_option("--erode", erode_,
                             "keep a voxel iff every voxel within ±RX, ±RY, ±RZ of it is set (outside the grid is "
                             "empty)")
                  ->expected(3);
    auto* d =
        app.add_option("--dilate", dilate_, "set a voxel iff any voxel within ±RX, ±RY, ±RZ of it is set")->expected(3);
    e->excludes(d);
    add_grid_output_options(app, out_, "output");
  }
  int execute(Run& run) override {
    if (erode_.empty() == dilate_.empty())
      return fail(geom::Status(geom::Error::kInvalidArgument, "give one of --erode RX RY RZ or --dilate RX RY RZ"));
    const std::vector<int>& r = erode_.empty() ? dilate_ : erode_;
    for (int x : r)
      if (x < 0) return fail(geom::Status(geom::Error::kInvalidArgument, "kernel radii must be ≥ 0"));
    const std::string ext = out_.ext();
    if (geom::Status s = prepare_voxelize_output(args_, out_.path, ext); !s) return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    vis::GridSpec g0;
    vis::VoxelizeOptions o0;
    if (geom::Status s = resolve_voxelize_args(args_, *mesh, g0, o0); !s) return fail(s);
    auto sm = voxelize_for_command(run, args_, *mesh, 2 * ((g0.voxel_count() + 7) / 8), /*allow_local=*/false);
    if (!sm) return fail(sm.status());
    const vis::MorphOp op = erode_.empty() ? vis::MorphOp::kDilate : vis::MorphOp::kErode;
    geom::Stopwatch clock;
    auto out = vis::morphology(*sm, op, {r[0], r[1], r[2]});
    if (!out) return fail(out.status());
    run.add_timing("morphology", clock.ms());
    auto& rep = run.report();
    rep["operation"] = op == vis::MorphOp::kErode ? "erode" : "dilate";
    rep["radius"] = r;
    rep["set_voxels_before"] = sm->count_set();
    rep["set_voxels"] = out->count_set();
    rep["volume_before"] = vis::slicemap_volume(*sm);
    rep["volume"] = vis::slicemap_volume(*out);
    if (!out_.path.empty()) {
      {
        StageTimer t(run, "write");
        if (geom::Status s = write_voxelize_output(out_.path, ext, *out, false, false, run, exr_compression(out_)); !s)
          return fail(s);
      }
      run.add_output(out_.path, ext);
    }
    if (!run.common().json && !run.common().quiet)
      std::printf("%s: %s by ±(%d, %d, %d): %llu → %llu set voxels\n", args_.mesh_path.c_str(),
                  rep["operation"].get<std::string>().c_str(), r[0], r[1], r[2],
                  (unsigned long long)rep["set_voxels_before"].get<uint64_t>(),
                  (unsigned long long)rep["set_voxels"].get<uint64_t>());
    return kExitOk;
  }

 private:
  VoxelizeArgs args_;
  std::vector<int> erode_, dilate_;
  GridOutput out_;
};

}  // namespace

std::unique_ptr<Command> make_morph_command() { return std::make_unique<MorphCommand>(); }

}  // namespace cli
