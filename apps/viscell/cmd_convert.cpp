// `viscell convert IN OUT`: mesh format conversion.
#include <cstdio>
#include <vector>

#include "cli.h"
#include "geom/file_util.h"
#include "geom/io.h"
#include "mesh_input.h"

namespace cli {
namespace {

class ConvertCommand : public Command {
 public:
  const char* name() const override { return "convert"; }
  const char* summary() const override { return "convert a mesh between the mesh formats (--in-format lists them)"; }
  void add_options(CLI::App& app) override {
    add_mesh_input(app, "input", in_, in_format_);
    app.add_option("output", out_,
                   "output mesh; the format comes from its extension unless --out-format; - writes standard output "
                   "(with --out-format; the report then goes to standard error)")
        ->required();
    app.add_option("--out-format", out_format_, "output format, overriding the extension")
        ->check(CLI::IsMember(geom::enum_names(geom::kMeshFormatNames)));
    auto* ascii = app.add_flag("--ascii", ascii_, "PLY and STL: write text");
    app.add_flag("--binary", binary_, "PLY and STL: write binary (the default)")->excludes(ascii);
    app.add_flag("--draco", draco_,
                 "glTF/GLB: compress the primitives with KHR_draco_mesh_compression (implied by any --draco-level "
                 "or --quantize-* option with a .gltf/.glb output)");
    draco_opts_.push_back(
        app.add_option("--draco-level", wo_.draco_level, "Draco compression level, 0 (fast) to 10 (small)")
            ->check(CLI::Range(0, 10))
            ->capture_default_str());
    draco_opts_.push_back(app.add_option("--quantize-position-bits", wo_.draco_position_bits,
                                         "Draco position quantization bits, 0 = lossless")
                              ->check(CLI::Range(0, 30))
                              ->capture_default_str());
    draco_opts_.push_back(
        app.add_option("--quantize-normal-bits", wo_.draco_normal_bits, "Draco normal quantization bits, 0 = lossless")
            ->check(CLI::Range(0, 30))
            ->capture_default_str());
    draco_opts_.push_back(app.add_option("--quantize-uv-bits", wo_.draco_uv_bits,
                                         "Draco texture-coordinate quantization bits, 0 = lossless")
                              ->check(CLI::Range(0, 30))
                              ->capture_default_str());
    draco_opts_.push_back(
        app.add_option("--quantize-color-bits", wo_.draco_color_bits, "Draco colour quantization bits, 0 = lossless")
            ->check(CLI::Range(0, 30))
            ->capture_default_str());
    app.add_option("--precision", wo_.precision, "significant digits in text formats (17 = exact doubles)")
        ->check(CLI::Range(1, 17))
        ->capture_default_str();
  }
  int execute(Run& run) override {
    if (in_ != "-" && same_file(in_, out_))
      return fail(geom::Status(geom::Error::kInvalidArgument, "refusing to overwrite the input '" + in_ + "'"));
    if (!out_format_.empty()) {
      auto f = geom::parse_mesh_format(out_format_);
      if (!f) return fail(for_flag("--out-format", f.status()));
      wo_.format = *f;
    } else {
      wo_.format = geom::format_from_path(out_);
    }
    if (wo_.format == geom::MeshFormat::kAuto)
      return fail(geom::Status(geom::Error::kInvalidArgument,
                               "cannot tell the output format of '" + out_ + "' (use --out-format)"));
    wo_.binary = !ascii_;
    if (wo_.format == geom::MeshFormat::kGltf || wo_.format == geom::MeshFormat::kGlb) {
      wo_.gltf_draco = draco_;
      for (const CLI::Option* opt : draco_opts_) wo_.gltf_draco |= opt->count() > 0;
    } else if (draco_) {
      return fail(geom::Status(geom::Error::kInvalidArgument,
                               "--draco compresses glTF/GLB outputs (for .drc it is the format)"));
    }
    // "-": the mesh goes to standard output, the summary or report to standard error.
    if (out_ == "-")
      if (geom::Status s = reserve_stdout_for_data_output(); !s) return fail(s);
    auto mesh = read_input_mesh(run, in_, in_format_, /*allow_empty=*/false);
    if (!mesh) return fail(mesh.status());
    {
      StageTimer t(run, "write");
      geom::Status s = geom::write_mesh(out_, *mesh, wo_);
      if (!s) return fail(s);
    }
    run.add_output(out_, geom::to_string(wo_.format));
    auto& r = run.report();
    r["vertices"] = mesh->num_vertices();
    r["triangles"] = mesh->num_triangles();
    if (!run.common().json && !run.common().quiet)
      std::printf("%s -> %s: %zu vertices, %zu triangles\n", in_.c_str(), out_.c_str(), mesh->num_vertices(),
                  mesh->num_triangles());
    return kExitOk;
  }

 private:
  std::string in_, out_, in_format_, out_format_;
  bool ascii_ = false;
  bool binary_ = false;
  bool draco_ = false;
  std::vector<const CLI::Option*> draco_opts_;  // any given: Draco-compressed glTF
  geom::WriteOptions wo_;
};

}  // namespace

std::unique_ptr<Command> make_convert_command() { return std::make_unique<ConvertCommand>(); }

}  // namespace cli
