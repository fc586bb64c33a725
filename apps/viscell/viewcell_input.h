#pragma once
// The viewcell options the view-dependent commands share (simplify, bbc):
// --viewcell FILE, --halfspace, --plane, --eye, turned into a Viewcell3 and
// reported as "viewcell" in the JSON.

#include <string>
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

}  // namespace cli
