// Tests of write_slicemap_vdb (vis/slicemap_export.h): files read back with
// OpenVDB's own io::File must hold exactly the set voxels of the slicemap at
// their world indices, for every column axis and sizes around the 8³ leaves
// and the 64-bit words, with the index-to-world transform of the grid's voxel
// centres, and the same bytes for any thread count.
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <random>
#include <string>

#include "geom/file_util.h"
#include "slicemap_brute_force.h"
#include "test_files.h"
#include "vis/slicemap_export.h"

namespace {

using geom::Vec3d;
using testing_files::TempDir;

vis::GridSpec grid(std::array<int, 3> res, int axis, Vec3d lo = {-3.25, 10, 1000}, Vec3d hi = {4.5, 12.5, 1003}) {
  vis::GridSpec g;
  g.min = lo;
  g.max = hi;
  g.res = res;
  g.axis = axis;
  return g;
}

std::string res_name(const vis::GridSpec& g) {
  return std::to_string(g.res[0]) + "x" + std::to_string(g.res[1]) + "x" + std::to_string(g.res[2]) + " axis " +
         std::to_string(g.axis);
}

openvdb::BoolGrid::Ptr read_vdb(const std::string& path, const std::string& name = "voxels") {
  openvdb::initialize();
  openvdb::io::File f(path);
  f.open(/*delayLoad=*/false);
  openvdb::GridBase::Ptr base = f.readGrid(name);
  f.close();
  return openvdb::gridPtrCast<openvdb::BoolGrid>(base);
}

// Every voxel of the grid box against Slicemap::voxel, every active value of the file true and inside the
// box, and as many active voxels as set bits.
void expect_same_voxels(const openvdb::BoolGrid& vdb, const vis::Slicemap& s) {
  const auto& r = s.grid().res;
  auto acc = vdb.getConstAccessor();
  uint64_t mismatches = 0;
  for (int i = 0; i < r[0]; ++i)
    for (int j = 0; j < r[1]; ++j)
      for (int k = 0; k < r[2]; ++k) {
        const openvdb::Coord c(i, j, k);
        const bool want = s.voxel(i, j, k);
        if (acc.isValueOn(c) != want || acc.getValue(c) != want) {
          if (++mismatches <= 5) ADD_FAILURE() << res_name(s.grid()) << ": voxel " << i << "," << j << "," << k;
        }
      }
  EXPECT_EQ(mismatches, 0u) << res_name(s.grid());
  EXPECT_EQ(vdb.activeVoxelCount(), s.count_set()) << res_name(s.grid());
  uint64_t outside = 0, false_on = 0;
  for (auto it = vdb.cbeginValueOn(); it; ++it) {
    false_on += !*it;
    openvdb::CoordBBox box;
    it.getBoundingBox(box);
    for (int a = 0; a < 3; ++a) outside += box.min()[a] < 0 || box.max()[a] >= r[a];
  }
  EXPECT_EQ(false_on, 0u);
  EXPECT_EQ(outside, 0u);
}

// Index (i, j, k) maps to GridSpec::center(i, j, k), within 1e-12 of the coordinate's size.
void expect_centres(const openvdb::BoolGrid& vdb, const vis::GridSpec& g) {
  const openvdb::math::Transform& t = vdb.constTransform();
  EXPECT_TRUE(t.isLinear());
  for (int i : {0, 1, g.res[0] / 2, g.res[0] - 1})
    for (int j : {0, g.res[1] / 3, g.res[1] - 1})
      for (int k : {0, 7, g.res[2] - 1}) {
        if (k >= g.res[2]) continue;
        const openvdb::Vec3d w = t.indexToWorld(openvdb::Vec3d(i, j, k));
        const Vec3d c = g.center(i, j, k);
        for (int a = 0; a < 3; ++a)
          EXPECT_NEAR(w[a], c[a], 1e-12 * std::max(std::fabs(c[a]), g.max[a] - g.min[a]))
              << res_name(g) << " index " << i << "," << j << "," << k << " axis " << a;
      }
  const openvdb::Vec3d h = t.voxelSize();
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(h[a], g.cell_size(a), 1e-15 * g.cell_size(a));
}

const std::vector<std::array<int, 3>> kSizes = {{7, 65, 130}, {1, 1, 1},  {63, 64, 65}, {65, 63, 64},
                                                {64, 65, 63}, {9, 17, 3}, {8, 8, 8},    {16, 9, 129}};

TEST(SlicemapVdb, RandomSlicemapsRoundTripForEveryAxis) {
  TempDir dir;
  uint32_t seed = 11;
  for (const auto& res : kSizes)
    for (int axis = 0; axis < 3; ++axis)
      for (double p : {0.3, 0.97}) {
        const vis::GridSpec g = grid(res, axis);
        const vis::Slicemap s = brute::random_slicemap(g, p, seed++);
        const std::string path = dir.file("r.vdb");
        ASSERT_TRUE(vis::write_slicemap_vdb(path, s).is_ok()) << res_name(g);
        const openvdb::BoolGrid::Ptr vdb = read_vdb(path);
        ASSERT_TRUE(vdb) << res_name(g);
        expect_same_voxels(*vdb, s);
        expect_centres(*vdb, g);
      }
}

// Sparse structure on word and leaf boundaries: runs that start and stop at 63/64/65 and 7/8/9.
TEST(SlicemapVdb, RunsAcrossWordAndLeafBoundaries) {
  TempDir dir;
  for (int axis = 0; axis < 3; ++axis) {
    vis::GridSpec g = grid({65, 66, 67}, axis);
    vis::Slicemap s(g, vis::Slicing::kUniform);
    std::mt19937 rng(axis + 5);
    for (int v = 0; v < s.height(); ++v)
      for (int u = 0; u < s.width(); ++u) {
        if ((u * 7 + v * 3) % 5 == 0) continue;  // some empty columns
        const int a = int(rng() % uint32_t(s.depth())), b = int(rng() % uint32_t(s.depth()));
        for (int c = std::min(a, b); c <= std::max(a, b); ++c) s.column(u, v)[c >> 6] |= uint64_t(1) << (c & 63);
      }
    ASSERT_TRUE(vis::write_slicemap_vdb(dir.file("b.vdb"), s).is_ok());
    const openvdb::BoolGrid::Ptr vdb = read_vdb(dir.file("b.vdb"));
    ASSERT_TRUE(vdb);
    expect_same_voxels(*vdb, s);
  }
}

TEST(SlicemapVdb, AllSetGridIsPrunedToTiles) {
  TempDir dir;
  for (int axis = 0; axis < 3; ++axis) {
    // 130 = 16 leaves + 2 voxels, 199 = 24 leaves + 7: full 8³ blocks become tiles, the border stays in leaves.
    const vis::GridSpec g = grid({130, 72, 199}, axis);
    const vis::Slicemap s = brute::random_slicemap(g, 1.0, 1);
    ASSERT_EQ(s.count_set(), g.voxel_count());
    ASSERT_TRUE(vis::write_slicemap_vdb(dir.file("f.vdb"), s).is_ok());
    const openvdb::BoolGrid::Ptr vdb = read_vdb(dir.file("f.vdb"));
    ASSERT_TRUE(vdb);
    expect_same_voxels(*vdb, s);
    // Leaves only along the faces x = 128..129 and z = 192..198 (72 = 9 whole blocks: none along y).
    EXPECT_EQ(vdb->tree().leafCount(), uint64_t(17 * 9 * 25 - 16 * 9 * 24));
    EXPECT_GT(vdb->tree().activeTileCount(), 0u);
  }
  // 256³, all set: each 128³ node is full and becomes one tile of the 4096³ node: no leaf, 8 tiles.
  const vis::GridSpec g = grid({256, 256, 256}, 2, {0, 0, 0}, {1, 1, 1});
  const vis::Slicemap s = brute::random_slicemap(g, 1.0, 1);
  ASSERT_TRUE(vis::write_slicemap_vdb(dir.file("c.vdb"), s).is_ok());
  const openvdb::BoolGrid::Ptr vdb = read_vdb(dir.file("c.vdb"));
  ASSERT_TRUE(vdb);
  EXPECT_EQ(vdb->tree().leafCount(), 0u);
  EXPECT_EQ(vdb->tree().activeTileCount(), 8u);
  EXPECT_EQ(vdb->activeVoxelCount(), g.voxel_count());
  EXPECT_LT(std::filesystem::file_size(dir.file("c.vdb")), 10000u);  // the 4096³ node's masks, 8 tiles
}

// A small object in a 1024³ grid costs what the object costs: the file holds its leaves, not the grid.
TEST(SlicemapVdb, SmallObjectInAHugeGridGivesASmallFile) {
  TempDir dir;
  const vis::GridSpec g = grid({1024, 1024, 1024}, 1, {0, 0, 0}, {1, 1, 1});
  vis::Slicemap s(g, vis::Slicing::kUniform);  // 128 MiB of zero pages, never written but here
  uint64_t set = 0;
  for (int i = 500; i < 520; ++i)
    for (int j = 300; j < 317; ++j)
      for (int k = 1000; k < 1024; ++k) {
        const auto im = g.to_image(i, j, k);
        s.column(im[0], im[1])[im[2] >> 6] |= uint64_t(1) << (im[2] & 63);
        ++set;
      }
  ASSERT_EQ(s.count_set(), set);
  ASSERT_TRUE(vis::write_slicemap_vdb(dir.file("small.vdb"), s).is_ok());
  const openvdb::BoolGrid::Ptr vdb = read_vdb(dir.file("small.vdb"));
  ASSERT_TRUE(vdb);
  EXPECT_EQ(vdb->activeVoxelCount(), set);
  // 8³ blocks: x 500..519 in 62 (partly), 63, 64; y 300..316 in 37 (partly), 38, 39 (partly); z 1000..1023
  // in 125, 126, 127: 27 blocks, of which 2 · 1 · 3 are full (tiles) and 21 partly set (leaves).
  EXPECT_EQ(vdb->tree().leafCount(), 21u);
  EXPECT_EQ(vdb->tree().activeTileCount(), 6u);
  // 204 bytes a leaf, about 1 KiB for each of the two 128³ nodes and 8 KiB for the 4096³ node's masks:
  // what the object costs, not the 128 MiB of the grid's bits.
  EXPECT_LT(std::filesystem::file_size(dir.file("small.vdb")), 21u * 204 + 2 * 1200 + 9000);
  const openvdb::CoordBBox box = vdb->evalActiveVoxelBoundingBox();
  EXPECT_EQ(box.min(), openvdb::Coord(500, 300, 1000));
  EXPECT_EQ(box.max(), openvdb::Coord(519, 316, 1023));
}

TEST(SlicemapVdb, EmptySlicemapGivesAnEmptyReadableGrid) {
  TempDir dir;
  const vis::GridSpec g = grid({33, 20, 70}, 0);
  const vis::Slicemap s(g, vis::Slicing::kUniform);
  ASSERT_TRUE(vis::write_slicemap_vdb(dir.file("e.vdb"), s).is_ok());
  const openvdb::BoolGrid::Ptr vdb = read_vdb(dir.file("e.vdb"));
  ASSERT_TRUE(vdb);
  EXPECT_EQ(vdb->activeVoxelCount(), 0u);
  EXPECT_TRUE(vdb->tree().empty());
  expect_centres(*vdb, g);
}

TEST(SlicemapVdb, GridNameClassTransformAndMetadata) {
  TempDir dir;
  // Non-cubic cells: a ScaleTranslateMap with the three cell sizes.
  const vis::GridSpec g = grid({20, 30, 40}, 2);
  const vis::Slicemap s = brute::random_slicemap(g, 0.5, 3);
  ASSERT_TRUE(vis::write_slicemap_vdb(dir.file("m.vdb"), s).is_ok());
  const openvdb::BoolGrid::Ptr vdb = read_vdb(dir.file("m.vdb"));
  ASSERT_TRUE(vdb);
  EXPECT_EQ(vdb->getName(), "voxels");
  EXPECT_EQ(vdb->getGridClass(), openvdb::GRID_UNKNOWN);
  EXPECT_EQ(vdb->background(), false);
  EXPECT_EQ(vdb->getCreator(), "viscell");
  EXPECT_EQ(vdb->constTransform().mapType(), openvdb::math::ScaleTranslateMap::mapType());
  EXPECT_EQ(vdb->metaValue<openvdb::Vec3i>("grid_res"), openvdb::Vec3i(20, 30, 40));
  EXPECT_EQ(vdb->metaValue<openvdb::Vec3d>("grid_min"), openvdb::Vec3d(g.min[0], g.min[1], g.min[2]));
  EXPECT_EQ(vdb->metaValue<openvdb::Vec3d>("grid_max"), openvdb::Vec3d(g.max[0], g.max[1], g.max[2]));
  expect_centres(*vdb, g);
  // Cubic cells: a uniform scale (what most tools expect for a voxel size).
  const vis::GridSpec c = grid({16, 32, 8}, 1, {-1, 2, 0.5}, {1, 6, 1.5});
  ASSERT_TRUE(vis::write_slicemap_vdb(dir.file("u.vdb"), brute::random_slicemap(c, 0.5, 4)).is_ok());
  const openvdb::BoolGrid::Ptr u = read_vdb(dir.file("u.vdb"));
  ASSERT_TRUE(u);
  EXPECT_EQ(u->constTransform().mapType(), openvdb::math::UniformScaleTranslateMap::mapType());
  EXPECT_TRUE(u->hasUniformVoxels());
  expect_centres(*u, c);
  // A grid of another name, as asked.
  ASSERT_TRUE(vis::write_slicemap_vdb(dir.file("n.vdb"), s, "mask").is_ok());
  EXPECT_TRUE(read_vdb(dir.file("n.vdb"), "mask"));
}

TEST(SlicemapVdb, SameBytesForAnyThreadCountAndAContentUuid) {
  TempDir dir;
  for (int axis = 0; axis < 3; ++axis) {
    const vis::GridSpec g = grid({130, 70, 193}, axis);
    vis::Slicemap s = brute::random_slicemap(g, 0.2, 20 + axis);
    // And a solid block, for tiles.
    for (int i = 16; i < 80; ++i)
      for (int j = 8; j < 56; ++j)
        for (int k = 64; k < 160; ++k) {
          const auto im = g.to_image(i, j, k);
          s.column(im[0], im[1])[im[2] >> 6] |= uint64_t(1) << (im[2] & 63);
        }
    std::string bytes[3];
    for (int t : {1, 2, 0}) {
      std::optional<tbb::global_control> gc;
      if (t > 0) gc.emplace(tbb::global_control::max_allowed_parallelism, size_t(t));
      const std::string path = dir.file("t" + std::to_string(t) + ".vdb");
      ASSERT_TRUE(vis::write_slicemap_vdb(path, s).is_ok());
      bytes[t] = testing_files::read_bytes(path);
    }
    ASSERT_GT(bytes[1].size(), 1000u);
    EXPECT_TRUE(bytes[1] == bytes[2]) << "axis " << axis << ": 1 and 2 threads differ";
    EXPECT_TRUE(bytes[1] == bytes[0]) << "axis " << axis << ": 1 thread and the default differ";
    // The header's UUID (byte 21 on) is what io::File reads as the unique tag: RFC 9562 version 8.
    openvdb::initialize();
    openvdb::io::File f(dir.file("t1.vdb"));
    f.open(false);
    const std::string tag = f.getUniqueTag();
    f.close();
    EXPECT_EQ(tag, bytes[1].substr(21, 36));
    ASSERT_EQ(tag.size(), 36u);
    EXPECT_EQ(tag[14], '8');
    EXPECT_NE(std::string("89ab").find(tag[19]), std::string::npos) << tag;
    // A different grid, a different UUID.
    s.column(0, 0)[0] ^= 1;
    ASSERT_TRUE(vis::write_slicemap_vdb(dir.file("x.vdb"), s).is_ok());
    EXPECT_NE(testing_files::read_bytes(dir.file("x.vdb")).substr(21, 36), tag);
  }
}

TEST(SlicemapVdb, PerspectiveAndLocalSlicingAreRefused) {
  TempDir dir;
  vis::GridSpec p;
  p.perspective = true;
  p.eye = {0, 0, -5};
  p.target = {0, 0, 0};
  p.fov_deg = 40;
  p.near = 1;
  p.far = 9;
  p.res = {16, 12, 20};
  const vis::Slicemap sp(p, vis::Slicing::kUniform);
  const geom::Status a = vis::write_slicemap_vdb(dir.file("p.vdb"), sp);
  EXPECT_EQ(a.error(), geom::Error::kUnsupported);
  EXPECT_NE(a.message().find("perspective"), std::string::npos) << a.message();
  const vis::Slicemap sl(grid({8, 8, 8}, 2), vis::Slicing::kLocal);
  const geom::Status b = vis::write_slicemap_vdb(dir.file("l.vdb"), sl);
  EXPECT_EQ(b.error(), geom::Error::kUnsupported);
  EXPECT_NE(b.message().find("local"), std::string::npos) << b.message();
  EXPECT_TRUE(dir.entries().empty());  // nothing written, no temporary left
}

TEST(SlicemapVdb, UnwritableFolderFailsWithoutLeavingFiles) {
  TempDir dir;
  const vis::Slicemap s = brute::random_slicemap(grid({9, 9, 9}, 0), 0.5, 9);
  const geom::Status st = vis::write_slicemap_vdb(dir.file("missing/x.vdb"), s);
  EXPECT_EQ(st.error(), geom::Error::kIo);
  EXPECT_TRUE(dir.entries().empty());
}

}  // namespace
