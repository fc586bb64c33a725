#pragma once
// Options shared by `viscell voxelize` and `viscell check voxelize`: the
// grid (SPEC.md "Voxel grids") and the voxelization settings.

#include <string>
#include <vector>

#include "cli.h"
#include "geom/diagnostics.h"
#include "geom/mesh.h"
#include "vis/grid.h"
#include "vis/image_io.h"
#include "vis/slicemap.h"

namespace cli {

struct VoxelizeArgs {
  std::string mesh_path;
  std::string in_format;
  std::vector<int> res{128};
  std::vector<double> bbox;
  std::string axis = "z";
  std::string mode = "solid";
  std::string rules = "gpu";
  std::string slicing = "uniform";
  int tile_size = 0;
  // Perspective grids (SPEC.md): --eye, --target, --fov-deg (all three), --up, --near, --far.
  std::vector<double> eye, target, up;
  double fov_deg = 0;
  double near = 0, far = 0;
};

/// Declares the mesh positional (unless `with_mesh` is false: commands with
/// several inputs declare their own) and the grid / voxelization options.
void add_voxelize_options(CLI::App& app, VoxelizeArgs& a, bool with_mesh = true);

/// The voxelization of a slicemap application (density, morph, csg, query):
/// the grid and options of `a` for `mesh`, the memory estimate checked
/// (`extra_bytes` for what the command adds), local slicing refused unless
/// `allow_local`, a warning for a solid of an open mesh; timings and the
/// voxelization's fields go into the report under `key` ("" = top level).
geom::Result<vis::Slicemap> voxelize_for_command(Run& run, const VoxelizeArgs& a, const geom::Mesh& mesh,
                                                 uint64_t extra_bytes, bool allow_local, const std::string& key = "");

/// Builds the grid and options for `mesh` (kInvalidArgument for bad values;
/// a perspective grid when --eye is given).
geom::Status resolve_voxelize_args(const VoxelizeArgs& a, const geom::Mesh& mesh, vis::GridSpec& grid,
                                   vis::VoxelizeOptions& options);

/// The grid, the settings and the statistics of a voxelization into the report.
void report_voxelization(const vis::GridSpec& grid, const vis::VoxelizeOptions& options,
                         const vis::VoxelizeStats& stats, nlohmann::json& report);

/// A grid output of `voxelize`, `morph` and `csg`: --out (`what` says what is written) and --out-format.
struct GridOutput {
  std::string path, format;
  std::string exr_compression = "zip";  ///< --exr-compression: a name of vis::kExrCompressionNames
  /// The format: --out-format, else the extension of --out.
  std::string ext() const;
};
void add_grid_output_options(CLI::App& app, GridOutput& out, const std::string& what);

/// The output formats (.npy, .binvox, .exr, .vdb), checked before any work is done.
geom::Status check_voxelize_output(const std::string& path, const std::string& ext, bool perspective);
/// Before reading the input: the output's format (check_voxelize_output),
/// standard output reserved for the data when OUT is "-", and no overwriting
/// of the input. Nothing to do when `out` is empty.
geom::Status prepare_voxelize_output(const VoxelizeArgs& a, const std::string& out, const std::string& ext);
/// Solid, conservative-solid and interior voxelization take inside = odd
/// parity, which needs a closed surface: warns (code solid_of_open_mesh) when
/// the mesh has boundary or non-manifold edges.
void warn_if_solid_of_open_mesh(const geom::Mesh& mesh, vis::VoxelMode mode, Run& run);

/// Writes a slicemap to a path accepted by check_voxelize_output (`ext` its
/// format); .exr is the GPU slicemap layout of SPEC.md.
geom::Status write_voxelize_output(const std::string& path, const std::string& ext, const vis::Slicemap& s,
                                   bool skip_32nd_bit, bool npy_packed, Run& run,
                                   vis::ExrCompression exr_compression = vis::ExrCompression::kZip);
/// The --exr-compression of `out` (checked by the option's IsMember).
vis::ExrCompression exr_compression(const GridOutput& out);

/// The grid as JSON (min, max, res, axis, cell size; perspective: the camera,
/// its frame and the depth range).
nlohmann::json grid_json(const vis::GridSpec& g);

}  // namespace cli
