// `viscell csg A B --op union|intersection|difference|xor`: Boolean
// operations of two solid slicemaps on one grid (thesis ch. 8 §4), the
// volumes from the popcounts, and with --reference the exact volume of the
// same Boolean from CGAL corefinement.
#include <cmath>
#include <cstdio>

#include "check/slicemap_ops_check.h"
#include "cmd_voxelize.h"
#include "geom/file_util.h"
#include "mesh_input.h"
#include "vis/slicemap_ops.h"

namespace cli {
namespace {

class CsgCommand : public Command {
 public:
  const char* name() const override { return "csg"; }
  const char* summary() const override { return "Boolean operations of two meshes' slicemaps, with their volumes"; }
  void add_options(CLI::App& app) override {
    add_mesh_input(app, "a", a_path_, args_.in_format, "first mesh (A)");
    app.add_option("b", b_path_, "second mesh (B), same formats")->required();
    add_voxelize_options(app, args_, /*with_mesh=*/false);
    app.add_option("--op", op_, "union | intersection | difference (A minus B) | xor")
        ->check(CLI::IsMember(geom::enum_names(vis::kCsgOpNames)))
        ->capture_default_str();
    add_grid_output_options(app, out_, "result");
    app.add_flag("--reference", reference_,
                 "also compute the exact volume of the same Boolean with CGAL corefinement (closed, "
                 "intersection-free meshes) and report the voxel volume's error");
  }
  int execute(Run& run) override {
    args_.mesh_path = a_path_;
    const std::string ext = out_.ext();
    if (geom::Status s = prepare_voxelize_output(args_, out_.path, ext); !s) return fail(s);
    if (!out_.path.empty() && b_path_ != "-" && same_file(b_path_, out_.path))
      return fail(geom::Status(geom::Error::kInvalidArgument, "refusing to overwrite the input '" + out_.path + "'"));
    auto op = vis::parse_csg_op(op_);
    if (!op) return fail(for_flag("--op", op.status()));
    auto a = read_input_mesh(run, a_path_, args_.in_format);
    if (!a) return fail(a.status());
    auto b = read_input_mesh(run, b_path_, args_.in_format);
    if (!b) return fail(b.status());
    // One grid around both (the positions of A and B; --bbox overrides).
    geom::Mesh both;
    both.positions = a->positions;
    both.positions.insert(both.positions.end(), b->positions.begin(), b->positions.end());
    vis::GridSpec grid;
    vis::VoxelizeOptions opt;
    if (geom::Status s = resolve_voxelize_args(args_, both, grid, opt); !s) return fail(s);
    VoxelizeArgs fixed = args_;  // both voxelizations on exactly this grid
    if (!grid.perspective) fixed.bbox = {grid.min[0], grid.min[1], grid.min[2], grid.max[0], grid.max[1], grid.max[2]};
    else {
      fixed.near = grid.near;
      fixed.far = grid.far;
    }
    const uint64_t words = (grid.voxel_count() + 7) / 8;
    auto sa = voxelize_for_command(run, fixed, *a, 2 * words, /*allow_local=*/false, "a");
    if (!sa) return fail(sa.status());
    auto sb = voxelize_for_command(run, fixed, *b, words, /*allow_local=*/false, "b");
    if (!sb) return fail(sb.status());
    geom::Stopwatch clock;
    auto c = vis::combine(*sa, *sb, *op);
    if (!c) return fail(c.status());
    run.add_timing("combine", clock.ms());
    auto& r = run.report();
    r["op"] = vis::to_string(*op);
    r["grid"] = grid_json(grid);
    r["set_voxels"] = c->count_set();
    r["volume_a"] = vis::slicemap_volume(*sa);
    r["volume_b"] = vis::slicemap_volume(*sb);
    const double volume = vis::slicemap_volume(*c);
    r["volume"] = volume;
    if (reference_) {
      geom::Stopwatch ref_clock;
      auto exact = check::exact_boolean_volume(*a, *b, *op);
      if (!exact) return fail(exact.status());
      run.add_timing("reference", ref_clock.ms());
      const double err = volume - *exact;
      r["reference"] = {{"method", "CGAL corefinement, exact kernel"},
                        {"exact_volume", *exact},
                        {"error", err},
                        {"relative_error", *exact != 0 ? err / std::fabs(*exact) : 0.0}};
    }
    if (!out_.path.empty()) {
      {
        StageTimer t(run, "write");
        if (geom::Status s = write_voxelize_output(out_.path, ext, *c, false, false, run, exr_compression(out_)); !s)
          return fail(s);
      }
      run.add_output(out_.path, ext);
    }
    if (!run.common().json && !run.common().quiet) {
      std::printf("%s %s %s: volume %.6g (A %.6g, B %.6g)", a_path_.c_str(), r["op"].get<std::string>().c_str(),
                  b_path_.c_str(), volume, r["volume_a"].get<double>(), r["volume_b"].get<double>());
      if (reference_)
        std::printf(", exact %.6g (relative error %.2e)", r["reference"]["exact_volume"].get<double>(),
                    r["reference"]["relative_error"].get<double>());
      std::printf("\n");
    }
    return kExitOk;
  }

 private:
  VoxelizeArgs args_;
  std::string a_path_, b_path_, op_ = "intersection";
  GridOutput out_;
  bool reference_ = false;
};

}  // namespace

std::unique_ptr<Command> make_csg_command() { return std::make_unique<CsgCommand>(); }

}  // namespace cli
