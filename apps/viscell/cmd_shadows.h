#pragma once
// Options of `viscell shadows`, shared with `viscell check shadows`.
#include <string>
#include <vector>

#include "cli.h"
#include "geom/mesh.h"
#include "light_input.h"
#include "vis/soft_shadows.h"

namespace cli {

struct ShadowArgs {
  std::string mesh_path, in_format;
  std::vector<double> eye, target, up;
  double fov_deg = 60;
  std::vector<int> res{512, 512};
  LightArgs light;
  int samples = 256;
  std::string pattern = "auto";
  std::string method = "exact";
  int lut_res = 64;
  std::string light_grid = "auto";
  std::string bound = "auto";
  std::string backface_culling = "auto";
  bool no_early_out = false;
  bool no_silhouette_marks = false;
  int decorrelate = 1;
};

/// The resolved problem (before the mesh is read: camera, light, samples, options).
struct ShadowProblem {
  vis::ShadowCamera camera;
  vis::ShadowLight light;
  std::vector<geom::Vec3d> samples;
  std::string pattern;  ///< the effective pattern (auto resolved)
  vis::ShadowOptions options;
  /// --decorrelate P > 1: the P translated copies of the samples (copy 0 = `samples`) and their (u, v) offsets.
  std::vector<std::vector<geom::Vec3d>> patterns;
  std::vector<std::array<double, 2>> offsets;
};

void add_shadow_options(CLI::App& app, ShadowArgs& a);
/// Builds the camera, light, samples and options. Errors name the flag (exit 1).
geom::Status resolve_shadow_args(const ShadowArgs& a, uint64_t seed, ShadowProblem& p, nlohmann::json& auto_report);
/// Decides --backface-culling auto from the casters (closed, consistently
/// outward, with neither the light nor the eye in their bounding box),
/// refuses `on` for casters that are not closed and outward.
geom::Status resolve_shadow_auto(const geom::Mesh& mesh, const ShadowArgs& a, ShadowProblem& p, Run& run,
                                 nlohmann::json& auto_report);
/// The problem for the report: camera, light, light samples (N <= 4096).
void report_shadow_problem(const ShadowProblem& p, nlohmann::json& r);
/// The memory check (the shadow pass's estimate plus `extra_bytes`, under `what`) and the view
/// samples (stage "view_samples"), as `shadows` and `check shadows` both start.
geom::Result<vis::ViewSamples> shadow_view_samples(Run& run, const geom::Mesh& mesh, const ShadowProblem& p,
                                                   uint64_t extra_bytes, const char* what, vis::ViewSampleStats* vst);
/// The masks of the problem: vis::compute_shadows, or per copy with --decorrelate.
geom::Result<vis::HiddenMap> solve_shadows(const geom::Mesh& mesh, const vis::ViewSamples& views,
                                           const ShadowProblem& p, uint64_t seed, vis::ShadowStats* st);
nlohmann::json shadow_stats_json(const vis::ViewSampleStats& v, const vis::ShadowStats& s);
/// Writes V as .png (8-bit grey) or .exr (FLOAT channel `channel`, NaN: no hit), by the extension.
geom::Status write_v_image(const std::string& path, int width, int height, std::vector<float> v,
                           const char* channel = "V");

}  // namespace cli
