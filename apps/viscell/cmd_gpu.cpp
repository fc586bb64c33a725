// `viscell gpu voxelize MESH ...`: the GLSL slicemap of libvis/gl on the GL
// driver found through EGL (headless), with `viscell voxelize`'s options and
// outputs. Without the harness (VISCELL_GL=OFF) the command says so.
#include <cstdio>

#include "cmd_visibility.h"
#include "cmd_voxelize.h"
#include "geom/file_util.h"
#include "mesh_input.h"
#include "vis/hough_fragments.h"
#ifdef VISCELL_HAVE_GL
#include "vis/gl/slicemap_gl.h"
#include "vis/gl/visibility_gl.h"
#endif

namespace cli {
namespace {

#ifdef VISCELL_HAVE_GL
nlohmann::json driver_json(const vis::gl::DriverInfo& info) {
  return {{"vendor", info.vendor},
          {"renderer", info.renderer},
          {"version", info.version},
          {"glsl_version", info.glsl_version},
          {"egl_vendor", info.egl_vendor},
          {"egl_version", info.egl_version},
          {"subpixel_bits", info.subpixel_bits}};
}
#endif

#ifndef VISCELL_HAVE_GL
geom::Status no_gl_harness() {
  return geom::Status(geom::Error::kUnsupported,
                      "this viscell was built without the GL harness (cmake -DVISCELL_GL=ON with libEGL and "
                      "libOpenGL)");
}
#endif

class GpuVoxelizeCommand : public Command {
 public:
  const char* name() const override { return "voxelize"; }
  const char* summary() const override {
    return "slicemap voxelization in GLSL (surface: OR of one-bit masks, solid: XOR of prefix masks)";
  }
  void add_options(CLI::App& app) override {
    add_voxelize_options(app, args_);
    add_grid_output_options(app, out_, "output");
    app.add_flag("--npy-packed", npy_packed_, ".npy: 8 voxels per byte, as for voxelize");
  }
  int execute(Run& run) override {
#ifndef VISCELL_HAVE_GL
    (void)run;
    return fail(no_gl_harness());
#else
    const std::string ext = out_.ext();
    if (geom::Status s = prepare_voxelize_output(args_, out_.path, ext); !s) return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    vis::GridSpec grid;
    vis::VoxelizeOptions opt;
    if (geom::Status s = resolve_voxelize_args(args_, *mesh, grid, opt); !s) return fail(s);
    // The bits, the readback of one target and the binary32 vertices.
    const uint64_t est = uint64_t(grid.width()) * grid.height() * ((grid.depth() + 63) / 64 * 8 + 16) +
                         mesh->num_vertices() * 12 + mesh->num_triangles() * 12;
    if (geom::Status s = run.check_memory(est, "gpu voxelization"); !s) return fail(s);
    auto context = [&] {
      StageTimer t(run, "context");
      return vis::gl::Context::create();
    }();
    if (!context) return fail(context.status());
    const vis::gl::DriverInfo& info = (*context)->info();
    vis::gl::GlVoxelizeStats st;
    auto sm = vis::gl::voxelize(**context, *mesh, grid, opt, &st);
    if (!sm) return fail(sm.status());
    run.add_timing("upload", st.ms_upload);
    run.add_timing("draw", st.ms_draw);
    run.add_timing("readback", st.ms_readback);
    if (!out_.path.empty()) {
      {
        StageTimer t(run, "write");
        if (geom::Status s = write_voxelize_output(out_.path, ext, *sm, false, npy_packed_, run, exr_compression(out_));
            !s)
          return fail(s);
      }
      run.add_output(out_.path, ext);
    }
    warn_if_solid_of_open_mesh(*mesh, opt.mode, run);
    auto& r = run.report();
    r["grid"] = grid_json(grid);
    r["mode"] = vis::to_string(opt.mode);
    r["driver"] = driver_json(info);
    r["matching_rules"] = info.llvmpipe() ? "llvmpipe" : nullptr;
    r["targets"] = st.targets;
    r["draws"] = st.draws;
    r["viewport"] = st.viewport;
    r["triangles"] = mesh->num_triangles();
    r["set_voxels"] = sm->count_set();
    r["voxels"] = grid.voxel_count();
    if (!run.common().json && !run.common().quiet)
      std::printf("%s: GLSL %s voxelization %dx%dx%d on %s: %llu set voxels (%d targets, %d draws)\n",
                  args_.mesh_path.c_str(), args_.mode.c_str(), grid.res[0], grid.res[1], grid.res[2],
                  info.renderer.c_str(), (unsigned long long)sm->count_set(), st.targets, st.draws);
    return kExitOk;
#endif
  }

 private:
  VoxelizeArgs args_;
  GridOutput out_;
  bool npy_packed_ = false;
};

// `viscell gpu visibility MESH ...`: the GLSL bitmask visibility (Hough
// method, the thesis' box regions) with `viscell visibility`'s options and outputs.
class GpuVisibilityCommand : public Command {
 public:
  GpuVisibilityCommand() {
    args_.method = "hough";  // what the GLSL implements
    args_.bound = "aabb";
  }
  const char* name() const override { return "visibility"; }
  const char* summary() const override {
    return "bitmask visibility in GLSL (geometry-shader influence quads, texture of bitmasks, OR of the AND-ed edges)";
  }
  void add_options(CLI::App& app) override {
    add_visibility_options(app, args_, true, true, /*with_rules=*/false);
    app.add_option("--out-hidden", out_hidden_,
                   "hidden samples: .npy (uint64 H×W×ceil(N/64)) or .exr (UINT); - = standard output (--out-format)");
    app.add_option("--out-shadow", out_shadow_,
                   "fraction of visible samples: .exr (FLOAT V) or .png (grey); - = standard output (--out-format)");
    add_visibility_out_format_option(app, args_);
  }
  int execute(Run& run) override {
#ifndef VISCELL_HAVE_GL
    (void)run;
    return fail(no_gl_harness());
#else
    if (geom::Status s = check_visibility_outputs(args_, out_hidden_, out_shadow_, ""); !s) return fail(s);
    if (args_.method != "hough")
      return fail(geom::Status(geom::Error::kUnsupported,
                               "the GLSL reference implements the hough method (the texture of bitmasks); compare "
                               "with `viscell visibility --method exact` on the CPU"));
    if (args_.bound != "aabb")
      return fail(geom::Status(geom::Error::kUnsupported,
                               "the GLSL reference rasterizes the thesis' box regions: --bound aabb"));
    VisibilityProblem p;
    if (geom::Status s = resolve_visibility_args(args_, run.common().seed, p); !s) return fail(s);
    const uint64_t est = 2 * vis::estimate_visibility_bytes(p.width, p.height, p.samples.size(), p.options);
    if (geom::Status s = run.check_memory(est, "gpu visibility"); !s) return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    nlohmann::json chosen = nlohmann::json::object();
    if (geom::Status s = resolve_visibility_auto(*mesh, args_, p, run, chosen); !s) return fail(s);
    auto model = [&] {
      StageTimer t(run, "setup");
      return vis::HoughFragments::create(*mesh, p.sample_patch, p.samples, p.texel_patch, p.width, p.height, p.options);
    }();
    if (!model) return fail(model.status());
    auto context = [&] {
      StageTimer t(run, "context");
      return vis::gl::Context::create();
    }();
    if (!context) return fail(context.status());
    const vis::gl::DriverInfo& info = (*context)->info();
    vis::gl::GlVisibilityStats st;
    auto map = vis::gl::compute_hidden_samples(**context, **model, &st);
    if (!map) return fail(map.status());
    run.add_timing("upload", st.ms_upload);
    run.add_timing("draw", st.ms_draw);
    run.add_timing("readback", st.ms_readback);
    if (geom::Status s = write_visibility_outputs(run, args_, out_hidden_, out_shadow_, p, *map); !s) return fail(s);
    uint64_t hidden = 0;
    for (uint64_t w : map->bits) hidden += uint64_t(__builtin_popcountll(w));
    auto& r = run.report();
    r["method"] = "hough";
    r["bound"] = "aabb";
    r["hough_res"] = {p.options.hough_theta, p.options.hough_r};
    r["auto"] = chosen;
    r["backface_culling"] = p.options.backface_culling;
    report_visibility_problem(args_, p, r);
    r["driver"] = driver_json(info);
    r["matching_rules"] = "glsl";  // the CPU's --rules glsl gives these bits on an IEEE binary64 driver
    r["targets"] = st.targets;
    r["draws"] = st.draws;
    r["stats"] = visibility_stats_json((*model)->setup_stats());
    const double total = double(p.width) * p.height * double(p.samples.size());
    r["hidden_fraction"] = double(hidden) / total;
    if (!run.common().json && !run.common().quiet)
      std::printf("%d x %d texels x %zu samples on %s: %.4f hidden, %llu triangles drawn (%d targets, %d draws)\n",
                  p.width, p.height, p.samples.size(), info.renderer.c_str(), double(hidden) / total,
                  (unsigned long long)st.triangles, st.targets, st.draws);
    return kExitOk;
#endif
  }

 private:
  VisibilityArgs args_;
  std::string out_hidden_, out_shadow_;
};

class GpuCommand : public Command {
 public:
  GpuCommand() {
    passes_.push_back(std::make_unique<GpuVoxelizeCommand>());
    passes_.push_back(std::make_unique<GpuVisibilityCommand>());
  }
  const char* name() const override { return "gpu"; }
  const char* summary() const override {
    return "run the GLSL reference on the GL driver found through EGL (headless)";
  }
  void add_options(CLI::App& app) override {
    app.require_subcommand(1, 1);
    for (auto& c : passes_) {
      CLI::App* sub = app.add_subcommand(c->name(), c->summary());
      sub->fallthrough();
      c->add_options(*sub);
      subs_.push_back(sub);
    }
  }
  int execute(Run& run) override {
    for (size_t i = 0; i < passes_.size(); ++i)
      if (subs_[i]->parsed()) return passes_[i]->execute(run);
    print_error("gpu: name the pass (voxelize or visibility)");
    return kExitUsage;
  }

 private:
  std::vector<std::unique_ptr<Command>> passes_;
  std::vector<CLI::App*> subs_;
};

}  // namespace

std::unique_ptr<Command> make_gpu_command() { return std::make_unique<GpuCommand>(); }

}  // namespace cli
