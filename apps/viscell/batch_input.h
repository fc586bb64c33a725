#pragma once
// What the batch, view-dependent commands (simplify, bbc) share: the
// viewcell options (--viewcell FILE, --halfspace, --plane, --eye, turned into
// a Viewcell3 and reported as "viewcell" in the JSON), and their jobs
// (inputs and folders of meshes, each with its output path).

#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "cli.h"
#include "geom/validity.h"

namespace cli {

struct ViewcellInput {
  std::string path;
  std::vector<double> halfspaces, planes, eye;

  void add_options(CLI::App& app);
  /// The viewcell of the options given (empty when none); kInvalidArgument
  /// for a zero or non-finite normal or a wrong count of numbers.
  geom::Status build(Run& run, geom::Viewcell3& cell) const;
};

/// The mesh files under `dir` (recursively, any supported format), sorted.
std::vector<std::string> mesh_files_in(const std::string& dir);

/// The (input, output) pairs of a batch: a folder's meshes under `out_dir`
/// with their relative paths kept (renamed by `rename`, e.g. the output
/// extension), one input to `out` or into `out_dir`, else to
/// `default_name(input)` (`*used_default` set). kInvalidArgument for several
/// inputs or a folder without --out-dir, or both --out and --out-dir;
/// kBadInput when no mesh is found.
using BatchJobs = std::vector<std::pair<std::string, std::string>>;
geom::Status collect_batch_jobs(const std::vector<std::string>& inputs, const std::string& out,
                                const std::string& out_dir,
                                const std::function<std::filesystem::path(std::filesystem::path)>& rename,
                                const std::function<std::string(const std::string&)>& default_name, BatchJobs& jobs,
                                bool* used_default);

}  // namespace cli
