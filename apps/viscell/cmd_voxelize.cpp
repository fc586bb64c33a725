// `viscell voxelize MESH`: slicemap voxelization (surface, solid,
// conservative) to .npy, .binvox, .exr (the GPU slicemap layout) or .vdb
// (a sparse OpenVDB BoolGrid).
#include "cmd_voxelize.h"

#include <cmath>
#include <cstdio>

#include "geom/file_util.h"
#include "geom/vec.h"
#include "mesh_input.h"
#include "vis/image_io.h"
#include "vis/slicemap_export.h"

namespace cli {

void add_voxelize_options(CLI::App& app, VoxelizeArgs& a, bool with_mesh) {
  if (with_mesh) add_mesh_input(app, "mesh", a.mesh_path, a.in_format);
  app.add_option("--res", a.res, "grid resolution: N, or NX NY NZ")->expected(1, 3)->capture_default_str();
  app.add_option("--bbox", a.bbox, "grid box XMIN YMIN ZMIN XMAX YMAX ZMAX (default: the mesh's bounding box)")
      ->expected(6);
  app.add_option("--axis", a.axis, "column axis")
      ->check(CLI::IsMember(geom::enum_names(vis::kAxisNames)))
      ->capture_default_str();
  app.add_option("--mode", a.mode, "surface | solid | conservative-surface | conservative-solid | interior")
      ->check(CLI::IsMember(geom::enum_names(vis::kVoxelModeNames)))
      ->capture_default_str();
  app.add_option("--rules", a.rules,
                 "gpu (D3D10/11 hardware rules) | exact (exact predicates) | llvmpipe (Mesa llvmpipe, measured)")
      ->check(CLI::IsMember(geom::enum_names(vis::kRasterRulesNames)))
      ->capture_default_str();
  app.add_option("--slicing", a.slicing, "uniform | local (per-column near/far depth range)")
      ->check(CLI::IsMember(geom::enum_names(vis::kSlicingNames)))
      ->capture_default_str();
  app.add_option("--tile-size", a.tile_size, "tile side in columns (0 = automatic); results do not depend on it")
      ->check(CLI::Range(0, 1 << 20))
      ->capture_default_str();
  app.add_option("--eye", a.eye, "perspective grid: eye position X Y Z (with --target and --fov-deg)")->expected(3);
  app.add_option("--target", a.target, "perspective grid: point looked at X Y Z")->expected(3);
  app.add_option("--up", a.up, "perspective grid: up vector (default +Z, or +Y when looking along Z)")->expected(3);
  app.add_option("--fov-deg", a.fov_deg, "perspective grid: vertical field of view in degrees, in (0, 180)");
  app.add_option("--near", a.near,
                 "perspective grid: view depth of the first slice's near side (default: the mesh's nearest vertex)");
  app.add_option("--far", a.far,
                 "perspective grid: view depth of the last slice's far side (default: the farthest vertex)");
}

geom::Status resolve_voxelize_args(const VoxelizeArgs& a, const geom::Mesh& mesh, vis::GridSpec& grid,
                                   vis::VoxelizeOptions& options) {
  if (a.res.size() != 1 && a.res.size() != 3)
    return geom::Status(geom::Error::kInvalidArgument, "--res takes N or NX NY NZ");
  std::array<int, 3> res = a.res.size() == 1 ? std::array<int, 3>{a.res[0], a.res[0], a.res[0]}
                                             : std::array<int, 3>{a.res[0], a.res[1], a.res[2]};
  const bool persp =
      !a.eye.empty() || !a.target.empty() || a.fov_deg != 0 || !a.up.empty() || a.near != 0 || a.far != 0;
  if (persp) {
    if (a.eye.empty() || a.target.empty() || a.fov_deg == 0)
      return geom::Status(geom::Error::kInvalidArgument,
                          "a perspective grid needs --eye X Y Z, --target X Y Z and --fov-deg F");
    if (!a.bbox.empty() || a.axis != "z")
      return geom::Status(geom::Error::kInvalidArgument,
                          "--bbox and --axis describe orthographic grids; a perspective grid takes --near/--far");
    if (a.near < 0 || a.far < 0)
      return geom::Status(geom::Error::kInvalidArgument, "--near and --far must be positive view depths");
    const geom::Vec3d up = a.up.empty() ? geom::Vec3d{0, 0, 0} : geom::Vec3d{a.up[0], a.up[1], a.up[2]};
    auto g = vis::perspective_grid_around(mesh, {a.eye[0], a.eye[1], a.eye[2]}, {a.target[0], a.target[1], a.target[2]},
                                          up, a.fov_deg, res, a.near, a.far);
    if (!g) return g.status();
    grid = *g;
  } else {
    auto axis = vis::parse_axis(a.axis);
    if (!axis) return for_flag("--axis", axis.status());
    grid = vis::grid_around(mesh, res, *axis);
  }
  if (!persp && !a.bbox.empty()) {
    for (int c = 0; c < 3; ++c) {
      grid.min[c] = a.bbox[c];
      grid.max[c] = a.bbox[c + 3];
    }
  }
  VISCELL_RETURN_IF_ERROR(vis::validate_grid(grid));
  auto mode = vis::parse_voxel_mode(a.mode);
  if (!mode) return for_flag("--mode", mode.status());
  auto rules = vis::parse_raster_rules(a.rules);
  if (!rules) return for_flag("--rules", rules.status());
  auto slicing = vis::parse_slicing(a.slicing);
  if (!slicing) return for_flag("--slicing", slicing.status());
  options.mode = *mode;
  options.rules = *rules;
  options.slicing = *slicing;
  options.tile_size = a.tile_size;
  return geom::Status::ok();
}

geom::Result<vis::Slicemap> voxelize_for_command(Run& run, const VoxelizeArgs& a, const geom::Mesh& mesh,
                                                 uint64_t extra_bytes, bool allow_local, const std::string& key) {
  vis::GridSpec grid;
  vis::VoxelizeOptions opt;
  if (geom::Status s = resolve_voxelize_args(a, mesh, grid, opt); !s) return s;
  if (!allow_local && opt.slicing != vis::Slicing::kUniform)
    return geom::Status(geom::Error::kInvalidArgument,
                        "--slicing local: this command combines neighbouring columns, whose local cells do not line "
                        "up; use --slicing uniform");
  const uint64_t est = vis::estimate_voxelize_bytes(grid, opt, mesh.num_vertices(), mesh.num_triangles()) + extra_bytes;
  if (geom::Status s = run.check_memory(est, "voxelization"); !s) return s;
  vis::VoxelizeStats st;
  opt.progress = run.progress_sink();
  geom::Stopwatch clock;
  auto sm = vis::voxelize(mesh, grid, opt, &st);
  if (!sm) return sm.status();
  run.add_timing(key.empty() ? "voxelize" : "voxelize_" + key, clock.ms());
  warn_if_solid_of_open_mesh(mesh, opt.mode, run);
  nlohmann::json& r = key.empty() ? run.report()["voxelization"] : run.report()["voxelization"][key];
  report_voxelization(grid, opt, st, r);
  r["estimated_bytes"] = est;
  return sm;
}

void report_voxelization(const vis::GridSpec& grid, const vis::VoxelizeOptions& options, const vis::VoxelizeStats& st,
                         nlohmann::json& r) {
  r["grid"] = grid_json(grid);
  r["mode"] = vis::to_string(options.mode);
  r["rules"] = vis::to_string(options.rules);
  r["slicing"] = vis::to_string(options.slicing);
  r["triangles"] = st.triangles;
  r["triangles_rasterized"] = st.triangles_rasterized;
  r["fragments"] = st.fragments;
  r["conservative_fragments"] = st.conservative_fragments;
  r["exact_fallbacks"] = st.exact_fallbacks;
  r["occupied_columns"] = st.occupied_columns;
  r["columns"] = uint64_t(grid.width()) * grid.height();
  r["set_voxels"] = st.set_voxels;
  r["voxels"] = grid.voxel_count();
  r["tiles"] = st.tiles;
  r["tiles_touched"] = st.tiles_touched;
}

nlohmann::json grid_json(const vis::GridSpec& g) {
  static const char* names[3] = {"x", "y", "z"};
  if (g.perspective) {
    const vis::PerspectiveFrame f = g.frame();
    return {{"type", "perspective"},
            {"eye", g.eye},
            {"target", g.target},
            {"up", (g.up[0] != 0 || g.up[1] != 0 || g.up[2] != 0) ? g.up
                   : std::fabs(f.forward[2]) > 1 - 1e-9           ? geom::Vec3d{0, 1, 0}
                                                                  : geom::Vec3d{0, 0, 1}},
            {"fov_deg", g.fov_deg},
            {"fov_rad", g.fov_deg * geom::kPi / 180},
            {"near", g.near},
            {"far", g.far},
            {"slice_thickness", g.cell_size(2)},
            {"frame", {{"right", f.right}, {"down", f.down}, {"forward", f.forward}, {"tan_half_fov", {f.sx, f.sy}}}},
            {"res", g.res},
            {"image", {{"width", g.width()}, {"height", g.height()}, {"slices", g.depth()}}}};
  }
  return {{"min", g.min},
          {"max", g.max},
          {"res", g.res},
          {"axis", names[g.axis]},
          {"cell_size", {g.cell_size(0), g.cell_size(1), g.cell_size(2)}},
          {"image", {{"width", g.width()}, {"height", g.height()}, {"slices", g.depth()}}}};
}

std::string GridOutput::ext() const { return format.empty() ? geom::lower_extension(path) : format; }

void add_grid_output_options(CLI::App& app, GridOutput& out, const std::string& what) {
  app.add_option("--out", out.path,
                 what +
                     ": .npy (uint8 NX×NY×NZ), .binvox, .exr (GPU slicemap layout), .vdb (sparse OpenVDB BoolGrid "
                     "\"voxels\", index (i, j, k), voxel centres in world units); - = standard output (with "
                     "--out-format; the report then goes to standard error)");
  app.add_option("--out-format", out.format, "output format, overriding the extension")
      ->check(CLI::IsMember({"npy", "binvox", "exr", "vdb"}));
  app.add_option("--exr-compression", out.exr_compression,
                 ".exr: lossless compression of the channels, the same cells whichever: zip (smallest), rle "
                 "(about 1.5x faster to write, about 3x larger), none (fastest, 1 bit per cell), piz, zips "
                 "(docs/BENCHMARKS.md, File I/O)")
      ->check(CLI::IsMember(geom::enum_names(vis::kExrCompressionNames)))
      ->capture_default_str();
}

vis::ExrCompression exr_compression(const GridOutput& out) {
  auto c = geom::parse_enum(vis::kExrCompressionNames, out.exr_compression, "EXR compression");
  return c ? *c : vis::ExrCompression::kZip;
}

geom::Status prepare_voxelize_output(const VoxelizeArgs& a, const std::string& out, const std::string& ext) {
  if (out.empty()) return geom::Status::ok();
  if (geom::Status s = check_voxelize_output(out, ext, !a.eye.empty()); !s) return s;
  if (ext == "vdb" && a.slicing == "local")
    return geom::Status(geom::Error::kInvalidArgument,
                        "--out '" + out +
                            "': --slicing local gives each column its own depth range, which no .vdb transform "
                            "describes; use --slicing uniform, or write .npy or .exr");
  if (out == "-")
    if (geom::Status s = reserve_stdout_for_data_output(); !s) return s;
  if (a.mesh_path != "-" && same_file(a.mesh_path, out))
    return geom::Status(geom::Error::kInvalidArgument, "refusing to overwrite the input '" + out + "'");
  return geom::Status::ok();
}

void warn_if_solid_of_open_mesh(const geom::Mesh& mesh, vis::VoxelMode mode, Run& run) {
  if (mode != vis::VoxelMode::kSolid && mode != vis::VoxelMode::kConservativeSolid && mode != vis::VoxelMode::kInterior)
    return;
  const geom::EdgeUseCounts c = geom::count_edge_uses(mesh);
  if (c.closed() || mesh.triangles.empty()) return;
  run.warn("solid_of_open_mesh",
           "the mesh is not closed (" + std::to_string(c.boundary_edges) + " boundary edges, " +
               std::to_string(c.non_manifold_edges) +
               " non-manifold edges): inside-by-parity leaks through the openings as streaks along the columns; "
               "run `viscell repair` first, or use --mode surface or conservative-surface");
}

geom::Status check_voxelize_output(const std::string& path, const std::string& ext, bool perspective) {
  if (path == "-" && ext.empty())
    return geom::Status(geom::Error::kInvalidArgument,
                        "--out -: standard output needs --out-format npy|binvox|exr|vdb");
  if (ext != "npy" && ext != "binvox" && ext != "exr" && ext != "vdb")
    return geom::Status(geom::Error::kInvalidArgument,
                        "--out '" + path + "': expected a .npy, .binvox, .exr or .vdb file");
  if (ext == "binvox" && perspective)
    return geom::Status(
        geom::Error::kInvalidArgument,
        "--out '" + path + "': binvox holds axis-aligned grids; write a perspective grid as .npy or .exr");
  if (ext == "vdb" && perspective)
    return geom::Status(geom::Error::kInvalidArgument,
                        "--out '" + path +
                            "': a .vdb transform is affine and a perspective grid's cells are frustum cells; write "
                            "a perspective grid as .npy or .exr");
  return geom::Status::ok();
}

geom::Status write_voxelize_output(const std::string& path, const std::string& ext, const vis::Slicemap& s,
                                   bool skip_32nd_bit, bool npy_packed, Run& run, vis::ExrCompression exr_compression) {
  const vis::GridSpec& g = s.grid();
  if (ext != "exr" && exr_compression != vis::ExrCompression::kZip)
    run.warn("exr_compression_unused", "--exr-compression applies to .exr outputs; this one is ." + ext);
  if (ext == "npy") return vis::write_slicemap_npy(path, s, npy_packed);
  if (ext == "vdb") return vis::write_slicemap_vdb(path, s);
  if (ext == "binvox") {
    const int dim = std::max({g.res[0], g.res[1], g.res[2]});
    const double h0 = g.cell_size(0);
    auto differs = [&](int a) { return std::fabs(g.cell_size(a) - h0) > 1e-9 * std::fabs(h0); };
    if (differs(1) || differs(2))  // one warning, not one per axis
      run.warn("binvox_not_cubic", "binvox assumes cubic voxels; this grid's cells are not cubic (scale uses dx)");
    return vis::write_slicemap_binvox(path, s, g.min, dim * h0);
  }
  {  // exr
    vis::Image img;
    img.width = s.width();
    img.height = s.height();
    auto ch = s.gpu_channels(skip_32nd_bit);
    for (size_t c = 0; c < ch.size(); ++c)
      img.add_channel("S" + std::to_string(c), vis::PixelType::kUint).u = std::move(ch[c]);
    if (s.slicing() == vis::Slicing::kLocal) {
      // Per-column near / far depth in world units along the axis (NaN: empty column).
      const double w0 = g.perspective ? g.near : g.min[g.axis], dw = g.cell_size(g.axis);
      const size_t n = size_t(s.width()) * s.height();
      std::vector<float> nearv(n), farv(n);
      for (size_t i = 0; i < n; ++i) {
        nearv[i] = float(w0 + s.near_depth()[i] * dw);
        farv[i] = float(w0 + s.far_depth()[i] * dw);
      }
      img.add_channel("Near", vis::PixelType::kFloat).f = std::move(nearv);
      img.add_channel("Far", vis::PixelType::kFloat).f = std::move(farv);
    }
    return vis::write_exr(path, img, {exr_compression});
  }
}

namespace {

class VoxelizeCommand : public Command {
 public:
  const char* name() const override { return "voxelize"; }
  const char* summary() const override {
    return "slicemap voxelization (surface, solid, conservative) to .npy, .binvox, .exr or .vdb";
  }
  void add_options(CLI::App& app) override {
    add_voxelize_options(app, args_);
    add_grid_output_options(app, out_, "output");
    app.add_flag("--skip-32nd-bit", skip32_, ".exr: 31 cells per 32-bit channel (ch. 7 §3.6 sidebox)");
    app.add_flag("--npy-packed", npy_packed_,
                 ".npy: 8 voxels per byte, uint8 (NX, NY, ceil(NZ/8)); numpy.unpackbits(a, axis=2, "
                 "bitorder='little')[..., :NZ] is the dense grid");
  }
  int execute(Run& run) override {
    const std::string ext = out_.ext();
    if (geom::Status s = prepare_voxelize_output(args_, out_.path, ext); !s) return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    vis::GridSpec grid;
    vis::VoxelizeOptions opt;
    if (geom::Status s = resolve_voxelize_args(args_, *mesh, grid, opt); !s) return fail(s);
    if (grid.perspective) {
      const vis::PerspectiveFrame f = grid.frame();
      size_t behind = 0;
      for (const auto& p : mesh->positions) behind += f.to_camera(p)[2] <= 0;
      if (behind > 0)
        run.warn(
            "vertices_behind_eye",
            std::to_string(behind) + " vertices lie at or behind the eye plane: triangles are clipped at view depth " +
                "near/1024 (the results are those of the rays from the eye; near = " + std::to_string(grid.near) + ")");
    }
    // The estimate, checked before anything is allocated (exit 4). Not counted: the .vdb tree and
    // its bytes (about 350 bytes per partly set 8³ block), unknown before the voxelization.
    uint64_t est = vis::estimate_voxelize_bytes(grid, opt, mesh->num_vertices(), mesh->num_triangles());
    if (!out_.path.empty() && ext != "exr" && ext != "vdb")
      // The .npy and binvox writers stream from the words: a slab of 64 planes of 64-bit rows
      // (8 bytes per NY·NZ) and two chunks.
      est += 10 * uint64_t(grid.res[1]) * uint64_t(grid.res[2]) + (uint64_t(32) << 20);
    if (geom::Status s = run.check_memory(est, "voxelization"); !s) return fail(s);
    vis::VoxelizeStats st;
    opt.progress = run.progress_sink();
    auto sm = vis::voxelize(*mesh, grid, opt, &st);
    if (!sm) return fail(sm.status());
    run.add_timing("transform", st.ms_transform);
    run.add_timing("bin", st.ms_bin);
    run.add_timing("raster", st.ms_raster);
    warn_if_solid_of_open_mesh(*mesh, opt.mode, run);
    if (!out_.path.empty()) {
      {
        StageTimer t(run, "write");
        if (geom::Status s =
                write_voxelize_output(out_.path, ext, *sm, skip32_, npy_packed_, run, exr_compression(out_));
            !s)
          return fail(s);
      }
      run.add_output(out_.path, ext);
    }
    auto& r = run.report();
    report_voxelization(grid, opt, st, r);
    r["estimated_bytes"] = est;
    if (!run.common().json && !run.common().quiet)
      std::printf("%s: %s %s voxelization %dx%dx%d (%s): %llu set voxels, %llu occupied columns, %llu fragments\n",
                  args_.mesh_path.c_str(), args_.rules.c_str(), args_.mode.c_str(), grid.res[0], grid.res[1],
                  grid.res[2], grid.perspective ? "perspective" : ("axis " + args_.axis).c_str(),
                  (unsigned long long)st.set_voxels, (unsigned long long)st.occupied_columns,
                  (unsigned long long)st.fragments);
    return kExitOk;
  }

 private:
  VoxelizeArgs args_;
  GridOutput out_;
  bool skip32_ = false;
  bool npy_packed_ = false;
};

}  // namespace

std::unique_ptr<Command> make_voxelize_command() { return std::make_unique<VoxelizeCommand>(); }

}  // namespace cli
