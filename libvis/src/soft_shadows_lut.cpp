// The lookup table of planes for the lut method of vis::compute_shadows: the
// light samples in front of a plane, looked up by (two angles, distance) of
// the plane after the light's virtual scaling to a ball; the word kernel that
// ANDs the three edge-plane masks of a fragment (AVX2 chosen at run time).
// Based on: thesis ch. 13 §3.2 ("LU takes a 3D plane as input and returns a
// bit pattern corresponding to the light-samples behind the plane"; "a 3D
// texture ... two angles and a distance"), §3.1 (virtual scaling of
// ellipsoidal sources). The error bound is in vis/soft_shadows.h (ShadowLut).
#include <immintrin.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>

#include "geom/vec.h"
#include "soft_shadows_internal.h"
#include "vis/soft_shadows.h"

namespace vis {
namespace {

using geom::Vec3d;

// 3×3 row-major helpers.
Vec3d mul(const std::array<double, 9>& m, const Vec3d& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}

bool invert(const std::array<double, 9>& m, std::array<double, 9>& inv) {
  const double a = m[0], b = m[1], c = m[2], d = m[3], e = m[4], f = m[5], g = m[6], h = m[7], i = m[8];
  const double A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
  const double det = a * A + b * B + c * C;
  if (!(std::fabs(det) > 0) || !std::isfinite(det)) return false;
  const double k = 1 / det;
  inv = {A * k, -(b * i - c * h) * k, (b * f - c * e) * k, B * k, (a * i - c * g) * k, -(a * f - c * d) * k,
         C * k, -(a * h - b * g) * k, (a * e - b * d) * k};
  return true;
}

// M's columns: the light's semi-axes (see ShadowLut).
bool light_axes(const ShadowLight& l, std::array<Vec3d, 3>& col) {
  switch (l.kind) {
    case ShadowLightKind::kPoint: return false;
    case ShadowLightKind::kSphere: col = {Vec3d{l.radius, 0, 0}, Vec3d{0, l.radius, 0}, Vec3d{0, 0, l.radius}}; break;
    case ShadowLightKind::kEllipsoid: col = l.axes; break;
    case ShadowLightKind::kDisc: {
      const Vec3d n = geom::normalized(l.axes[0]);
      const Vec3d e1 = geom::any_perpendicular(n), e2 = geom::normalized(geom::cross(n, e1));
      col = {geom::scale(e1, l.radius), geom::scale(e2, l.radius), geom::scale(n, l.radius)};
      break;
    }
    case ShadowLightKind::kRect: {
      const double r = 1 / std::sqrt(2.0);
      const double h = std::min(geom::norm(l.axes[0]), geom::norm(l.axes[1])) * r;
      col = {geom::scale(l.axes[0], r), geom::scale(l.axes[1], r),
             geom::scale(geom::normalized(geom::cross(l.axes[0], l.axes[1])), h)};
      break;
    }
  }
  return true;
}

std::atomic<int> g_lut_isa{-1};  // -1: not chosen yet, 0: baseline x86-64, 1: AVX2

bool lut_avx2() {
  int isa = g_lut_isa.load(std::memory_order_relaxed);
  if (isa < 0) {
    isa = __builtin_cpu_supports("avx2") ? 1 : 0;
    g_lut_isa.store(isa, std::memory_order_relaxed);
  }
  return isa == 1;
}

void or_words_baseline(uint64_t* mask, const uint64_t* side, uint64_t sx, const detail::LutRef r[3], int words) {
  for (int w = 0; w < words; ++w)
    mask[w] |= (side[w] ^ sx) & (r[0].w[w] ^ r[0].x) & (r[1].w[w] ^ r[1].x) & (r[2].w[w] ^ r[2].x);
}

#define LUT_LD(p) _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p))
__attribute__((target("avx2"))) void or_words_avx2(uint64_t* mask, const uint64_t* side, uint64_t sx,
                                                   const detail::LutRef r[3], int words) {
  int w = 0;
  const __m256i vsx = _mm256_set1_epi64x(int64_t(sx)), x0 = _mm256_set1_epi64x(int64_t(r[0].x)),
                x1 = _mm256_set1_epi64x(int64_t(r[1].x)), x2 = _mm256_set1_epi64x(int64_t(r[2].x));
  for (; w + 4 <= words; w += 4) {
    __m256i v = _mm256_xor_si256(LUT_LD(side + w), vsx);
    v = _mm256_and_si256(v, _mm256_xor_si256(LUT_LD(r[0].w + w), x0));
    v = _mm256_and_si256(v, _mm256_xor_si256(LUT_LD(r[1].w + w), x1));
    v = _mm256_and_si256(v, _mm256_xor_si256(LUT_LD(r[2].w + w), x2));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(mask + w), _mm256_or_si256(LUT_LD(mask + w), v));
  }
  for (; w < words; ++w) mask[w] |= (side[w] ^ sx) & (r[0].w[w] ^ r[0].x) & (r[1].w[w] ^ r[1].x) & (r[2].w[w] ^ r[2].x);
}
#undef LUT_LD

}  // namespace

bool detail::use_avx2_shadow_lut(bool on) {
  if (on && !__builtin_cpu_supports("avx2")) return false;
  g_lut_isa.store(on ? 1 : 0, std::memory_order_relaxed);
  return true;
}

double ShadowLut::cell_error() const { return rho * ((1.5 * geom::kPi + 1) / double(res) + 1e-9); }

uint64_t estimate_lut_bytes(size_t samples, int res) {
  const uint64_t r = uint64_t(std::max(res, 0));
  return (r / 2) * r * r * ((uint64_t(samples) + 63) / 64) * 8;
}

geom::Result<ShadowLut> build_shadow_lut(const ShadowLight& light, std::span<const Vec3d> samples, int res) {
  auto bad = [](const std::string& m) { return geom::Status(geom::Error::kInvalidArgument, m); };
  VISCELL_RETURN_IF_ERROR(validate_shadow_light(light));
  if (res < 16 || res > 512 || res % 2 != 0) return bad("the lookup table's resolution must be even, in [16, 512]");
  if (samples.empty()) return bad("the lookup table needs at least one light sample");
  std::array<Vec3d, 3> col{};
  if (!light_axes(light, col)) return bad("a point light has no lookup table (one sample: the exact test)");
  const std::array<double, 9> m{col[0][0], col[1][0], col[2][0], col[0][1], col[1][1],
                                col[2][1], col[0][2], col[1][2], col[2][2]};
  ShadowLut lut;
  if (!invert(m, lut.to_unit)) return bad("the light's axes are linearly dependent");
  lut.normal = {m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]};  // Mᵀ
  lut.res = res;
  lut.num_samples = samples.size();
  lut.words = int((samples.size() + 63) / 64);
  lut.center = light_center(light);
  const size_t N = samples.size();
  std::vector<Vec3d> unit(N);
  double rho = 0;
  for (size_t i = 0; i < N; ++i) {
    unit[i] = mul(lut.to_unit, geom::sub(samples[i], lut.center));
    rho = std::max(rho, geom::norm(unit[i]));
  }
  if (!(rho > 0) || !std::isfinite(rho)) rho = 1;
  lut.rho = rho * (1 + 1e-12);
  const int nt = res / 2, nf = res, nd = res, words = lut.words;
  lut.bits.assign(size_t(nt) * size_t(nf) * size_t(nd) * size_t(words), 0);
  const double dth = geom::kPi / res, dph = 2 * geom::kPi / res, dd = 2 * lut.rho / res;
  tbb::parallel_for(tbb::blocked_range<int>(0, nt * nf), [&](const tbb::blocked_range<int>& r) {
    std::vector<std::pair<double, uint32_t>> t(N);
    std::vector<uint64_t> acc(static_cast<size_t>(words));
    for (int cell = r.begin(); cell != r.end(); ++cell) {
      const int it = cell / nf, ip = cell % nf;
      const double th = (it + 0.5) * dth, ph = -geom::kPi + (ip + 0.5) * dph;
      const Vec3d nc{std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
      for (size_t i = 0; i < N; ++i) t[i] = {geom::dot(nc, unit[i]), uint32_t(i)};
      std::sort(t.begin(), t.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      std::fill(acc.begin(), acc.end(), 0);
      size_t k = 0;
      uint64_t* base = lut.bits.data() + size_t(cell) * size_t(nd) * size_t(words);
      for (int id = nd - 1; id >= 0; --id) {
        const double dc = -lut.rho + (id + 0.5) * dd;
        for (; k < N && t[k].first >= dc; ++k) acc[t[k].second / 64] |= uint64_t(1) << (t[k].second % 64);
        std::copy(acc.begin(), acc.end(), base + size_t(id) * size_t(words));
      }
    }
  });
  return lut;
}

int detail::lut_find(const ShadowLut& lut, const Vec3d& n, const Vec3d& p, const uint64_t* zeros, LutRef& out) {
  Vec3d u = mul(lut.normal, n);
  const double len = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  if (!(len > 0) || !std::isfinite(len)) return -1;
  const double inv = 1 / len;
  u = geom::scale(u, inv);
  double d = geom::dot(n, geom::sub(p, lut.center)) * inv;
  uint64_t x = 0;
  if (u[2] < 0) u = geom::scale(u, -1.0), d = -d, x = ~uint64_t(0);
  const int R = lut.res;
  if (d > lut.rho) {  // no sample in front; complemented: every one
    if (!x) return 0;
    out = {zeros, x};
    return 1;
  }
  if (d <= -lut.rho) {  // every sample; complemented: none
    if (x) return 0;
    out = {zeros, ~uint64_t(0)};
    return 1;
  }
  const double th = std::atan2(std::sqrt(u[0] * u[0] + u[1] * u[1]), u[2]);
  const double ph = std::atan2(u[1], u[0]);
  const int it = std::min(R / 2 - 1, int(th * (R / geom::kPi)));
  const int ip = std::clamp(int((ph + geom::kPi) * (R / (2 * geom::kPi))), 0, R - 1);
  const int id = std::clamp(int((d + lut.rho) * (R / (2 * lut.rho))), 0, R - 1);
  out = {lut.bits.data() + ((size_t(it) * size_t(R) + size_t(ip)) * size_t(R) + size_t(id)) * size_t(lut.words), x};
  return 1;
}

void detail::lut_or_words(uint64_t* mask, const uint64_t* side, uint64_t side_x, const LutRef r[3], int words,
                          uint64_t last_mask) {
  if (lut_avx2()) or_words_avx2(mask, side, side_x, r, words);
  else or_words_baseline(mask, side, side_x, r, words);
  mask[words - 1] &= last_mask;
}

bool lut_plane_mask(const ShadowLut& lut, const Vec3d& n, const Vec3d& p, uint64_t* out) {
  const std::vector<uint64_t> zeros(size_t(lut.words), 0);
  detail::LutRef r;
  const int k = detail::lut_find(lut, n, p, zeros.data(), r);
  if (k < 0) return false;
  for (int w = 0; w < lut.words; ++w) out[w] = k == 0 ? 0 : r.w[w] ^ r.x;
  const size_t N = lut.num_samples;
  if (N % 64) out[lut.words - 1] &= (uint64_t(1) << (N % 64)) - 1;
  return true;
}

double lut_plane_distance(const ShadowLut& lut, const Vec3d& n, const Vec3d& p, const Vec3d& s) {
  const Vec3d u = mul(lut.normal, n);
  const double len = geom::norm(u);
  const Vec3d su = mul(lut.to_unit, geom::sub(s, lut.center));
  return geom::dot(u, su) / len - geom::dot(n, geom::sub(p, lut.center)) / len;
}

}  // namespace vis
