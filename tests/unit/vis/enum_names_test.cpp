// parse_X / to_string of libvis's enums: each table's names round-trip, unknown
// names are refused with the choices listed.
#include <gtest/gtest.h>

#include "enum_checks.h"
#include "vis/bitmask.h"
#include "vis/grid.h"
#include "vis/slicemap.h"

namespace {

using enum_checks::expect_round_trips;

TEST(VisEnumNames, RoundTrip) {
  expect_round_trips(vis::kRasterRulesNames, vis::parse_raster_rules);
  expect_round_trips(vis::kVoxelModeNames, vis::parse_voxel_mode);
  expect_round_trips(vis::kSlicingNames, vis::parse_slicing);
  expect_round_trips(vis::kSamplePatternNames, vis::parse_sample_pattern);
  expect_round_trips(vis::kBitmaskMethodNames, vis::parse_bitmask_method);
  expect_round_trips(vis::kRegionBoundNames, vis::parse_region_bound);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(*vis::parse_axis(vis::axis_name(a)), a);
  EXPECT_FALSE(vis::parse_axis("w").is_ok());
}

}  // namespace
