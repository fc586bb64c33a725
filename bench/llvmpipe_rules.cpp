// Measures which rasterization rules Mesa's llvmpipe follows (docs/ACCURACY.md,
// "llvmpipe rules"): every fragment of a scene is fingerprinted on the GPU
// (per pixel, the XOR of its binary32 slice coordinate's bits and of a hash
// of its primitive id, through glLogicOp(GL_XOR)), and the same fingerprints
// are computed on the CPU with the llvmpipe rules of vis/raster.h and with
// one rule changed at a time. A rule that llvmpipe does not follow shows up
// as mismatching pixels. Usage: llvmpipe_rules [MESH...] (default: a random
// triangle soup and the real meshes of ../shared/data).
#include <GL/glcorearb.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "geom/io.h"
#include "vis/gl/egl_context.h"
#include "vis/grid.h"
#include "vis/raster.h"

namespace {

using geom::Vec3d;

const char* kVs = R"(#version 450 core
layout(location = 0) in vec3 g;
uniform float u_scale;
noperspective out float t;
void main() { t = g.z; gl_Position = vec4(g.x * u_scale, g.y * u_scale, 0.0, 1.0); }
)";
const char* kFs = R"(#version 450 core
noperspective in float t;
layout(location = 0) out uvec4 o;
uint hash(uint x) { x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16; return x; }
void main() { o = uvec4(floatBitsToUint(t), hash(uint(gl_PrimitiveID) + 1u), 1u, 0u); }
)";

uint32_t hash(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}
uint32_t bits_of(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

struct Fingerprints {
  std::vector<uint32_t> px;  // (t bits, id hash, count parity) per pixel
  uint64_t fragments = 0;
};

Fingerprints render(const std::vector<std::array<Vec3d, 3>>& tris, int W, int H) {
  std::vector<float> v;
  for (const auto& t : tris)
    for (const auto& p : t)
      for (int c = 0; c < 3; ++c) v.push_back(float(p[c]));
  auto sh = [](GLenum type, const char* src) {
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, nullptr);
    glCompileShader(s);
    return s;
  };
  GLuint prog = glCreateProgram();
  glAttachShader(prog, sh(GL_VERTEX_SHADER, kVs));
  glAttachShader(prog, sh(GL_FRAGMENT_SHADER, kFs));
  glLinkProgram(prog);
  GLuint vao, vbo, tex, fbo, query;
  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  glGenBuffers(1, &vbo);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * 4), v.data(), GL_STATIC_DRAW);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
  glEnableVertexAttribArray(0);
  glGenTextures(1, &tex);
  glBindTexture(GL_TEXTURE_2D, tex);
  glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32UI, W, H);
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex, 0);
  const GLuint zero[4] = {0, 0, 0, 0};
  glClearBufferuiv(GL_COLOR, 0, zero);
  glUseProgram(prog);
  const int P = 16384;
  glUniform1f(glGetUniformLocation(prog, "u_scale"), 2.0f / P);
  glViewport(-P / 2, -P / 2, P, P);
  glEnable(GL_COLOR_LOGIC_OP);
  glLogicOp(GL_XOR);
  glGenQueries(1, &query);
  glBeginQuery(GL_SAMPLES_PASSED, query);
  glDrawArrays(GL_TRIANGLES, 0, GLsizei(tris.size() * 3));
  glEndQuery(GL_SAMPLES_PASSED);
  GLuint64 samples = 0;
  glGetQueryObjectui64v(query, GL_QUERY_RESULT, &samples);
  Fingerprints f;
  f.fragments = samples;
  std::vector<uint32_t> rgba(size_t(W) * H * 4);
  glReadPixels(0, 0, W, H, GL_RGBA_INTEGER, GL_UNSIGNED_INT, rgba.data());
  f.px.resize(size_t(W) * H * 3);
  for (size_t i = 0; i < size_t(W) * H; ++i)
    for (int c = 0; c < 3; ++c) f.px[i * 3 + c] = rgba[i * 4 + c];
  glDeleteQueries(1, &query);
  glDeleteFramebuffers(1, &fbo);
  glDeleteTextures(1, &tex);
  glDeleteBuffers(1, &vbo);
  glDeleteVertexArrays(1, &vao);
  glDeleteProgram(prog);
  return f;
}

enum class Variant { kLlvmpipe, kGpuSnapping, kTopEdgeRule, kNoFma, kFixedVertexOrder, kDoublePlane };
const char* name(Variant v) {
  switch (v) {
    case Variant::kLlvmpipe: return "llvmpipe rules (vis/raster.h)";
    case Variant::kGpuSnapping: return "snapping from double, not binary32";
    case Variant::kTopEdgeRule: return "top edges inclusive, not bottom";
    case Variant::kNoFma: return "plane evaluated without fma";
    case Variant::kFixedVertexOrder: return "plane vertex order always (v0,v1,v2)";
    case Variant::kDoublePlane: return "gpu rules' double plane";
  }
  return "";
}

// The llvmpipe plane with a chosen vertex order, evaluated with or without fma.
float plane_value(const std::array<Vec3d, 3>& v, bool swap, bool fma, int px, int py) {
  float x[3], y[3], z[3];
  for (int i = 0; i < 3; ++i) x[i] = float(v[i][0]), y[i] = float(v[i][1]), z[i] = float(v[i][2]);
  const int a = swap ? 1 : 0, b = swap ? 0 : 1, c = 2;
  const float dx01 = x[a] - x[b], dy01 = y[a] - y[b], dx20 = x[c] - x[a], dy20 = y[c] - y[a];
  const float ooa = 1.0f / (dx01 * dy20 - dy01 * dx20);
  const float dz01 = z[a] - z[b], dz20 = z[c] - z[a];
  const float dadx = dz01 * (dy20 * ooa) - dz20 * (dy01 * ooa);
  const float dady = dz20 * (dx01 * ooa) - dz01 * (dx20 * ooa);
  const float a0 = z[a] - (dadx * (x[a] - 0.5f) + dady * (y[a] - 0.5f));
  if (fma) return std::fma(dady, float(py), std::fma(dadx, float(px), a0));
  const float s = a0 + dadx * float(px);
  return s + dady * float(py);
}

Fingerprints model(const std::vector<std::array<Vec3d, 3>>& tris, int W, int H, Variant var) {
  Fingerprints f;
  f.px.assign(size_t(W) * H * 3, 0);
  for (size_t id = 0; id < tris.size(); ++id) {
    const auto& v = tris[id];
    vis::TriangleSetup s;
    vis::LlvmpipePlane lp;
    if (vis::setup_triangle_llvmpipe(v, s, lp) != vis::SetupResult::kOk && var != Variant::kGpuSnapping) continue;
    // llvmpipe's own vertex order, from its fixed area.
    int64_t X[3], Y[3];
    for (int i = 0; i < 3; ++i) {
      X[i] = int64_t(std::nearbyint((float(v[i][0]) - 0.5f) * 256.0f));
      Y[i] = int64_t(std::nearbyint((float(v[i][1]) - 0.5f) * 256.0f));
    }
    const bool swap = !((X[0] - X[1]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[0] - Y[1]) > 0);
    vis::TriangleSetup d;
    const bool gpu_ok = vis::setup_triangle(v, d) == vis::SetupResult::kOk;
    auto emit = [&](int x, int y) {
      float t = lp.at(x, y);
      if (var == Variant::kNoFma) t = plane_value(v, swap, false, x, y);
      if (var == Variant::kFixedVertexOrder) t = plane_value(v, false, true, x, y);
      if (var == Variant::kDoublePlane) t = float(vis::depth_at_pixel(d, x, y));
      uint32_t* p = &f.px[(size_t(y) * W + x) * 3];
      p[0] ^= bits_of(t);
      p[1] ^= hash(uint32_t(id) + 1);
      p[2] ^= 1;
      ++f.fragments;
    };
    if (var == Variant::kGpuSnapping) {
      if (gpu_ok) vis::for_each_covered_pixel(d, 0, W - 1, 0, H - 1, emit);
    } else if (var == Variant::kTopEdgeRule) {
      // The mirrored triangle (fixed y → −y) under the same top-left rule: horizontal edges swap roles.
      std::array<Vec3d, 3> m;
      for (int i = 0; i < 3; ++i) m[i] = {double(X[i] + 128) / 256, -double(Y[i] + 128) / 256, 0};
      vis::TriangleSetup ms;
      if (vis::setup_triangle(m, ms) == vis::SetupResult::kOk)
        vis::for_each_covered_pixel(ms, 0, W - 1, -H, -1, [&](int x, int y) { emit(x, -1 - y); });
    } else {
      vis::for_each_covered_pixel(s, 0, W - 1, 0, H - 1, emit);
    }
  }
  return f;
}

// Triangles in pixel space of a W × H image: a mesh fitted into the grid, or a soup.
std::vector<std::array<Vec3d, 3>> mesh_triangles(const geom::Mesh& m, int W, int H) {
  const vis::GridSpec g = vis::grid_around(m, {W, H, 512});
  std::vector<std::array<Vec3d, 3>> t;
  for (const auto& tri : m.triangles)
    t.push_back({g.to_grid_space(m.positions[tri[0]]), g.to_grid_space(m.positions[tri[1]]),
                 g.to_grid_space(m.positions[tri[2]])});
  return t;
}

std::vector<std::array<Vec3d, 3>> soup(int n, int W, int H, uint64_t seed, bool on_grid) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-8, W + 8), uy(-8, H + 8), uz(-10, 600);
  std::vector<std::array<Vec3d, 3>> t(n);
  for (auto& tri : t)
    for (auto& p : tri) {
      p = {ux(rng), uy(rng), uz(rng)};
      // On-grid soups: vertices at quarter pixels (many edges through sample points).
      if (on_grid) p[0] = std::round(p[0] * 4) / 4, p[1] = std::round(p[1] * 4) / 4;
    }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  auto ctx = vis::gl::Context::create();
  if (!ctx) {
    std::fprintf(stderr, "no GL: %s\n", ctx.status().to_string().c_str());
    return 2;
  }
  const auto& info = (*ctx)->info();
  std::printf("driver: %s | %s | %s, GL_SUBPIXEL_BITS %d\n", info.vendor.c_str(), info.renderer.c_str(),
              info.version.c_str(), info.subpixel_bits);
  std::vector<std::pair<std::string, std::vector<std::array<Vec3d, 3>>>> scenes;
  const int W = 256, H = 256;
  scenes.push_back({"random soup (5120 triangles)", soup(5120, W, H, 1, false)});
  scenes.push_back({"quarter-pixel soup (5120 triangles)", soup(5120, W, H, 2, true)});
  std::vector<std::string> paths;
  for (int i = 1; i < argc; ++i) paths.push_back(argv[i]);
  if (paths.empty())
    for (const char* rel : {"scans/bunny-closed.off", "scans/dragon_vrip_res4.ply", "cad/spot.obj", "cad/fandisk.obj"})
      paths.push_back(std::string(VISCELL_SHARED_DATA) + "/" + rel);
  for (const auto& p : paths) {
    if (!std::filesystem::exists(p)) continue;
    auto m = geom::read_mesh(p);
    if (m) scenes.push_back({std::filesystem::path(p).filename().string(), mesh_triangles(*m, W, H)});
  }
  const Variant variants[] = {Variant::kLlvmpipe, Variant::kGpuSnapping,      Variant::kTopEdgeRule,
                              Variant::kNoFma,    Variant::kFixedVertexOrder, Variant::kDoublePlane};
  std::printf("%-36s %10s %10s | pixels whose fingerprint differs from llvmpipe's (of %d)\n", "scene", "fragments",
              "modelled", W * H);
  for (const auto& [name_s, tris] : scenes) {
    const Fingerprints gl = render(tris, W, H);
    std::printf("%-36s %10llu\n", name_s.c_str(), (unsigned long long)gl.fragments);
    for (Variant var : variants) {
      const Fingerprints cpu = model(tris, W, H, var);
      uint64_t cov = 0, depth = 0;
      for (size_t i = 0; i < size_t(W) * H; ++i) {
        const bool c = gl.px[3 * i + 1] != cpu.px[3 * i + 1] || gl.px[3 * i + 2] != cpu.px[3 * i + 2];
        cov += c;
        depth += !c && gl.px[3 * i] != cpu.px[3 * i];
      }
      std::printf("  %-44s %10llu  coverage %6llu, depth bits %6llu\n", name(var), (unsigned long long)cpu.fragments,
                  (unsigned long long)cov, (unsigned long long)depth);
    }
  }
  return 0;
}
