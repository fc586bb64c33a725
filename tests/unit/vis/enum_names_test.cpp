// parse_X / to_string of libvis's enums: each table's names round-trip.
#include <gtest/gtest.h>

#include "vis/bitmask.h"
#include "vis/grid.h"
#include "vis/slicemap.h"

namespace {

template <class E, size_t N, class Parse>
void round_trips(const geom::EnumName<E> (&table)[N], Parse parse) {
  for (const auto& e : table) {
    auto v = parse(e.name);
    ASSERT_TRUE(v.is_ok()) << e.name;
    EXPECT_EQ(*v, e.value);
    EXPECT_STREQ(to_string(*v), e.name);
  }
  EXPECT_FALSE(parse("").is_ok());
  EXPECT_FALSE(parse("no-such-name").is_ok());
}

TEST(VisEnumNames, RoundTrip) {
  round_trips(vis::kRasterRulesNames, vis::parse_raster_rules);
  round_trips(vis::kVoxelModeNames, vis::parse_voxel_mode);
  round_trips(vis::kSlicingNames, vis::parse_slicing);
  round_trips(vis::kSamplePatternNames, vis::parse_sample_pattern);
  round_trips(vis::kBitmaskMethodNames, vis::parse_bitmask_method);
  round_trips(vis::kRegionBoundNames, vis::parse_region_bound);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(*vis::parse_axis(vis::axis_name(a)), a);
  EXPECT_FALSE(vis::parse_axis("w").is_ok());
}

}  // namespace
