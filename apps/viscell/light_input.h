#pragma once
// The light options of SPEC.md "Cameras, lights, viewcells", shared by
// `penumbra` (area lights) and `shadows` (a point light too): exactly one of
// --light-point, --light-rect, --light-disc, --light-sphere,
// --light-ellipsoid, and --disc-segments.
#include <string>
#include <vector>

#include "cli.h"
#include "geom/lights.h"
#include "vis/soft_shadows.h"

namespace cli {

struct LightArgs {
  std::vector<double> point, rect, disc, sphere, ellipsoid;
  int disc_segments = 32;
};

/// Adds the option group "light" (exactly one light required: CLI11 makes a
/// missing or second light a usage error) and --disc-segments.
void add_light_options(CLI::App& app, LightArgs& a, bool with_point);

/// Adds --light-sun DX DY DZ ANGLE_DEG (a distant square light: the
/// direction the light travels and the full angular width of the square, in
/// degrees) to the "light" group of add_light_options (call it after), for a
/// command that supports a distant light; `sun` gets the four values.
void add_sun_light_option(CLI::App& app, std::vector<double>& sun);

/// The light as vis::ShadowLight (validated; errors name the flag).
geom::Result<vis::ShadowLight> shadow_light_from_args(const LightArgs& a);

/// The area light as geom::Light (--light-point is not one; the disc as its
/// circumscribed polygon of --disc-segments sides). Errors name the flag.
geom::Result<geom::Light> area_light_from_args(const LightArgs& a);

}  // namespace cli
