#pragma once
// `viscell shadows --method occlusion-textures` (thesis ch. 11): its options
// and its run, beside the light-sample methods of cmd_shadows.cpp.
#include <string>
#include <vector>

#include "cmd_shadows.h"

namespace cli {

struct OcclusionTextureArgs {
  int slices = 16, tex_res = 256;
  std::string filter = "sat";
  std::string fusion = "probabilistic";
  std::string projection = "auto";
  bool successor_projection = false;
  bool no_receiver_plane = false;
  std::vector<double> sun;  ///< --light-sun DX DY DZ ANGLE_DEG
};

/// The method's options, and --light-sun in the "light" group (call after
/// add_shadow_options); --light-sun with another --method is a usage error.
void add_occlusion_texture_options(CLI::App& app, OcclusionTextureArgs& ot);
/// Reads the scene, writes `out` (none when empty) and the report; returns the exit code.
int run_occlusion_textures(Run& run, const ShadowArgs& args, const OcclusionTextureArgs& ot, const std::string& out);

}  // namespace cli
