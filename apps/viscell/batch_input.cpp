// The shared inputs of simplify and bbc: viewcell options, folders of meshes, batch jobs.
#include "batch_input.h"

#include <algorithm>
#include <filesystem>

#include "geom/vec.h"
#include "mesh_input.h"

namespace cli {

void ViewcellInput::add_options(CLI::App& app) {
  app.add_option("--viewcell", path, "viewcell mesh: planar polygons or a closed polyhedron");
  app.add_option("--halfspace", halfspaces, "half-space viewcell PX PY PZ NX NY NZ (the side n points to)")
      ->expected(-6);
  app.add_option("--plane", planes, "plane viewcell PX PY PZ NX NY NZ")->expected(-6);
  app.add_option("--eye", eye, "a single viewpoint X Y Z (repeatable)")->expected(-3);
}

geom::Status ViewcellInput::build(Run& run, geom::Viewcell3& cell) const {
  if (halfspaces.size() % 6 || planes.size() % 6 || eye.size() % 3)
    return geom::Status(geom::Error::kInvalidArgument, "--halfspace and --plane take 6 numbers each, --eye 3");
  auto add_planes = [&](const std::vector<double>& v, bool half) {
    for (size_t i = 0; i < v.size(); i += 6) {
      geom::Viewcell3::Plane p{{v[i], v[i + 1], v[i + 2]}, {v[i + 3], v[i + 4], v[i + 5]}, half};
      if (!(geom::norm(p.normal) > 0) || !geom::is_finite(p.point) || !geom::is_finite(p.normal)) return false;
      cell.planes.push_back(p);
    }
    return true;
  };
  if (!add_planes(halfspaces, true) || !add_planes(planes, false))
    return geom::Status(geom::Error::kInvalidArgument, "a plane's normal must be finite and not zero");
  for (size_t i = 0; i < eye.size(); i += 3) cell.points.push_back({eye[i], eye[i + 1], eye[i + 2]});
  if (!path.empty()) {
    auto mesh = read_input_mesh(run, path, "", false);
    if (!mesh) return for_flag("--viewcell", mesh.status());
    auto c = geom::viewcell_from_mesh(*mesh);
    if (!c) return for_flag("--viewcell", c.status());
    cell.polygons = c->polygons;
    cell.closed = c->closed;
  }
  run.report()["viewcell"] = {{"points", cell.points.size()},
                              {"planes", cell.planes.size()},
                              {"polygons", cell.polygons.size()},
                              {"closed", cell.closed}};
  return {};
}

std::vector<std::string> mesh_files_in(const std::string& dir) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    if (it->is_regular_file() && geom::format_from_path(it->path().string()) != geom::MeshFormat::kAuto)
      files.push_back(it->path().string());
  std::sort(files.begin(), files.end());
  return files;
}

geom::Status collect_batch_jobs(const std::vector<std::string>& inputs, const std::string& out,
                                const std::string& out_dir,
                                const std::function<std::filesystem::path(std::filesystem::path)>& rename,
                                const std::function<std::string(const std::string&)>& default_name, BatchJobs& jobs,
                                bool* used_default) {
  namespace fs = std::filesystem;
  const bool several = inputs.size() > 1 || (inputs.size() == 1 && fs::is_directory(inputs[0]));
  if (several && out_dir.empty())
    return geom::Status(geom::Error::kInvalidArgument, "several inputs or a folder need --out-dir");
  if (!out.empty() && !out_dir.empty())
    return geom::Status(geom::Error::kInvalidArgument, "give --out or --out-dir, not both");
  auto under_out_dir = [&](const fs::path& rel) { return (fs::path(out_dir) / rename(rel)).string(); };
  for (const std::string& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      for (const std::string& f : mesh_files_in(in)) jobs.push_back({f, under_out_dir(fs::relative(f, in))});
    } else if (!out.empty()) {
      jobs.push_back({in, out});
    } else if (!out_dir.empty()) {
      jobs.push_back({in, under_out_dir(fs::path(in).filename())});
    } else {
      jobs.push_back({in, default_name(in)});
      *used_default = true;
    }
  }
  if (jobs.empty()) return geom::Status(geom::Error::kBadInput, "no mesh found in the inputs");
  return {};
}

}  // namespace cli
