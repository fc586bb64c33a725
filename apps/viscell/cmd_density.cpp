// `viscell density MESH`: the box-filter density map of a slicemap
// (thesis ch. 7 §4) to .npy or .exr, and its normals (§4.3) to .npy.
#include <cstdio>

#include "cmd_voxelize.h"
#include "geom/file_util.h"
#include "mesh_input.h"
#include "vis/image_io.h"
#include "vis/slicemap_ops.h"

namespace cli {
namespace {

// The thesis' storage: an image of the half-resolution cross-section whose
// 32-bit UINT channels D0, D1, … each hold 8 cells of 4 bits (cell 8c + n in
// bits 4n … 4n + 3 of channel c, nearest first).
geom::Status write_density_exr(const std::string& path, const vis::DensityMap& d) {
  vis::Image img;
  img.width = d.width();
  img.height = d.height();
  const int channels = (d.depth() + 7) / 8;
  const size_t pixels = size_t(d.width()) * d.height();
  for (int c = 0; c < channels; ++c) {
    std::vector<uint32_t> values(pixels);
    for (int v = 0; v < d.height(); ++v)
      for (int u = 0; u < d.width(); ++u)
        values[size_t(v) * d.width() + u] = uint32_t(d.column(u, v)[c / 2] >> (32 * (c & 1)));
    img.add_channel("D" + std::to_string(c), vis::PixelType::kUint).u = std::move(values);
  }
  return vis::write_exr(path, img);
}

class DensityCommand : public Command {
 public:
  const char* name() const override { return "density"; }
  const char* summary() const override { return "density map (box filter of the slicemap) and normals"; }
  void add_options(CLI::App& app) override {
    add_voxelize_options(app, args_);
    app.add_option("--out", out_,
                   "density: .npy (uint8 (NX/2, NY/2, NZ/2) in natural order, values 0..8; uint32 for --kernel 8 "
                   "and more; odd sizes round up, cells past the grid count as empty) or .exr (the thesis' layout: "
                   "channels D0, D1, … of 8 four-bit cells; --kernel 2 only); - = standard output (with "
                   "--out-format; the report then goes to standard error)");
    app.add_option("--out-format", out_format_, "format of --out, overriding its extension (needed for --out -)")
        ->check(CLI::IsMember({"npy", "exr"}));
    app.add_option("--normals", normals_out_,
                   ".npy of float32 (NX/2, NY/2, NZ/2, 3): outward unit normals −∇d/|∇d| (6-neighbour central "
                   "differences), 0 where the gradient is 0");
    app.add_option("--kernel", kernel_, "box filter side: 2 (bit-parallel, ch. 7 §4.2) or 4, 8, 16, 32 (repeated)")
        ->check(CLI::IsMember({2, 4, 8, 16, 32}))
        ->capture_default_str();
    app.add_flag("--surface-area", area_, "also estimate the surface area from the slicemap (normal-weighted faces)");
  }
  int execute(Run& run) override {
    const std::string ext = out_format_.empty() ? geom::lower_extension(out_) : out_format_,
                      next = geom::lower_extension(normals_out_);
    if (out_ == "-" && out_format_.empty())
      return fail(geom::Status(geom::Error::kInvalidArgument, "--out -: standard output needs --out-format npy|exr"));
    if (!out_.empty() && ext != "npy" && ext != "exr")
      return fail(geom::Status(geom::Error::kInvalidArgument, "--out '" + out_ + "': expected a .npy or .exr file"));
    if (normals_out_ == "-")
      return fail(
          geom::Status(geom::Error::kInvalidArgument, "--normals: write the normals to a file (--out may be -)"));
    if (ext == "exr" && kernel_ != 2)
      return fail(geom::Status(geom::Error::kInvalidArgument, "--out .exr holds the 4-bit layout of --kernel 2"));
    if (!normals_out_.empty() && next != "npy")
      return fail(
          geom::Status(geom::Error::kInvalidArgument, "--normals '" + normals_out_ + "': expected a .npy file"));
    if (!normals_out_.empty() && kernel_ != 2)
      return fail(geom::Status(geom::Error::kInvalidArgument, "--normals: computed from the --kernel 2 density"));
    if (out_ == "-")
      if (geom::Status s = reserve_stdout_for_data_output(); !s) return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    vis::GridSpec g0;
    vis::VoxelizeOptions o0;
    if (geom::Status s = resolve_voxelize_args(args_, *mesh, g0, o0); !s) return fail(s);
    const uint64_t half = (g0.voxel_count() + 7) / 8;
    const uint64_t extra =
        half / 2 + (out_.empty() ? 0 : half * (kernel_ > 4 ? 4 : 1)) + (normals_out_.empty() ? 0 : half * 12);
    auto sm = voxelize_for_command(run, args_, *mesh, extra, /*allow_local=*/false);
    if (!sm) return fail(sm.status());
    auto& r = run.report();
    const vis::GridSpec& g = sm->grid();
    if (kernel_ == 2) {
      geom::Stopwatch clock;
      auto d = vis::density_map(*sm);
      if (!d) return fail(d.status());
      run.add_timing("density", clock.ms());
      std::vector<uint64_t> histogram(9, 0);
      for (int v = 0; v < d->height(); ++v)
        for (int u = 0; u < d->width(); ++u)
          for (int c = 0; c < d->depth(); ++c) ++histogram[d->at(u, v, c)];
      r["shape"] = d->res();
      r["histogram"] = histogram;
      r["sum"] = d->sum();
      if (!out_.empty()) {
        StageTimer t(run, "write");
        const std::array<int, 3> res = d->res();
        const std::vector<uint64_t> shape{uint64_t(res[0]), uint64_t(res[1]), uint64_t(res[2])};
        geom::Status s =
            ext == "npy" ? vis::write_npy<uint8_t>(out_, shape, d->to_dense()) : write_density_exr(out_, *d);
        if (!s) return fail(s);
      }
      if (!normals_out_.empty()) {
        std::vector<float> normals;
        {
          StageTimer t(run, "normals");
          normals = vis::density_normals(*d);
        }
        StageTimer t(run, "write");
        const std::array<int, 3> res = d->res();
        const std::vector<uint64_t> shape{uint64_t(res[0]), uint64_t(res[1]), uint64_t(res[2]), 3};
        if (geom::Status s = vis::write_npy<float>(normals_out_, shape, normals); !s) return fail(s);
      }
    } else {
      int levels = 0;
      while ((1 << levels) < kernel_) ++levels;
      geom::Stopwatch clock;
      auto b = vis::box_density(*sm, levels);
      if (!b) return fail(b.status());
      run.add_timing("density", clock.ms());
      r["shape"] = b->res;
      uint64_t sum = 0;
      for (uint16_t x : b->values) sum += x;
      r["sum"] = sum;
      if (!out_.empty()) {
        StageTimer t(run, "write");
        const std::vector<uint64_t> shape{uint64_t(b->res[0]), uint64_t(b->res[1]), uint64_t(b->res[2])};
        geom::Status s;
        if (kernel_ <= 4) {
          std::vector<uint8_t> v(b->values.begin(), b->values.end());
          s = vis::write_npy<uint8_t>(out_, shape, v);
        } else {
          std::vector<uint32_t> v(b->values.begin(), b->values.end());
          s = vis::write_npy<uint32_t>(out_, shape, v);
        }
        if (!s) return fail(s);
      }
    }
    r["kernel"] = kernel_;
    r["max_value"] = kernel_ * kernel_ * kernel_;
    r["volume"] = vis::slicemap_volume(*sm);
    if (area_) {
      StageTimer t(run, "surface_area");
      auto a = vis::slicemap_surface_area(*sm);
      if (!a) return fail(a.status());
      r["surface_area"] = *a;
    }
    if (!out_.empty()) run.add_output(out_, ext == "npy" ? "density_npy" : "density_exr");
    if (!normals_out_.empty()) run.add_output(normals_out_, "normals_npy");
    if (!run.common().json && !run.common().quiet)
      std::printf("%s: density of %dx%dx%d with a %d³ box: volume %.6g\n", args_.mesh_path.c_str(), g.res[0], g.res[1],
                  g.res[2], kernel_, r["volume"].get<double>());
    return kExitOk;
  }

 private:
  VoxelizeArgs args_;
  std::string out_, out_format_, normals_out_;
  int kernel_ = 2;
  bool area_ = false;
};

}  // namespace

std::unique_ptr<Command> make_density_command() { return std::make_unique<DensityCommand>(); }

}  // namespace cli
