// `viscell transmittance SCENE --light-point X Y Z | --light-dir D`:
// transmittance shadow maps (thesis ch. 8 §1). A slicemap of the
// semi-transparent geometry is built from the light (perspective from a
// point light, orthographic along a directional one; local slicing by
// default); a query point's transmittance is (1 − σ)^n with n the filled
// cells between it and the light on its column. --reference counts the
// surfaces Embree finds on the same segments.
#include <cmath>
#include <cstdio>

#include "check/embree_reference.h"
#include "check/slicemap_ops_check.h"
#include "cmd_voxelize.h"
#include "geom/file_util.h"
#include "geom/vec.h"
#include "mesh_input.h"
#include "point_list.h"
#include "vis/image_io.h"
#include "vis/slicemap_ops.h"

namespace cli {
namespace {

using geom::Vec3d;

// An orthonormal frame (u, v, w) with w along the light's direction: the
// directional light's grid is axis-aligned in it (columns along w).
struct LightFrame {
  Vec3d u, v, w;
  Vec3d to_frame(const Vec3d& p) const { return {geom::dot(u, p), geom::dot(v, p), geom::dot(w, p)}; }
};

LightFrame frame_along(const Vec3d& dir) {
  LightFrame f;
  f.w = geom::scale(dir, 1 / geom::norm(dir));
  const Vec3d helper = std::fabs(f.w[2]) < 0.9 ? Vec3d{0, 0, 1} : Vec3d{1, 0, 0};
  f.u = geom::cross(helper, f.w);
  f.u = geom::scale(f.u, 1 / geom::norm(f.u));
  f.v = geom::cross(f.w, f.u);
  return f;
}

class TransmittanceCommand : public Command {
 public:
  const char* name() const override { return "transmittance"; }
  const char* summary() const override { return "transmittance shadow maps: filled cells towards a light"; }
  void add_options(CLI::App& app) override {
    add_mesh_input(app, "scene", scene_, in_format_, "semi-transparent geometry (leaves, hair, glass)");
    auto* lp =
        app.add_option("--light-point", light_point_, "point light X Y Z (outside the geometry's box)")->expected(3);
    auto* ld = app.add_option("--light-dir", light_dir_, "directional light: direction DX DY DZ the light travels")
                   ->expected(3);
    lp->excludes(ld);
    app.add_option("--res", res_, "slicemap: W H SLICES (or N for N N N)")->expected(1, 3)->capture_default_str();
    app.add_option("--slicing", slicing_, "local (default: each column's slices span its own geometry) | uniform")
        ->check(CLI::IsMember(geom::enum_names(vis::kSlicingNames)))
        ->capture_default_str();
    app.add_option("--mode", mode_, "surface | conservative-surface (thin leaves never vanish)")
        ->check(CLI::IsMember({"surface", "conservative-surface"}))
        ->capture_default_str();
    app.add_option("--sigma", sigma_, "attenuation of one filled cell, in [0, 1]: transmittance (1 − σ)^n")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
    auto* pts = app.add_option("--points", points_, "text file of query points 'x y z', one per line");
    auto* rc = app.add_option("--receiver", receiver_,
                              "receiver parallelogram: corner CX CY CZ, edges UX UY UZ VX VY VZ (an image)")
                   ->expected(9);
    pts->excludes(rc);
    app.add_option("--receiver-res", receiver_res_, "receiver image W H")->expected(2)->capture_default_str();
    app.add_option("--out", out_, "points: .csv; receiver: .exr (FLOAT channels T, N[, E]) or .png (T as grey)");
    app.add_flag("--reference", reference_,
                 "also count, with Embree, the surfaces crossed by each segment from the point to the light");
  }
  int execute(Run& run) override {
    if (light_point_.empty() == light_dir_.empty())
      return fail(geom::Status(geom::Error::kInvalidArgument, "give one of --light-point or --light-dir"));
    if (points_.empty() == receiver_.empty())
      return fail(geom::Status(geom::Error::kInvalidArgument, "give one of --points FILE or --receiver ..."));
    const std::string ext = geom::lower_extension(out_);
    if (!out_.empty() && !points_.empty() && ext != "csv")
      return fail(geom::Status(geom::Error::kInvalidArgument, "--out with --points: expected a .csv file"));
    if (!out_.empty() && !receiver_.empty() && ext != "exr" && ext != "png")
      return fail(geom::Status(geom::Error::kInvalidArgument, "--out with --receiver: expected a .exr or .png file"));
    if (receiver_res_[0] < 1 || receiver_res_[1] < 1 || receiver_res_[0] > 16384 || receiver_res_[1] > 16384)
      return fail(geom::Status(geom::Error::kInvalidArgument, "--receiver-res W H must be in [1, 16384]"));
    const std::array<int, 3> res = res_.size() == 1
                                       ? std::array<int, 3>{res_[0], res_[0], res_[0]}
                                       : std::array<int, 3>{res_[0], res_[1], res_.size() > 2 ? res_[2] : 128};
    // The query points, read before the scene so a bad list fails fast.
    std::vector<Vec3d> pts;
    if (!points_.empty()) {
      auto recs = read_number_records(points_, 3);
      if (!recs) return fail(recs.status());
      for (const auto& x : *recs) pts.push_back({x[0], x[1], x[2]});
    } else {
      const Vec3d c{receiver_[0], receiver_[1], receiver_[2]}, u{receiver_[3], receiver_[4], receiver_[5]},
          v{receiver_[6], receiver_[7], receiver_[8]};
      for (int y = 0; y < receiver_res_[1]; ++y)
        for (int x = 0; x < receiver_res_[0]; ++x) {
          const double a = (x + 0.5) / receiver_res_[0], b = (y + 0.5) / receiver_res_[1];
          pts.push_back({c[0] + a * u[0] + b * v[0], c[1] + a * u[1] + b * v[1], c[2] + a * u[2] + b * v[2]});
        }
    }
    auto mesh = read_input_mesh(run, scene_, in_format_);
    if (!mesh) return fail(mesh.status());
    vis::VoxelizeOptions opt;
    opt.mode = *vis::parse_voxel_mode(mode_);
    opt.slicing = *vis::parse_slicing(slicing_);
    opt.progress = run.progress_sink();
    const bool point_light = !light_point_.empty();
    const Vec3d L = point_light ? Vec3d{light_point_[0], light_point_[1], light_point_[2]}
                                : Vec3d{light_dir_[0], light_dir_[1], light_dir_[2]};
    if (!point_light && geom::norm(L) == 0)
      return fail(geom::Status(geom::Error::kInvalidArgument, "--light-dir must be non-zero"));
    vis::GridSpec grid;
    geom::Mesh light_space;  // directional: the scene in the light's frame
    LightFrame lf;
    if (point_light) {
      // A frustum from the light towards the box centre covering all eight corners.
      const geom::Box3 box = geom::bounding_box(*mesh);
      const Vec3d centre = geom::scale(geom::add(box.min, box.max), 0.5);
      vis::GridSpec probe;
      probe.perspective = true;
      probe.eye = L;
      probe.target = centre;
      const vis::PerspectiveFrame f = probe.frame();
      double tan_half = 0;
      for (int k = 0; k < 8; ++k) {
        const Vec3d p{(k & 1) ? box.max[0] : box.min[0], (k & 2) ? box.max[1] : box.min[1],
                      (k & 4) ? box.max[2] : box.min[2]};
        const Vec3d c = f.to_camera(p);
        if (c[2] <= 0)
          return fail(geom::Status(geom::Error::kInvalidArgument,
                                   "--light-point lies inside or beside the scene's bounding box: one frustum from "
                                   "it cannot cover the scene (move the light out, or use --light-dir)"));
        tan_half = std::max({tan_half, std::fabs(c[0] / c[2]) * res[1] / res[0], std::fabs(c[1] / c[2])});
      }
      const double fov = 2 * std::atan(tan_half * (1 + 1e-6)) * 180 / geom::kPi;
      if (!(fov < 179))
        return fail(geom::Status(geom::Error::kInvalidArgument, "--light-point is too close to the scene"));
      auto g = vis::perspective_grid_around(*mesh, L, centre, {0, 0, 0}, fov, res);
      if (!g) return fail(g.status());
      grid = *g;
    } else {
      lf = frame_along(L);
      light_space.positions.reserve(mesh->positions.size());
      for (const auto& p : mesh->positions) light_space.positions.push_back(lf.to_frame(p));
      light_space.triangles = mesh->triangles;
      grid = vis::grid_around(light_space, res, 2);
    }
    if (geom::Status s = vis::validate_grid(grid); !s) return fail(s);
    const uint64_t est = vis::estimate_voxelize_bytes(grid, opt, mesh->num_vertices(), mesh->num_triangles());
    if (geom::Status s = run.check_memory(est, "transmittance slicemap"); !s) return fail(s);
    vis::VoxelizeStats st;
    geom::Stopwatch clock;
    auto sm = vis::voxelize(point_light ? *mesh : light_space, grid, opt, &st);
    if (!sm) return fail(sm.status());
    run.add_timing("slicemap", clock.ms());
    std::vector<int> cells(pts.size());
    std::vector<float> trans(pts.size());
    {
      StageTimer t(run, "shade");
      for (size_t i = 0; i < pts.size(); ++i) {
        cells[i] = vis::filled_cells_before(*sm, point_light ? pts[i] : lf.to_frame(pts[i]));
        trans[i] = float(std::pow(1 - sigma_, cells[i]));
      }
    }
    auto& r = run.report();
    report_voxelization(grid, opt, st, r["slicemap"]);
    r["light"] = point_light ? nlohmann::json{{"point", L}} : nlohmann::json{{"direction", L}};
    r["sigma"] = sigma_;
    r["queries"] = pts.size();
    uint64_t lit = 0;
    double mean_t = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      lit += cells[i] == 0;
      mean_t += trans[i];
    }
    r["fully_lit"] = lit;
    r["mean_transmittance"] = pts.empty() ? 1.0 : mean_t / pts.size();
    std::vector<int> embree;
    if (reference_) {
      geom::Stopwatch ref_clock;
      auto ref = check::EmbreeReference::build_recentered(*mesh);
      if (!ref) return fail(ref.status());
      const geom::Box3 box = geom::bounding_box(*mesh);
      const double far = 4 * geom::norm(geom::sub(box.max, box.min));
      std::vector<check::Segment> segs(pts.size());
      for (size_t i = 0; i < pts.size(); ++i) {
        segs[i].a = pts[i];
        segs[i].b =
            point_light ? L : geom::sub(pts[i], geom::scale(lf.w, far + geom::norm(geom::sub(pts[i], box.min))));
      }
      embree = check::embree_crossings(*ref, segs);
      run.add_timing("reference", ref_clock.ms());
      uint64_t mismatches = 0, under = 0;
      double max_err = 0, sum_abs = 0;
      for (size_t i = 0; i < pts.size(); ++i) {
        if (cells[i] != embree[i]) ++mismatches;
        if (cells[i] < embree[i]) ++under;
        sum_abs += std::abs(cells[i] - embree[i]);
        max_err = std::max(max_err, std::fabs(trans[i] - std::pow(1 - sigma_, embree[i])));
      }
      r["reference"] = {{"method", "Embree: distinct triangles hit on the open segment from the point to the light"},
                        {"mismatches", mismatches},
                        {"mismatch_rate", pts.empty() ? 0.0 : double(mismatches) / pts.size()},
                        {"fewer_cells_than_surfaces", under},
                        {"mean_abs_count_difference", pts.empty() ? 0.0 : sum_abs / pts.size()},
                        {"max_transmittance_error", max_err}};
    }
    if (!out_.empty()) {
      StageTimer t(run, "write");
      geom::Status s;
      if (ext == "csv") {
        std::string csv = reference_ ? "x,y,z,cells,transmittance,embree_surfaces\n" : "x,y,z,cells,transmittance\n";
        char buf[256];
        for (size_t i = 0; i < pts.size(); ++i) {
          std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%d,%.9g", pts[i][0], pts[i][1], pts[i][2], cells[i],
                        trans[i]);
          csv += buf;
          if (reference_) csv += "," + std::to_string(embree[i]);
          csv += "\n";
        }
        s = geom::write_file_atomic(out_, csv);
      } else if (ext == "exr") {
        vis::Image img;
        img.width = receiver_res_[0];
        img.height = receiver_res_[1];
        img.add_channel("T", vis::PixelType::kFloat).f = trans;
        img.add_channel("N", vis::PixelType::kFloat).f = std::vector<float>(cells.begin(), cells.end());
        if (reference_)
          img.add_channel("E", vis::PixelType::kFloat).f = std::vector<float>(embree.begin(), embree.end());
        s = vis::write_exr(out_, img);
      } else {
        vis::PngImage img;
        img.width = receiver_res_[0];
        img.height = receiver_res_[1];
        img.pixels = trans;
        s = vis::write_png(out_, img);
      }
      if (!s) return fail(s);
      run.add_output(out_, ext);
    }
    if (!run.common().json && !run.common().quiet) {
      std::printf("%s: %zu points, %llu fully lit, mean transmittance %.4f", scene_.c_str(), pts.size(),
                  (unsigned long long)lit, r["mean_transmittance"].get<double>());
      if (reference_)
        std::printf("; Embree: %llu mismatching counts (rate %.4f)",
                    (unsigned long long)r["reference"]["mismatches"].get<uint64_t>(),
                    r["reference"]["mismatch_rate"].get<double>());
      std::printf("\n");
    }
    return kExitOk;
  }

 private:
  std::string scene_, in_format_, points_, out_;
  std::vector<double> light_point_, light_dir_, receiver_;
  std::vector<int> res_{512, 512, 128};
  std::vector<int> receiver_res_{256, 256};
  std::string slicing_ = "local", mode_ = "surface";
  double sigma_ = 0.25;
  bool reference_ = false;
};

}  // namespace

std::unique_ptr<Command> make_transmittance_command() { return std::make_unique<TransmittanceCommand>(); }

}  // namespace cli
