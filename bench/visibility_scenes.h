#pragma once
// The scenes of the visibility-sampling benchmark and accuracy study
// (issue 7): occluders, source patch and receiver patch, shared by
// bench/visibility_bench.cpp and bench/visibility_accuracy.cpp so both time
// and measure exactly the same configurations.
//
// Scenes (units are the files'; "above" is the scene's up axis):
//  - spot    cad/spot.obj, closed, 5,856 triangles, bbox x ±0.47, y −0.74..0.95,
//            z −0.67..1.05. Source 1.3 × 1.1 at z = 2 (corner (−0.65, −0.55, 2)),
//            receiver 3 × 3 at z = −1.5 (corner (−1.5, −1.5, −1.5)): the
//            configuration of the earlier bench and of docs/ACCURACY.md.
//  - bunny   scans/bunny-closed.off, closed, 75,408 triangles, bbox x ±0.50,
//            y ±0.49, z ±0.39. A source as wide as the model, 1 × 1 at
//            z = 1.4 (1 above its top), centred; receiver 2.4 × 2.4 at
//            z = −0.4, just under the model (0.014 below its lowest point),
//            centred. (A 1.2 × 1.2 source at z = 1 over a receiver at z = −1
//            makes every triangle's region ~16 % of the receiver: 17M
//            fragments at 32² texels, unaffordable at 512².)
//  - pine    scenes/smallpine/scene.gltf, 1,650 triangles of foliage cards
//            (82 open components: no back-face culling), y up, bbox
//            x −29.2..29.1, y 0.017..75.0, z −29.1..28.2. The thesis' hard
//            case, many small triangles close to a large source: a 30 × 30
//            source (half the crown's width) 5 above the top at y = 80,
//            centred on the trunk; receiver the ground y = 0, 120 × 120
//            centred on the trunk (the trunk's base is at y = 0.017).
//  - office  generated here (make_office_mesh): a 4 × 4 m room, z up, with a
//            desk, a monitor, a keyboard, a chair, a bookshelf with 54 books,
//            a filing cabinet and cardboard boxes, every piece a closed
//            outward-oriented axis-aligned cuboid (12 triangles, its own 8
//            vertices). Source: a 1.2 × 0.6 ceiling panel at z = 2.5 over
//            the desk (corner (1.4, 1.7, 2.5)); receiver: the floor 4 × 4 at
//            z = −0.01 (corner (0, 0, −0.01)), 1 cm below the furniture's
//            feet so no texel centre lies on a box face (the patches must lie
//            outside the closed casters for back-face culling).
//
// Back-face culling (§3.7) is valid only for closed casters with outward
// normals and patches outside them: `backface_valid` is set only when
// geom::diagnose finds the mesh closed and consistently oriented with a
// positive volume (for the office, every box is also checked outward when
// generated); it is false for the pine.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "geom/diagnostics.h"
#include "geom/io.h"
#include "geom/mesh.h"
#include "geom/status.h"
#include "vis/bitmask.h"

namespace visbench {

struct VisibilityScene {
  std::string name;         ///< the --scene key
  std::string description;  ///< one line for the report
  geom::Mesh mesh;
  vis::Patch source, receiver;
  bool backface_valid = false;  ///< closed, outward, patches outside: back-face culling allowed
};

inline const std::vector<std::string>& visibility_scene_names() {
  static const std::vector<std::string> names{"spot", "bunny", "pine", "office"};
  return names;
}

namespace detail {

// Appends the axis-aligned box [lo, hi] as 12 triangles, counter-clockwise
// seen from outside (outward normals), on 8 vertices of its own.
inline void add_box(geom::Mesh& m, const geom::Vec3d& lo, const geom::Vec3d& hi) {
  const auto base = static_cast<uint32_t>(m.positions.size());
  for (int k = 0; k < 8; ++k)  // vertex k: bit 0 → x, bit 1 → y, bit 2 → z
    m.positions.push_back({(k & 1) ? hi[0] : lo[0], (k & 2) ? hi[1] : lo[1], (k & 4) ? hi[2] : lo[2]});
  // Each face as a quad (a, b, c, d) counter-clockwise from outside.
  static constexpr uint32_t kFaces[6][4] = {
      {0, 2, 3, 1},  // z = lo, normal −z
      {4, 5, 7, 6},  // z = hi, normal +z
      {0, 1, 5, 4},  // y = lo, normal −y
      {2, 6, 7, 3},  // y = hi, normal +y
      {0, 4, 6, 2},  // x = lo, normal −x
      {1, 3, 7, 5},  // x = hi, normal +x
  };
  double volume6 = 0;  // six times the signed volume, positive iff outward
  for (const auto& f : kFaces) {
    const geom::Tri t0{base + f[0], base + f[1], base + f[2]}, t1{base + f[0], base + f[2], base + f[3]};
    for (const geom::Tri& t : {t0, t1}) {
      m.triangles.push_back(t);
      const geom::Vec3d &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
      volume6 +=
          a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
  }
  VISCELL_CHECK(volume6 > 0);
}

// read_mesh's errors name the file (Status::to_string gives "path: message").
inline geom::Result<geom::Mesh> read(const std::string& path) { return geom::read_mesh(path); }

}  // namespace detail

/// The office of the `office` scene (see the top of this file), in metres.
/// Deterministic: the books' sizes come from std::mt19937 with a fixed seed
/// mapped by hand (the standard distributions differ between libraries).
inline geom::Mesh make_office_mesh() {
  geom::Mesh m;
  auto box = [&](double x0, double y0, double z0, double x1, double y1, double z1) {
    detail::add_box(m, {x0, y0, z0}, {x1, y1, z1});
  };
  // Desk: top and four legs.
  box(1.3, 1.6, 0.70, 2.7, 2.3, 0.74);
  for (double x : {1.33, 2.62})
    for (double y : {1.63, 2.22}) box(x, y, 0.0, x + 0.05, y + 0.05, 0.70);
  // Monitor (base, stand, screen) and keyboard on the desk.
  box(1.90, 2.10, 0.74, 2.10, 2.25, 0.75);
  box(1.97, 2.16, 0.75, 2.03, 2.19, 0.85);
  box(1.75, 2.15, 0.85, 2.25, 2.18, 1.15);
  box(1.80, 1.75, 0.74, 2.20, 1.90, 0.76);
  // Chair: seat, back, four legs.
  box(1.75, 1.10, 0.45, 2.25, 1.55, 0.50);
  box(1.75, 1.05, 0.50, 2.25, 1.10, 0.95);
  for (double x : {1.76, 2.20})
    for (double y : {1.11, 1.50}) box(x, y, 0.0, x + 0.04, y + 0.04, 0.45);
  // Bookshelf against the wall y = 4: sides, back, five boards.
  box(0.20, 3.60, 0.0, 0.22, 3.95, 1.80);
  box(1.20, 3.60, 0.0, 1.22, 3.95, 1.80);
  box(0.22, 3.93, 0.0, 1.20, 3.95, 1.80);
  const double boards[] = {0.0, 0.45, 0.90, 1.35, 1.78};
  for (double z : boards) box(0.22, 3.60, z, 1.20, 3.93, z + 0.02);
  // Books on the lower three boards, 18 each, left to right.
  std::mt19937 rng(7);
  auto unit = [&] { return static_cast<double>(rng()) / 4294967296.0; };  // [0, 1)
  for (int shelf = 0; shelf < 3; ++shelf) {
    double x = 0.23;
    const double z = boards[shelf] + 0.02;
    for (int b = 0; b < 18; ++b) {
      const double width = 0.025 + 0.025 * unit(), height = 0.20 + 0.18 * unit(), depth = 0.20 + 0.10 * unit();
      box(x, 3.92 - depth, z, x + width, 3.92, z + height);
      x += width + 0.002;
    }
  }
  // Filing cabinet, cardboard boxes (one stacked), a waste bin.
  box(3.20, 2.80, 0.0, 3.65, 3.40, 0.70);
  box(3.00, 0.50, 0.0, 3.50, 0.90, 0.40);
  box(3.10, 0.55, 0.40, 3.40, 0.85, 0.65);
  box(0.40, 0.40, 0.0, 0.80, 0.70, 0.30);
  box(2.80, 1.90, 0.0, 3.05, 2.15, 0.35);
  return m;
}

/// Loads (or generates) scene `name` (one of visibility_scene_names()),
/// reading files under `data_dir` (the shared data folder). Errors name the file.
inline geom::Result<VisibilityScene> load_visibility_scene(const std::string& name, const std::string& data_dir) {
  VisibilityScene s;
  s.name = name;
  if (name == "spot") {
    auto mesh = detail::read(data_dir + "/cad/spot.obj");
    if (!mesh) return mesh.status();
    s.mesh = std::move(*mesh);
    s.source = {{-0.65, -0.55, 2}, {1.3, 0, 0}, {0, 1.1, 0}};
    s.receiver = {{-1.5, -1.5, -1.5}, {3, 0, 0}, {0, 3, 0}};
    s.description = "cad/spot.obj, source 1.3x1.1 at z=2, receiver 3x3 at z=-1.5";
  } else if (name == "bunny") {
    auto mesh = detail::read(data_dir + "/scans/bunny-closed.off");
    if (!mesh) return mesh.status();
    s.mesh = std::move(*mesh);
    s.source = {{-0.5, -0.5, 1.4}, {1, 0, 0}, {0, 1, 0}};
    s.receiver = {{-1.2, -1.2, -0.4}, {2.4, 0, 0}, {0, 2.4, 0}};
    s.description = "scans/bunny-closed.off, source 1x1 at z=1.4, receiver 2.4x2.4 at z=-0.4";
  } else if (name == "pine") {
    auto mesh = detail::read(data_dir + "/scenes/smallpine/scene.gltf");
    if (!mesh) return mesh.status();
    s.mesh = std::move(*mesh);
    s.source = {{-15, 80, -15}, {30, 0, 0}, {0, 0, 30}};
    s.receiver = {{-60, 0, -60}, {120, 0, 0}, {0, 0, 120}};
    s.description = "scenes/smallpine (foliage cards), source 30x30 at y=80 (top 75), receiver 120x120 at y=0";
  } else if (name == "office") {
    s.mesh = make_office_mesh();
    s.source = {{1.4, 1.7, 2.5}, {1.2, 0, 0}, {0, 0.6, 0}};
    s.receiver = {{0, 0, -0.01}, {4, 0, 0}, {0, 4, 0}};
    s.description = "generated office (cuboids), ceiling panel 1.2x0.6 at z=2.5, floor 4x4 at z=-0.01";
  } else {
    return geom::Status(geom::Error::kInvalidArgument,
                        "unknown scene '" + name + "' (expected spot, bunny, pine, office or all)");
  }
  const geom::MeshDiagnostics d = geom::diagnose(s.mesh);
  s.backface_valid = d.closed && d.consistently_oriented && d.volume && *d.volume > 0;
  return s;
}

/// "all" → every scene, else the comma-separated list as given.
inline std::vector<std::string> expand_scene_list(const std::string& list) {
  if (list == "all") return visibility_scene_names();
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= list.size()) {
    const size_t comma = list.find(',', start);
    const size_t end = comma == std::string::npos ? list.size() : comma;
    if (end > start) out.push_back(list.substr(start, end - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

/// The scenes of a --scene list ("all" or names), loaded; the first error stops.
inline geom::Result<std::vector<VisibilityScene>> load_visibility_scenes(const std::string& list,
                                                                         const std::string& data_dir) {
  std::vector<VisibilityScene> scenes;
  for (const std::string& name : expand_scene_list(list)) {
    auto s = load_visibility_scene(name, data_dir);
    if (!s) return s.status();
    scenes.push_back(std::move(*s));
  }
  return scenes;
}

/// A CSV file opened for writing with its header line (nullptr and a message on failure).
using CsvFile = std::unique_ptr<FILE, int (*)(FILE*)>;
inline CsvFile open_csv(const std::string& path, const char* header) {
  CsvFile f(std::fopen(path.c_str(), "w"), &std::fclose);
  if (!f) std::fprintf(stderr, "error: %s: cannot open for writing\n", path.c_str());
  else std::fprintf(f.get(), "%s\n", header);
  return f;
}

/// The common start of both tools: the scenes of the list and, when a path
/// is given, the CSV with its header. False (with a message) on failure.
inline bool load_scenes_and_csv(const std::string& list, const std::string& data_dir, const std::string& csv_path,
                                const char* header, std::vector<VisibilityScene>& scenes, CsvFile& csv) {
  auto loaded = load_visibility_scenes(list, data_dir);
  if (!loaded) {
    std::fprintf(stderr, "error: %s\n", loaded.status().to_string().c_str());
    return false;
  }
  scenes = std::move(*loaded);
  if (!csv_path.empty()) csv = open_csv(csv_path, header);
  return csv_path.empty() || csv != nullptr;
}

/// The source samples of both tools: a grid when n is a square (32² for
/// 1024, 64² for 4096), else Poisson (32, 128), seed 1.
inline geom::Result<std::vector<vis::SourceSample>> bench_samples(int n) {
  const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(n))));
  return vis::make_source_samples(side * side == n ? vis::SamplePattern::kGrid : vis::SamplePattern::kPoisson, n, 1);
}

inline const char* bench_pattern_name(int n) {
  const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(n))));
  return side * side == n ? "grid" : "poisson";
}

}  // namespace visbench
