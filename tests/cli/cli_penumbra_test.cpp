// CLI tests of `viscell penumbra`: the JSON report and the --out files
// (.json regions, .svg drawing, region polygons as a mesh) against hand-computed areas
// (a Minkowski sum for a rectangle light, a cone section for a sphere), the
// SPEC's orientation and plane conventions, and error exits.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geom/io.h"
#include "geom/vec.h"
#include "run_command.h"
#include "test_files.h"
#include "test_paths.h"

namespace {

using nlohmann::json;
using testing_cmd::CommandResult;
using testing_files::TempDir;

CommandResult viscell(const std::vector<std::string>& args) {
  std::vector<std::string> argv{testing_paths::viscell()};
  argv.insert(argv.end(), args.begin(), args.end());
  return testing_cmd::run_command(argv, testing_cmd::with_timeout(120));
}

std::string write_obj(const TempDir& d, const std::string& name, const std::string& text) {
  const std::string p = d.file(name);
  EXPECT_TRUE(testing_files::write_bytes(p, text));
  return p;
}

// The triangle (0,0,1) (1,0,1) (0,1,1) under the unit square light at
// height 2, receiver z = 0: the region is 2T minus the square, a Minkowski
// sum of area 2 + 2 + 2 + 1 = 7.
TEST(CliPenumbra, RectLightJsonAreaAndConventions) {
  TempDir d;
  ASSERT_TRUE(d.ok());
  const std::string mesh = write_obj(d, "t.obj", "v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n");
  const std::string out = d.file("r.json");
  const CommandResult r = viscell({"penumbra", mesh,    "--light-rect",     "0", "0", "2", "1", "0", "0", "0",
                                   "1",        "0",     "--receiver-plane", "0", "0", "0", "0", "0", "1", "--out",
                                   out,        "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json rep = json::parse(r.out, nullptr, false);
  ASSERT_TRUE(rep.is_object());
  EXPECT_EQ(rep["command"], "penumbra");
  EXPECT_TRUE(rep["timings_ms"].contains("total"));
  EXPECT_TRUE(rep["timings_ms"].contains("penumbra"));
  EXPECT_EQ(rep["region_count"], 1);
  const json f = json::parse(testing_files::read_bytes(out), nullptr, false);
  ASSERT_TRUE(f.is_object());
  ASSERT_EQ(f["regions"].size(), 1u);
  const json& g = f["regions"][0];
  EXPECT_EQ(g["triangle"], 0);
  EXPECT_FALSE(g["unbounded"].get<bool>());
  EXPECT_NEAR(g["area"].get<double>(), 7.0, 1e-12);
  // Counter-clockwise seen from +z, in the plane z = 0, shoelace = area.
  double a = 0;
  const json& p = g["polygon"];
  for (size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p[i][2].get<double>(), 0.0);
    const json& q = p[(i + 1) % p.size()];
    a += p[i][0].get<double>() * q[1].get<double>() - q[0].get<double>() * p[i][1].get<double>();
  }
  EXPECT_NEAR(0.5 * a, 7.0, 1e-12);
}

// A point-like (degenerate) triangle at height 1 right under a unit sphere
// at height 5: a disc of radius tan(asin(1/4)) = 1/sqrt(15).
TEST(CliPenumbra, SphereDegenerateTriangleAndSvg) {
  TempDir d;
  ASSERT_TRUE(d.ok());
  const std::string mesh = write_obj(d, "p.obj", "v 0 0 1\nv 0 0 1\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\nf 1 4 5\n");
  const CommandResult r = viscell({"penumbra", mesh, "--light-sphere", "0", "0", "5", "1", "--receiver-plane", "0", "0",
                                   "0", "0", "0", "1", "--json", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const json rep = json::parse(r.out, nullptr, false);
  ASSERT_TRUE(rep.is_object());
  ASSERT_EQ(rep["regions"].size(), 2u);
  EXPECT_NEAR(rep["regions"][0]["area"].get<double>(), geom::kPi / 15, 1e-12);
  EXPECT_TRUE(rep["regions"][1].contains("arcs"));
  EXPECT_GT(rep["regions"][1]["area"].get<double>(), geom::kPi / 15);
  const std::string svg = d.file("r.svg");
  const CommandResult s = viscell({"penumbra", mesh, "--light-sphere", "0", "0", "5", "1", "--receiver-plane", "0", "0",
                                   "0", "0", "0", "1", "--umbra", "--out", svg, "--quiet"});
  ASSERT_EQ(s.exit_code, 0) << s.describe();
  const std::string text = testing_files::read_bytes(svg);
  EXPECT_EQ(text.rfind("<?xml", 0), 0u);
  EXPECT_NE(text.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - 7), "</svg>\n");
  EXPECT_NE(text.find("<path"), std::string::npos);
  EXPECT_NE(text.find("<ellipse"), std::string::npos);
}

TEST(CliPenumbra, ObjOutputAndBounds) {
  TempDir d;
  ASSERT_TRUE(d.ok());
  const std::string mesh =
      write_obj(d, "t.obj", "v 0 0 1\nv 1 0 1\nv 0 1 1\nv 0 0 9\nv 1 0 9\nv 0 1 9\nf 1 2 3\nf 4 5 6\n");
  // Nested: kgon:4 contains kgon:16 contains the exact region; so does the AABB.
  double prev = 1e300, aabb = 0;
  for (const char* b : {"kgon:4", "kgon:16", "exact", "aabb"}) {
    const CommandResult r = viscell({"penumbra", mesh, "--light-sphere", "0.2", "0.1", "4", "0.5", "--receiver-plane",
                                     "0", "0", "0", "0", "0", "1", "--bound", b, "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    const json rep = json::parse(r.out, nullptr, false);
    ASSERT_EQ(rep["regions"].size(), 1u) << b;  // the triangle above the light has none
    EXPECT_EQ(rep["empty_triangles"], 1);
    const double a = rep["regions"][0]["area"].get<double>();
    if (std::string(b) == "aabb") {
      aabb = a;
    } else {
      EXPECT_LE(a, prev * (1 + 1e-12)) << b;
      prev = a;
    }
  }
  EXPECT_GE(aabb, prev);
  // The region polygons as a mesh: fan triangles in the receiver plane whose
  // area is the regions' total area, for OBJ and PLY alike.
  for (const char* ext : {"obj", "ply"}) {
    const std::string out = d.file(std::string("r.") + ext);
    const CommandResult r = viscell({"penumbra", mesh,    "--light-rect",     "0", "0", "2", "1", "0", "0", "0",
                                     "1",        "0",     "--receiver-plane", "0", "0", "0", "0", "0", "1", "--out",
                                     out,        "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.describe();
    auto m = geom::read_mesh(out);
    ASSERT_TRUE(m.is_ok()) << m.status().to_string();
    double area = 0;
    for (const geom::Tri& t : m->triangles) {
      const geom::Vec3d n = geom::cross(geom::sub(m->positions[t[1]], m->positions[t[0]]),
                                        geom::sub(m->positions[t[2]], m->positions[t[0]]));
      EXPECT_GT(n[2], 0) << "counter-clockwise seen from the receiver's normal";
      area += 0.5 * geom::norm(n);
    }
    for (const geom::Vec3d& p : m->positions) EXPECT_EQ(p[2], 0.0);
    EXPECT_NEAR(area, json::parse(r.out)["total_area"].get<double>(), 1e-12);
  }
}

TEST(CliPenumbra, Errors) {
  TempDir d;
  ASSERT_TRUE(d.ok());
  const std::string mesh = write_obj(d, "t.obj", "v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n");
  // No light: usage error.
  CommandResult r = viscell({"penumbra", mesh, "--receiver-plane", "0", "0", "0", "0", "0", "1"});
  EXPECT_EQ(r.exit_code, 1) << r.describe();
  // A light crossing the receiver: refused, and no output file left.
  const std::string out = d.file("bad.json");
  r = viscell({"penumbra", mesh, "--light-sphere", "0", "0", "0.5", "1", "--receiver-plane", "0", "0", "0", "0", "0",
               "1", "--out", out});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(d.entries(), std::vector<std::string>{"t.obj"});
  r = viscell({"penumbra", mesh, "--light-sphere", "0", "0", "5", "1", "--receiver-plane", "0", "0", "0", "0", "0", "1",
               "--bound", "kgon:2"});
  EXPECT_EQ(r.exit_code, 1) << r.describe();
}

}  // namespace
