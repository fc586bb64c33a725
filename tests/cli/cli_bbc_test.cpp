// CLI tests of `viscell bbc` on real meshes (spot, smallpine): the report's
// contract (planes, faces per plane, triangles, timings, max_error_deg ≤ Θ),
// and the written OBJ read back and checked here without the command's own
// assignment: every input face must have a billboard of the file whose plane
// is within ε of its three vertices (original) or onto which the exact
// predicate accepts the projection of its vertices (view-dependent), with
// the projections inside that billboard's rectangle. Exit statuses: bad
// input 2 (with the file and line), usage 1, batches with a failure 3.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geom/io.h"
#include "geom/validity.h"
#include "geom/vec.h"
#include "run_command.h"
#include "test_files.h"
#include "test_paths.h"
#include "vis/image_io.h"

namespace {

using geom::Vec3d;
using nlohmann::json;
using testing_cmd::CommandResult;
using testing_cmd::run_command;
namespace fs = std::filesystem;

const std::string kSpot = testing_paths::shared("cad/spot.obj");
const std::string kPine = testing_paths::shared("scenes/smallpine/scene.gltf");

json run_bbc(const std::vector<std::string>& args, CommandResult& r) {
  std::vector<std::string> argv{testing_paths::viscell(), "bbc"};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back("--json");
  r = run_command(argv, testing_cmd::with_timeout(300));
  return json::parse(r.out, nullptr, /*allow_exceptions=*/false);
}

// A billboard read back from the output: the plane of its quad and the quad's frame.
struct Board {
  Vec3d o, e0, e1, n;
  double offset;
};

std::vector<Board> boards_of(const geom::Mesh& out) {
  std::vector<Board> b;
  for (size_t t = 0; t + 1 < out.triangles.size(); t += 2) {
    // Triangles (0, 1, 2) and (0, 2, 3) of the quad's corners.
    const Vec3d q0 = out.positions[out.triangles[t][0]], q1 = out.positions[out.triangles[t][1]],
                q2 = out.positions[out.triangles[t][2]], q3 = out.positions[out.triangles[t + 1][2]];
    Board x;
    x.o = q0;
    x.e0 = geom::sub(q1, q0);
    x.e1 = geom::sub(q3, q0);
    const Vec3d c = geom::cross(x.e0, geom::sub(q2, q0));
    x.n = geom::norm(c) > 0 ? geom::normalized(c) : Vec3d{0, 0, 1};
    x.offset = geom::dot(x.n, q0);
    b.push_back(x);
  }
  return b;
}

bool inside_quad(const Board& b, const Vec3d& p, double tol) {
  const Vec3d r = geom::sub(p, b.o);
  const double l0 = geom::dot(b.e0, b.e0), l1 = geom::dot(b.e1, b.e1);
  const double a = l0 > 0 ? geom::dot(r, b.e0) / l0 : 0, c = l1 > 0 ? geom::dot(r, b.e1) / l1 : 0;
  return a >= -tol && a <= 1 + tol && c >= -tol && c <= 1 + tol;
}

Vec3d project(const Board& b, const Vec3d& p) { return geom::axpy(p, b.offset - geom::dot(p, b.n), b.n); }

// Faces (every `stride`-th) with no billboard of `boards` that holds them: `fits(face, board)` decides.
template <class Fits>
size_t faces_without_board(const geom::Mesh& in, const std::vector<Board>& boards, size_t stride, Fits fits) {
  size_t missing = 0;
  for (size_t f = 0; f < in.triangles.size(); f += stride) {
    bool found = false;
    for (size_t b = 0; b < boards.size() && !found; ++b) {
      bool all_inside = true;
      for (uint32_t v : in.triangles[f])
        all_inside = all_inside && inside_quad(boards[b], project(boards[b], in.positions[v]), 1e-7);
      found = all_inside && fits(in.triangles[f], boards[b]);
    }
    if (!found) ++missing;
  }
  return missing;
}

void check_report(const json& a) {
  ASSERT_TRUE(a.contains("planes")) << a.dump();
  const size_t planes = a["planes"].get<size_t>();
  size_t faces = 0;
  for (const auto& n : a["faces_per_plane"]) faces += n.get<size_t>();
  EXPECT_EQ(a["faces_per_plane"].size(), planes);
  EXPECT_EQ(faces + a["kept_triangles"].get<size_t>(), a["triangles_in"].get<size_t>());
  EXPECT_EQ(a["triangles_out"].get<size_t>(), 2 * planes + a["kept_triangles"].get<size_t>());
  for (const char* k : {"density", "select", "quads"}) EXPECT_TRUE(a["timings_ms"].contains(k)) << k;
  EXPECT_EQ(a["billboards"].size(), planes);
}

TEST(CliBbc, EpsilonOnSpotEveryFaceWithinEpsilonOfABillboard) {
  testing_files::TempDir dir;
  CommandResult r;
  const json j = run_bbc({kSpot, "--epsilon", "0.05", "--bins", "32", "16", "32", "--out", dir.file("spot.obj")}, r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["command"], "bbc");
  EXPECT_TRUE(j["timings_ms"].contains("total"));
  EXPECT_TRUE(j["timings_ms"].contains("write"));
  const json& a = j["assets"][0];
  check_report(a);
  EXPECT_EQ(a["method"], "original");
  EXPECT_EQ(a["kept_triangles"], 0);
  const double eps_abs = a["epsilon_abs"].get<double>();
  EXPECT_NEAR(eps_abs, 0.05 * a["radius"].get<double>(), 1e-12);
  EXPECT_LE(a["epsilon_achieved_abs"].get<double>(), eps_abs);
  EXPECT_TRUE(a["max_error_deg"].is_null());  // no viewcell: nothing to measure from

  auto in = geom::read_mesh(kSpot);
  auto out = geom::read_mesh(dir.file("spot.obj"));
  ASSERT_TRUE(in.is_ok() && out.is_ok());
  EXPECT_EQ(out->triangles.size(), a["triangles_out"].get<size_t>());
  EXPECT_EQ(out->materials.size(), a["texture"]["pages"].get<size_t>());  // one material per atlas page
  EXPECT_TRUE(fs::exists(dir.file("spot.mtl")));
  EXPECT_TRUE(fs::exists(dir.file("spot_atlas0.png")));
  const auto boards = boards_of(*out);
  const size_t missing = faces_without_board(*in, boards, 1, [&](const geom::Tri& t, const Board& b) {
    for (uint32_t v : t)
      if (std::fabs(geom::dot(in->positions[v], b.n) - b.offset) > eps_abs * (1 + 1e-9) + 1e-12) return false;
    return true;
  });
  EXPECT_EQ(missing, 0u);
}

// The half-space one bounding-box diagonal away from the mesh, on the −x side.
std::vector<std::string> halfspace_one_diagonal_away(const std::string& mesh) {
  auto m = geom::read_mesh(mesh);
  EXPECT_TRUE(m.is_ok());
  const geom::Box3 b = geom::bounding_box(*m);
  const double diag = geom::dist(b.min, b.max);
  return {"--halfspace", std::to_string(b.min[0] - diag), "0", "0", "-1", "0", "0"};
}

void check_view_dependent_output(const std::string& mesh, const std::string& theta_deg, size_t stride) {
  testing_files::TempDir dir;
  // --samples: fewer evaluated points than the default (the test's own recheck is below).
  std::vector<std::string> args = {mesh, "--theta-deg", theta_deg, "--samples", "6000", "--out", dir.file("out.obj")};
  const auto hs = halfspace_one_diagonal_away(mesh);
  args.insert(args.end(), hs.begin(), hs.end());
  CommandResult r;
  const json j = run_bbc(args, r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json& a = j["assets"][0];
  check_report(a);
  EXPECT_EQ(a["method"], "vd");
  const double theta = std::stod(theta_deg);
  ASSERT_TRUE(a["max_error_deg"].is_number());
  EXPECT_LE(a["max_error_deg"].get<double>(), theta * (1 + 1e-9));
  EXPECT_LE(a["closed_form_error_deg"].get<double>(), theta * (1 + 1e-9));
  EXPECT_GT(a["max_error_deg"].get<double>(), 0.1 * theta);                          // the bound is used
  EXPECT_LT(a["max_image_offset"].get<double>(), 1e-9 * a["radius"].get<double>());  // images lie on the quads
  EXPECT_EQ(j["guarantee_violations"], 0);
  EXPECT_LT(a["planes"].get<size_t>(), a["triangles_in"].get<size_t>() / 4);
  EXPECT_EQ(a["decisions"]["plane_closed_form"].get<size_t>() + a["decisions"]["plane_exact_predicate"].get<size_t>() +
                a["decisions"]["identity"].get<size_t>(),
            a["triangles_in"].get<size_t>());

  auto in = geom::read_mesh(mesh);
  auto out = geom::read_mesh(dir.file("out.obj"));
  ASSERT_TRUE(in.is_ok() && out.is_ok());
  EXPECT_EQ(out->triangles.size(), a["triangles_out"].get<size_t>());
  geom::Viewcell3 cell;
  cell.planes.push_back({{std::stod(hs[1]), 0, 0}, {-1, 0, 0}, true});
  const double th = geom::deg_to_rad(theta);
  const auto boards = boards_of(*out);
  const size_t missing = faces_without_board(*in, boards, stride, [&](const geom::Tri& t, const Board& b) {
    for (uint32_t v : t) {
      const Vec3d& p = in->positions[v];
      auto ok = geom::is_valid_exact(cell, p, project(b, p), th);
      if (!ok.is_ok() || !*ok) return false;
    }
    return true;
  });
  EXPECT_EQ(missing, 0u);
}

TEST(CliBbc, HalfspaceOnSpotProvenAndRecheckedExactly) { check_view_dependent_output(kSpot, "1", 7); }

TEST(CliBbc, HalfspaceOnSmallpineProvenAndRecheckedExactly) { check_view_dependent_output(kPine, "0.5", 3); }

TEST(CliBbc, EpsilonOnSmallpineWithAViewcellMeasuresTheAngle) {
  testing_files::TempDir dir;
  std::vector<std::string> args = {kPine, "--epsilon", "0.02", "--out", dir.file("pine.glb")};
  const auto hs = halfspace_one_diagonal_away(kPine);
  args.insert(args.end(), hs.begin(), hs.end());
  CommandResult r;
  const json j = run_bbc(args, r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json& a = j["assets"][0];
  check_report(a);
  EXPECT_EQ(a["method"], "original");
  EXPECT_TRUE(a["max_error_deg"].is_number());
  EXPECT_LE(a["epsilon_achieved"].get<double>(), 0.02);
  bool warned = false;
  for (const auto& w : j["warnings"]) warned = warned || w["code"] == "viewcell_measures_only";
  EXPECT_TRUE(warned);
  auto out = geom::read_mesh(dir.file("pine.glb"));
  ASSERT_TRUE(out.is_ok()) << out.status().to_string();
  EXPECT_EQ(out->triangles.size(), a["triangles_out"].get<size_t>());
}

TEST(CliBbc, BatchWithOutDirAndAFailure) {
  testing_files::TempDir in, out;
  fs::copy_file(kSpot, in.file("a.obj"));
  {
    std::ofstream bad(in.file("b.obj"));
    bad << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n";
  }
  CommandResult r;
  const json j = run_bbc({in.path(), "--epsilon", "0.1", "--bins", "16", "8", "16", "--out-dir", out.path()}, r);
  EXPECT_EQ(r.exit_code, 3) << r.describe();
  ASSERT_TRUE(j.is_object());
  ASSERT_EQ(j["assets"].size(), 2u);
  EXPECT_EQ(j["failed"], 1);
  EXPECT_TRUE(fs::exists(out.file("a.obj")));
  EXPECT_FALSE(fs::exists(out.file("b.obj")));
  EXPECT_NE(j["assets"][1]["error"].get<std::string>().find("b.obj:4"), std::string::npos) << j["assets"][1].dump();
}

TEST(CliBbc, ExitStatuses) {
  testing_files::TempDir dir;
  {
    std::ofstream bad(dir.file("bad.obj"));
    bad << "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n";
  }
  CommandResult r;
  run_bbc({dir.file("bad.obj"), "--epsilon", "0.1", "--out", dir.file("o.obj")}, r);
  EXPECT_EQ(r.exit_code, 2) << r.describe();
  EXPECT_NE(r.err.find("bad.obj:3"), std::string::npos) << r.err;
  run_bbc({kSpot, "--eye", "0", "0", "9", "--out", dir.file("o.obj")}, r);  // a viewcell and no --theta-deg
  EXPECT_EQ(r.exit_code, 1) << r.describe();
  run_bbc({kSpot, "--theta-deg", "1", "--out", dir.file("o.obj")}, r);  // no viewcell
  EXPECT_EQ(r.exit_code, 1) << r.describe();
  run_bbc({kSpot, "--epsilon", "0.1", "--theta-deg", "1", "--eye", "0", "0", "9"}, r);
  EXPECT_EQ(r.exit_code, 1) << r.describe();
  run_bbc({kSpot, "--epsilon", "0.1", "--out", dir.file("o.ply")}, r);
  EXPECT_EQ(r.exit_code, 1) << r.describe();
  EXPECT_FALSE(fs::exists(dir.file("o.obj")));
}

// The textured output: the MTL names the page for colour and mask, the page is the PNG the report
// describes (its covered texels are the opaque ones), and the render of the worst viewpoint shows
// the original and the cloud covering nearly the same pixels.
TEST(CliBbc, TexturedOutputAndWorstViewpointRenderOnSpot) {
  testing_files::TempDir dir;
  std::vector<std::string> args = {
      kSpot,          "--theta-deg", "1",   "--samples",    "3000", "--out", dir.file("spot.obj"), "--render-worst",
      "--render-res", "160",         "120", "--out-mapping"};
  const auto hs = halfspace_one_diagonal_away(kSpot);
  args.insert(args.end(), hs.begin(), hs.end());
  CommandResult r;
  const json j = run_bbc(args, r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json& a = j["assets"][0];
  const json& t = a["texture"];
  ASSERT_TRUE(t.is_object()) << a.dump();
  std::ifstream mtl(dir.file("spot.mtl"));
  const std::string m((std::istreambuf_iterator<char>(mtl)), std::istreambuf_iterator<char>());
  EXPECT_NE(m.find("map_Kd spot_atlas0.png"), std::string::npos) << m;
  EXPECT_NE(m.find("map_d spot_atlas0.png"), std::string::npos) << m;
  uint64_t texels = 0, opaque = 0;
  for (size_t k = 0; k < t["pages"].get<size_t>(); ++k) {
    auto png = vis::read_png(dir.file("spot_atlas" + std::to_string(k) + ".png"));
    ASSERT_TRUE(png.is_ok()) << png.status().to_string();
    EXPECT_EQ(png->channels, 4);
    EXPECT_EQ(png->width, t["page_sizes"][k][0].get<int>());
    EXPECT_EQ(png->height, t["page_sizes"][k][1].get<int>());
    texels += uint64_t(png->width) * uint64_t(png->height);
    for (size_t q = 3; q < png->pixels.size(); q += 4) opaque += png->pixels[q] == 1.f;
  }
  EXPECT_EQ(texels, t["texels"].get<uint64_t>());
  EXPECT_EQ(4 * texels, a["output_size"]["texture_bytes_rgba8"].get<uint64_t>());
  EXPECT_EQ(opaque, t["covered_texels"].get<uint64_t>());
  EXPECT_GT(opaque, texels / 20);  // charts are rectangles around thin projected shapes
  // The render: original | 4 white columns | cloud.
  auto img = vis::read_png(dir.file("spot.worst.png"));
  ASSERT_TRUE(img.is_ok()) << img.status().to_string();
  ASSERT_EQ(img->width, 2 * 160 + 4);
  ASSERT_EQ(img->height, 120);
  auto background = [&](int x, int y) {
    const float* p = &img->pixels[(size_t(y) * size_t(img->width) + size_t(x)) * size_t(img->channels)];
    return std::fabs(p[0] - 0.85f) < 0.01f && std::fabs(p[1] - 0.89f) < 0.01f && std::fabs(p[2] - 0.94f) < 0.01f;
  };
  size_t both = 0, either = 0;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      const bool l = !background(x, y), rr = !background(x + 164, y);
      both += l && rr;
      either += l || rr;
    }
  EXPECT_GT(either, 160u * 120u / 20);  // the object is in view
  EXPECT_GT(double(both), 0.8 * double(either)) << both << " of " << either;
  // The mapping: `viscell validity` decides every vertex move exactly (for a half-space the vertices
  // decide the faces) and measures the closed-form error.
  ASSERT_TRUE(a["mapping"].is_object());
  std::vector<std::string> v{testing_paths::viscell(),     "validity", "--theta-deg", "1", "--mapping",
                             dir.file("spot.mapping.txt"), "--json"};
  v.insert(v.end(), hs.begin(), hs.end());
  auto vr = run_command(v, testing_cmd::with_timeout(300));
  ASSERT_EQ(vr.exit_code, 0) << vr.describe();
  const json vj = json::parse(vr.out);
  EXPECT_EQ(vj["mapping"]["invalid_pairs"], 0);
  EXPECT_EQ(vj["mapping"]["pairs"], a["mapping"]["pairs"]);
  EXPECT_GE(vj["mapping"]["pairs"].get<size_t>(), 2930u);  // every vertex at least once
  EXPECT_LE(vj["mapping"]["max_error"]["deg"].get<double>(), 1.0);
  EXPECT_GT(vj["mapping"]["max_error"]["deg"].get<double>(), 0.5);
}

// An input texture is sampled through the uvs: a square with a PNG of four colour blocks comes out as
// a chart whose opaque texels hold each of those colours on about a fifth of them (inside the blocks,
// in whatever orientation the minimal rectangle takes); the same cloud as a Draco GLB reads back.
TEST(CliBbc, InputTextureSampledThroughTheUvs) {
  testing_files::TempDir dir;
  {
    std::ofstream obj(dir.file("sq.obj"));
    obj << "mtllib sq.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl t\n"
           "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
    std::ofstream mtl(dir.file("sq.mtl"));
    mtl << "newmtl t\nKd 1 1 1\nmap_Kd tex.png\n";
  }
  // 16×16 texels in four 8×8 blocks (bilinear sampling is one colour inside each, away from the block edges).
  vis::PngImage tex;
  tex.width = tex.height = 16;
  tex.channels = 3;
  const float block[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}};  // red green / blue yellow
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      for (int k = 0; k < 3; ++k) tex.pixels.push_back(block[(y / 8) * 2 + x / 8][k]);
  ASSERT_TRUE(vis::write_png(dir.file("tex.png"), tex).is_ok());
  CommandResult r;
  const json j = run_bbc(
      {dir.file("sq.obj"), "--epsilon", "0.1", "--texel-size", "0.01", "--no-shading", "--out", dir.file("o.obj")}, r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json& a = j["assets"][0];
  EXPECT_EQ(a["input_textures"]["read"], 1);
  EXPECT_EQ(a["texture"]["textured_faces"], 2);
  auto png = vis::read_png(dir.file("o_atlas0.png"));
  ASSERT_TRUE(png.is_ok());
  const float want[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}};
  size_t opaque = 0, count[4] = {0, 0, 0, 0};
  for (size_t q = 0; q < size_t(png->width) * size_t(png->height); ++q) {
    const float* p = &png->pixels[q * 4];
    if (p[3] != 1.f) continue;
    ++opaque;
    for (int c = 0; c < 4; ++c)
      if (std::fabs(p[0] - want[c][0]) < 0.05f && std::fabs(p[1] - want[c][1]) < 0.05f &&
          std::fabs(p[2] - want[c][2]) < 0.05f)
        ++count[c];
  }
  EXPECT_GE(opaque, 9000u);  // 100 × 100 texels of 0.01
  for (int c = 0; c < 4; ++c) EXPECT_GT(count[c], opaque / 8) << c;
  const json g = run_bbc({dir.file("sq.obj"), "--epsilon", "0.1", "--draco", "--out", dir.file("g.glb")}, r);
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  auto back = geom::read_mesh(dir.file("g.glb"));
  ASSERT_TRUE(back.is_ok()) << back.status().to_string();
  EXPECT_EQ(back->triangles.size(), g["assets"][0]["triangles_out"].get<size_t>());
  EXPECT_FALSE(fs::exists(dir.file("g_atlas0.png")));  // a GLB carries its pages
}

// With no bound given the command still succeeds: the original method at
// ε = 0.01, with a warning; a viewcell without Θ is a usage error.
TEST(CliBbc, NoBoundRunsTheOriginalMethodAtOnePercentAndSaysSo) {
  testing_files::TempDir dir;
  const std::string mesh = testing_paths::shared("cad/spot.obj");
  auto r = testing_cmd::run_command({testing_paths::viscell(), "bbc", mesh, "--out", dir.file("b.obj"), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const auto rep = nlohmann::json::parse(r.out);
  EXPECT_EQ(rep["method"], "original");
  EXPECT_EQ(rep["epsilon"], 0.01);
  bool warned = false;
  for (const auto& w : rep["warnings"]) warned |= w["code"] == "default_epsilon";
  EXPECT_TRUE(warned) << rep["warnings"].dump();
  EXPECT_GT(rep["assets"][0]["planes"].get<int>(), 0);
  EXPECT_LE(rep["assets"][0]["epsilon_achieved"].get<double>(), 0.01 * (1 + 1e-9));
  auto bad = testing_cmd::run_command({testing_paths::viscell(), "bbc", mesh, "--halfspace", "-3", "0", "0", "-1", "0",
                                       "0", "--out", dir.file("c.obj")});
  EXPECT_EQ(bad.exit_code, 1) << bad.describe();
  EXPECT_NE(bad.err.find("--theta-deg"), std::string::npos) << bad.err;
}

}  // namespace
