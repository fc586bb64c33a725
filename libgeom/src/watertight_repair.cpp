// repair_watertight: diagnose, run the repair steps in order (each optional,
// each reported), carry the attributes over, verify, fall back if asked and
// measure the change.
// Based on: thesis ch. 7 §3.4 ("Watertightness": one in/out classification
// per region of space) — the repair is the preprocess that section calls for.
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "geom/stopwatch.h"
#include "geom/vec.h"
#include "internal/repair_bridge.h"
#include "internal/watertight_steps.h"

namespace geom {
namespace {

using detail::RepairState;

Status check_request(const Mesh& mesh, const RepairOptions& o) {
  if (mesh.triangles.empty()) return Status(Error::kBadInput, "the mesh is empty: nothing to repair");
  VISCELL_RETURN_IF_ERROR(detail::check_input(mesh));
  if (o.resolution < 4 || o.resolution > 512)
    return Status(Error::kInvalidArgument,
                  "fallback voxel resolution must be in [4, 512], got " + std::to_string(o.resolution));
  if (!(o.shell_thickness_relative >= 0) || !(o.sheet_fraction >= 0 && o.sheet_fraction <= 1) ||
      o.shell_max_halvings < 0 || o.shell_max_halvings > 60)
    return Status(Error::kInvalidArgument,
                  "shell thickness must be >= 0 (0: auto), sheet fraction in [0, 1], halvings in [0, 60]");
  if (!(o.merge_tolerance >= 0) || !(o.alpha_relative >= 0) || !(o.offset_relative > 0) || !(o.max_deviation >= 0))
    return Status(Error::kInvalidArgument,
                  "merge tolerance, alpha and max deviation must be >= 0 (alpha 0: auto), offset > 0");
  return Status::ok();
}

Status diagnose_input(const Mesh& mesh, const RepairOptions& o, RepairResult& res) {
  const Stopwatch clock;
  CheckOptions co;
  co.voxel_resolution = o.verify.voxel_resolution;
  auto before = check_watertight(mesh, co);
  if (!before) return before.status();
  res.before = std::move(*before);
  res.volume_before = res.before.diag.volume;
  res.diagnose_ms = clock.ms();
  return Status::ok();
}

// Runs `body` as the step `name` when `enabled`, else records it as skipped;
// either way the step is timed and reported.
Status run_step(RepairState& st, RepairResult& res, const char* name, bool enabled, detail::StepFn body) {
  RepairStep s;
  s.name = name;
  const Stopwatch clock;
  if (st.cancelled()) return Status(Error::kCancelled, "repair cancelled");
  if (st.o.progress) st.o.progress->report(double(res.steps.size()) / 10, s.name);
  if (enabled) {
    VISCELL_RETURN_IF_ERROR(body(st, s));
  } else {
    s.detail = st.needed ? "skipped: off, or nothing to do" : "not needed: the input passed every check";
  }
  st.any_change |= s.changed;
  s.ms = clock.ms();
  s.vertices_after = st.w.pts.size();
  s.triangles_after = st.w.tris.size();
  res.steps.push_back(std::move(s));
  return Status::ok();
}

// The input itself when no step changed it (bit for bit), else the repaired
// mesh with the input's attributes.
void take_output(RepairState& st, RepairResult& res) {
  if (!st.any_change) {
    res.mesh = st.input;
    res.unchanged = true;
  } else {
    detail::compact(st.w);
    res.mesh = detail::build_output(st.input, st.w, st.rep);
  }
}

// `more_to_try`: a fallback follows if this output fails, so the checks
// stop at the first failure (the next output is verified in full).
Status verify_output(const RepairOptions& o, RepairResult& res, bool more_to_try) {
  const Stopwatch clock;
  auto ver = detail::verify_watertight(res.mesh, o.verify, more_to_try);
  if (!ver) return ver.status();
  res.verify = *ver;
  res.verify_ms = clock.ms();
  res.verify_total_ms += res.verify_ms;
  return Status::ok();
}

// Replaces the output by the surface of fallback `method` applied to
// `local` (the local steps' output) and verifies that instead.
Status fall_back(const RepairState& st, RepairFallback method, const Mesh& local, bool more_to_try, RepairResult& res) {
  const RepairOptions& o = st.o;
  if (st.cancelled()) return Status(Error::kCancelled, "repair cancelled");
  const Stopwatch clock;
  RepairStep s;
  s.name = std::string("fallback_") + to_string(method);
  Mesh surface;
  VISCELL_RETURN_IF_ERROR(detail::run_fallback(st, method, local, s, &surface));
  res.mesh = std::move(surface);
  res.unchanged = false;
  res.fallback_used = to_string(method);
  s.ms = clock.ms();
  s.vertices_after = res.mesh.positions.size();
  s.triangles_after = res.mesh.triangles.size();
  res.steps.push_back(std::move(s));
  if (res.mesh.triangles.empty()) {
    res.verify = VerifyReport{};
    return Status::ok();
  }
  return verify_output(o, res, more_to_try);
}

// Volume of the output and its Hausdorff distance to the input.
void measure_change(const Mesh& mesh, const RepairOptions& o, RepairResult& res) {
  if (res.mesh.triangles.empty()) return;
  const MeshDiagnostics da = diagnose(res.mesh);
  res.volume_after = da.volume;
  if (!o.hausdorff) return;
  if (res.unchanged) {
    res.hausdorff_in_to_out = res.hausdorff_out_to_in = 0.0;
    return;
  }
  // The triangles both meshes have are at distance 0 from the other: not queried.
  const std::vector<char> in_out = detail::triangles_found_in(mesh, res.mesh);
  const std::vector<char> out_in = detail::triangles_found_in(res.mesh, mesh);
  auto a = detail::hausdorff_one_sided(detail::to_soup(mesh), detail::to_soup(res.mesh), o.hausdorff_samples, &in_out);
  auto b = detail::hausdorff_one_sided(detail::to_soup(res.mesh), detail::to_soup(mesh), o.hausdorff_samples, &out_in);
  if (a) res.hausdorff_in_to_out = *a;
  if (b) res.hausdorff_out_to_in = *b;
  if (o.max_deviation > 0 && a && b) {
    const Box3 box = bounding_box(mesh);
    res.within_deviation = std::max(*a, *b) <= o.max_deviation * dist(box.min, box.max);
  }
}

// Every measure of the change, timed: Hausdorff, volume, input area kept
// and the sites.
Status measure(const Mesh& mesh, const RepairOptions& o, RepairResult& res) {
  const Stopwatch clock;
  measure_change(mesh, o, res);
  res.input_area_kept = res.unchanged ? 1.0 : detail::input_area_kept(mesh, res.mesh);
  VISCELL_RETURN_IF_ERROR(detail::report_sites(mesh, o, res));
  res.measure_ms = clock.ms();
  return Status::ok();
}

// The fallbacks to try in order: auto is the arrangement (it keeps the
// input's triangles), then the alpha wrap (it always closes).
std::vector<RepairFallback> fallback_chain(RepairFallback f) {
  if (f == RepairFallback::kOff) return {};
  if (f == RepairFallback::kAuto) return {RepairFallback::kArrangement, RepairFallback::kAlphaWrap};
  return {f};
}

// Runs the chain until one output verifies. A fallback that fails inside a
// bridged library (kInternal), runs out of time (kResourceLimit) or finds
// the input outside what it can do (kCheckFailed) in an automatic chain
// hands over to the next.
Status run_fallbacks(const RepairState& st, RepairResult& res) {
  const std::vector<RepairFallback> chain = fallback_chain(st.o.fallback);
  if (chain.empty() || res.verify.passed()) return Status::ok();
  const Mesh local = res.mesh;
  const bool automatic = chain.size() > 1;
  for (size_t i = 0; i < chain.size(); ++i) {
    const std::string name = to_string(chain[i]);
    Status r = fall_back(st, chain[i], local, automatic && i + 1 < chain.size(), res);
    const bool next =
        r.error() == Error::kInternal || r.error() == Error::kResourceLimit || r.error() == Error::kCheckFailed;
    if (!r && !(automatic && next && i + 1 < chain.size())) return r;
    if (!r) {
      res.fallback_attempts.push_back(name + ": " + r.to_string());
      RepairStep s;
      s.name = "fallback_" + name;
      s.applied = true;
      s.detail = "failed: " + r.to_string();
      res.steps.push_back(std::move(s));
      continue;
    }
    if (res.verify.passed()) {
      res.fallback_attempts.push_back(name + ": verified");
      return Status::ok();
    }
    std::string why;
    for (const std::string& f : res.verify.failures()) why += (why.empty() ? "" : ", ") + f;
    res.fallback_attempts.push_back(name + ": failed " + why);
  }
  return Status::ok();
}

}  // namespace

Result<RepairResult> repair_watertight(const Mesh& mesh, const RepairOptions& o) {
  using namespace detail;
  // The diagnosis, the local steps, the fallbacks and the verifications test the same surface for
  // self-intersections up to four times (the arrangement's second pass is a nested repair): each
  // surface is tested once, the repeats answered from memory.
  const SelfIntersectionMemo memo;
  VISCELL_RETURN_IF_ERROR(check_request(mesh, o));
  RepairResult res;
  VISCELL_RETURN_IF_ERROR(diagnose_input(mesh, o, res));
  RepairState st(mesh, o, /*needed=*/!res.before.watertight());
  const bool needed = st.needed;

  VISCELL_RETURN_IF_ERROR(run_step(st, res, "merge_vertices", needed && o.merge_vertices, merge_vertices));
  st.tri_of = index_triangles(mesh, st.rep);
  VISCELL_RETURN_IF_ERROR(run_step(st, res, "remove_degenerate", needed && o.remove_degenerate, remove_degenerate));
  if (st.w.tris.empty()) return Status(Error::kBadInput, "every triangle of the mesh is degenerate");
  VISCELL_RETURN_IF_ERROR(run_step(st, res, "repair_and_orient_soup", needed && o.soup_repair, repair_and_orient_soup));
  // The halfedge steps below need a polygon mesh; decided once, here.
  st.is_mesh = is_polygon_mesh(st.w.tris);
  const bool open = st.diagnose_work().boundary_edges > 0;
  VISCELL_RETURN_IF_ERROR(
      run_step(st, res, "stitch_borders", needed && o.stitch && st.is_mesh && open, stitch_borders));
  VISCELL_RETURN_IF_ERROR(
      run_step(st, res, "split_non_manifold_vertices",
               needed && o.split_non_manifold && st.is_mesh && st.diagnose_work().non_manifold_vertices > 0,
               split_non_manifold));
  st.os.policy = to_string(o.open_surfaces);
  st.os.reason = needed ? "no boundary edge left after stitching" : "the input passed every check";
  VISCELL_RETURN_IF_ERROR(
      run_step(st, res, "open_surfaces", needed && st.diagnose_work().boundary_edges > 0, open_surfaces));
  res.open_surfaces = st.os;
  if (st.os.refused) {
    // Policy refuse: nothing closes the surface; the result fails its
    // verification (not closed) and no fallback runs.
    take_output(st, res);
    VISCELL_RETURN_IF_ERROR(verify_output(o, res, /*more_to_try=*/false));
    VISCELL_RETURN_IF_ERROR(measure(mesh, o, res));
    return res;
  }
  const MeshDiagnostics d = st.diagnose_work();
  VISCELL_RETURN_IF_ERROR(run_step(
      st, res, "fill_holes",
      needed && o.fill_holes_max_edges > 0 && st.is_mesh && d.boundary_edges > 0 && d.non_manifold_vertices == 0,
      fill_holes));
  VISCELL_RETURN_IF_ERROR(count_self_intersections(st));
  VISCELL_RETURN_IF_ERROR(run_step(st, res, "remove_self_intersections",
                                   needed && o.remove_self_intersections && st.si > 0 && st.is_mesh,
                                   remove_self_intersections));
  const bool closed = st.diagnose_work().closed;
  VISCELL_RETURN_IF_ERROR(
      run_step(st, res, "orient_outward", needed && o.orient && st.is_mesh && closed, orient_outward));

  take_output(st, res);
  VISCELL_RETURN_IF_ERROR(verify_output(o, res, /*more_to_try=*/!fallback_chain(o.fallback).empty()));
  VISCELL_RETURN_IF_ERROR(run_fallbacks(st, res));
  VISCELL_RETURN_IF_ERROR(measure(mesh, o, res));
  return res;
}

}  // namespace geom
