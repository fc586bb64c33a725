// bench/repair: geom::repair_watertight over the real broken meshes of
// ../shared/data (docs/BENCHMARKS.md, "Repair"). For each mesh: the defects
// found, the pipeline with --fallback off, then (when that fails) the
// fallback chosen on the command line (default auto: the arrangement, then
// the alpha wrap); success = every check of verify_watertight passes and
// the output is within the default --max-deviation of the input. Prints a
// markdown table and a summary. "area kept": RepairResult::input_area_kept
// (input triangles whose three corner positions are an output triangle's,
// by area). Stage times: the input's diagnosis, the local steps, the
// fallbacks (with their own inner checks), every verification, and the
// measures (Hausdorff, area kept, sites).
//
// Usage: repair_bench [--fallback auto|arrangement|alpha-wrap|vote|winding|off] [--resolution N]
//                     [--open-surfaces auto|shell|fill|refuse] [--no-tetgen] [--details] [--out DIR] [MESH...]
//                     (paths relative to shared/data; --details: every step's detail on stderr;
//                     --out: each output written to DIR as OFF, for comparing runs with cmp)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "geom/io.h"
#include "geom/watertight.h"

namespace {

const char* kDefault[] = {"broken/bunny-pymeshfix.ply",
                          "broken/bunny-trimesh.ply",
                          "broken/chair_model.obj",
                          "broken/cycloidal.ply",
                          "broken/ogre.obj",
                          "broken/lato000.ply",
                          "broken/conrod.stl",
                          "broken/cat_01.stl",
                          "broken/heart.stl",
                          "broken/mech-holes-shark.off",
                          "broken/blobby-shuffled.off",
                          "scans/stanford-bunny.obj",
                          "scans/horse.ply",
                          "scans/dragon_vrip_res4.ply",
                          "scenes/office_chair.obj",
                          "cad/gears.stl",
                          "cad/spot.obj"};

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s.empty() ? "-" : s;
}

}  // namespace

int main(int argc, char** argv) {
  geom::RepairFallback fb = geom::RepairFallback::kAuto;
  int resolution = 128;
  bool tetgen = true;
  bool details = false;
  std::string out_dir;
  geom::OpenSurfaces open_surfaces = geom::OpenSurfaces::kAuto;
  std::vector<std::string> meshes;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--fallback") && i + 1 < argc) {
      auto f = geom::parse_repair_fallback(argv[++i]);
      if (!f) {
        std::fprintf(stderr, "error: %s\n", f.status().to_string().c_str());
        return 2;
      }
      fb = *f;
    } else if (!std::strcmp(argv[i], "--resolution") && i + 1 < argc) {
      resolution = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--no-tetgen")) {
      tetgen = false;
    } else if (!std::strcmp(argv[i], "--details")) {
      details = true;
    } else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) {
      out_dir = argv[++i];
    } else if (!std::strcmp(argv[i], "--open-surfaces") && i + 1 < argc) {
      auto p = geom::parse_open_surfaces(argv[++i]);
      if (!p) {
        std::fprintf(stderr, "error: %s\n", p.status().to_string().c_str());
        return 2;
      }
      open_surfaces = *p;
    } else {
      meshes.push_back(argv[i]);
    }
  }
  if (meshes.empty()) meshes.assign(std::begin(kDefault), std::end(kDefault));
  std::printf(
      "| mesh | T in | defects found | steps that changed it | fallback | T out | checks | time s (slowest step) | "
      "diagnose / local / fallbacks / verify / measure s | Hausdorff / diag | area kept | volume in -> out |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  size_t ok = 0, small = 0;
  std::vector<double> times, small_times;
  for (const auto& rel : meshes) {
    const std::string path = std::string(VISCELL_SHARED_DATA) + "/" + rel;
    auto m = geom::read_mesh(path);
    if (!m) {
      std::printf("| %s | read failed: %s |\n", rel.c_str(), m.status().to_string().c_str());
      continue;
    }
    geom::RepairOptions o;
    o.fallback = fb;
    o.resolution = resolution;
    o.verify.tetgen = tetgen;
    o.open_surfaces = open_surfaces;
    const double t0 = now_s();
    auto r = geom::repair_watertight(*m, o);
    const double t = now_s() - t0;
    if (!r) {
      std::printf("| %s | %zu | error: %s |\n", rel.c_str(), m->num_triangles(), r.status().to_string().c_str());
      continue;
    }
    if (details)
      for (const auto& s : r->steps)
        if (s.applied)
          std::fprintf(stderr, "%s: %s (%.2f s): %s\n", rel.c_str(), s.name.c_str(), s.ms / 1000, s.detail.c_str());
    std::vector<std::string> changed;
    const geom::RepairStep* slow = nullptr;
    double local_ms = 0, fallback_ms = 0;
    for (const auto& s : r->steps) {
      if (s.changed) changed.push_back(s.name);
      if (!slow || s.ms > slow->ms) slow = &s;
      (s.name.rfind("fallback_", 0) == 0 ? fallback_ms : local_ms) += s.ms;
    }
    char stages[96];
    std::snprintf(stages, sizeof stages, "%.2f / %.2f / %.2f / %.2f / %.2f", r->diagnose_ms / 1000, local_ms / 1000,
                  fallback_ms / 1000, r->verify_total_ms / 1000, r->measure_ms / 1000);
    if (!out_dir.empty()) {
      std::string name = rel;
      std::replace(name.begin(), name.end(), '/', '_');
      geom::WriteOptions wo;
      wo.format = geom::MeshFormat::kOff;
      if (geom::Status ws = geom::write_mesh(out_dir + "/" + name + ".off", r->mesh, wo); !ws)
        std::fprintf(stderr, "%s: %s\n", rel.c_str(), ws.to_string().c_str());
    }
    char slowest[96];
    if (slow && slow->ms > r->verify_ms)
      std::snprintf(slowest, sizeof slowest, "%s %.1f", slow->name.c_str(), slow->ms / 1000);
    else std::snprintf(slowest, sizeof slowest, "verify %.1f", r->verify_ms / 1000);
    const geom::Box3 bb = geom::bounding_box(*m);
    const double diag = std::sqrt(std::pow(bb.max[0] - bb.min[0], 2) + std::pow(bb.max[1] - bb.min[1], 2) +
                                  std::pow(bb.max[2] - bb.min[2], 2));
    const double hd = r->hausdorff_in_to_out && r->hausdorff_out_to_in
                          ? std::max(*r->hausdorff_in_to_out, *r->hausdorff_out_to_in) / diag
                          : -1;
    const bool pass = r->verify.passed() && r->within_deviation;
    ok += pass;
    times.push_back(t);
    if (m->num_triangles() < 200000) {
      small_times.push_back(t);
      ++small;
    }
    char vol[96];
    std::snprintf(vol, sizeof vol, "%s -> %s", r->volume_before ? std::to_string(*r->volume_before).c_str() : "none",
                  r->volume_after ? std::to_string(*r->volume_after).c_str() : "none");
    std::printf("| %s | %zu | %s | %s | %s | %zu | %s | %.2f (%s) | %s | %.2e | %.4f | %s |\n", rel.c_str(),
                m->num_triangles(), join(r->before.defects()).c_str(), join(changed).c_str(), r->fallback_used.c_str(),
                r->mesh.num_triangles(),
                pass                 ? "pass"
                : r->verify.passed() ? "FAIL: deviation"
                                     : ("FAIL: " + join(r->verify.failures())).c_str(),
                t, slowest, stages, hd, r->input_area_kept, vol);
    std::fflush(stdout);
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  std::printf("\nsuccess %zu / %zu; median %.2f s, worst %.2f s; median under 200k triangles %.2f s (%zu meshes)\n", ok,
              times.size(), median(times), times.empty() ? 0.0 : *std::max_element(times.begin(), times.end()),
              median(small_times), small);
  return 0;
}
