// `viscell visibility MESH`: bitmask visibility sampling between a source and
// a receiver patch (thesis ch. 12): hidden-samples map (.npy / .exr), shadow
// (.exr / .png, RGB for a coloured source) and unblocked rays (.ply), per
// SPEC.md "Visibility sampling"; the §4-5 extensions (shaped and coloured
// sources, height-field receivers, swapped orientation, decorrelation).
#include "cmd_visibility.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "geom/diagnostics.h"
#include "geom/file_util.h"
#include "mesh_input.h"
#include "vis/bitmask_rays.h"
#include "vis/image_io.h"

namespace cli {
namespace {

// The receiver's heights: one FLOAT/HALF channel of exactly W × H pixels,
// pixel (x, y) (row 0 first, as image_io reads it) = texel (x, y).
geom::Status read_receiver_heights(const std::string& path, int width, int height, std::vector<double>& out) {
  auto bad = [&](const std::string& what) { return geom::Status(geom::Error::kBadInput, what, geom::FileLoc{path}); };
  if (geom::lower_extension(path) != "exr")
    return geom::Status(geom::Error::kInvalidArgument, "--receiver-height must be an .exr file", geom::FileLoc{path});
  auto img = vis::read_exr(path);
  if (!img) return img.status();
  if (img->channels.size() != 1)
    return bad("a receiver height map needs exactly one channel, it has " + std::to_string(img->channels.size()));
  const vis::ImageChannel& c = img->channels[0];
  if (c.type == vis::PixelType::kUint) return bad("receiver height channel " + c.name + " is UINT, not FLOAT/HALF");
  if (img->width != width || img->height != height)
    return bad("the receiver height map is " + std::to_string(img->width) + " x " + std::to_string(img->height) +
               " pixels; --receiver-res is " + std::to_string(width) + " x " + std::to_string(height));
  out.assign(c.f.begin(), c.f.end());
  for (size_t k = 0; k < out.size(); ++k)
    if (!std::isfinite(out[k]))
      return bad("receiver height at pixel (" + std::to_string(k % size_t(width)) + ", " +
                 std::to_string(k / size_t(width)) + ") is not finite");
  return geom::Status::ok();
}

}  // namespace

void add_visibility_options(CLI::App& app, VisibilityArgs& a, bool with_mesh, bool patches_required, bool with_rules) {
  if (with_mesh) add_mesh_input(app, "mesh", a.mesh_path, a.in_format, "occluding triangles");
  app.add_option("--source", a.source, "source parallelogram: corner X Y Z, edge U (3), edge V (3)")
      ->expected(9)
      ->required(patches_required);
  app.add_option("--receiver", a.receiver, "receiver parallelogram: corner X Y Z, edge U (3), edge V (3)")
      ->expected(9)
      ->required(patches_required);
  if (with_rules)
    app.add_option("--rules", a.rules,
                   "hough arithmetic: cpu (edge functions stepped along each row: fastest) | glsl (evaluated at "
                   "every texel, as the GLSL reference of `gpu visibility` does: its bits on an IEEE binary64 "
                   "driver) | llvmpipe (= glsl, measured on Mesa's llvmpipe); exact: no effect")
        ->check(CLI::IsMember({"cpu", "glsl", "llvmpipe"}))
        ->capture_default_str();
  app.add_option("--receiver-res", a.receiver_res, "map W H (over the receiver; with --swap over the source)")
      ->expected(2)
      ->capture_default_str();
  app.add_option("--samples", a.samples, "source samples N (grid, jitter: a square)")->capture_default_str();
  app.add_option("--pattern", a.pattern, "grid | jitter | poisson | FILE (one \"u v\" per line)")
      ->capture_default_str();
  app.add_option("--method", a.method, "exact (exact predicates) | hough (texture of bitmasks)")
      ->check(CLI::IsMember(geom::enum_names(vis::kBitmaskMethodNames)))
      ->capture_default_str();
  app.add_option("--hough-res", a.hough_res,
                 "hough table resolution T R (θ, r), each in [4, 8192], or auto: T = R = the power of two at or "
                 "above 1.4 / --hough-error, from the measured mismatch rate ~ k/T, k <= 1.4 (docs/ACCURACY.md)")
      ->expected(1, 2)
      ->capture_default_str();
  app.add_option("--hough-error", a.hough_error,
                 "with --hough-res auto: the mismatch rate with the exact method to aim at, in (0, 0.1]")
      ->check(CLI::Range(1e-6, 0.1))
      ->capture_default_str();
  std::vector<std::string> bounds = geom::enum_names(vis::kRegionBoundNames);
  bounds.push_back("auto");
  app.add_option("--bound", a.bound,
                 "influence region: aabb (the thesis) | hull | hull-one-sided (the hull from the source behind the "
                 "triangle only; needs back-face culling) | auto (hull-one-sided with culling, else hull)")
      ->check(CLI::IsMember(bounds))
      ->capture_default_str();
  app.add_flag("--no-shaft-culling", a.no_shaft_culling, "rasterize triangles outside the shaft too");
  app.add_option("--backface-culling", a.backface_culling,
                 "skip triangles front-facing for the whole source: on (refused for casters that are not closed "
                 "and outward) | off | auto (on where it cannot change a bit: closed, consistently outward casters "
                 "whose bounding box neither patch meets)")
      ->check(CLI::IsMember({"on", "off", "auto"}))
      ->capture_default_str();
  app.add_flag("--no-early-out", a.no_early_out, "evaluate texels whose mask is already full");
  CLI::Option* mask = app.add_option(
      "--source-mask", a.source_mask,
      "source of any shape (.png | .exr over the source's (u, v) square): keep the samples whose pixel is > 0 "
      "(png: any channel; exr: channel Y, V, A or the only one). Pixel column px covers u in [px/w, (px+1)/w), "
      "row py covers v in [py/h, (py+1)/h): row 0 is v = 0, as in the output maps");
  CLI::Option* texture = app.add_option(
      "--source-texture", a.source_texture,
      "coloured source (.png | .exr, laid out as --source-mask): each sample takes its pixel's colour (png: RGB "
      "or grey, alpha ignored; exr: R G B, or Y / V / the only channel as grey); samples are grouped per colour "
      "and --out-shadow becomes RGB");
  CLI::Option* height = app.add_option(
      "--receiver-height", a.receiver_height,
      "height-field receiver (.exr, one FLOAT/HALF channel of exactly W x H, pixel (x, y) = texel (x, y)): texel "
      "centres lifted along the receiver's unit normal unit(U x V)");
  app.add_flag("--swap", a.swap,
               "the opposite orientation (thesis §3.6): the N samples on the receiver, the W x H texels on the "
               "source; output maps are over the source")
      ->excludes(mask)
      ->excludes(texture)
      ->excludes(height);
  app.add_flag("--decorrelate", a.decorrelate,
               "per-texel decorrelation (thesis §3.6.2): each texel sees the sample pattern translated by up to "
               "half a grid cell (0.5/sqrt(N), N counted before --source-mask) per axis, hashed from --seed and "
               "the texel");
}

namespace {

int auto_hough_res(double error) {
  // The measured curve (docs/visibility_error_vs_time.csv: spot, pine, office, T = 64..1024): the
  // mismatch rate halves as T doubles, rate ~ k/T with k in [0.17, 1.34], nearly independent of the samples.
  int t = 64;
  while (t < 8192 && 1.4 / t > error) t *= 2;
  return t;
}

geom::Status resolve_hough_res(const VisibilityArgs& a, vis::VisibilityOptions& o) {
  if (a.hough_res.size() == 1 && a.hough_res[0] == "auto") {
    o.hough_theta = o.hough_r = auto_hough_res(a.hough_error);
    return geom::Status::ok();
  }
  if (a.hough_res.size() != 2)
    return geom::Status(geom::Error::kInvalidArgument, "takes T R (two integers in [4, 8192]) or auto");
  int v[2];
  for (int k = 0; k < 2; ++k) {
    size_t used = 0;
    try {
      v[k] = std::stoi(a.hough_res[size_t(k)], &used);
    } catch (...) {
      used = 0;
    }
    if (used == 0 || used != a.hough_res[size_t(k)].size() || v[k] < 4 || v[k] > 8192)
      return geom::Status(geom::Error::kInvalidArgument,
                          "'" + a.hough_res[size_t(k)] + "' is not an integer in [4, 8192] (or use auto)");
  }
  o.hough_theta = v[0];
  o.hough_r = v[1];
  return geom::Status::ok();
}

}  // namespace

geom::Status resolve_visibility_args(const VisibilityArgs& a, uint64_t seed, VisibilityProblem& p) {
  auto patch = [](const std::vector<double>& v) {
    return vis::Patch{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}, {v[6], v[7], v[8]}};
  };
  p.swapped = a.swap;
  p.sample_patch = patch(a.swap ? a.receiver : a.source);
  p.texel_patch = patch(a.swap ? a.source : a.receiver);
  p.width = a.receiver_res[0];
  p.height = a.receiver_res[1];
  if (auto pat = vis::parse_sample_pattern(a.pattern)) {
    auto s = vis::make_source_samples(*pat, a.samples, seed);
    if (!s) return for_flag("--samples", s.status());
    p.samples = std::move(*s);
  } else {
    auto s = vis::read_source_samples(a.pattern);
    if (!s) return s.status();
    p.samples = std::move(*s);
  }
  p.pattern_samples = p.samples.size();
  if (!a.source_mask.empty()) {
    auto mask = vis::read_source_mask(a.source_mask);
    if (!mask) return mask.status();
    auto kept = vis::samples_inside_mask(p.samples, *mask);
    if (!kept) return kept.status();
    p.samples = std::move(*kept);
  }
  if (!a.source_texture.empty()) {
    auto texture = vis::read_source_texture(a.source_texture);
    if (!texture) return texture.status();
    p.colors = vis::group_samples_by_color(p.samples, *texture);
  }
  if (!a.receiver_height.empty()) {
    if (p.width < 1 || p.height < 1)
      return geom::Status(geom::Error::kInvalidArgument, "--receiver-res must be positive");
    if (geom::Status s = read_receiver_heights(a.receiver_height, p.width, p.height, p.heights); !s) return s;
    p.options.receiver_heights = p.heights;
  }
  auto method = vis::parse_bitmask_method(a.method);
  if (!method) return for_flag("--method", method.status());
  p.options.method = *method;
  if (a.bound != "auto") {  // auto is decided with the casters (resolve_visibility_auto)
    auto bound = vis::parse_region_bound(a.bound);
    if (!bound) return for_flag("--bound", bound.status());
    p.options.bound = *bound;
  }
  if (geom::Status s = resolve_hough_res(a, p.options); !s) return for_flag("--hough-res", s);
  p.options.stepped_rows = a.rules == "cpu";
  p.options.shaft_culling = !a.no_shaft_culling;
  p.options.backface_culling = a.backface_culling == "on";
  p.options.early_out = !a.no_early_out;
  p.options.decorrelate = a.decorrelate;
  p.options.decorrelation_seed = seed;
  // Offsets follow the density of the pattern before the mask dropped samples.
  p.options.decorrelation_range = 0.5 / std::sqrt(double(p.pattern_samples));
  return geom::Status::ok();
}

geom::Status refuse_unsafe_culling(const std::string& choice, const geom::MeshDiagnostics& d, std::string& unsafe) {
  unsafe = culling_unsafe_reason(d);
  if (choice == "on" && !unsafe.empty())
    return geom::Status(geom::Error::kInvalidArgument,
                        "--backface-culling on would give wrong bits: " + unsafe + " (use auto or off)");
  return geom::Status::ok();
}

std::string culling_unsafe_reason(const geom::MeshDiagnostics& d) {
  if (d.triangles == 0) return "no casters";
  if (!d.closed)
    return "the casters are not closed (" + std::to_string(d.boundary_edges) + " boundary, " +
           std::to_string(d.non_manifold_edges) + " non-manifold edges)";
  if (!d.consistently_oriented)
    return "the casters are not consistently oriented (" + std::to_string(d.inconsistent_edges) + " edges)";
  if (d.inward_components > 0)
    return std::to_string(d.inward_components) + " component(s) of the casters are oriented inward";
  return "";
}

namespace {

// The box of the patch's points at (u, v) in [u0, u1] x [v0, v1], widened by
// `widen` world units on every side (receiver heights).
geom::Box3 patch_box(const vis::Patch& patch, double u0, double u1, double v0, double v1, double widen) {
  geom::Box3 b;
  for (int a = 0; a < 3; ++a) {
    const double c[4] = {
        patch.corner[a] + u0 * patch.u[a] + v0 * patch.v[a], patch.corner[a] + u1 * patch.u[a] + v0 * patch.v[a],
        patch.corner[a] + u0 * patch.u[a] + v1 * patch.v[a], patch.corner[a] + u1 * patch.u[a] + v1 * patch.v[a]};
    const double pad = widen + 1e-9 * (std::fabs(c[0]) + std::fabs(c[3]) + 1.0);  // rounding of at()
    b.min[a] = *std::min_element(c, c + 4) - pad;
    b.max[a] = *std::max_element(c, c + 4) + pad;
  }
  return b;
}

bool boxes_meet(const geom::Box3& a, const geom::Box3& b) {
  for (int k = 0; k < 3; ++k)
    if (a.max[k] < b.min[k] || b.max[k] < a.min[k]) return false;
  return true;
}

}  // namespace

geom::Status resolve_visibility_auto(const geom::Mesh& mesh, const VisibilityArgs& a, VisibilityProblem& p, Run& run,
                                     nlohmann::json& auto_report) {
  const geom::MeshDiagnostics d = geom::diagnose(mesh);
  std::string unsafe;
  VISCELL_RETURN_IF_ERROR(refuse_unsafe_culling(a.backface_culling, d, unsafe));
  // A pair end inside or on the casters' solid could lose its only blocker to culling.
  // The samples' (u, v) range (a pattern file or decorrelation may leave [0, 1]), the texels' heights.
  const vis::PairPoints points = p.pair_points();
  const double h = points.max_offset();
  double u0 = 0, u1 = 1, v0 = 0, v1 = 1;
  for (const auto& sm : p.samples)
    u0 = std::min(u0, sm[0]), u1 = std::max(u1, sm[0]), v0 = std::min(v0, sm[1]), v1 = std::max(v1, sm[1]);
  const double lift =
      p.heights.empty() ? 0.0 : std::max(std::fabs(points.min_height()), std::fabs(points.max_height()));
  std::string meets;
  if (boxes_meet(patch_box(p.sample_patch, u0 - h, u1 + h, v0 - h, v1 + h, 0.0), d.bbox))
    meets = p.swapped ? "the receiver patch" : "the source patch";
  else if (boxes_meet(patch_box(p.texel_patch, 0, 1, 0, 1, lift), d.bbox))
    meets = p.swapped ? "the source patch" : "the receiver patch";
  if (a.backface_culling == "auto") {
    std::string reason = !unsafe.empty()  ? unsafe
                         : !meets.empty() ? meets + " meets the casters' bounding box"
                                          : "closed, consistently outward casters apart from both patches";
    p.options.backface_culling = unsafe.empty() && meets.empty();
    auto_report["backface_culling"] = {{"chosen", p.options.backface_culling}, {"reason", reason}};
  } else if (a.backface_culling == "on" && !meets.empty()) {
    run.warn("backface_culling_patch_meets_casters",
             meets +
                 " meets the casters' bounding box: a pair ending inside or on the solid may lose its blocker "
                 "to back-face culling (auto would not cull here)");
  }
  if (a.hough_res.size() == 1 && a.hough_res[0] == "auto")
    auto_report["hough_res"] = {
        {"chosen", {p.options.hough_theta, p.options.hough_r}},
        {"reason", "the power of two at or above 1.4 / " + std::to_string(a.hough_error) +
                       " (--hough-error): the measured mismatch rate is about k/T with k <= 1.4"}};
  if (a.bound == "auto") {
    p.options.bound = p.options.backface_culling ? vis::RegionBound::kHullOneSided : vis::RegionBound::kHull;
    auto_report["bound"] = {{"chosen", vis::to_string(p.options.bound)},
                            {"reason", p.options.backface_culling ? "back-face culling is on"
                                                                  : "no back-face culling: the two-sided hull"}};
  }
  return geom::Status::ok();
}

nlohmann::json visibility_stats_json(const vis::VisibilityStats& s) {
  return {{"triangles", s.triangles},
          {"culled", {{"degenerate", s.culled_degenerate}, {"shaft", s.culled_shaft}, {"backface", s.culled_backface}}},
          {"unbounded_regions", s.unbounded_regions},
          {"processed_triangles", s.processed_triangles},
          {"region_texels", s.region_texels},
          {"early_out_fragments", s.early_out_fragments},
          {"fragments", s.fragments},
          {"exact_fallbacks", s.exact_fallbacks},
          {"backprojection_misses", s.backprojection_misses},
          {"slab_fragments", s.slab_fragments},
          {"hidden_bits", s.hidden_bits}};
}

void report_visibility_problem(const VisibilityArgs& a, const VisibilityProblem& p, nlohmann::json& r) {
  r["orientation"] = p.swapped ? "samples_on_receiver" : "samples_on_source";
  r["num_samples"] = p.samples.size();
  r["words_per_texel"] = (p.samples.size() + 63) / 64;
  nlohmann::json ss = nlohmann::json::array();
  for (const auto& s : p.samples) ss.push_back({s[0], s[1]});
  r["source_samples"] = ss;
  r["receiver_res"] = {p.width, p.height};
  if (!a.source_mask.empty())
    r["source_mask"] = {{"file", a.source_mask}, {"pattern_samples", p.pattern_samples}, {"kept", p.samples.size()}};
  if (p.colors) {
    nlohmann::json groups = nlohmann::json::array();
    for (const vis::ColorGroup& g : p.colors->groups)
      groups.push_back({{"color", {g.color[0], g.color[1], g.color[2]}}, {"samples", g.count}});
    r["color_groups"] = groups;
  }
  const vis::PairPoints points = p.pair_points();
  if (p.options.decorrelate)
    r["decorrelation"] = {{"seed", p.options.decorrelation_seed}, {"max_offset", points.max_offset()}};
  if (!p.heights.empty())
    r["receiver_height"] = {
        {"file", a.receiver_height},
        {"min", points.min_height()},
        {"max", points.max_height()},
        {"normal", {points.receiver_normal()[0], points.receiver_normal()[1], points.receiver_normal()[2]}}};
}

std::string visibility_output_format(const VisibilityArgs& a, const std::string& path) {
  return path == "-" ? a.out_format : geom::lower_extension(path);
}

void add_visibility_out_format_option(CLI::App& app, VisibilityArgs& a) {
  app.add_option("--out-format", a.out_format,
                 "format of the map output given as - (standard output): npy or exr for --out-hidden, exr or png "
                 "for --out-shadow; --out-rays - is ply")
      ->check(CLI::IsMember({"npy", "exr", "png"}));
}

geom::Status check_visibility_outputs(const VisibilityArgs& a, const std::string& hidden, const std::string& shadow,
                                      const std::string& rays) {
  const std::string* outputs[3] = {&hidden, &shadow, &rays};
  const char* flags[3] = {"--out-hidden", "--out-shadow", "--out-rays"};
  int to_stdout = 0;
  for (int k = 0; k < 3; ++k) {
    const std::string& o = *outputs[k];
    if (o.empty()) continue;
    if (o == "-") ++to_stdout;
    if (o == "-" && k < 2 && a.out_format.empty())
      return geom::Status(
          geom::Error::kInvalidArgument,
          std::string(flags[k]) + " -: standard output needs --out-format " + (k == 0 ? "npy|exr" : "exr|png"));
    const std::string ext = k == 2 && o == "-" ? "ply" : visibility_output_format(a, o);
    const bool ok = k == 0 ? (ext == "npy" || ext == "exr") : k == 1 ? (ext == "exr" || ext == "png") : ext == "ply";
    if (!ok)
      return geom::Status(geom::Error::kInvalidArgument,
                          std::string(flags[k]) + " '" + o + "': unsupported output format '" + ext + "'");
    for (const std::string& in : {a.mesh_path, a.source_mask, a.source_texture, a.receiver_height, a.pattern})
      if (!in.empty() && in != "-" && o != "-" && same_file(in, o))
        return geom::Status(geom::Error::kInvalidArgument, "refusing to overwrite the input '" + o + "'");
  }
  if (to_stdout > 1)
    return geom::Status(geom::Error::kInvalidArgument, "only one output can go to standard output (-)");
  if (!a.out_format.empty() && hidden != "-" && shadow != "-")
    return geom::Status(geom::Error::kInvalidArgument,
                        "--out-format is the format of the map given as - (a file's format is its extension)");
  if (to_stdout == 1) VISCELL_RETURN_IF_ERROR(reserve_stdout_for_data_output());
  return geom::Status::ok();
}

namespace {

geom::Status write_hidden_map(const std::string& path, const std::string& format, const vis::HiddenMap& map) {
  if (format == "npy") {
    const uint64_t shape[3] = {uint64_t(map.height), uint64_t(map.width), uint64_t(map.words)};
    return vis::write_npy<uint64_t>(path, shape, map.bits);
  }
  return vis::write_slicemap_exr(path, map.width, map.height, map.words, map.bits.data());
}

geom::Status write_shadow_image(const std::string& path, const std::string& format, const VisibilityProblem& p,
                                const vis::HiddenMap& map) {
  const bool rgb = p.colors.has_value();
  std::vector<float> v = rgb ? vis::colored_shadow(map, *p.colors) : vis::shadow_from_hidden(map);
  if (format == "png") {
    vis::PngImage img;
    img.width = p.width, img.height = p.height, img.channels = rgb ? 3 : 1, img.pixels = std::move(v);
    return vis::write_png(path, img);
  }
  vis::Image img;
  img.width = p.width, img.height = p.height;
  if (!rgb) {
    img.add_channel("V", vis::PixelType::kFloat).f = std::move(v);
  } else {
    const size_t n = size_t(p.width) * size_t(p.height);
    for (int k = 0; k < 3; ++k) {
      std::vector<float> c(n);
      for (size_t t = 0; t < n; ++t) c[t] = v[t * 3 + size_t(k)];
      img.add_channel(std::string(1, "RGB"[k]), vis::PixelType::kFloat).f = std::move(c);
    }
  }
  return vis::write_exr(path, img);
}

}  // namespace

geom::Status write_visibility_outputs(Run& run, const VisibilityArgs& a, const std::string& hidden,
                                      const std::string& shadow, const VisibilityProblem& p,
                                      const vis::HiddenMap& map) {
  if (!hidden.empty()) {
    StageTimer t(run, "write");
    const std::string format = visibility_output_format(a, hidden);
    VISCELL_RETURN_IF_ERROR(write_hidden_map(hidden, format, map));
    run.add_output(hidden, format);
  }
  if (!shadow.empty()) {
    StageTimer t(run, "write");
    const std::string format = visibility_output_format(a, shadow);
    VISCELL_RETURN_IF_ERROR(write_shadow_image(shadow, format, p, map));
    run.add_output(shadow, format);
  }
  return geom::Status::ok();
}

namespace {

class VisibilityCommand : public Command {
 public:
  const char* name() const override { return "visibility"; }
  const char* summary() const override { return "bitmask visibility sampling between a source and a receiver patch"; }
  void add_options(CLI::App& app) override {
    add_visibility_options(app, args_);
    app.add_option("--out-hidden", out_hidden_,
                   "hidden samples: .npy (uint64 H×W×ceil(N/64)) or .exr (UINT); - = standard output (with "
                   "--out-format; the report then goes to standard error)");
    app.add_option("--out-shadow", out_shadow_,
                   "fraction of visible samples: .exr (FLOAT V) or .png (grey); with --source-texture the coloured "
                   "shadow sum_c colour_c * visible_c / N: .exr (FLOAT R G B) or .png (RGB); - = standard output");
    add_visibility_out_format_option(app, args_);
    CLI::Option* rays = app.add_option(
        "--out-rays", out_rays_,
        "unblocked (visible) rays as line segments: .ply (ascii; vertex 2k the sample's end, 2k+1 the texel's end; "
        "edge k with texel_x texel_y sample), for visibility editing (thesis §5)");
    app.add_option("--max-rays", max_rays_,
                   "at most K rays in --out-rays: an even stride over the (texel row-major, sample) order")
        ->check(CLI::Range(uint64_t(1), uint64_t(1) << 30))
        ->needs(rays)
        ->capture_default_str();
  }
  int execute(Run& run) override {
    if (geom::Status s = check_visibility_outputs(args_, out_hidden_, out_shadow_, out_rays_); !s) return fail(s);
    VisibilityProblem p;
    if (geom::Status s = resolve_visibility_args(args_, run.common().seed, p); !s) return fail(s);
    const uint64_t texels = uint64_t(p.width) * uint64_t(p.height);
    // The library's own memory, then the outputs' buffers.
    const uint64_t est = vis::estimate_visibility_bytes(p.width, p.height, p.samples.size(), p.options) +
                         (p.colors ? texels * 12 : 0) +
                         (out_rays_.empty() ? 0 : texels * 4 + std::min(max_rays_, texels * p.samples.size()) * 200);
    if (geom::Status s = run.check_memory(est, "visibility"); !s) return fail(s);
    auto mesh = read_input_mesh(run, args_.mesh_path, args_.in_format, /*allow_empty=*/true);
    if (!mesh) return fail(mesh.status());
    nlohmann::json chosen = nlohmann::json::object();
    if (geom::Status s = resolve_visibility_auto(*mesh, args_, p, run, chosen); !s) return fail(s);
    vis::VisibilityStats st;
    p.options.progress = run.progress_sink();
    auto map = [&] {
      StageTimer t(run, "visibility");
      return vis::compute_hidden_samples(*mesh, p.sample_patch, p.samples, p.texel_patch, p.width, p.height, p.options,
                                         &st);
    }();
    if (!map) return fail(map.status());
    if (geom::Status s = write_visibility_outputs(run, args_, out_hidden_, out_shadow_, p, *map); !s) return fail(s);
    auto& r = run.report();
    if (!out_rays_.empty()) {
      StageTimer t(run, "rays");
      const vis::UnblockedRays rays = vis::select_unblocked_rays(*map, p.pair_points(), max_rays_);
      if (geom::Status s = vis::write_rays_ply(out_rays_, rays.rays); !s) return fail(s);
      run.add_output(out_rays_, "ply");
      r["unblocked_rays"] = rays.total;
      r["rays_written"] = rays.rays.size();
    }
    r["method"] = args_.method;
    r["rules"] = args_.rules;
    r["auto"] = chosen;
    r["backface_culling"] = p.options.backface_culling;
    r["bound"] = vis::to_string(p.options.bound);
    report_visibility_problem(args_, p, r);
    r["stats"] = visibility_stats_json(st);
    const double total = double(texels) * double(p.samples.size());
    r["hidden_fraction"] = double(st.hidden_bits) / total;
    if (!run.common().json && !run.common().quiet)
      std::printf("%d x %d texels x %zu samples: %.4f hidden, %llu fragments, %llu triangles processed\n", p.width,
                  p.height, p.samples.size(), double(st.hidden_bits) / total, (unsigned long long)st.fragments,
                  (unsigned long long)st.processed_triangles);
    return kExitOk;
  }

 private:
  VisibilityArgs args_;
  std::string out_hidden_, out_shadow_, out_rays_;
  uint64_t max_rays_ = 100000;
};

}  // namespace

std::unique_ptr<Command> make_visibility_command() { return std::make_unique<VisibilityCommand>(); }

}  // namespace cli
