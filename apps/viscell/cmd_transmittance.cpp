// `viscell transmittance SCENE --light-point X Y Z | --light-dir D`:
// transmittance shadow maps (thesis ch. 8 §1). A slicemap of the
// semi-transparent geometry is built from the light (perspective from a
// point light, orthographic along a directional one; local slicing by
// default); a query point's transmittance is (1 − σ)^n with n the filled
// cells between it and the light on its column. `--color material` builds
// one slicemap per material and tints by its colour; `--opaque NAMES` puts
// those materials in an opaque map (the thesis's extra shadow-map lookup).
// --reference counts the surfaces Embree finds on the same segments.
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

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

// The triangles of one slicemap: all translucent ones (grey), one material
// (coloured), or the opaque materials.
struct Layer {
  std::string name;
  std::array<double, 3> color{0, 0, 0};  // filter colour: a cell passes (1 − σ) + σ·colour per channel
  bool opaque = false;
  geom::Mesh mesh;  // the scene's positions, this layer's triangles
  std::vector<int> cells, embree;
};

std::vector<std::string> split_names(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  for (std::string n; std::getline(ss, n, ',');)
    if (!n.empty()) out.push_back(n);
  return out;
}

// Splits the scene into layers; kInvalidArgument for an --opaque name no material has.
geom::Result<std::vector<Layer>> make_layers(const geom::Mesh& m, bool by_material, const std::string& opaque_list) {
  const std::vector<std::string> opaque_names = split_names(opaque_list);
  std::set<int32_t> opaque_ids;
  for (const std::string& n : opaque_names) {
    bool found = false;
    for (size_t k = 0; k < m.materials.size(); ++k)
      if (m.materials[k].name == n) {
        opaque_ids.insert(int32_t(k));
        found = true;
      }
    if (!found) {
      std::string have;
      for (const auto& mat : m.materials) have += (have.empty() ? "" : ", ") + mat.name;
      return geom::Status(geom::Error::kInvalidArgument, "--opaque: no material named '" + n + "' (the scene has: " +
                                                             (have.empty() ? std::string("no materials") : have) + ")");
    }
  }
  auto material_of = [&](size_t t) { return m.triangle_materials.empty() ? -1 : m.triangle_materials[t]; };
  // Layer keys: -2 opaque, -1 no material, k material k; grey mode maps every translucent triangle to -1.
  std::vector<int32_t> key(m.num_triangles());
  std::set<int32_t> keys;
  for (size_t t = 0; t < m.num_triangles(); ++t) {
    const int32_t id = material_of(t);
    key[t] = opaque_ids.count(id) ? -2 : (by_material ? id : -1);
    keys.insert(key[t]);
  }
  std::vector<Layer> layers;
  for (int32_t k : keys) {
    Layer l;
    l.mesh.positions = m.positions;
    for (size_t t = 0; t < m.num_triangles(); ++t)
      if (key[t] == k) l.mesh.triangles.push_back(m.triangles[t]);
    if (k == -2) {
      l.name = opaque_list;
      l.opaque = true;
    } else if (k >= 0) {
      l.name = m.materials[size_t(k)].name;
      for (int c = 0; c < 3; ++c) l.color[size_t(c)] = m.materials[size_t(k)].base_color[size_t(c)];
    } else {
      l.name = by_material ? "(no material)" : "translucent";
    }
    layers.push_back(std::move(l));
  }
  return layers;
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
    app.add_option("--out", out_,
                   "points: .csv; receiver: .exr (FLOAT channels T or R G B, N cells, O opaque cells, E Embree) "
                   "or .png (T as grey, or RGB); - = standard output (with --out-format; the report then goes to "
                   "standard error)");
    app.add_option("--out-format", out_format_, "format of --out, overriding its extension (needed for --out -)")
        ->check(CLI::IsMember({"csv", "exr", "png"}));
    app.add_option("--color", color_,
                   "grey: one slicemap, (1 − σ)^n | material: one slicemap per material, each cell a filter of the "
                   "material's base colour k passing (1 − σ) + σ·k per channel (R, G, B out)")
        ->check(CLI::IsMember({"grey", "material"}))
        ->capture_default_str();
    app.add_option("--opaque", opaque_,
                   "materials (comma-separated names) that block the light: an opaque map is looked up first, "
                   "as a shadow map whose depth bias is one cell");
    app.add_flag("--reference", reference_,
                 "also count, with Embree, the surfaces crossed by each segment from the point to the light");
  }
  int execute(Run& run) override {
    if (light_point_.empty() == light_dir_.empty())
      return fail(geom::Status(geom::Error::kInvalidArgument, "give one of --light-point or --light-dir"));
    if (points_.empty() == receiver_.empty())
      return fail(geom::Status(geom::Error::kInvalidArgument, "give one of --points FILE or --receiver ..."));
    const std::string ext = out_format_.empty() ? geom::lower_extension(out_) : out_format_;
    if (out_ == "-" && out_format_.empty())
      return fail(
          geom::Status(geom::Error::kInvalidArgument, "--out -: standard output needs --out-format csv|exr|png"));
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
    if (out_ == "-")
      if (geom::Status s = reserve_stdout_for_data_output(); !s) return fail(s);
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
    const bool colored = color_ == "material";
    auto layers = make_layers(*mesh, colored, opaque_);
    if (!layers) return fail(layers.status());
    if (colored && mesh->materials.empty())
      run.warn("no_materials", "--color material: the scene has no materials; every cell is a black filter (grey)");
    if (colored)
      for (const auto& mat : mesh->materials)
        if (!mat.base_color_texture.empty())
          run.warn("texture_ignored",
                   "material '" + mat.name + "' has a base-colour texture (" + mat.base_color_texture +
                       "): its constant base colour is the filter colour, the texture is not sampled");
    if (colored)
      for (const Layer& l : *layers)
        if (!l.opaque && l.color[0] >= 1 && l.color[1] >= 1 && l.color[2] >= 1)
          run.warn("white_filter", "layer '" + l.name +
                                       "' has a white colour: with --color material its cells attenuate nothing "
                                       "(use --color grey for (1 - sigma)^n)");
    // Query points in the light's frame (directional) once for all layers.
    std::vector<Vec3d> qpts = pts;
    if (!point_light)
      for (auto& q : qpts) q = lf.to_frame(q);
    auto& r = run.report();
    r["light"] = point_light ? nlohmann::json{{"point", L}} : nlohmann::json{{"direction", L}};
    r["sigma"] = sigma_;
    r["color"] = color_;
    r["queries"] = pts.size();
    double slicemap_ms = 0, shade_ms = 0;
    for (Layer& l : *layers) {
      const uint64_t est = vis::estimate_voxelize_bytes(grid, opt, l.mesh.num_vertices(), l.mesh.num_triangles());
      if (geom::Status s = run.check_memory(est, "transmittance slicemap"); !s) return fail(s);
      geom::Mesh light_layer;  // directional: this layer in the light's frame
      if (!point_light) {
        light_layer.positions = light_space.positions;
        light_layer.triangles = l.mesh.triangles;
      }
      vis::VoxelizeStats st;
      geom::Stopwatch clock;
      auto sm = vis::voxelize(point_light ? l.mesh : light_layer, grid, opt, &st);
      if (!sm) return fail(sm.status());
      slicemap_ms += clock.ms();
      clock = geom::Stopwatch();
      l.cells = vis::filled_cells_before(*sm, qpts);
      shade_ms += clock.ms();
      nlohmann::json lj;
      lj["name"] = l.name;
      lj["opaque"] = l.opaque;
      lj["triangles"] = l.mesh.num_triangles();
      if (!l.opaque) lj["color"] = l.color;
      report_voxelization(grid, opt, st, lj["slicemap"]);
      r["layers"].push_back(lj);
    }
    run.add_timing("slicemap", slicemap_ms);
    // Per point: the opaque test, then the product of the translucent layers' filters.
    const int nch = colored ? 3 : 1;
    auto transmit = [&](const std::vector<int>& (*counts)(const Layer&), size_t i, int c) {
      double t = 1;
      for (const Layer& l : *layers) {
        const int n = counts(l)[i];
        if (l.opaque) {
          if (n > 0) return 0.0;
          continue;
        }
        const double tau = colored ? (1 - sigma_) + sigma_ * l.color[size_t(c)] : 1 - sigma_;
        t *= std::pow(tau, n);
      }
      return t;
    };
    auto ours = [](const Layer& l) -> const std::vector<int>& { return l.cells; };
    auto theirs = [](const Layer& l) -> const std::vector<int>& { return l.embree; };
    std::vector<float> trans(pts.size() * size_t(nch));
    std::vector<int> cells(pts.size(), 0), blocked(pts.size(), 0);
    {
      geom::Stopwatch clock;
      for (size_t i = 0; i < pts.size(); ++i) {
        for (int c = 0; c < nch; ++c) trans[i * nch + size_t(c)] = float(transmit(ours, i, c));
        for (const Layer& l : *layers) (l.opaque ? blocked[i] : cells[i]) += l.cells[i];
      }
      run.add_timing("shade", shade_ms + clock.ms());
    }
    uint64_t lit = 0, shadowed = 0;
    std::array<double, 3> mean_t{0, 0, 0};
    for (size_t i = 0; i < pts.size(); ++i) {
      lit += cells[i] == 0 && blocked[i] == 0;
      shadowed += blocked[i] > 0;
      for (int c = 0; c < nch; ++c) mean_t[size_t(c)] += trans[i * nch + size_t(c)];
    }
    for (double& m : mean_t) m = pts.empty() ? 1.0 : m / double(pts.size());
    r["fully_lit"] = lit;
    r["opaque_shadowed"] = shadowed;
    if (colored) r["mean_transmittance_rgb"] = mean_t;
    r["mean_transmittance"] = colored ? (mean_t[0] + mean_t[1] + mean_t[2]) / 3 : mean_t[0];
    std::vector<int> embree(pts.size(), 0);
    if (reference_) {
      geom::Stopwatch ref_clock;
      const geom::Box3 box = geom::bounding_box(*mesh);
      const double far = 4 * geom::norm(geom::sub(box.max, box.min));
      std::vector<check::Segment> segs(pts.size());
      for (size_t i = 0; i < pts.size(); ++i) {
        segs[i].a = pts[i];
        segs[i].b =
            point_light ? L : geom::sub(pts[i], geom::scale(lf.w, far + geom::norm(geom::sub(pts[i], box.min))));
      }
      nlohmann::json per_layer = nlohmann::json::array();
      uint64_t mismatches = 0, under = 0, opaque_mismatches = 0;
      double sum_abs = 0;
      for (Layer& l : *layers) {
        auto ref = check::EmbreeReference::build_recentered(l.mesh);
        if (!ref) return fail(ref.status());
        l.embree = check::embree_crossings(*ref, segs);
        uint64_t lm = 0;
        for (size_t i = 0; i < pts.size(); ++i) {
          if (l.opaque) {
            lm += (l.cells[i] > 0) != (l.embree[i] > 0);
          } else {
            lm += l.cells[i] != l.embree[i];
            embree[i] += l.embree[i];
          }
        }
        if (l.opaque) opaque_mismatches += lm;
        per_layer.push_back({{"name", l.name}, {"opaque", l.opaque}, {"mismatches", lm}});
      }
      double max_err = 0, sum_err = 0;
      for (size_t i = 0; i < pts.size(); ++i) {
        bool differs = false;
        for (const Layer& l : *layers)
          if (!l.opaque) differs |= l.cells[i] != l.embree[i];
        mismatches += differs;
        under += cells[i] < embree[i];
        sum_abs += std::abs(cells[i] - embree[i]);
        for (int c = 0; c < nch; ++c) {
          const double e = std::fabs(trans[i * nch + size_t(c)] - transmit(theirs, i, c));
          max_err = std::max(max_err, e);
          sum_err += e;
        }
      }
      run.add_timing("reference", ref_clock.ms());
      r["reference"] = {{"method", "Embree: distinct triangles hit on the open segment from the point to the light"},
                        {"mismatches", mismatches},
                        {"mismatch_rate", pts.empty() ? 0.0 : double(mismatches) / pts.size()},
                        {"opaque_mismatches", opaque_mismatches},
                        {"fewer_cells_than_surfaces", under},
                        {"mean_abs_count_difference", pts.empty() ? 0.0 : sum_abs / pts.size()},
                        {"max_transmittance_error", max_err},
                        {"mean_transmittance_error", pts.empty() ? 0.0 : sum_err / double(pts.size() * nch)},
                        {"layers", per_layer}};
    }
    if (!out_.empty()) {
      StageTimer t(run, "write");
      geom::Status s;
      if (ext == "csv") {
        std::string csv = "x,y,z,cells";
        if (!opaque_.empty()) csv += ",opaque_cells";
        csv += colored ? ",r,g,b" : ",transmittance";
        csv += reference_ ? ",embree_surfaces\n" : "\n";
        char buf[256];
        for (size_t i = 0; i < pts.size(); ++i) {
          std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%d", pts[i][0], pts[i][1], pts[i][2], cells[i]);
          csv += buf;
          if (!opaque_.empty()) csv += "," + std::to_string(blocked[i]);
          for (int c = 0; c < nch; ++c) {
            std::snprintf(buf, sizeof buf, ",%.9g", trans[i * nch + size_t(c)]);
            csv += buf;
          }
          if (reference_) csv += "," + std::to_string(embree[i]);
          csv += "\n";
        }
        s = geom::write_file_atomic(out_, csv);
      } else if (ext == "exr") {
        vis::Image img;
        img.width = receiver_res_[0];
        img.height = receiver_res_[1];
        auto channel = [&](int c) {
          std::vector<float> v(pts.size());
          for (size_t i = 0; i < pts.size(); ++i) v[i] = trans[i * nch + size_t(c)];
          return v;
        };
        if (colored) {
          img.add_channel("R", vis::PixelType::kFloat).f = channel(0);
          img.add_channel("G", vis::PixelType::kFloat).f = channel(1);
          img.add_channel("B", vis::PixelType::kFloat).f = channel(2);
        } else {
          img.add_channel("T", vis::PixelType::kFloat).f = trans;
        }
        img.add_channel("N", vis::PixelType::kFloat).f = std::vector<float>(cells.begin(), cells.end());
        if (!opaque_.empty())
          img.add_channel("O", vis::PixelType::kFloat).f = std::vector<float>(blocked.begin(), blocked.end());
        if (reference_)
          img.add_channel("E", vis::PixelType::kFloat).f = std::vector<float>(embree.begin(), embree.end());
        s = vis::write_exr(out_, img);
      } else {
        vis::PngImage img;
        img.width = receiver_res_[0];
        img.height = receiver_res_[1];
        img.channels = nch;
        img.pixels = trans;
        s = vis::write_png(out_, img);
      }
      if (!s) return fail(s);
      run.add_output(out_, ext);
    }
    if (!run.common().json && !run.common().quiet) {
      std::printf("%s: %zu points, %llu fully lit, mean transmittance %.4f", scene_.c_str(), pts.size(),
                  (unsigned long long)lit, r["mean_transmittance"].get<double>());
      if (!opaque_.empty()) std::printf(", %llu behind opaque", (unsigned long long)shadowed);
      if (reference_)
        std::printf("; Embree: %llu mismatching counts (rate %.4f)",
                    (unsigned long long)r["reference"]["mismatches"].get<uint64_t>(),
                    r["reference"]["mismatch_rate"].get<double>());
      std::printf("\n");
    }
    return kExitOk;
  }

 private:
  std::string scene_, in_format_, points_, out_, out_format_, color_ = "grey", opaque_;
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
