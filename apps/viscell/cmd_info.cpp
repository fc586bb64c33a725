// `viscell info MESH`: counts and topology diagnostics of a mesh.
#include <cstdio>

#include "cli.h"
#include "geom/diagnostics.h"
#include "mesh_input.h"

namespace cli {
namespace {

class InfoCommand : public Command {
 public:
  const char* name() const override { return "info"; }
  const char* summary() const override {
    return "counts, bounding box, components, boundary / non-manifold edges, orientation, closed?, volume";
  }
  void add_options(CLI::App& app) override { add_mesh_input(app, "mesh", path_, in_format_); }
  int execute(Run& run) override {
    auto mesh = read_input_mesh(run, path_, in_format_, /*allow_empty=*/false);
    if (!mesh) return fail(mesh.status());
    geom::MeshDiagnostics d;
    {
      StageTimer t(run, "diagnose");
      d = geom::diagnose(*mesh);
    }
    auto& r = run.report();
    r["vertices"] = d.vertices;
    r["triangles"] = d.triangles;
    r["unreferenced_vertices"] = d.unreferenced_vertices;
    r["bbox"] = {{"min", d.bbox.min}, {"max", d.bbox.max}};
    r["components"] = d.components;
    r["edges"] = d.edges;
    r["boundary_edges"] = d.boundary_edges;
    r["boundary_loops"] = d.boundary_loops;
    r["non_manifold_edges"] = d.non_manifold_edges;
    r["non_manifold_vertices"] = d.non_manifold_vertices;
    r["degenerate_triangles"] = d.degenerate_triangles;
    r["duplicate_triangles"] = d.duplicate_triangles;
    r["inconsistent_edges"] = d.inconsistent_edges;
    r["consistently_oriented"] = d.consistently_oriented;
    r["closed"] = d.closed;
    r["area"] = d.area;
    r["volume"] = d.volume ? nlohmann::json(*d.volume) : nlohmann::json(nullptr);
    r["attributes"] = {{"normals", !mesh->normals.empty()          ? "vertex"
                                   : !mesh->corner_normals.empty() ? "corner"
                                                                   : "none"},
                       {"uvs", !mesh->uvs.empty()          ? "vertex"
                               : !mesh->corner_uvs.empty() ? "corner"
                                                           : "none"},
                       {"colors", !mesh->colors.empty() ? "vertex" : "none"},
                       {"materials", mesh->materials.size()}};
    if (!run.common().json) {
      std::printf("%s: %zu vertices, %zu triangles, %zu component(s)\n", path_.c_str(), d.vertices, d.triangles,
                  d.components);
      std::printf("  bbox [%g %g %g] - [%g %g %g]\n", d.bbox.min[0], d.bbox.min[1], d.bbox.min[2], d.bbox.max[0],
                  d.bbox.max[1], d.bbox.max[2]);
      std::printf("  boundary edges %zu in %zu loop(s), non-manifold edges %zu, vertices %zu\n", d.boundary_edges,
                  d.boundary_loops, d.non_manifold_edges, d.non_manifold_vertices);
      std::printf("  degenerate %zu, duplicate %zu, %s, %s\n", d.degenerate_triangles, d.duplicate_triangles,
                  d.consistently_oriented ? "consistently oriented" : "inconsistently oriented",
                  d.closed ? "closed" : "not closed");
      if (d.volume) std::printf("  area %.10g, volume %.10g\n", d.area, *d.volume);
      else std::printf("  area %.10g\n", d.area);
    }
    return kExitOk;
  }

 private:
  std::string path_;
  std::string in_format_;
};

}  // namespace

std::unique_ptr<Command> make_info_command() { return std::make_unique<InfoCommand>(); }

}  // namespace cli
