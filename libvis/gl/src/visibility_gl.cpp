// The GLSL bitmask visibility sampling (Hough method): the influence-region
// quad from a geometry shader, per fragment the backprojected edges looked up
// in a texture of bitmasks, AND-ed and OR-ed into GL_RGBA32UI targets.
// Every double operation mirrors vis::HoughFragments (libvis/src/bitmask_hough.cpp,
// bitmask_regions.cpp) in the same order, marked precise.
// Based on: thesis ch. 12 §3.2 (influence region, eq. 12.3), §3.3-3.5
// (backprojection, texture of bitmasks, AND of the edge masks, OR into the
// hidden-samples map), Fig. 12.4.
#include "vis/gl/visibility_gl.h"

#include <GL/glcorearb.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "geom/stopwatch.h"
#include "geom/vec.h"
#include "gl_program.h"

namespace vis::gl {
namespace {

constexpr int kWordsPerTarget = 2;  // 4 channels of 32 bits
constexpr int kMaxTargets = 8;

const char* kVertexShader = R"(#version 450 core
layout(location = 0) in dvec3 p;
out dvec3 vp;
void main() {
  vp = p;
  gl_Position = vec4(0.0);
}
)";

// Helpers of both shaders, in the CPU's operation order (geom/vec.h).
const char* kCommon = R"(
dvec3 lerp3(dvec3 a, dvec3 b, double t) {  // a + t·(b − a), componentwise
  precise dvec3 q;
  q.x = a.x + t * (b.x - a.x);
  q.y = a.y + t * (b.y - a.y);
  q.z = a.z + t * (b.z - a.z);
  return q;
}
dvec3 cross3(dvec3 p, dvec3 q) {
  precise dvec3 n;
  n.x = p.y * q.z - p.z * q.y;
  n.y = p.z * q.x - p.x * q.z;
  n.z = p.x * q.y - p.y * q.x;
  return n;
}
double dot3(dvec3 a, dvec3 b) {
  precise double r = a.x * b.x + a.y * b.y + a.z * b.z;
  return r;
}
)";

// The influence region (vis::detail::influence_region, planar receiver, both
// sides of the source) and the per-triangle values of the fragments.
std::string geometry_shader() {
  return std::string("#version 450 core\n") + kCommon + R"(
layout(triangles) in;
layout(triangle_strip, max_vertices = 4) out;
in dvec3 vp[];
flat out dvec3 f_v0, f_v1, f_v2;
flat out dvec3 f_hv, f_qv;
flat out dvec2 f_hrange;
flat out dvec4 f_box;  // xmin, xmax, ymin, ymax (pixels, margin included)

uniform dvec3 u_rn, u_rc, u_ru, u_rv, u_nu;
uniform double u_nn, u_h_lo, u_h_hi, u_m, u_cond, u_k6, u_k7;
uniform dvec3 u_sc[4];
uniform double u_dW, u_dH;
uniform dvec3 u_s0, u_ns, u_wv;
uniform double u_side;

double hgt(dvec3 x) {
  precise double r = u_rn.x * (x.x - u_rc.x) + u_rn.y * (x.y - u_rc.y) + u_rn.z * (x.z - u_rc.z);
  return r;
}
double src_height(dvec3 p) {
  precise double r = u_side * (u_ns.x * (p.x - u_s0.x) + u_ns.y * (p.y - u_s0.y) + u_ns.z * (p.z - u_s0.z));
  return r;
}
double src_v(dvec3 p) {
  precise double r = (p.x - u_s0.x) * u_wv.x + (p.y - u_s0.y) * u_wv.y + (p.z - u_s0.z) * u_wv.z;
  return r;
}

void emit(double px, double py, dvec3 hv, dvec3 qv, dvec2 hr, dvec4 box) {
  f_v0 = vp[0];
  f_v1 = vp[1];
  f_v2 = vp[2];
  f_hv = hv;
  f_qv = qv;
  f_hrange = hr;
  f_box = box;
  gl_Position = vec4(float(2.0 * px / u_dW - 1.0), float(2.0 * py / u_dH - 1.0), 0.0, 1.0);
  EmitVertex();
}

void main() {
  dvec3 tri[3] = dvec3[3](vp[0], vp[1], vp[2]);
  // Clip the triangle to h >= h_lo - m.
  dvec3 poly[4];
  int np = 0;
  for (int i = 0; i < 3; ++i) {
    dvec3 a = tri[i];
    dvec3 b = tri[(i + 1) % 3];
    precise double ha = hgt(a) - u_h_lo + u_m;
    precise double hb = hgt(b) - u_h_lo + u_m;
    if (ha >= 0.0) poly[np++] = a;
    if ((ha >= 0.0) != (hb >= 0.0)) {
      precise double t = ha / (ha - hb);
      poly[np++] = lerp3(a, b, t);
    }
  }
  if (np == 0) return;
  precise double hmin_src = hgt(u_sc[0]);
  for (int c = 1; c < 4; ++c) hmin_src = min(hmin_src, hgt(u_sc[c]));
  precise double cmp = u_h_hi + u_m;
  bool whole = hmin_src <= cmp;
  precise double xmin = 0.0, xmax = 0.0, ymin = 0.0, ymax = 0.0;
  bool first = true;
  for (int i = 0; i < np && !whole; ++i) {
    dvec3 x = poly[i];
    precise double hx = hgt(x);
    for (int c = 0; c < 4 && !whole; ++c) {
      dvec3 s = u_sc[c];
      precise double hc = hgt(s);
      precise double gap = hc - hx;
      if (!(gap > u_cond)) {
        whole = true;
        break;
      }
      precise double t = (hc - u_h_lo) / (hc - hx);
      precise dvec3 d = lerp3(s, x, t) - u_rc;
      precise double sx = dot3(cross3(d, u_rv), u_nu) / u_nn * u_dW;
      precise double sy = dot3(cross3(u_ru, d), u_nu) / u_nn * u_dH;
      if (isnan(sx) || isinf(sx) || isnan(sy) || isinf(sy)) {
        whole = true;
        break;
      }
      if (first) {
        xmin = sx, xmax = sx, ymin = sy, ymax = sy;
        first = false;
      } else {
        xmin = min(xmin, sx), xmax = max(xmax, sx), ymin = min(ymin, sy), ymax = max(ymax, sy);
      }
    }
  }
  precise dvec4 box;
  if (whole) {
    box = dvec4(0.0, u_dW, 0.0, u_dH);
  } else {
    precise double span = max(max(xmax - xmin, ymax - ymin), max(u_dW, u_dH));
    precise double ext = max(max(abs(xmin), abs(xmax)), max(abs(ymin), abs(ymax)));
    precise double margin = u_k6 + u_k7 * (span + ext);
    box = dvec4(xmin - margin, xmax + margin, ymin - margin, ymax + margin);
    if (box.y < 0.0 || box.w < 0.0 || box.x > u_dW || box.z > u_dH) return;
  }
  precise dvec3 hv = dvec3(src_height(vp[0]), src_height(vp[1]), src_height(vp[2]));
  precise dvec3 qv = dvec3(src_v(vp[0]), src_v(vp[1]), src_v(vp[2]));
  precise dvec2 hr = dvec2(min(min(hv.x, hv.y), hv.z), max(max(hv.x, hv.y), hv.z));
  // A quad one pixel beyond the box: the fragment shader decides the texels.
  double x0 = clamp(floor(box.x) - 1.0, 0.0, u_dW), x1 = clamp(ceil(box.y) + 1.0, 0.0, u_dW);
  double y0 = clamp(floor(box.z) - 1.0, 0.0, u_dH), y1 = clamp(ceil(box.w) + 1.0, 0.0, u_dH);
  if (!(x0 < x1) || !(y0 < y1)) return;
  emit(x0, y0, hv, qv, hr, box);
  emit(x1, y0, hv, qv, hr, box);
  emit(x0, y1, hv, qv, hr, box);
  emit(x1, y1, hv, qv, hr, box);
  EndPrimitive();
}
)";
}

// The fragments: vis::detail::hough_fragment.
std::string fragment_shader(int targets) {
  std::string s = std::string("#version 450 core\n") + kCommon + R"(
flat in dvec3 f_v0, f_v1, f_v2;
flat in dvec3 f_hv, f_qv;
flat in dvec2 f_hrange;
flat in dvec4 f_box;

uniform int u_W;
uniform double u_dW, u_dH;
uniform dvec3 u_s0, u_su, u_sv, u_ns, u_wv, u_rc, u_ru, u_rv;
uniform double u_nss, u_side, u_slab_margin;
uniform double u_k6, u_one_m6, u_one_m9;  // 1e-6, 1 - 1e-6, 1 - 1e-9
uniform int u_bwlo[64];
uniform int u_bwhi[64];
uniform int u_T, u_R;
uniform double u_rhalf, u_rscale;  // sqrt(2)/2, R/sqrt(2)
uniform int u_words, u_base, u_last_bits;  // map words, first word of this draw, samples in the last word (0: 64)
uniform usampler2DArray u_table;
layout(std430, binding = 0) readonly buffer Boundaries { dvec2 u_bdir[]; };
)";
  for (int i = 0; i < targets; ++i)
    s += "layout(location = " + std::to_string(i) + ") out uvec4 o" + std::to_string(i) + ";\n";
  s += R"(
int n_lines = 0;
int l_theta[5];
int l_r[5];
int w_lo = 0, w_hi = -1;

int theta_bin(double nx, double ny) {
  int i = int((atan(float(ny), float(nx)) + 3.14159265) * (float(u_T) / 6.2831853));
  i = clamp(i, 0, u_T - 1);
  for (int steps = 0; steps <= u_T; ++steps) {
    precise double lo = u_bdir[i].x * ny - u_bdir[i].y * nx;
    precise double hi = u_bdir[i + 1].x * ny - u_bdir[i + 1].y * nx;
    if (lo < 0.0) {
      i = i == 0 ? u_T - 1 : i - 1;
    } else if (hi >= 0.0) {
      i = i == u_T - 1 ? 0 : i + 1;
    } else {
      return i;
    }
  }
  return i;
}
int r_bin(double nx, double ny, double c) {
  precise double len = sqrt(nx * nx + ny * ny);
  precise double f = (c / len + u_rhalf) * u_rscale;
  return int(min(max(f, 0.0), double(u_R - 1)));
}
void add_line(double nx, double ny, double c) {
  l_theta[n_lines] = theta_bin(nx, ny);
  l_r[n_lines] = r_bin(nx, ny, c);
  ++n_lines;
}

// The slab fast path; false when the backprojection is degenerate.
bool slab(double a[3], double b[3], double g[3], double orient, double hr, double qr) {
  if (!(orient != 0.0)) return false;
  precise double v0 = 1e300LF, v1 = -1e300LF;
  for (int k = 0; k < 3; ++k) {
    precise double t = hr / (hr - f_hv[k]);
    precise double v = qr + t * (f_qv[k] - qr);
    v0 = min(v0, v), v1 = max(v1, v);
  }
  precise double mg = u_k6 * (1.0 + max(abs(v0), abs(v1)));
  v0 = v0 - (mg + 0.0);
  v1 = v1 + (mg - 0.0);
  if (v1 < 0.0 || v0 > 1.0) return true;
  int b0 = int(clamp(v0 * 64.0, 0.0, 63.0));
  int b1 = int(clamp(v1 * 64.0, 0.0, 63.0));
  int w0 = u_words, w1 = -1;
  for (int bb = b0; bb <= b1; ++bb) w0 = min(w0, u_bwlo[bb]), w1 = max(w1, u_bwhi[bb]);
  if (w0 > w1) return true;
  double sigma = orient > 0.0 ? 1.0 : -1.0;
  for (int k = 0; k < 3; ++k) {
    precise double ak = sigma * a[k], bk = sigma * b[k], gk = sigma * g[k];
    if (ak == 0.0 && bk == 0.0) {
      if (gk < 0.0) {
        n_lines = 0;
        return true;
      }
      continue;
    }
    precise double cc = ak * 0.5 + bk * 0.5 + gk;
    add_line(-ak, -bk, cc);
  }
  w_lo = w0, w_hi = w1;
  return true;
}

// The triangle clipped to the slab 0 <= h <= h(R), backprojected from R.
void general(dvec3 R) {
  precise double hr = u_side * (u_ns.x * (R.x - u_s0.x) + u_ns.y * (R.y - u_s0.y) + u_ns.z * (R.z - u_s0.z));
  if (!(hr > 0.0)) return;
  precise double hcap = hr * u_one_m9;
  dvec3 v[3] = dvec3[3](f_v0, f_v1, f_v2);
  dvec3 tmp[4];
  double ht[4];
  int nt = 0;
  for (int k = 0; k < 3; ++k) {
    dvec3 a = v[k];
    dvec3 b = v[(k + 1) % 3];
    double ha = f_hv[k], hb = f_hv[(k + 1) % 3];
    if (ha >= 0.0) tmp[nt] = a, ht[nt++] = ha;
    if ((ha >= 0.0) != (hb >= 0.0)) {
      precise double t = ha / (ha - hb);
      tmp[nt] = lerp3(a, b, t), ht[nt++] = 0.0;
    }
  }
  dvec3 poly[5];
  double hp[5];
  int np = 0;
  for (int k = 0; k < nt; ++k) {
    dvec3 a = tmp[k];
    dvec3 b = tmp[(k + 1) % nt];
    double ha = ht[k], hb = ht[(k + 1) % nt];
    if (ha <= hcap) poly[np] = a, hp[np++] = ha;
    if ((ha <= hcap) != (hb <= hcap) && np < 5) {
      precise double t = (ha - hcap) / (ha - hb);
      poly[np] = lerp3(a, b, t), hp[np++] = hcap;
    }
  }
  if (np < 3) return;
  dvec2 q[5];
  for (int k = 0; k < np; ++k) {
    precise double t = hr / (hr - hp[k]);
    dvec3 X = poly[k];
    precise dvec3 d = lerp3(R, X, t) - u_s0;
    precise double qx = dot3(cross3(d, u_sv), u_ns) / u_nss - 0.5 - 0.0;
    precise double qy = dot3(cross3(u_su, d), u_ns) / u_nss - 0.5 - 0.0;
    q[k] = dvec2(qx, qy);
  }
  precise double area = 0.0;
  for (int k = 0; k < np; ++k) {
    dvec2 a = q[k];
    dvec2 b = q[(k + 1) % np];
    area += a.x * b.y - a.y * b.x;
  }
  if (!(abs(area) > 0.0)) return;
  if (area < 0.0)
    for (int k = 0; k < np / 2; ++k) {
      dvec2 t = q[k];
      q[k] = q[np - 1 - k];
      q[np - 1 - k] = t;
    }
  for (int k = 0; k < np; ++k) {
    dvec2 a = q[k];
    dvec2 b = q[(k + 1) % np];
    precise double dx = b.x - a.x, dy = b.y - a.y;
    if (dx == 0.0 && dy == 0.0) continue;
    precise double cc = dy * a.x - dx * a.y;
    add_line(dy, -dx, cc);
  }
  w_lo = 0, w_hi = u_words - 1;
}

// Word w of the fragment's mask (0 outside its words).
uvec2 word_bits(int w) {
  if (w < w_lo || w > w_hi || w >= u_words) return uvec2(0u);
  uvec2 m = uvec2(0xffffffffu);
  if (w == u_words - 1 && u_last_bits != 0) {
    m.x = u_last_bits >= 32 ? 0xffffffffu : ((1u << uint(u_last_bits)) - 1u);
    m.y = u_last_bits <= 32 ? 0u : (u_last_bits == 64 ? 0xffffffffu : ((1u << uint(u_last_bits - 32)) - 1u));
  }
  for (int k = 0; k < n_lines; ++k) {
    uvec4 t = texelFetch(u_table, ivec3(l_r[k], l_theta[k], w >> 1), 0);
    m &= (w & 1) == 0 ? t.xy : t.zw;
  }
  return m;
}

void main() {
  int x = int(gl_FragCoord.x), y = int(gl_FragCoord.y);
  // The CPU's row of the box (vis::detail::region_row, bound aabb).
  precise double cy = double(y) + 0.5;
  if (cy < f_box.z || cy > f_box.w) discard;
  precise double fl = ceil(f_box.x - 0.5), fh = floor(f_box.y - 0.5);
  if (fh < 0.0 || fl > double(u_W - 1) || fl > fh) discard;
  if (double(x) < fl || double(x) > fh) discard;
  // The texel's point R = (C + s·U) + t·V.
  precise double s = (double(x) + 0.5) / u_dW;
  precise double t = (double(y) + 0.5) / u_dH;
  precise dvec3 R;
  R.x = (u_rc.x + s * u_ru.x) + t * u_rv.x;
  R.y = (u_rc.y + s * u_ru.y) + t * u_rv.y;
  R.z = (u_rc.z + s * u_ru.z) + t * u_rv.z;
  // The edge functions at R (vis::detail::edge_lines), normalized by powers of two.
  dvec3 v[3] = dvec3[3](f_v0, f_v1, f_v2);
  precise dvec3 CR = u_s0 - R;
  double a[3], b[3], g[3];
  precise dvec3 n0;
  for (int k = 0; k < 3; ++k) {
    precise dvec3 n = cross3(v[k] - R, v[(k + 1) % 3] - R);
    if (k == 0) n0 = n;
    precise double ak = dot3(n, u_su);
    precise double bk = dot3(n, u_sv);
    precise double gk = dot3(n, CR);
    precise double m = max(abs(ak), abs(bk));
    if (m > 0.0 && !isinf(m) && !isnan(m)) {
      int e;
      frexp(m, e);
      precise double f = ldexp(1.0LF, 1 - e);
      ak = ak * f, bk = bk * f, gk = gk * f;
    }
    a[k] = ak, b[k] = bk, g[k] = gk;
  }
  precise double orient = n0.x * (v[2].x - R.x) + n0.y * (v[2].y - R.y) + n0.z * (v[2].z - R.z);
  precise double hr = u_side * (u_ns.x * (R.x - u_s0.x) + u_ns.y * (R.y - u_s0.y) + u_ns.z * (R.z - u_s0.z));
  precise double qr = (R.x - u_s0.x) * u_wv.x + (R.y - u_s0.y) * u_wv.y + (R.z - u_s0.z) * u_wv.z;
  precise double lo = max(u_slab_margin, u_k6 * hr);
  precise double hi = hr * u_one_m6 - u_slab_margin;
  bool in_slab = f_hrange.x > lo && f_hrange.y < hi;
  if (!(in_slab && slab(a, b, g, orient, hr, qr))) {
    n_lines = 0;
    general(R);
  }
  if (w_lo > w_hi) discard;
)";
  for (int i = 0; i < targets; ++i) {
    const std::string w = "u_base + " + std::to_string(kWordsPerTarget * i);
    s += "  o" + std::to_string(i) + " = uvec4(word_bits(" + w + "), word_bits(" + w + " + 1));\n";
  }
  s += "}\n";
  return s;
}

struct Objects {
  GLuint vao = 0, vbo = 0, ssbo = 0, table = 0, program = 0, fbo = 0;
  std::vector<GLuint> textures;
  ~Objects() {
    if (!textures.empty()) glDeleteTextures(GLsizei(textures.size()), textures.data());
    if (fbo) glDeleteFramebuffers(1, &fbo);
    if (program) glDeleteProgram(program);
    if (table) glDeleteTextures(1, &table);
    if (ssbo) glDeleteBuffers(1, &ssbo);
    if (vbo) glDeleteBuffers(1, &vbo);
    if (vao) glDeleteVertexArrays(1, &vao);
  }
};

void set3(GLuint p, const char* name, const geom::Vec3d& v) {
  glUniform3d(glGetUniformLocation(p, name), v[0], v[1], v[2]);
}
void set1(GLuint p, const char* name, double v) { glUniform1d(glGetUniformLocation(p, name), v); }

}  // namespace

geom::Result<HiddenMap> compute_hidden_samples(Context& context, const HoughFragments& model,
                                               GlVisibilityStats* stats) {
  const VisibilityOptions& o = model.options();
  if (o.bound != RegionBound::kAabb)
    return geom::Status(
        geom::Error::kUnsupported,
        std::string("the GLSL visibility rasterizes the thesis' box region (--bound aabb), not ") + to_string(o.bound));
  if (o.decorrelate || !o.receiver_heights.empty())
    return geom::Status(geom::Error::kUnsupported,
                        "the GLSL visibility has no decorrelation and no height-field receiver");
  const DriverInfo& info = context.info();
  const int W = model.width(), H = model.height(), words = model.words();
  const HoughTable& table = model.table();
  const int T = table.theta_res(), R = table.r_res();
  const int layers = (words + 1) / 2;
  GLint max_layers = 0;
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &max_layers);
  if (W > info.max_viewport_dims[0] || H > info.max_viewport_dims[1] || W > info.max_texture_size ||
      H > info.max_texture_size || T > info.max_texture_size || R > info.max_texture_size || layers > max_layers)
    return geom::Status(geom::Error::kUnsupported, "map " + std::to_string(W) + "x" + std::to_string(H) + " or table " +
                                                       std::to_string(R) + "x" + std::to_string(T) + "x" +
                                                       std::to_string(layers) + " beyond this driver's limits");
  GlVisibilityStats st;
  geom::Stopwatch clock;
  const HoughFragments::Constants k = model.constants();

  std::vector<double> vertices;
  vertices.reserve(model.size() * 9);
  for (size_t t = 0; t < model.size(); ++t)
    for (const geom::Vec3d& p : model.vertices(t)) vertices.insert(vertices.end(), p.begin(), p.end());
  st.triangles = model.size();
  const int words_per_draw = std::min(words, kMaxTargets * kWordsPerTarget);
  const int targets = (words_per_draw + kWordsPerTarget - 1) / kWordsPerTarget;
  st.targets = targets;
  st.draws = (words + words_per_draw - 1) / words_per_draw;

  while (glGetError() != GL_NO_ERROR) {
  }
  Objects ob;
  VISCELL_RETURN_IF_ERROR(build_program(ob.program, {{GL_VERTEX_SHADER, kVertexShader},
                                                     {GL_GEOMETRY_SHADER, geometry_shader()},
                                                     {GL_FRAGMENT_SHADER, fragment_shader(targets)}}));
  glGenVertexArrays(1, &ob.vao);
  glBindVertexArray(ob.vao);
  glGenBuffers(1, &ob.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, ob.vbo);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(double)), vertices.data(), GL_STATIC_DRAW);
  glVertexAttribLPointer(0, 3, GL_DOUBLE, 3 * sizeof(double), nullptr);
  glEnableVertexAttribArray(0);
  // The θ boundary directions of the table.
  std::vector<double> bdir;
  for (size_t i = 0; i < k.boundary_x.size(); ++i) bdir.push_back(k.boundary_x[i]), bdir.push_back(k.boundary_y[i]);
  glGenBuffers(1, &ob.ssbo);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, ob.ssbo);
  glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(bdir.size() * sizeof(double)), bdir.data(), GL_STATIC_DRAW);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, ob.ssbo);
  // The texture of bitmasks: texel (r, θ) of layer L holds words 2L and 2L + 1 (low, high halves).
  glGenTextures(1, &ob.table);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D_ARRAY, ob.table);
  glTexStorage3D(GL_TEXTURE_2D_ARRAY, 1, GL_RGBA32UI, R, T, layers);
  {
    std::vector<uint32_t> layer(size_t(R) * T * 4);
    for (int L = 0; L < layers; ++L) {
      for (int i = 0; i < T; ++i)
        for (int r = 0; r < R; ++r) {
          uint32_t* px = &layer[(size_t(i) * R + r) * 4];
          for (int h = 0; h < 2; ++h) {
            const int w = 2 * L + h;
            const uint64_t m = w < words ? table.word(i, r, w) : 0;
            px[2 * h] = uint32_t(m), px[2 * h + 1] = uint32_t(m >> 32);
          }
        }
      glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, L, R, T, 1, GL_RGBA_INTEGER, GL_UNSIGNED_INT, layer.data());
    }
  }
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  ob.textures.resize(size_t(targets));
  glGenTextures(targets, ob.textures.data());
  glGenFramebuffers(1, &ob.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, ob.fbo);
  std::vector<GLenum> draw_buffers(static_cast<size_t>(targets));
  for (int i = 0; i < targets; ++i) {
    glBindTexture(GL_TEXTURE_2D, ob.textures[size_t(i)]);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32UI, W, H);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + i, GL_TEXTURE_2D, ob.textures[size_t(i)], 0);
    draw_buffers[size_t(i)] = GL_COLOR_ATTACHMENT0 + i;
  }
  glDrawBuffers(targets, draw_buffers.data());
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    return gl_failure("incomplete framebuffer of " + std::to_string(targets) + " GL_RGBA32UI targets");
  if (glGetError() != GL_NO_ERROR) return gl_failure("setting up the buffers and the texture of bitmasks");

  const GLuint p = ob.program;
  glUseProgram(p);
  const Patch& src = k.source;
  const Patch& rec = k.receiver;
  const geom::Vec3d nu = geom::cross(rec.u, rec.v);
  // Geometry shader.
  set3(p, "u_rn", k.region_normal);
  set3(p, "u_rc", rec.corner);
  set3(p, "u_ru", rec.u);
  set3(p, "u_rv", rec.v);
  set3(p, "u_nu", nu);
  set1(p, "u_nn", geom::dot(nu, nu));
  set1(p, "u_h_lo", k.region_h_lo);
  set1(p, "u_h_hi", k.region_h_hi);
  set1(p, "u_m", 1e-9 * k.scale);
  set1(p, "u_cond", 1e-6 * k.scale);
  set1(p, "u_k6", 1e-6);
  set1(p, "u_k7", 1e-7);
  {
    double sc[12];
    for (int c = 0; c < 4; ++c)
      for (int a = 0; a < 3; ++a) sc[3 * c + a] = k.source_corners[size_t(c)][size_t(a)];
    glUniform3dv(glGetUniformLocation(p, "u_sc"), 4, sc);
  }
  set1(p, "u_dW", double(W));
  set1(p, "u_dH", double(H));
  set3(p, "u_s0", src.corner);
  set3(p, "u_ns", k.ns);
  set3(p, "u_wv", k.wv);
  set1(p, "u_side", k.side);
  // Fragment shader.
  glUniform1i(glGetUniformLocation(p, "u_W"), W);
  set3(p, "u_su", src.u);
  set3(p, "u_sv", src.v);
  set1(p, "u_nss", k.nss);
  set1(p, "u_slab_margin", k.slab_margin);
  set1(p, "u_one_m6", 1 - 1e-6);
  set1(p, "u_one_m9", 1 - 1e-9);
  glUniform1iv(glGetUniformLocation(p, "u_bwlo"), 64, k.band_wlo.data());
  glUniform1iv(glGetUniformLocation(p, "u_bwhi"), 64, k.band_whi.data());
  glUniform1i(glGetUniformLocation(p, "u_T"), T);
  glUniform1i(glGetUniformLocation(p, "u_R"), R);
  set1(p, "u_rhalf", std::numbers::sqrt2 / 2);
  set1(p, "u_rscale", R / std::numbers::sqrt2);
  glUniform1i(glGetUniformLocation(p, "u_words"), words);
  glUniform1i(glGetUniformLocation(p, "u_last_bits"), int(model.num_samples() % 64));
  glUniform1i(glGetUniformLocation(p, "u_table"), 0);
  glFinish();
  if (glGetError() != GL_NO_ERROR) return gl_failure("setting the uniforms");
  st.ms_upload = clock.lap_ms();

  glViewport(0, 0, W, H);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glDisable(GL_MULTISAMPLE);
  glEnable(GL_COLOR_LOGIC_OP);
  glLogicOp(GL_OR);
  HiddenMap map;
  map.width = W, map.height = H, map.words = words, map.num_samples = int(model.num_samples());
  map.bits.assign(size_t(W) * H * words, 0);
  std::vector<uint32_t> pixels(size_t(W) * H * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  for (int d = 0; d < st.draws; ++d) {
    const int base = d * words_per_draw;
    const GLuint zero[4] = {0, 0, 0, 0};
    for (int i = 0; i < targets; ++i) glClearBufferuiv(GL_COLOR, i, zero);
    glUniform1i(glGetUniformLocation(p, "u_base"), base);
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(model.size() * 3));
    glFinish();
    st.ms_draw += clock.lap_ms();
    if (glGetError() != GL_NO_ERROR) return gl_failure("drawing the triangles");
    for (int i = 0; i < targets && base + i * kWordsPerTarget < words; ++i) {
      glReadBuffer(GL_COLOR_ATTACHMENT0 + i);
      glReadPixels(0, 0, W, H, GL_RGBA_INTEGER, GL_UNSIGNED_INT, pixels.data());
      if (glGetError() != GL_NO_ERROR) return gl_failure("reading back a target");
      for (int h = 0; h < 2; ++h) {
        const int w = base + i * kWordsPerTarget + h;
        if (w >= words) break;
        for (size_t t = 0; t < size_t(W) * H; ++t)
          map.bits[t * words + w] = uint64_t(pixels[t * 4 + 2 * h]) | uint64_t(pixels[t * 4 + 2 * h + 1]) << 32;
      }
    }
    st.ms_readback += clock.lap_ms();
  }
  glDisable(GL_COLOR_LOGIC_OP);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (stats) *stats = st;
  return map;
}

}  // namespace vis::gl
