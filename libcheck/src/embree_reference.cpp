// The Embree 3 ground truth: scene building from a geom::Mesh, single-ray,
// multi-hit and batched occlusion queries, Embree errors turned into Status.
#include "check/embree_reference.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <mutex>
#include <string>

#include "geom/vec.h"

namespace check {
namespace {

const char* rtc_error_name(RTCError e) {
  switch (e) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_UNKNOWN: return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "unrecognized error";
}

RTCBuildQuality rtc_quality(EmbreeBuildQuality q) {
  switch (q) {
    case EmbreeBuildQuality::kLow: return RTC_BUILD_QUALITY_LOW;
    case EmbreeBuildQuality::kMedium: return RTC_BUILD_QUALITY_MEDIUM;
    case EmbreeBuildQuality::kHigh: return RTC_BUILD_QUALITY_HIGH;
  }
  return RTC_BUILD_QUALITY_HIGH;
}

// The context of an all_hits query: Embree hands the context pointer to the
// filter, so the collector rides behind the RTCIntersectContext it extends.
struct HitCollector {
  RTCIntersectContext ctx;
  std::vector<RayHit>* hits;
};

// The context of a hit_distances query: only the distances are kept.
struct DistanceCollector {
  RTCIntersectContext ctx;
  std::vector<float>* out;
};

void collect_distance_and_reject(const RTCFilterFunctionNArguments* args) {
  auto* collector = reinterpret_cast<DistanceCollector*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    collector->out->push_back(RTCRayN_tfar(args->ray, args->N, i));
    args->valid[i] = 0;  // reject: traversal continues past this hit
  }
}

void collect_and_reject(const RTCFilterFunctionNArguments* args) {
  auto* collector = reinterpret_cast<HitCollector*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    RayHit h;
    // During the filter call the ray's tfar holds the candidate's distance.
    h.t = RTCRayN_tfar(args->ray, args->N, i);
    h.triangle = RTCHitN_primID(args->hit, args->N, i);
    h.u = RTCHitN_u(args->hit, args->N, i);
    h.v = RTCHitN_v(args->hit, args->N, i);
    h.ng = {RTCHitN_Ng_x(args->hit, args->N, i), RTCHitN_Ng_y(args->hit, args->N, i),
            RTCHitN_Ng_z(args->hit, args->N, i)};
    collector->hits->push_back(h);
    args->valid[i] = 0;  // reject: traversal continues past this hit
  }
}

// The context of an occluded_segments_if query: which candidates count.
struct KeepFilter {
  RTCIntersectContext ctx;
  const std::function<bool(size_t, uint32_t)>* keep;
  size_t first;  // index of the packet's first segment
};

void keep_or_reject(const RTCFilterFunctionNArguments* args) {
  auto* f = reinterpret_cast<KeepFilter*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const size_t seg = f->first + RTCRayN_id(args->ray, args->N, i);
    if (!(*f->keep)(seg, RTCHitN_primID(args->hit, args->N, i))) args->valid[i] = 0;
  }
}

}  // namespace

struct EmbreeReference::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  geom::Vec3d translation{0, 0, 0};
  size_t triangles = 0;
  bool packets16 = false;

  // Errors reported by the device callback (from any thread).
  std::atomic<uint64_t> error_count{0};
  mutable std::mutex error_mutex;
  geom::Status first_error;
  geom::Status last_error;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  static void on_error(void* user, RTCError code, const char* message) {
    auto* self = static_cast<Impl*>(user);
    geom::Status s(geom::Error::kInternal, std::string("Embree: ") + rtc_error_name(code) +
                                               (message && *message ? std::string(": ") + message : ""));
    std::lock_guard<std::mutex> lock(self->error_mutex);
    if (self->first_error.is_ok()) self->first_error = s;
    self->last_error = s;
    self->error_count.fetch_add(1, std::memory_order_relaxed);
  }

  geom::Status error_since(uint64_t count_before) const {
    if (error_count.load(std::memory_order_relaxed) == count_before) return geom::Status::ok();
    std::lock_guard<std::mutex> lock(error_mutex);
    return last_error;
  }

  void origin_to_float(const geom::Vec3d& o, float out[3]) const {
    for (int a = 0; a < 3; ++a) out[a] = float(o[a] - translation[a]);
  }

  void fill_ray(const geom::Vec3d& origin, const geom::Vec3d& dir, double tnear, double tfar, RTCRay& r) const {
    float o[3];
    origin_to_float(origin, o);
    r.org_x = o[0];
    r.org_y = o[1];
    r.org_z = o[2];
    r.dir_x = float(dir[0]);
    r.dir_y = float(dir[1]);
    r.dir_z = float(dir[2]);
    r.tnear = float(tnear);
    r.tfar = float(tfar);  // +inf stays +inf
    r.time = 0.f;
    r.mask = 0xFFFFFFFFu;
    r.id = 0;
    r.flags = 0;
  }  /// One rtcIntersect1 whose context filter (`filter`, reading `collector`,
  /// whose first member is the RTCIntersectContext) sees and rejects every
  /// candidate hit, so traversal visits them all.
  template <class Collector>
  void intersect_all(Collector& collector, RTCFilterFunctionN filter, const geom::Vec3d& origin, const geom::Vec3d& dir,
                     double tnear, double tfar) const {
    rtcInitIntersectContext(&collector.ctx);
    collector.ctx.filter = filter;
    RTCRayHit rh;
    fill_ray_hit(origin, dir, tnear, tfar, rh);
    rtcIntersect1(scene, &collector.ctx, &rh);
  }
  /// A ray as fill_ray, with no hit yet.
  void fill_ray_hit(const geom::Vec3d& origin, const geom::Vec3d& dir, double tnear, double tfar, RTCRayHit& rh) const {
    fill_ray(origin, dir, tnear, tfar, rh.ray);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  }
};

EmbreeReference::EmbreeReference(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
EmbreeReference::EmbreeReference(EmbreeReference&&) noexcept = default;
EmbreeReference& EmbreeReference::operator=(EmbreeReference&&) noexcept = default;
EmbreeReference::~EmbreeReference() = default;

geom::Result<EmbreeReference> EmbreeReference::build(const geom::Mesh& mesh, const EmbreeOptions& options) {
  auto impl = std::make_unique<Impl>();
  const size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
  if (nt > size_t(UINT32_MAX) || nv > size_t(UINT32_MAX))
    return geom::Status(geom::Error::kInvalidArgument, "mesh too large for Embree (more than 2^32 elements)");
  for (size_t t = 0; t < nt; ++t)
    for (uint32_t v : mesh.triangles[t])
      if (v >= nv)
        return geom::Status(geom::Error::kInvalidArgument, "triangle " + std::to_string(t) + " uses vertex " +
                                                               std::to_string(v) + " but there are " +
                                                               std::to_string(nv) + " vertices");
  for (size_t i = 0; i < nv; ++i)
    if (!geom::is_finite(mesh.positions[i]))
      return geom::Status(geom::Error::kInvalidArgument,
                          "vertex " + std::to_string(i) + " has a non-finite coordinate");

  impl->translation = options.translation;
  if (options.recenter && nv > 0) {
    geom::Box3 box = geom::bounding_box(mesh);
    for (int a = 0; a < 3; ++a) impl->translation[a] = 0.5 * (box.min[a] + box.max[a]);
  }
  if (!geom::is_finite(impl->translation))
    return geom::Status(geom::Error::kInvalidArgument, "the Embree translation is not finite");
  impl->triangles = nt;

  impl->device = rtcNewDevice(nullptr);
  if (!impl->device) {
    RTCError e = rtcGetDeviceError(nullptr);
    return geom::Status(geom::Error::kInternal, std::string("Embree: cannot create a device: ") + rtc_error_name(e));
  }
  rtcSetDeviceErrorFunction(impl->device, &Impl::on_error, impl.get());
  if (rtcGetDeviceProperty(impl->device, RTC_DEVICE_PROPERTY_BACKFACE_CULLING_ENABLED) != 0)
    return geom::Status(geom::Error::kUnsupported,
                        "this Embree library culls back faces; the reference needs both faces of every triangle");
  if (rtcGetDeviceProperty(impl->device, RTC_DEVICE_PROPERTY_FILTER_FUNCTION_SUPPORTED) == 0)
    return geom::Status(geom::Error::kUnsupported, "this Embree library has no filter functions; all_hits needs them");

  impl->scene = rtcNewScene(impl->device);
  if (!impl->scene) return impl->error_since(0);
  rtcSetSceneFlags(impl->scene, RTCSceneFlags(RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION));
  rtcSetSceneBuildQuality(impl->scene, rtc_quality(options.quality));

  if (nt > 0) {
    RTCGeometry g = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!g) return impl->error_since(0);
    rtcSetGeometryBuildQuality(g, rtc_quality(options.quality));
    auto* vb = static_cast<float*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
    auto* ib = static_cast<uint32_t*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), nt));
    if (!vb || !ib) {
      rtcReleaseGeometry(g);
      geom::Status s = impl->error_since(0);
      return s.is_ok() ? geom::Status(geom::Error::kResourceLimit, "Embree could not allocate the mesh buffers") : s;
    }
    for (size_t i = 0; i < nv; ++i)
      for (int a = 0; a < 3; ++a) {
        const double c = mesh.positions[i][a] - impl->translation[a];
        if (!(std::fabs(c) <= double(FLT_MAX))) {
          rtcReleaseGeometry(g);
          return geom::Status(geom::Error::kInvalidArgument,
                              "vertex " + std::to_string(i) + " does not fit a float after the translation");
        }
        vb[3 * i + a] = float(c);
      }
    for (size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) ib[3 * t + k] = mesh.triangles[t][k];
    rtcCommitGeometry(g);
    rtcAttachGeometry(impl->scene, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(impl->scene);
  VISCELL_RETURN_IF_ERROR(impl->error_since(0));

  // Probe packet support once: a 16-wide call with every lane masked off.
  {
    const uint64_t before = impl->error_count.load();
    alignas(64) int valid[16];
    alignas(64) RTCRay16 r{};
    for (int i = 0; i < 16; ++i) {
      valid[i] = 0;
      r.tfar[i] = 0.f;
    }
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    rtcOccluded16(valid, impl->scene, &ctx, &r);
    impl->packets16 = impl->error_count.load() == before;
    if (!impl->packets16) {
      // Not an error of the reference: forget it and use single rays.
      std::lock_guard<std::mutex> lock(impl->error_mutex);
      impl->first_error = geom::Status::ok();
      impl->last_error = geom::Status::ok();
      impl->error_count.store(0);
    }
  }
  return EmbreeReference(std::move(impl));
}

geom::Result<EmbreeReference> EmbreeReference::build_recentered(const geom::Mesh& mesh) {
  EmbreeOptions o;
  o.recenter = true;
  return build(mesh, o);
}

geom::Vec3d EmbreeReference::translation() const { return impl_->translation; }
size_t EmbreeReference::num_triangles() const { return impl_->triangles; }

geom::Status EmbreeReference::status() const {
  std::lock_guard<std::mutex> lock(impl_->error_mutex);
  return impl_->first_error;
}

std::optional<RayHit> EmbreeReference::first_hit(const geom::Vec3d& origin, const geom::Vec3d& dir, double tnear,
                                                 double tfar) const {
  VISCELL_DCHECK(geom::is_finite(origin) && geom::is_finite(dir) && tnear >= 0 && tnear <= tfar);
  RTCRayHit rh;
  impl_->fill_ray_hit(origin, dir, tnear, tfar, rh);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  RayHit h;
  h.t = rh.ray.tfar;
  h.triangle = rh.hit.primID;
  h.u = rh.hit.u;
  h.v = rh.hit.v;
  h.ng = {rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z};
  return h;
}

bool EmbreeReference::occluded(const geom::Vec3d& origin, const geom::Vec3d& dir, double tnear, double tfar) const {
  VISCELL_DCHECK(geom::is_finite(origin) && geom::is_finite(dir) && tnear >= 0 && tnear <= tfar);
  RTCRay r;
  impl_->fill_ray(origin, dir, tnear, tfar, r);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcOccluded1(impl_->scene, &ctx, &r);
  return r.tfar == -std::numeric_limits<float>::infinity();
}

std::vector<RayHit> EmbreeReference::all_hits(const geom::Vec3d& origin, const geom::Vec3d& dir, double tfar,
                                              double tnear) const {
  VISCELL_DCHECK(geom::is_finite(origin) && geom::is_finite(dir) && tnear >= 0 && tnear <= tfar);
  std::vector<RayHit> hits;
  HitCollector collector;
  collector.hits = &hits;
  impl_->intersect_all(collector, &collect_and_reject, origin, dir, tnear, tfar);
  // Merge the repeats of one triangle (spatial splits reference a triangle
  // from several leaves), keeping its smallest t.
  std::sort(hits.begin(), hits.end(), [](const RayHit& a, const RayHit& b) {
    return a.triangle != b.triangle ? a.triangle < b.triangle : a.t < b.t;
  });
  hits.erase(
      std::unique(hits.begin(), hits.end(), [](const RayHit& a, const RayHit& b) { return a.triangle == b.triangle; }),
      hits.end());
  std::sort(hits.begin(), hits.end(),
            [](const RayHit& a, const RayHit& b) { return a.t != b.t ? a.t < b.t : a.triangle < b.triangle; });
  return hits;
}

void EmbreeReference::hit_distances(const geom::Vec3d& origin, const geom::Vec3d& dir, std::vector<float>& out,
                                    double tfar, double tnear) const {
  VISCELL_DCHECK(geom::is_finite(origin) && geom::is_finite(dir) && tnear >= 0 && tnear <= tfar);
  DistanceCollector collector;
  collector.out = &out;
  impl_->intersect_all(collector, &collect_distance_and_reject, origin, dir, tnear, tfar);
}

namespace {

// Lane k of a 16-ray packet from one ray (its id is the lane).
void put_lane(RTCRay16& r, int k, const RTCRay& one) {
  r.org_x[k] = one.org_x;
  r.org_y[k] = one.org_y;
  r.org_z[k] = one.org_z;
  r.tnear[k] = one.tnear;
  r.dir_x[k] = one.dir_x;
  r.dir_y[k] = one.dir_y;
  r.dir_z[k] = one.dir_z;
  r.time[k] = 0.f;
  r.tfar[k] = one.tfar;
  r.mask[k] = one.mask;
  r.id[k] = unsigned(k);
  r.flags[k] = 0;
}

}  // namespace

geom::Result<std::vector<uint8_t>> EmbreeReference::occluded_rays(std::span<const RayQuery> rays) const {
  for (size_t i = 0; i < rays.size(); ++i) {
    const RayQuery& q = rays[i];
    if (!geom::is_finite(q.origin) || !geom::is_finite(q.dir) || std::isnan(q.tfar) || !(q.tnear >= 0) ||
        !(q.tnear <= q.tfar))
      return geom::Status(geom::Error::kInvalidArgument,
                          "ray " + std::to_string(i) + " has a non-finite origin or direction or a bad t range");
  }
  std::vector<uint8_t> out(rays.size(), 0);
  const uint64_t before = impl_->error_count.load();
  const size_t packets = (rays.size() + 15) / 16;
  const Impl& impl = *impl_;
  // Fixed packets of 16 consecutive rays: the same rays share a packet
  // whatever the thread count, so the results cannot depend on it.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, packets), [&](const tbb::blocked_range<size_t>& range) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (size_t p = range.begin(); p != range.end(); ++p) {
      const size_t first = 16 * p, count = std::min<size_t>(16, rays.size() - first);
      if (!impl.packets16) {
        for (size_t k = 0; k < count; ++k) {
          const RayQuery& q = rays[first + k];
          RTCRay r;
          impl.fill_ray(q.origin, q.dir, q.tnear, q.tfar, r);
          rtcOccluded1(impl.scene, &ctx, &r);
          out[first + k] = r.tfar == -std::numeric_limits<float>::infinity();
        }
        continue;
      }
      alignas(64) int valid[16];
      alignas(64) RTCRay16 r;
      for (int k = 0; k < 16; ++k) {
        // Masked-off lanes still get a harmless ray (Embree may read them).
        const bool live = size_t(k) < count;
        RTCRay one;
        if (live) {
          const RayQuery& q = rays[first + k];
          impl.fill_ray(q.origin, q.dir, q.tnear, q.tfar, one);
        } else {
          impl.fill_ray({0, 0, 0}, {0, 0, 1}, 0, 0, one);
        }
        valid[k] = live ? -1 : 0;
        put_lane(r, k, one);
      }
      rtcOccluded16(valid, impl.scene, &ctx, &r);
      for (size_t k = 0; k < count; ++k) out[first + k] = r.tfar[k] == -std::numeric_limits<float>::infinity();
    }
  });
  VISCELL_RETURN_IF_ERROR(impl_->error_since(before));
  return out;
}

geom::Result<std::vector<uint8_t>> EmbreeReference::occluded_segments(std::span<const Segment> segments, double s_begin,
                                                                      double s_end) const {
  if (!(s_begin >= 0) || !(s_begin <= s_end) || !std::isfinite(s_end))
    return geom::Status(geom::Error::kInvalidArgument, "occluded_segments needs 0 <= s_begin <= s_end");
  std::vector<RayQuery> rays(segments.size());
  std::vector<uint8_t> degenerate(segments.size(), 0);
  for (size_t i = 0; i < segments.size(); ++i) {
    const Segment& s = segments[i];
    RayQuery& q = rays[i];
    q.origin = s.a;
    q.dir = {s.b[0] - s.a[0], s.b[1] - s.a[1], s.b[2] - s.a[2]};
    q.tnear = s_begin;
    q.tfar = s_end;
    if (q.dir[0] == 0 && q.dir[1] == 0 && q.dir[2] == 0) {
      degenerate[i] = 1;
      q.dir = {0, 0, 1};
      q.tfar = q.tnear;
    }
  }
  geom::Result<std::vector<uint8_t>> r = occluded_rays(rays);
  if (!r) return r;
  for (size_t i = 0; i < segments.size(); ++i)
    if (degenerate[i]) (*r)[i] = 0;
  return r;
}

}  // namespace check

namespace check {

geom::Result<std::vector<uint8_t>> EmbreeReference::occluded_segments_if(
    std::span<const Segment> segments, const std::function<bool(size_t, uint32_t)>& keep, double s_begin,
    double s_end) const {
  if (!(s_begin >= 0) || !(s_begin <= s_end) || !std::isfinite(s_end))
    return geom::Status(geom::Error::kInvalidArgument, "occluded_segments_if needs 0 <= s_begin <= s_end");
  for (size_t i = 0; i < segments.size(); ++i)
    if (!geom::is_finite(segments[i].a) || !geom::is_finite(segments[i].b))
      return geom::Status(geom::Error::kInvalidArgument, "segment " + std::to_string(i) + " is not finite");
  std::vector<uint8_t> out(segments.size(), 0);
  const uint64_t before = impl_->error_count.load();
  const size_t packets = (segments.size() + 15) / 16;
  const Impl& impl = *impl_;
  auto ray_of = [&](size_t i, RTCRay& r) {
    const Segment& s = segments[i];
    const geom::Vec3d d{s.b[0] - s.a[0], s.b[1] - s.a[1], s.b[2] - s.a[2]};
    if (d[0] == 0 && d[1] == 0 && d[2] == 0) impl.fill_ray(s.a, {0, 0, 1}, s_begin, s_begin, r);
    else impl.fill_ray(s.a, d, s_begin, s_end, r);
  };
  // Fixed packets of 16 consecutive segments, as occluded_rays.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, packets), [&](const tbb::blocked_range<size_t>& range) {
    KeepFilter f;
    rtcInitIntersectContext(&f.ctx);
    f.ctx.filter = &keep_or_reject;
    f.keep = &keep;
    for (size_t p = range.begin(); p != range.end(); ++p) {
      const size_t first = 16 * p, count = std::min<size_t>(16, segments.size() - first);
      f.first = first;
      if (!impl.packets16) {
        for (size_t k = 0; k < count; ++k) {
          RTCRay r;
          ray_of(first + k, r);
          r.id = unsigned(k);
          rtcOccluded1(impl.scene, &f.ctx, &r);
          out[first + k] = r.tfar == -std::numeric_limits<float>::infinity();
        }
        continue;
      }
      alignas(64) int valid[16];
      alignas(64) RTCRay16 r;
      for (int k = 0; k < 16; ++k) {
        const bool live = size_t(k) < count;
        RTCRay one;
        if (live) ray_of(first + size_t(k), one);
        else impl.fill_ray({0, 0, 0}, {0, 0, 1}, 0, 0, one);
        valid[k] = live ? -1 : 0;
        put_lane(r, k, one);
      }
      rtcOccluded16(valid, impl.scene, &f.ctx, &r);
      for (size_t k = 0; k < count; ++k) out[first + k] = r.tfar[k] == -std::numeric_limits<float>::infinity();
    }
  });
  VISCELL_RETURN_IF_ERROR(impl_->error_since(before));
  for (size_t i = 0; i < segments.size(); ++i) {
    const Segment& s = segments[i];
    if (s.a == s.b) out[i] = 0;
  }
  return out;
}

}  // namespace check
