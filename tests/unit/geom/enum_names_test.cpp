// parse_X / to_string of every enum the command line names: each table's
// names round-trip, unknown names are refused with the choices listed.
#include <gtest/gtest.h>

#include "enum_checks.h"
#include "geom/io.h"
#include "geom/penumbra.h"
#include "geom/watertight.h"

namespace {

using enum_checks::expect_round_trips;

TEST(EnumNames, RoundTrip) {
  expect_round_trips(geom::kMeshFormatNames, geom::parse_mesh_format);
  expect_round_trips(geom::kRepairFallbackNames, geom::parse_repair_fallback);
  expect_round_trips(geom::kOpenSurfacesNames, geom::parse_open_surfaces);
  EXPECT_STREQ(geom::to_string(geom::MeshFormat::kAuto), "auto");
  EXPECT_EQ(geom::mesh_format_list(), "obj ply off stl gltf glb drc");
}

TEST(EnumNames, PenumbraBoundSpec) {
  for (const auto& e : geom::kPenumbraBoundNames) {
    auto b = geom::parse_penumbra_bound(e.name);
    ASSERT_TRUE(b.is_ok()) << e.name;
    EXPECT_EQ(b->bound, e.value);
    EXPECT_EQ(geom::to_string(*b), e.value == geom::PenumbraBound::kKgon ? "kgon:6" : e.name);
  }
  auto k = geom::parse_penumbra_bound("kgon:12");
  ASSERT_TRUE(k.is_ok());
  EXPECT_EQ(k->kgon_sides, 12);
  EXPECT_EQ(geom::to_string(*k), "kgon:12");
  for (const char* bad : {"kgon:", "kgon:2", "kgon:1234567", "hull:3", "exact:", "kgon:-4"})
    EXPECT_FALSE(geom::parse_penumbra_bound(bad).is_ok()) << bad;
}

}  // namespace
