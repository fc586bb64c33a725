// Box filters of occlusion textures: summed-area tables, NBuffers, mipmaps,
// and the fusion rules. Based on: thesis ch. 11 §1.2 (filters), §1.3 (fusion,
// eq. 11.5); Décoret 2005 (N-buffers). Definitions and bounds:
// vis/occlusion_textures.h.
#include <algorithm>
#include <cmath>
#include <string>

#include "vis/occlusion_textures.h"

namespace vis {

namespace {

int ceil_log2(double x) {
  int l = 0;
  while (l < 30 && double(1 << l) < x) ++l;
  return l;
}

// S at continuous texel coordinates (bilinear inside a texel: exact).
double sat_at(const uint32_t* S, int R, double x, double y) {
  x = std::clamp(x, 0.0, double(R)), y = std::clamp(y, 0.0, double(R));
  const int i = std::min(R - 1, int(x)), j = std::min(R - 1, int(y));
  const double fx = x - i, fy = y - j;
  const size_t w = size_t(R) + 1;
  const double s00 = S[j * w + i], s10 = S[j * w + i + 1], s01 = S[(j + 1) * w + i], s11 = S[(j + 1) * w + i + 1];
  return (1 - fy) * ((1 - fx) * s00 + fx * s10) + fy * ((1 - fx) * s01 + fx * s11);
}

// NBuffer level l at integer corner (i, j); corners outside [−2^l, R] hold empty squares.
float nb_at(const BoxFilterTexture& f, int l, int i, int j) {
  const int lo = -(1 << l), n = f.level_size[l];
  const int x = i - lo, y = j - lo;
  if (x < 0 || y < 0 || x >= n || y >= n) return 0;
  return f.data[f.level_offset[l] + size_t(y) * n + x];
}

// Exact mean of the square of side 2^l with corner (x0, y0): the mean is
// bilinear in the corner between integer corners.
double nb_square(const BoxFilterTexture& f, int l, double x0, double y0) {
  const double fi = std::floor(x0), fj = std::floor(y0);
  const int i = int(fi), j = int(fj);
  const double fx = x0 - fi, fy = y0 - fj;
  return (1 - fy) * ((1 - fx) * nb_at(f, l, i, j) + fx * nb_at(f, l, i + 1, j)) +
         fy * ((1 - fx) * nb_at(f, l, i, j + 1) + fx * nb_at(f, l, i + 1, j + 1));
}

// Mipmap level l bilinear at texel coordinates (x, y) of the base (texel centres at (i + ½)·2^l, zero border).
double mip_bilinear(const BoxFilterTexture& f, int l, double x, double y) {
  const int n = f.level_size[l];
  const double s = 1.0 / double(1 << l);
  const double u = x * s - 0.5, v = y * s - 0.5;
  const double fu = std::floor(u), fv = std::floor(v);
  const int i = int(fu), j = int(fv);
  const double ax = u - fu, ay = v - fv;
  const float* d = f.data.data() + f.level_offset[l];
  auto at = [&](int a, int b) -> double {
    return a < 0 || b < 0 || a >= n || b >= n ? 0.0 : double(d[size_t(b) * n + a]);
  };
  return (1 - ay) * ((1 - ax) * at(i, j) + ax * at(i + 1, j)) + ay * ((1 - ax) * at(i, j + 1) + ax * at(i + 1, j + 1));
}

// λ = log2(w) split into the level below and the blend towards the one above.
void level_and_blend(double w, int levels, int& l, double& f) {
  if (!(w > 1)) {
    l = 0, f = 0;
    return;
  }
  const double lambda = std::log2(w);
  if (lambda >= levels) {
    l = levels, f = 0;
    return;
  }
  l = int(std::floor(lambda));
  f = lambda - l;
}

}  // namespace

int box_filter_levels(int res, double max_kernel_texels) {
  return std::max(0, std::min(ceil_log2(double(std::max(res, 1))), ceil_log2(std::max(max_kernel_texels, 1.0))));
}

uint64_t estimate_occlusion_texture_bytes(int slices, int tex_res, OcclusionFilter filter, double max_kernel_texels) {
  const uint64_t r = uint64_t(std::max(tex_res, 0)), k = uint64_t(std::max(slices, 0));
  uint64_t per = r * r;  // the binary texture
  const int L = box_filter_levels(tex_res, max_kernel_texels);
  if (filter == OcclusionFilter::kSat) {
    per += (r + 1) * (r + 1) * 4;
  } else if (filter == OcclusionFilter::kNBuffers) {
    for (int l = 0; l <= L; ++l) per += (r + (uint64_t(1) << l) + 1) * (r + (uint64_t(1) << l) + 1) * 4;
  } else {
    const uint64_t p = uint64_t(1) << ceil_log2(double(std::max(tex_res, 1)));
    for (int l = 0; l <= L; ++l) per += (p >> l) * (p >> l) * 4;
  }
  return k * per;
}

geom::Result<BoxFilterTexture> build_box_filter(OcclusionFilter filter, int res, std::span<const uint8_t> texels,
                                                int levels) {
  if (res < 1 || res > 4096)
    return geom::Status(geom::Error::kInvalidArgument,
                        "texture resolution " + std::to_string(res) + " not in [1, 4096]");
  const size_t R = size_t(res);
  if (texels.size() != R * R) return geom::Status(geom::Error::kInvalidArgument, "texture: wrong size");
  BoxFilterTexture f;
  f.filter = filter, f.res = res;
  if (filter == OcclusionFilter::kSat) {
    const size_t w = R + 1;
    f.sat.assign(w * w, 0);
    for (size_t y = 0; y < R; ++y) {
      uint32_t row = 0;
      for (size_t x = 0; x < R; ++x) {
        row += texels[y * R + x] ? 1 : 0;
        f.sat[(y + 1) * w + x + 1] = f.sat[y * w + x + 1] + row;
      }
    }
    return f;
  }
  const int L = std::clamp(levels, 0, ceil_log2(double(res)));
  f.levels = L;
  if (filter == OcclusionFilter::kNBuffers) {
    // Level l: corners −2^l … R, the mean of [i, i+2^l) × [j, j+2^l); level l+1 from four level-l lookups.
    size_t total = 0;
    for (int l = 0; l <= L; ++l) {
      f.level_offset.push_back(total);
      f.level_size.push_back(res + (1 << l) + 1);
      total += size_t(f.level_size.back()) * size_t(f.level_size.back());
    }
    f.data.assign(total, 0.0f);
    {
      const int n = f.level_size[0];
      float* d = f.data.data();
      for (size_t y = 0; y < R; ++y)
        for (size_t x = 0; x < R; ++x) d[(y + 1) * n + x + 1] = texels[y * R + x] ? 1.0f : 0.0f;
    }
    for (int l = 0; l < L; ++l) {
      // Corner i of level l+1 is index i + 2^(l+1) there and i + 2^l in level l (m wide): level l+1 index x reads
      // level l at x − 2^l and x (the shift by 2^l), zero outside [0, m).
      const int n = f.level_size[l + 1], m = f.level_size[l], step = 1 << l;
      const float* s = f.data.data() + f.level_offset[l];
      float* d = f.data.data() + f.level_offset[l + 1];
      auto at = [&](int x, int y) { return x < 0 || y < 0 || x >= m || y >= m ? 0.0f : s[size_t(y) * m + x]; };
      for (int y = 0; y < n; ++y) {
        const int y0 = y - step, y1 = y;
        for (int x = 0; x < n; ++x) {
          const int x0 = x - step, x1 = x;
          // Sums of four means of 2^l-squares: exact in float (counts below 2^24).
          d[size_t(y) * n + x] = (at(x0, y0) + at(x1, y0) + at(x0, y1) + at(x1, y1)) * 0.25f;
        }
      }
    }
    return f;
  }
  // Mipmap: P = next power of two, level l of side P / 2^l, each texel the mean of its 2×2 children.
  const int P = 1 << ceil_log2(double(res));
  f.pyramid = P;
  size_t total = 0;
  for (int l = 0; l <= L; ++l) {
    f.level_offset.push_back(total);
    f.level_size.push_back(P >> l);
    total += size_t(P >> l) * size_t(P >> l);
  }
  f.data.assign(total, 0.0f);
  for (size_t y = 0; y < R; ++y)
    for (size_t x = 0; x < R; ++x) f.data[y * size_t(P) + x] = texels[y * R + x] ? 1.0f : 0.0f;
  for (int l = 0; l < L; ++l) {
    const size_t n = size_t(f.level_size[l + 1]), m = size_t(f.level_size[l]);
    const float* s = f.data.data() + f.level_offset[l];
    float* d = f.data.data() + f.level_offset[l + 1];
    for (size_t y = 0; y < n; ++y)
      for (size_t x = 0; x < n; ++x)
        d[y * n + x] = (s[2 * y * m + 2 * x] + s[2 * y * m + 2 * x + 1] + s[(2 * y + 1) * m + 2 * x] +
                        s[(2 * y + 1) * m + 2 * x + 1]) *
                       0.25f;
  }
  return f;
}

double box_filter_mean(const BoxFilterTexture& f, const uint8_t* base, double cx, double cy, double w) {
  const int R = f.res;
  double o = 0;
  switch (f.filter) {
    case OcclusionFilter::kSat: {
      if (w < 1e-6) {  // a point lookup: the texel holding the centre
        const double fx = std::floor(cx), fy = std::floor(cy);
        if (fx < 0 || fy < 0 || fx >= R || fy >= R) return 0;
        return base[size_t(fy) * R + size_t(fx)] ? 1 : 0;
      }
      const double h = w / 2, x0 = cx - h, x1 = cx + h, y0 = cy - h, y1 = cy + h;
      const uint32_t* S = f.sat.data();
      o = (sat_at(S, R, x1, y1) - sat_at(S, R, x0, y1) - sat_at(S, R, x1, y0) + sat_at(S, R, x0, y0)) / (w * w);
      break;
    }
    case OcclusionFilter::kNBuffers: {
      int l;
      double t;
      level_and_blend(w, f.levels, l, t);
      const double s = double(1 << l);
      o = nb_square(f, l, cx - s / 2, cy - s / 2);
      if (t > 0) o = (1 - t) * o + t * nb_square(f, l + 1, cx - s, cy - s);
      break;
    }
    case OcclusionFilter::kMipmap: {
      int l;
      double t;
      level_and_blend(w, f.levels, l, t);
      o = mip_bilinear(f, l, cx, cy);
      if (t > 0) o = (1 - t) * o + t * mip_bilinear(f, l + 1, cx, cy);
      break;
    }
  }
  return std::clamp(o, 0.0, 1.0);
}

double nbuffers_error_bound(double w, int levels) {
  int l;
  double t;
  level_and_blend(w, levels, l, t);
  auto term = [&](int j) {
    const double s = double(1 << j), lo = std::min(w, s), hi = std::max(w, s);
    return hi > 0 ? 1 - (lo / hi) * (lo / hi) : 0.0;
  };
  return (1 - t) * term(l) + (t > 0 ? t * term(l + 1) : 0.0);
}

double fuse_occlusion(OcclusionFusion fusion, std::span<const double> occlusions) {
  switch (fusion) {
    case OcclusionFusion::kProbabilistic: {
      double v = 1;
      for (double o : occlusions) v *= 1 - o;  // eq. 11.5
      return v;
    }
    case OcclusionFusion::kSum: {
      double s = 0;
      for (double o : occlusions) s += o;
      return std::max(0.0, 1 - s);
    }
    case OcclusionFusion::kMax: {
      double m = 0;
      for (double o : occlusions) m = std::max(m, o);
      return 1 - m;
    }
  }
  return 1;
}

}  // namespace vis
