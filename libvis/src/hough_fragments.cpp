// vis::HoughFragments: compute_hidden_samples' set-up kept alive, and its
// unstepped Hough fragments one (triangle, texel) at a time.
#include "vis/hough_fragments.h"

#include <bit>

#include "bitmask_internal.h"

namespace vis {

HoughFragments::HoughFragments() : p_(std::make_unique<detail::Prepared>()) {}
HoughFragments::~HoughFragments() = default;

geom::Result<std::unique_ptr<HoughFragments>> HoughFragments::create(const geom::Mesh& mesh, const Patch& source,
                                                                     std::span<const SourceSample> samples,
                                                                     const Patch& receiver, int width, int height,
                                                                     const VisibilityOptions& options) {
  if (options.method != BitmaskMethod::kHough)
    return geom::Status(geom::Error::kInvalidArgument, "Hough fragments need the hough method");
  std::unique_ptr<HoughFragments> f(new HoughFragments());
  VisibilityOptions o = options;
  o.stepped_rows = false;
  o.progress = nullptr;
  if (geom::Status s = detail::prepare(mesh, source, samples, receiver, width, height, o, *f->p_); !s) return s;
  return f;
}

size_t HoughFragments::size() const { return p_->jobs.size(); }
uint32_t HoughFragments::mesh_triangle(size_t k) const { return p_->job_triangle[k]; }
const std::array<geom::Vec3d, 3>& HoughFragments::vertices(size_t k) const { return p_->jobs[k].v; }

HoughFragments::Region HoughFragments::region(size_t k) const {
  const detail::Region& r = p_->jobs[k].region;
  return {r.xmin, r.xmax, r.ymin, r.ymax, r.unbounded};
}

bool HoughFragments::covers(size_t k, int x, int y) const {
  int x0, x1;
  detail::region_row(p_->jobs[k].region, p_->options.bound, y, width(), x0, x1);
  return x >= x0 && x <= x1;
}

HoughFragments::Fragment HoughFragments::fragment(size_t k, int x, int y) const {
  const detail::HoughFragment h = detail::hough_fragment(p_->c, p_->jobs[k], x, y);
  Fragment f;
  f.slab = h.slab, f.w0 = h.w0, f.w1 = h.w1, f.lines = h.lines;
  for (int i = 0; i < h.lines; ++i)
    f.line[size_t(i)] = {h.line[size_t(i)].nx, h.line[size_t(i)].ny, h.line[size_t(i)].c, h.line[size_t(i)].theta,
                         h.line[size_t(i)].r};
  return f;
}

void HoughFragments::apply(const Fragment& f, uint64_t* mask) const {
  detail::HoughFragment h;
  h.slab = f.slab, h.w0 = f.w0, h.w1 = f.w1, h.lines = f.lines;
  for (int i = 0; i < f.lines; ++i)
    h.line[size_t(i)] = {f.line[size_t(i)].nx, f.line[size_t(i)].ny, f.line[size_t(i)].c, f.line[size_t(i)].theta,
                         f.line[size_t(i)].r};
  detail::apply_fragment(p_->c, h, mask);
}

HiddenMap HoughFragments::compute(VisibilityStats* stats) const {
  HiddenMap map;
  map.width = width(), map.height = height(), map.words = words(), map.num_samples = int(num_samples());
  map.bits.assign(size_t(map.width) * size_t(map.height) * size_t(map.words), 0);
  VisibilityStats st = p_->st;
  for (size_t k = 0; k < size(); ++k)
    for (int y = 0; y < map.height; ++y) {
      int x0, x1;
      detail::region_row(p_->jobs[k].region, p_->options.bound, y, map.width, x0, x1);
      for (int x = x0; x <= x1; ++x) {
        ++st.region_texels, ++st.fragments;
        const detail::HoughFragment f = detail::hough_fragment(p_->c, p_->jobs[k], x, y);
        st.slab_fragments += f.slab ? 1 : 0;
        detail::apply_fragment(p_->c, f, map.texel(x, y));
      }
    }
  for (uint64_t w : map.bits) st.hidden_bits += uint64_t(std::popcount(w));
  if (stats) *stats = st;
  return map;
}

int HoughFragments::width() const { return p_->points->width(); }
int HoughFragments::height() const { return p_->points->height(); }
int HoughFragments::words() const { return p_->c.words; }
size_t HoughFragments::num_samples() const { return p_->c.N; }
const HoughTable& HoughFragments::table() const { return *p_->table; }
const VisibilityOptions& HoughFragments::options() const { return p_->options; }
const PairPoints& HoughFragments::points() const { return *p_->points; }
const VisibilityStats& HoughFragments::setup_stats() const { return p_->st; }

HoughFragments::Constants HoughFragments::constants() const {
  const detail::Context& c = p_->c;
  const PairPoints& pts = *p_->points;
  Constants k;
  k.source = p_->grown;
  k.receiver = pts.receiver();
  const Patch& s = p_->grown;
  k.source_corners = {s.corner, geom::sub(s.corner, {-s.u[0], -s.u[1], -s.u[2]}), s.at(1, 1),
                      geom::sub(s.corner, {-s.v[0], -s.v[1], -s.v[2]})};
  k.ns = c.ns, k.wv = c.wv, k.nss = c.nss, k.side = c.side, k.slab_margin = c.slab_margin, k.scale = c.scale;
  // As influence_region orients it: towards the source's centre.
  geom::Vec3d n = pts.receiver_normal();
  double flip = 1;
  if (geom::dot(n, geom::sub(s.at(0.5, 0.5), k.receiver.corner)) < 0) n = {-n[0], -n[1], -n[2]}, flip = -1;
  k.region_normal = n;
  k.region_h_lo = std::min(flip * pts.min_height(), flip * pts.max_height());
  k.region_h_hi = std::max(flip * pts.min_height(), flip * pts.max_height());
  std::copy(c.band_wlo.begin(), c.band_wlo.end(), k.band_wlo.begin());
  std::copy(c.band_whi.begin(), c.band_whi.end(), k.band_whi.begin());
  const HoughTable& t = *p_->table;
  for (int i = 0; i <= t.theta_res(); ++i)
    k.boundary_x.push_back(t.boundary_x(i)), k.boundary_y.push_back(t.boundary_y(i));
  return k;
}

}  // namespace vis
