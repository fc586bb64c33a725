// The light options shared by `penumbra` and `shadows` (light_input.h).
#include "light_input.h"

#include <cmath>

namespace cli {

void add_light_options(CLI::App& app, LightArgs& a, bool with_point) {
  auto* g = app.add_option_group("light", "exactly one light");
  if (with_point) g->add_option("--light-point", a.point, "point light X Y Z")->expected(3);
  g->add_option("--light-rect", a.rect, "parallelogram light: corner CX CY CZ, edges UX UY UZ VX VY VZ")->expected(9);
  g->add_option("--light-disc", a.disc, "disc light CX CY CZ NX NY NZ R (as its circumscribed polygon)")->expected(7);
  g->add_option("--light-sphere", a.sphere, "spherical light CX CY CZ R")->expected(4);
  g->add_option("--light-ellipsoid", a.ellipsoid, "ellipsoidal light: center, then three semi-axis vectors")
      ->expected(12);
  g->require_option(1);
  app.add_option("--disc-segments", a.disc_segments, "sides of the polygon circumscribing a disc light")
      ->check(CLI::Range(3, 4096))
      ->capture_default_str();
}

void add_sun_light_option(CLI::App& app, std::vector<double>& sun) {
  CLI::App* g = app.get_option_group("light");
  g->add_option("--light-sun", sun,
                "distant square light (sun): direction DX DY DZ the light travels, full angular width ANGLE_DEG of "
                "the square in (0, 90)")
      ->expected(4);
}

namespace {
geom::Vec3d v3(const std::vector<double>& v, size_t k) { return {v[k], v[k + 1], v[k + 2]}; }
}  // namespace

namespace {
// The light as given, with the flag that gave it (not validated).
geom::Result<vis::ShadowLight> light_as_given(const LightArgs& a, std::string& flag) {
  vis::ShadowLight l;
  if (!a.point.empty()) {
    flag = "--light-point";
    l.kind = vis::ShadowLightKind::kPoint;
    l.origin = v3(a.point, 0);
  } else if (!a.rect.empty()) {
    flag = "--light-rect";
    l.kind = vis::ShadowLightKind::kRect;
    l.origin = v3(a.rect, 0);
    l.axes = {v3(a.rect, 3), v3(a.rect, 6), geom::Vec3d{0, 0, 0}};
  } else if (!a.disc.empty()) {
    flag = "--light-disc";
    l.kind = vis::ShadowLightKind::kDisc;
    l.origin = v3(a.disc, 0);
    l.axes[0] = v3(a.disc, 3);
    l.radius = a.disc[6];
    l.disc_segments = a.disc_segments;
  } else if (!a.sphere.empty()) {
    flag = "--light-sphere";
    l.kind = vis::ShadowLightKind::kSphere;
    l.origin = v3(a.sphere, 0);
    l.radius = a.sphere[3];
  } else if (!a.ellipsoid.empty()) {
    flag = "--light-ellipsoid";
    l.kind = vis::ShadowLightKind::kEllipsoid;
    l.origin = v3(a.ellipsoid, 0);
    l.axes = {v3(a.ellipsoid, 3), v3(a.ellipsoid, 6), v3(a.ellipsoid, 9)};
  } else {
    return geom::Status(geom::Error::kInvalidArgument, "give one light (--light-point, --light-rect, ...)");
  }
  return l;
}
}  // namespace

geom::Result<vis::ShadowLight> shadow_light_from_args(const LightArgs& a) {
  std::string flag;
  auto l = light_as_given(a, flag);
  if (!l) return l;
  if (geom::Status s = vis::validate_shadow_light(*l); !s) return for_flag(flag, s);
  return l;
}

geom::Result<geom::Light> area_light_from_args(const LightArgs& a) {
  if (!a.point.empty())
    return geom::Status(geom::Error::kInvalidArgument, "--light-point: a point light has no penumbra regions");
  if (!a.disc.empty() && (!(a.disc[6] > 0) || !(std::hypot(a.disc[3], a.disc[4], a.disc[5]) > 0)))
    return geom::Status(geom::Error::kInvalidArgument, "--light-disc needs R > 0 and a non-zero normal");
  std::string flag;
  auto l = light_as_given(a, flag);  // compute_penumbra validates the light itself
  if (!l) return l.status();
  auto shape = vis::light_region_shape(*l);
  if (!shape) return geom::Status(geom::Error::kInvalidArgument, "no area light given");
  return *shape;
}

}  // namespace cli
