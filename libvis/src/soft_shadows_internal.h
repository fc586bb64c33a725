#pragma once
// Machinery shared by the soft-shadow sources (not installed): the lookup of
// one plane in the lut method's table and the word kernel that ANDs three
// looked-up masks into a fragment's mask.
#include <cstdint>

#include "geom/vec.h"
#include "vis/soft_shadows.h"

namespace vis::detail {

/// One looked-up plane: the words `w` XOR `x` (x = ~0 complements).
struct LutRef {
  const uint64_t* w = nullptr;
  uint64_t x = 0;
};

/// -1: n unusable (zero or not finite after the scaling); 0: no sample in
/// front of the plane; 1: `out` holds the mask. `zeros`: lut.words zero words
/// (the "every sample" answer is zeros XOR ~0).
int lut_find(const ShadowLut& lut, const geom::Vec3d& n, const geom::Vec3d& p, const uint64_t* zeros, LutRef& out);

/// mask[w] |= (side[w] ^ side_x) & r0 & r1 & r2 for w < words, then the bits
/// at or above `num_samples` cleared. AVX2 where detail::use_avx2_shadow_lut
/// allows (the default: when the CPU has it); the same bits either way.
void lut_or_words(uint64_t* mask, const uint64_t* side, uint64_t side_x, const LutRef r[3], int words,
                  uint64_t last_mask);

}  // namespace vis::detail
