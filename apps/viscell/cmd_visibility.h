#pragma once
// Options of `viscell visibility`, shared with `viscell check visibility`.
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "geom/diagnostics.h"
#include "geom/mesh.h"
#include "vis/bitmask.h"
#include "vis/bitmask_sources.h"

namespace cli {

struct VisibilityArgs {
  std::string mesh_path, in_format;
  std::vector<double> source, receiver;
  std::vector<int> receiver_res{64, 64};
  int samples = 64;
  std::string pattern = "grid";
  std::string method = "exact";
  std::vector<std::string> hough_res{"512", "512"};  // T R, or "auto" (from hough_error)
  double hough_error = 1e-3;
  std::string bound = "auto", backface_culling = "auto";
  bool no_shaft_culling = false, no_early_out = false;
  std::string source_mask, source_texture, receiver_height;
  bool swap = false, decorrelate = false;
  /// cpu: row-stepped edge functions; glsl (alias llvmpipe): per texel, as the GLSL reference.
  std::string rules = "cpu";
  /// --out-format: the format of the one map output written to standard output ("-").
  std::string out_format;
};

/// The resolved problem, as compute_hidden_samples takes it. Not copyable:
/// options.receiver_heights points into `heights`.
struct VisibilityProblem {
  VisibilityProblem() = default;
  VisibilityProblem(const VisibilityProblem&) = delete;
  VisibilityProblem& operator=(const VisibilityProblem&) = delete;

  /// The patch carrying the samples and the one carrying the W × H texels:
  /// the source and the receiver, or with --swap the receiver and the source.
  vis::Patch sample_patch, texel_patch;
  bool swapped = false;
  int width = 0, height = 0;
  /// The effective samples (after --source-mask), in the sample patch's (u, v).
  std::vector<vis::SourceSample> samples;
  size_t pattern_samples = 0;              ///< samples of the pattern before the mask
  std::optional<vis::ColorGroups> colors;  ///< with --source-texture
  std::vector<double> heights;             ///< with --receiver-height: W·H, texel (x, y) at y·W + x
  vis::VisibilityOptions options;

  /// The ends of every pair (valid while this problem lives).
  vis::PairPoints pair_points() const {
    return vis::PairPoints(sample_patch, samples, texel_patch, width, height, options);
  }
};

/// with_mesh: the positional mesh; patches_required: --source and --receiver
/// are required (validate-gpu checks them itself); with_rules: --rules.
void add_visibility_options(CLI::App& app, VisibilityArgs& a, bool with_mesh = true, bool patches_required = true,
                            bool with_rules = true);
/// Reads the mask, texture and height files and builds the problem. Errors
/// name the file (kBadInput → exit 2).
geom::Status resolve_visibility_args(const VisibilityArgs& a, uint64_t seed, VisibilityProblem& p);
/// Decides --backface-culling auto and --bound auto from the casters and the
/// patches (culling only where it cannot change a bit: closed, consistently
/// outward casters whose bounding box the patches do not meet), refuses
/// --backface-culling on for casters that would give wrong bits, and reports
/// the choices with their reasons in `auto_report`. Warnings go to `run`.
geom::Status resolve_visibility_auto(const geom::Mesh& mesh, const VisibilityArgs& a, VisibilityProblem& p, Run& run,
                                     nlohmann::json& auto_report);
/// Why back-face culling could change a bit for these casters (not closed,
/// not consistently oriented, some component inward, none), or "" when the
/// casters are closed and consistently outward. Shared with `shadows`.
std::string culling_unsafe_reason(const geom::MeshDiagnostics& d);
/// `--backface-culling on` refused (exit 1) for casters it would give wrong bits for; `unsafe`
/// gets culling_unsafe_reason(d) (empty: safe).
geom::Status refuse_unsafe_culling(const std::string& choice, const geom::MeshDiagnostics& d, std::string& unsafe);
/// The output paths' formats (hidden .npy/.exr, shadow .exr/.png, rays
/// .ply; empty = not asked; "-" = standard output, in a.out_format for a
/// map, at most one), that none is an input file; then standard output is
/// reserved for a "-" output (the report goes to standard error).
geom::Status check_visibility_outputs(const VisibilityArgs& a, const std::string& hidden, const std::string& shadow,
                                      const std::string& rays);
/// The format of a map output: a.out_format for "-", else the extension.
std::string visibility_output_format(const VisibilityArgs& a, const std::string& path);
/// --out-format, for the commands that write --out-hidden / --out-shadow.
void add_visibility_out_format_option(CLI::App& app, VisibilityArgs& a);
/// Writes the outputs asked for (empty path: not asked), each timed as
/// "write" and listed in the report: --out-hidden .npy (uint64 H × W ×
/// words) or .exr (UINT channels S0, S1, …); --out-shadow the fraction of
/// visible samples (.exr FLOAT V, .png grey), RGB for a coloured source.
geom::Status write_visibility_outputs(Run& run, const VisibilityArgs& a, const std::string& hidden,
                                      const std::string& shadow, const VisibilityProblem& p, const vis::HiddenMap& map);
/// The stats as a JSON object.
nlohmann::json visibility_stats_json(const vis::VisibilityStats& s);
/// The problem's description for the report: orientation, effective samples,
/// mask, colour groups, decorrelation and height range.
void report_visibility_problem(const VisibilityArgs& a, const VisibilityProblem& p, nlohmann::json& r);

}  // namespace cli
