#pragma once
// Repair options for the unit tests' small meshes: a coarser voxel check and fewer Hausdorff samples
// than the defaults.
#include <cstddef>

#include "geom/watertight.h"

namespace test_repair {

inline geom::RepairOptions fast_options(int voxel_resolution = 16, size_t hausdorff_samples = 2000) {
  geom::RepairOptions o;
  o.verify.voxel_resolution = voxel_resolution;
  o.hausdorff_samples = hausdorff_samples;
  return o;
}

}  // namespace test_repair
