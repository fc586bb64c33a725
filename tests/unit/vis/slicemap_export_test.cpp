// Tests of vis/slicemap_export.h: the streamed .npy (dense and packed) and binvox
// files must be byte for byte what the voxel-by-voxel reference encoders
// (encode_npy / encode_binvox of Slicemap::to_dense) write, for every column
// axis, resolutions that are not multiples of 64, perspective grids, and any
// thread count.
#include "vis/slicemap_export.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "geom/file_util.h"
#include "geom/io.h"
#include "test_meshes.h"
#include "test_paths.h"
#include "vis/image_io.h"

namespace {

namespace fs = std::filesystem;

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("viscell_export_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

vis::Slicemap solid(const geom::Mesh& m, const vis::GridSpec& g) {
  vis::VoxelizeOptions o;
  o.mode = vis::VoxelMode::kSolid;
  auto s = vis::voxelize(m, g, o);
  EXPECT_TRUE(s.is_ok()) << s.status().message();
  return std::move(*s);
}

// The packed reference: bit b of byte m of row (i, j) is voxel (i, j, 8m + b).
std::string packed_reference(const vis::Slicemap& s) {
  const auto res = s.grid().res;
  const size_t row = size_t(res[2] + 7) / 8;
  std::vector<uint8_t> bytes(static_cast<size_t>(res[0]) * res[1] * row, 0);
  for (int i = 0; i < res[0]; ++i)
    for (int j = 0; j < res[1]; ++j)
      for (int k = 0; k < res[2]; ++k)
        if (s.voxel(i, j, k)) bytes[(size_t(i) * res[1] + j) * row + size_t(k / 8)] |= uint8_t(1u << (k % 8));
  const uint64_t shape[3] = {uint64_t(res[0]), uint64_t(res[1]), row};
  return *vis::encode_npy<uint8_t>(shape, bytes);
}

void expect_files_match_reference(const vis::Slicemap& s, const TempDir& dir) {
  const auto res = s.grid().res;
  const std::vector<uint8_t> dense = s.to_dense();
  const uint64_t shape[3] = {uint64_t(res[0]), uint64_t(res[1]), uint64_t(res[2])};
  const std::string npy_ref = *vis::encode_npy<uint8_t>(shape, dense);
  vis::VoxelGrid vg;
  vg.dims = res;
  vg.voxels = dense;
  vg.translate = s.grid().min;
  vg.scale = 1.25;
  const std::string binvox_ref = *vis::encode_binvox(vg);
  const std::string packed_ref = packed_reference(s);
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    ASSERT_TRUE(vis::write_slicemap_npy(dir.file("d.npy"), s).is_ok());
    ASSERT_TRUE(vis::write_slicemap_npy(dir.file("p.npy"), s, /*packed=*/true).is_ok());
    ASSERT_TRUE(vis::write_slicemap_binvox(dir.file("b.binvox"), s, vg.translate, vg.scale).is_ok());
    EXPECT_TRUE(*geom::read_file(dir.file("d.npy")) == npy_ref) << "dense .npy, " << threads << " threads";
    EXPECT_TRUE(*geom::read_file(dir.file("p.npy")) == packed_ref) << "packed .npy, " << threads << " threads";
    EXPECT_TRUE(*geom::read_file(dir.file("b.binvox")) == binvox_ref) << "binvox, " << threads << " threads";
  }
}

TEST(SlicemapExport, EveryAxisMatchesTheVoxelByVoxelEncoders) {
  TempDir dir;
  auto bunny = geom::read_mesh(testing_paths::shared("scans/bunny-closed.off"));
  ASSERT_TRUE(bunny.is_ok()) << bunny.status().message();
  for (int axis = 0; axis < 3; ++axis) {
    // Not multiples of 64 and not equal, so that every padding and transpose edge is crossed.
    const vis::GridSpec g = vis::grid_around(*bunny, {131, 70, 97}, axis);
    const vis::Slicemap s = solid(*bunny, g);
    ASSERT_GT(s.count_set(), 1000u);
    SCOPED_TRACE("axis " + std::to_string(axis));
    expect_files_match_reference(s, dir);
  }
}

TEST(SlicemapExport, SmallAndPerspectiveGrids) {
  TempDir dir;
  const geom::Mesh sphere = test_meshes::icosphere(2);
  for (std::array<int, 3> res : {std::array<int, 3>{1, 1, 1}, {3, 64, 65}, {64, 1, 128}, {2, 67, 1100}}) {
    const vis::Slicemap s = solid(sphere, vis::grid_around(sphere, res, 2));
    SCOPED_TRACE(std::to_string(res[0]) + "x" + std::to_string(res[1]) + "x" + std::to_string(res[2]));
    expect_files_match_reference(s, dir);
  }
  auto pg = vis::perspective_grid_around(sphere, {0.3, -0.2, 4}, {0, 0, 0}, {0, 1, 0}, 50, {40, 30, 70});
  ASSERT_TRUE(pg.is_ok()) << pg.status().message();
  expect_files_match_reference(solid(sphere, *pg), dir);
}

TEST(SlicemapExport, FailedWriteLeavesNoFile) {
  const geom::Mesh sphere = test_meshes::icosphere(1);
  const vis::Slicemap s = solid(sphere, vis::grid_around(sphere, {8, 8, 8}, 2));
  const std::string missing = (fs::temp_directory_path() / "viscell_no_such_dir" / "x.npy").string();
  const geom::Status st = vis::write_slicemap_npy(missing, s);
  EXPECT_EQ(st.error(), geom::Error::kIo);
  EXPECT_FALSE(fs::exists(missing));
}

}  // namespace
