// bench/repair_arrangement_causes: why the arrangement fallback of
// geom::repair_watertight fails or declines on a mesh (issue 14). Replays the
// fallback's stages on the local steps' output and diagnoses each one: the
// intersecting pairs, the exact remeshing (pairs that still intersect after
// the new points are rounded to double), the winding-number selection
// (boundary and non-manifold edges, self-intersections, what kind of piece
// borders them) and the local steps' second pass (what is left after it).
//
// Usage: repair_arrangement_causes MESH...   (paths relative to shared/data)
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "geom/diagnostics.h"
#include "geom/io.h"
#include "geom/stopwatch.h"
#include "geom/vec.h"
#include "geom/watertight.h"
#include "geom/winding.h"
#include "internal/repair_bridge.h"
#include "internal/watertight_steps.h"

namespace {

using namespace geom;
using namespace geom::detail;

size_t count_pairs(const Soup& s) {
  size_t total = 0;
  auto r = soup_self_intersections(s, 0, &total);
  return r ? total : size_t(-1);
}

// Pieces welded by exact position, as arrangement_select does.
Soup welded(const Soup& in) {
  Soup s = in;
  std::map<Vec3d, uint32_t> at;
  std::vector<uint32_t> id(s.points.size());
  std::vector<Vec3d> pts;
  for (size_t i = 0; i < s.points.size(); ++i) {
    auto [it, fresh] = at.emplace(s.points[i], uint32_t(pts.size()));
    if (fresh) pts.push_back(s.points[i]);
    id[i] = it->second;
  }
  for (Tri& t : s.tris)
    for (uint32_t& v : t) v = id[v];
  s.points = std::move(pts);
  return s;
}

void describe(const char* what, const Soup& s) {
  Mesh m;
  m.positions = s.points;
  m.triangles = s.tris;
  const MeshDiagnostics d = diagnose(m);
  std::printf(
      "  %-28s T %zu, boundary edges %zu (%zu loops), non-manifold edges %zu, vertices %zu, degenerate %zu, "
      "duplicate %zu, inconsistent edges %zu, intersecting pairs %zu\n",
      what, d.triangles, d.boundary_edges, d.boundary_loops, d.non_manifold_edges, d.non_manifold_vertices,
      d.degenerate_triangles, d.duplicate_triangles, d.inconsistent_edges, count_pairs(s));
}

// Of the selection's boundary edges: how many lie on an edge of a remeshed
// piece (a new point at an end) and how many on an untouched input edge.
void boundary_origin(const Soup& sel, size_t input_points) {
  std::map<std::pair<uint32_t, uint32_t>, int> uses;
  for (const Tri& t : sel.tris)
    for (int k = 0; k < 3; ++k) {
      uint32_t u = t[size_t(k)], v = t[size_t((k + 1) % 3)];
      if (u > v) std::swap(u, v);
      ++uses[{u, v}];
    }
  size_t new_end = 0, old_edge = 0, odd_nm = 0;
  for (const auto& [e, n] : uses) {
    if (n == 1) (e.first >= input_points || e.second >= input_points ? new_end : old_edge)++;
    if (n > 2 && n % 2 == 1) ++odd_nm;
  }
  std::printf(
      "  selection boundary edges: %zu with a new point at an end, %zu between input points; %zu non-manifold "
      "edges with an odd count\n",
      new_end, old_edge, odd_nm);
}

// The pieces around the first few edges of the selection used by 3 or more
// faces: each one's winding numbers in front and behind, and whether it was kept.
void odd_edges(const Soup& refined_raw, const Soup& sel, size_t input_points) {
  const Soup r = welded(refined_raw);
  std::map<Vec3d, uint32_t> rid;
  for (uint32_t i = 0; i < r.points.size(); ++i) rid[r.points[i]] = i;
  std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> sel_faces, all_faces;
  auto edges = [](const Soup& s, auto& m, auto key) {
    for (uint32_t f = 0; f < s.tris.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        uint32_t u = key(s.tris[f][size_t(k)]), v = key(s.tris[f][size_t((k + 1) % 3)]);
        if (u > v) std::swap(u, v);
        m[{u, v}].push_back(f);
      }
  };
  edges(sel, sel_faces, [&](uint32_t v) { return rid.at(sel.points[v]); });
  edges(r, all_faces, [](uint32_t v) { return v; });
  const WindingTree tree(r.points, r.tris, 4.0);
  std::map<std::array<uint32_t, 3>, int> in_sel;  // sorted corners -> selected count
  for (const Tri& t : sel.tris) {
    std::array<uint32_t, 3> k{rid.at(sel.points[t[0]]), rid.at(sel.points[t[1]]), rid.at(sel.points[t[2]])};
    std::sort(k.begin(), k.end());
    ++in_sel[k];
  }
  int shown = 0;
  for (const auto& [e, fs] : sel_faces) {
    if ((fs.size() < 3 && fs.size() != 1) || fs.size() % 2 == 0 || shown >= 6) continue;
    ++shown;
    std::printf("    edge %u-%u (%s, length %.3g): %zu selected, %zu pieces:\n", e.first, e.second,
                e.first >= input_points || e.second >= input_points ? "new point" : "input points",
                dist(r.points[e.first], r.points[e.second]), fs.size(), all_faces[e].size());
    for (uint32_t f : all_faces[e]) {
      const Tri& t = r.tris[f];
      const Vec3d &p = r.points[t[0]], &q = r.points[t[1]], &s2 = r.points[t[2]];
      const Vec3d n = cross(sub(q, p), sub(s2, p));
      const double ta = norm(n), per = dist(p, q) + dist(q, s2) + dist(s2, p);
      const double delta = 0.01 * ta / per;
      const Vec3d c{(p[0] + q[0] + s2[0]) / 3, (p[1] + q[1] + s2[1]) / 3, (p[2] + q[2] + s2[2]) / 3};
      const Vec3d u = scale(n, delta / ta);
      const double front = tree.at(add(c, u)), back = tree.at(sub(c, u));
      std::array<uint32_t, 3> k = t;
      std::sort(k.begin(), k.end());
      std::printf("      piece %u (%u %u %u) area %.3g front %.3f back %.3f%s\n", f, t[0], t[1], t[2], ta / 2, front,
                  back, in_sel.count(k) ? " selected" : "");
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  for (int a = 1; a < argc; ++a) {
    const std::string path = std::string(VISCELL_SHARED_DATA) + "/" + argv[a];
    auto mesh = read_mesh(path);
    if (!mesh) {
      std::printf("%s: %s\n", argv[a], mesh.status().to_string().c_str());
      continue;
    }
    std::printf("%s\n", argv[a]);
    RepairOptions o;
    o.fallback = RepairFallback::kOff;
    o.hausdorff = false;
    o.max_site_reports = 0;
    o.verify.tetgen = false;
    o.verify.voxel_resolution = 0;
    Stopwatch clock;
    auto local = repair_watertight(*mesh, o);
    if (!local) {
      std::printf("  local: %s\n", local.status().to_string().c_str());
      continue;
    }
    Soup base{local->mesh.positions, local->mesh.triangles};
    if (!is_polygon_mesh(base.tris)) {
      bool changed = false;
      std::string detail;
      (void)soup_repair_and_orient(base, &changed, &detail);
    }
    std::printf("  local steps %.2f s\n", clock.lap_ms() / 1000);
    describe("local output:", base);
    size_t total = 0;
    auto pairs = soup_self_intersections(base, SIZE_MAX, &total);
    if (!pairs || total > 40000) {
      std::printf("  %zu pairs: declined\n", total);
      continue;
    }
    std::vector<uint32_t> source;
    auto refined = remesh_intersections(base, *pairs, &source, 60);
    if (!refined) {
      std::printf("  remeshing: %s\n", refined.status().to_string().c_str());
      continue;
    }
    std::printf("  remeshing %.2f s\n", clock.lap_ms() / 1000);
    describe("remeshed, welded:", welded(*refined));
    ArrangementStats st;
    Soup sel;
    std::vector<uint32_t> sel_source;
    if (!arrangement_select(*refined, source, &st, &sel, &sel_source)) continue;
    std::printf(
        "  selection: kept %zu of %zu (%zu taken back to close holes, %zu fins dropped), dropped %zu inside, %zu "
        "outside, %zu sheet, %zu coincident, %zu "
        "degenerate, %zu debris; sheet area %.4f, negative area %.4f\n",
        st.kept, st.pieces, st.hole_pieces, st.dropped_fins, st.dropped_inside, st.dropped_outside, st.dropped_sheet,
        st.dropped_coincident, st.dropped_degenerate, st.dropped_debris, st.sheet_area, st.negative_area);
    describe("selected:", sel);
    boundary_origin(sel, base.points.size());
    odd_edges(*refined, sel, base.points.size());
    Mesh selected;
    selected.positions = sel.points;
    selected.triangles = sel.tris;
    RepairOptions again = o;
    again.open_surfaces = OpenSurfaces::kFill;
    // The second pass with one step left out at a time: which one leaves the defects.
    for (int leave_out = 1; std::getenv("CAUSES_LEAVE_OUT") && leave_out <= 4; ++leave_out) {
      RepairOptions v = again;
      const char* name[] = {"", "merge_vertices", "fill_holes", "remove_self_intersections", "split_non_manifold"};
      if (leave_out == 1) v.merge_vertices = false;
      if (leave_out == 2) v.fill_holes_max_edges = 0;
      if (leave_out == 3) v.remove_self_intersections = false;
      if (leave_out == 4) v.split_non_manifold = false;
      auto c = repair_watertight(selected, v);
      if (!c) continue;
      char what[64];
      std::snprintf(what, sizeof what, "second pass without %s:", name[leave_out]);
      describe(what, Soup{c->mesh.positions, c->mesh.triangles});
    }
    auto cleaned = repair_watertight(selected, again);
    if (!cleaned) {
      std::printf("  second pass: %s\n", cleaned.status().to_string().c_str());
      continue;
    }
    std::string steps;
    for (const RepairStep& s : cleaned->steps)
      if (s.changed) steps += (steps.empty() ? "" : ", ") + s.name + " (" + std::to_string(s.ms / 1000) + " s)";
    std::printf("  second pass %.2f s: %s\n", clock.lap_ms() / 1000, steps.c_str());
    describe("after the second pass:", Soup{cleaned->mesh.positions, cleaned->mesh.triangles});
    std::string failed;
    for (const std::string& f : cleaned->verify.failures()) failed += " " + f;
    std::printf("  fails:%s\n", failed.c_str());
    std::fflush(stdout);
  }
  return 0;
}
