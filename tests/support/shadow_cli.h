#pragma once
// What the `viscell shadows` CLI tests share: the binary run with a timeout, argument lists
// joined, and the scene of a ground square with one floating square above it.
#include <string>
#include <vector>

#include "run_command.h"
#include "test_files.h"
#include "test_paths.h"

namespace shadow_cli {

inline testing_cmd::CommandResult viscell(std::vector<std::string> args) {
  args.insert(args.begin(), testing_paths::viscell());
  return testing_cmd::run_command(args, testing_cmd::with_timeout(120));
}

inline std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

/// scene.obj in `d`: a ground square [-3, 3]² at z = 0 and an occluder [-h, h]² at z = `height`, both
/// facing up.
inline std::string ground_and_square(const testing_files::TempDir& d, double h, double height) {
  const std::string path = d.file("scene.obj");
  const std::string s = std::to_string(h), z = std::to_string(height);
  testing_files::write_bytes(path, "v -3 -3 0\nv 3 -3 0\nv 3 3 0\nv -3 3 0\nv -" + s + " -" + s + " " + z + "\nv " + s +
                                       " -" + s + " " + z + "\nv " + s + " " + s + " " + z + "\nv -" + s + " " + s +
                                       " " + z + "\nf 1 2 3\nf 1 3 4\nf 5 6 7\nf 5 7 8\n");
  return path;
}

}  // namespace shadow_cli
