// `viscell check <name> ...`: recompute a result with the Embree reference
// and report mismatches, each classified exactly. A dispatcher over named
// checks (`voxelize` now; later issues add `visibility`).
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "cmd_voxelize.h"
#include "embree_reference.h"
#include "mesh_input.h"

namespace cli {

std::unique_ptr<Command> make_visibility_check();  // check_visibility.cpp

namespace {

// One named check: its options live on a nested CLI11 subcommand.
struct NamedCheck {
  virtual ~NamedCheck() = default;
  virtual const char* name() const = 0;
  virtual const char* summary() const = 0;
  virtual void add_options(CLI::App& app) = 0;
  virtual int execute(Run& run) = 0;
};

// `check voxelize`: per column one ray along the axis through the column
// centre (perspective grids: from the eye through the pixel centre), all hits (Embree, robust scene, intersection filter), parity (solid)
// or hit cells (surface) per voxel; every disagreement classified exactly.
class VoxelizeCheck : public NamedCheck {
 public:
  const char* name() const override { return "voxelize"; }
  const char* summary() const override {
    return "voxelize with our rules and with Embree rays; classify every differing voxel exactly";
  }
  void add_options(CLI::App& app) override {
    add_voxelize_options(app, args_);
    app.add_option("--tolerance", tolerance_, "Embree float tolerance in world units (0 = 1e-5 of the grid's size)")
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
                         uint64_t(mesh->num_triangles()) * 200;  // + the Embree BVH
    if (geom::Status s = run.check_memory(est, "check voxelize"); !s) return fail(s);
    vis::VoxelizeStats st;
    auto ours = [&] {
      StageTimer t(run, "voxelize");
      return vis::voxelize(*mesh, grid, opt, &st);
    }();
    if (!ours) return fail(ours.status());
    vis::EmbreeOptions eo;
    eo.recenter = true;
    auto ref = [&] {
      StageTimer t(run, "embree_build");
      return vis::EmbreeReference::build(*mesh, eo);
    }();
    if (!ref) return fail(ref.status());
    const vis::EmbreeReference& E = *ref;
    vis::ColumnRayFn rays;
    if (grid.perspective) {
      // Rays from the eye through each pixel centre; the hit's view depth is t · (forward · dir).
      const vis::PerspectiveFrame f = grid.frame();
      const int W = grid.res[0], H = grid.res[1];
      rays = [&, f, W, H](int u, int v) {
        const double qx = -f.sx + double(2 * int64_t(u) + 1) * (f.sx / double(W));
        const double qy = -f.sy + double(2 * int64_t(v) + 1) * (f.sy / double(H));
        const geom::Vec3d dir = f.to_world_dir(qx, qy, 1.0);
        const double fz = f.forward[0] * dir[0] + f.forward[1] * dir[1] + f.forward[2] * dir[2];
        std::vector<vis::ColumnHit> out;
        for (const vis::RayHit& h : E.all_hits(f.eye, dir)) out.push_back({h.t * fz, h.triangle});
        return out;
      };
    }
    // Rays start before everything (mesh and grid) and run to infinity.
    const int a = grid.axis, au = grid.u_axis(), av = grid.v_axis();
    const geom::Box3 bb = geom::bounding_box(*mesh);
    const double ext = std::max(bb.max[a] - bb.min[a], grid.max[a] - grid.min[a]);
    const double start = std::min(bb.min[a], grid.min[a]) - 0.5 * ext;  // relative: tiny meshes keep float precision
    geom::Vec3d dir{0, 0, 0};
    dir[a] = 1;
    if (!grid.perspective) rays = [&](int u, int v) {
      geom::Vec3d o;
      o[au] = grid.min[au] + (u + 0.5) * grid.cell_size(au);
      o[av] = grid.min[av] + (v + 0.5) * grid.cell_size(av);
      o[a] = start;
      std::vector<vis::ColumnHit> out;
      for (const vis::RayHit& h : E.all_hits(o, dir)) out.push_back({start + h.t, h.triangle});
      return out;
    };
    vis::VoxelCheckOptions co;
    co.reference_tolerance = tolerance_;
    auto counts = [&] {
      StageTimer t(run, "compare");
      return vis::check_voxelization(*mesh, *ours, opt.mode, opt.rules, rays, co);
    }();
    if (!counts) return fail(counts.status());
    if (geom::Status es = E.status(); !es) return fail(es);
    const vis::VoxelCheckCounts& c = *counts;
    auto& r = run.report();
    r["check"] = "voxelize";
    r["grid"] = grid_json(grid);
    r["mode"] = vis::to_string(opt.mode);
    r["rules"] = args_.rules;
    r["set_voxels"] = st.set_voxels;
    r["fragments"] = st.fragments;
    r["occupied_columns"] = st.occupied_columns;
    r["columns"] = c.columns;
    r["voxels"] = c.voxels;
    r["disagreements"] = c.disagreements;
    r["classes"] = {{"embree_wrong_at_edge_or_vertex", c.reference_wrong_edge},
                    {"tie_at_voxel_center", c.tie_at_center},
                    {"embree_wrong_elsewhere", c.reference_wrong_other},
                    {"gpu_snapping", c.gpu_snapping},
                    {"ours_wrong", c.ours_wrong}};
    r["exact_vs_embree"] = c.exact_vs_reference;
    nlohmann::json ex = nlohmann::json::array();
    for (auto& v : c.ours_wrong_examples) ex.push_back(v);
    r["ours_wrong_examples"] = ex;
    if (!run.common().json && !run.common().quiet)
      std::printf(
          "%s: %llu voxels, %llu differ from Embree: %llu Embree wrong at an edge/vertex, %llu ties at a voxel "
          "centre, %llu Embree wrong elsewhere, %llu gpu snapping, %llu ours wrong\n",
          args_.mesh_path.c_str(), (unsigned long long)c.voxels, (unsigned long long)c.disagreements,
          (unsigned long long)c.reference_wrong_edge, (unsigned long long)c.tie_at_center,
          (unsigned long long)c.reference_wrong_other, (unsigned long long)c.gpu_snapping,
          (unsigned long long)c.ours_wrong);
    return c.ours_wrong > 0 ? kExitCheckFailed : kExitOk;
  }

 private:
  VoxelizeArgs args_;
  double tolerance_ = 0;
};

// A named check written as a Command in its own file (check_<name>.cpp).
class CommandCheck : public NamedCheck {
 public:
  explicit CommandCheck(std::unique_ptr<Command> c) : c_(std::move(c)) {}
  const char* name() const override { return c_->name(); }
  const char* summary() const override { return c_->summary(); }
  void add_options(CLI::App& app) override { c_->add_options(app); }
  int execute(Run& run) override { return c_->execute(run); }

 private:
  std::unique_ptr<Command> c_;
};

class CheckCommand : public Command {
 public:
  CheckCommand() {
    checks_.push_back(std::make_unique<VoxelizeCheck>());
    checks_.push_back(std::make_unique<CommandCheck>(make_visibility_check()));
  }
  const char* name() const override { return "check"; }
  const char* summary() const override { return "recompute with the Embree reference and report mismatches"; }
  void add_options(CLI::App& app) override {
    app.require_subcommand(1, 1);
    for (auto& c : checks_) {
      CLI::App* sub = app.add_subcommand(c->name(), c->summary());
      // Common options (--json, --threads, ...) belong to `check`: let them through.
      sub->fallthrough();
      c->add_options(*sub);
      subs_.push_back(sub);
    }
  }
  int execute(Run& run) override {
    for (size_t i = 0; i < checks_.size(); ++i) {
      if (!subs_[i]->parsed()) continue;
      // Run::finish reports the named check's options under params.<name>.
      return checks_[i]->execute(run);
    }
    print_error("check: name what to check (voxelize, visibility)");
    return kExitUsage;
  }

 private:
  std::vector<std::unique_ptr<NamedCheck>> checks_;
  std::vector<CLI::App*> subs_;
};

}  // namespace

std::unique_ptr<Command> make_check_command() { return std::make_unique<CheckCommand>(); }

}  // namespace cli
