# Warnings and floating-point policy shared by every target of ours.
# -ffp-contract=off: no FMA contraction, so rasterizer and predicate results do
# not depend on the compiler's choices. Never -ffast-math.
# -Wno-restrict: GCC 12 reports false -Wrestrict overlaps in std::string
# concatenation at -O2 (GCC bug 105651).
add_library(viscell_flags INTERFACE)
target_compile_options(viscell_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wno-unused-parameter -Wno-restrict -ffp-contract=off -fno-fast-math)
if(VISCELL_SANITIZE)
  target_compile_options(viscell_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(viscell_flags INTERFACE -fsanitize=address,undefined)
endif()
