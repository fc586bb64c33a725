// `viscell query MESH --points F | --segments F`: collision queries on the
// solid slicemap (thesis ch. 8 §5): inside per point; per segment the first
// crossing of the voxel boundary (back-integrated to where the segment
// enters the voxel) and the density normal there. --reference compares
// with CGAL's exact point-in-mesh and Embree's first hit.
#include <cmath>
#include <cstdio>

#include "check/embree_reference.h"
#include "check/slicemap_ops_check.h"
#include "cmd_voxelize.h"
#include "geom/file_util.h"
#include "mesh_input.h"
#include "point_list.h"
#include "vis/slicemap_ops.h"

namespace cli {
namespace {

// Whether voxel (i, j, k)'s 3×3×3 neighbourhood holds both states (a cell
// the surface may cross): a point there is within one voxel of the boundary.
bool near_voxel_boundary(const vis::Slicemap& s, const geom::Vec3d& p) {
  const vis::GridSpec& g = s.grid();
  int c[3];
  for (int a = 0; a < 3; ++a) c[a] = int(std::floor((p[a] - g.min[a]) / g.cell_size(a)));
  bool any = false, all = true;
  for (int i = c[0] - 1; i <= c[0] + 1; ++i)
    for (int j = c[1] - 1; j <= c[1] + 1; ++j)
      for (int k = c[2] - 1; k <= c[2] + 1; ++k) {
        const bool in = i >= 0 && j >= 0 && k >= 0 && i < g.res[0] && j < g.res[1] && k < g.res[2] && s.voxel(i, j, k);
        any = any || in;
        all = all && in;
      }
  return any && !all;
}

class QueryCommand : public Command {
 public:
  const char* name() const override { return "query"; }
  const char* summary() const override { return "inside tests and first crossings of segments on the slicemap"; }
  void add_options(CLI::App& app) override {
    add_voxelize_options(app, args_);
    auto* p = app.add_option("--points", points_, "text file, one point 'x y z' per line: is it inside?");
    auto* s = app.add_option("--segments", segments_,
                             "text file, one segment 'x0 y0 z0 x1 y1 z1' per line (a particle's move): first "
                             "crossing of the voxel boundary and the normal there");
    p->excludes(s);
    app.add_option("--out", out_, "CSV of the answers (one line per query); - = standard output");
    app.add_flag("--reference", reference_,
                 "compare with CGAL's exact point-in-mesh (points) or Embree's first hit (segments)");
  }
  int execute(Run& run) override {
    if (points_.empty() == segments_.empty())
      return fail(geom::Status(geom::Error::kInvalidArgument, "give one of --points FILE or --segments FILE"));
    if (args_.mode != "solid")
      return fail(geom::Status(geom::Error::kInvalidArgument, "query works on solid voxelizations (--mode solid)"));
    if (!args_.eye.empty())
      return fail(geom::Status(geom::Error::kInvalidArgument, "query needs an orthographic grid"));
    auto recs = read_number_records(points_.empty() ? segments_ : points_, points_.empty() ? 6 : 3);
    if (!recs) return fail(recs.status());
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format);
    if (!mesh) return fail(mesh.status());
    auto sm = voxelize_for_command(run, args_, *mesh, 0, /*allow_local=*/false);
    if (!sm) return fail(sm.status());
    std::string csv;
    auto& r = run.report();
    r["queries"] = recs->size();
    char buf[512];
    if (!points_.empty()) {
      std::vector<geom::Vec3d> pts;
      for (const auto& x : *recs) pts.push_back({x[0], x[1], x[2]});
      std::vector<uint8_t> ours(pts.size());
      {
        StageTimer t(run, "query");
        for (size_t i = 0; i < pts.size(); ++i) ours[i] = vis::inside(*sm, pts[i]);
      }
      uint64_t inside_count = 0;
      for (uint8_t x : ours) inside_count += x;
      r["inside"] = inside_count;
      csv = "x,y,z,inside\n";
      for (size_t i = 0; i < pts.size(); ++i) {
        std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%d\n", pts[i][0], pts[i][1], pts[i][2], int(ours[i]));
        csv += buf;
      }
      if (reference_) {
        geom::Stopwatch clock;
        auto exact = check::exact_inside(*mesh, pts);
        if (!exact) return fail(exact.status());
        run.add_timing("reference", clock.ms());
        uint64_t mismatches = 0, near_boundary = 0, on_surface = 0;
        for (size_t i = 0; i < pts.size(); ++i) {
          if ((*exact)[i] == 2) {
            ++on_surface;
            continue;
          }
          if (ours[i] == (*exact)[i]) continue;
          ++mismatches;
          near_boundary += near_voxel_boundary(*sm, pts[i]);
        }
        r["reference"] = {{"method", "CGAL Side_of_triangle_mesh (exact predicates)"},
                          {"mismatches", mismatches},
                          {"mismatches_within_one_voxel_of_the_boundary", near_boundary},
                          {"mismatches_elsewhere", mismatches - near_boundary},
                          {"on_surface", on_surface},
                          {"mismatch_rate", pts.empty() ? 0.0 : double(mismatches) / pts.size()}};
        if (mismatches > near_boundary)
          run.warn("query_mismatch_far_from_boundary",
                   std::to_string(mismatches - near_boundary) +
                       " points differ from the exact test away from the voxel boundary (is the mesh closed?)");
      }
    } else {
      std::vector<vis::SegmentCrossing> hits(recs->size());
      {
        StageTimer t(run, "query");
        for (size_t i = 0; i < recs->size(); ++i) {
          const auto& x = (*recs)[i];
          auto c = vis::first_crossing(*sm, {x[0], x[1], x[2]}, {x[3], x[4], x[5]});
          if (!c) return fail(c.status());
          hits[i] = *c;
        }
      }
      // Normals only when something was hit (nothing computed that was not asked for).
      bool any = false;
      for (const auto& h : hits) any = any || h.hit;
      std::optional<vis::DensityMap> density;
      if (any) {
        StageTimer t(run, "density");
        auto d = vis::density_map(*sm);
        if (!d) return fail(d.status());
        density = std::move(*d);
      }
      csv = "hit,exit,t,x,y,z,nx,ny,nz\n";
      uint64_t hit_count = 0;
      for (const auto& h : hits) {
        geom::Vec3d n{0, 0, 0};
        if (h.hit) {
          ++hit_count;
          // The normal of the impact voxel's half-resolution cell (clamped: an exit out of the grid).
          const std::array<int, 3> res = density->res();
          int c[3];
          for (int a = 0; a < 3; ++a) c[a] = std::clamp(h.voxel[a] / 2, 0, res[a] - 1);
          n = vis::density_normal(*density, c[0], c[1], c[2]);
        }
        std::snprintf(buf, sizeof buf, "%d,%d,%.17g,%.17g,%.17g,%.17g,%.9g,%.9g,%.9g\n", int(h.hit),
                      int(h.hit && h.start_inside), h.t, h.point[0], h.point[1], h.point[2], n[0], n[1], n[2]);
        csv += buf;
      }
      r["hits"] = hit_count;
      if (reference_) {
        geom::Stopwatch clock;
        auto ref = check::EmbreeReference::build_recentered(*mesh);
        if (!ref) return fail(ref.status());
        const vis::GridSpec& g = sm->grid();
        const double cell = std::sqrt(g.cell_size(0) * g.cell_size(0) + g.cell_size(1) * g.cell_size(1) +
                                      g.cell_size(2) * g.cell_size(2));
        // Starts whose voxel state differs from the exact inside test (within a voxel of the
        // surface) cross at once on the slicemap: counted apart, not compared.
        std::vector<geom::Vec3d> starts;
        for (const auto& x : *recs) starts.push_back({x[0], x[1], x[2]});
        auto exact_start = check::exact_inside(*mesh, starts);
        if (!exact_start) return fail(exact_start.status());
        uint64_t both = 0, only_ours = 0, only_embree = 0, start_misclassified = 0;
        double max_dist = 0, sum_dist = 0;
        for (size_t i = 0; i < recs->size(); ++i) {
          const auto& x = (*recs)[i];
          if ((*exact_start)[i] != 2 && bool((*exact_start)[i]) != hits[i].start_inside) {
            ++start_misclassified;
            continue;
          }
          const geom::Vec3d a{x[0], x[1], x[2]}, d{x[3] - x[0], x[4] - x[1], x[5] - x[2]};
          auto e = (d[0] == 0 && d[1] == 0 && d[2] == 0) ? std::nullopt : ref->first_hit(a, d, 0, 1);
          if (e && hits[i].hit) {
            ++both;
            const double dist = std::fabs(e->t - hits[i].t) * geom::norm(d) / cell;
            max_dist = std::max(max_dist, dist);
            sum_dist += dist;
          } else if (e) ++only_embree;
          else if (hits[i].hit) ++only_ours;
        }
        run.add_timing("reference", clock.ms());
        r["reference"] = {{"method", "Embree first hit along the segment"},
                          {"both_hit", both},
                          {"only_ours", only_ours},
                          {"only_embree", only_embree},
                          {"start_voxel_state_differs_from_exact", start_misclassified},
                          {"impact_distance_max_voxel_diagonals", max_dist},
                          {"impact_distance_mean_voxel_diagonals", both ? sum_dist / both : 0.0}};
      }
    }
    if (!out_.empty()) {
      StageTimer t(run, "write");
      if (geom::Status s = geom::write_file_atomic(out_, csv); !s) return fail(s);
    }
    if (!out_.empty() && out_ != "-") run.add_output(out_, "csv");
    if (!run.common().json && !run.common().quiet && out_ != "-")
      std::printf("%s: %zu %s answered\n", args_.mesh_path.c_str(), recs->size(),
                  points_.empty() ? "segments" : "points");
    return kExitOk;
  }

 private:
  VoxelizeArgs args_;
  std::string points_, segments_, out_;
  bool reference_ = false;
};

}  // namespace

std::unique_ptr<Command> make_query_command() { return std::make_unique<QueryCommand>(); }

}  // namespace cli
