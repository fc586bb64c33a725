#pragma once
// Options of `viscell visibility`, shared with `viscell check visibility`.
#include <string>
#include <vector>

#include "cli.h"
#include "geom/mesh.h"
#include "vis/bitmask.h"

namespace cli {

struct VisibilityArgs {
  std::string mesh_path, in_format;
  std::vector<double> source, receiver;
  std::vector<int> receiver_res{64, 64};
  int samples = 64;
  std::string pattern = "grid";
  std::string method = "exact";
  std::vector<int> hough_res{512, 512};
  std::string bound = "aabb";
  bool no_shaft_culling = false, backface_culling = false, no_early_out = false;
};

/// The resolved problem.
struct VisibilityProblem {
  vis::Patch source, receiver;
  int width = 0, height = 0;
  std::vector<vis::SourceSample> samples;
  vis::VisibilityOptions options;
};

void add_visibility_options(CLI::App& app, VisibilityArgs& a);
geom::Status resolve_visibility_args(const VisibilityArgs& a, uint64_t seed, VisibilityProblem& p);
/// The stats as a JSON object.
nlohmann::json visibility_stats_json(const vis::VisibilityStats& s);

}  // namespace cli
