// The GLSL slicemap voxelization: one-bit masks OR-ed and prefix masks
// XOR-ed into GL_RGBA32UI targets by glLogicOp, read back into a Slicemap.
// Based on: thesis ch. 7 §3.1 (slicemap encoding in render targets), §3.2
// (rasterization with one-bit masks and the bitwise OR), §3.4 (solid
// voxelization with prefix masks and XOR), depth clamp of §3.2.
#include "vis/gl/slicemap_gl.h"

#include <GL/glcorearb.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "geom/stopwatch.h"

namespace vis::gl {
namespace {

constexpr int kCellsPerTarget = 128;  // 4 channels of 32 bits

const char* kVertexShader = R"(#version 450 core
layout(location = 0) in vec3 g;  // grid space: pixel u, pixel v, slice coordinate
uniform float u_scale;           // 2 / P: window coordinates equal (u, v) exactly
noperspective out float t;
void main() {
  t = g.z;
  gl_Position = vec4(g.x * u_scale, g.y * u_scale, 0.0, 1.0);
}
)";

// The fragment shader for `targets` attachments.
std::string fragment_shader(int targets) {
  std::string s = R"(#version 450 core
noperspective in float t;
uniform int u_n;      // cells per column
uniform int u_base;   // first cell of this draw
uniform bool u_solid;
)";
  for (int i = 0; i < targets; ++i)
    s += "layout(location = " + std::to_string(i) + ") out uvec4 o" + std::to_string(i) + ";\n";
  s += R"(
// The 32 cells [first, first + 32) of one channel: the prefix of the m cells
// at or before the fragment (solid), or the one bit of cell k (surface).
uint channel_bits(int first, int k, int m) {
  if (u_solid) {
    int nb = clamp(m - first, 0, 32);
    return nb == 32 ? 0xffffffffu : ((1u << uint(nb)) - 1u);
  }
  return (k >= first && k < first + 32) ? (1u << uint(k - first)) : 0u;
}
void main() {
  int k = -1;
  int m = 0;
  if (u_solid) {
    // m = clamp(floor(t + 0.5), 0, N) without rounding t + 0.5; NaN gives 0.
    if (t >= float(u_n)) {
      m = u_n;
    } else if (t >= 0.5) {
      float f = floor(t);
      m = int(f) + ((t - f) >= 0.5 ? 1 : 0);
    }
  } else if (t >= 0.0 && t <= float(u_n)) {
    k = min(int(floor(t)), u_n - 1);
  }
)";
  for (int i = 0; i < targets; ++i) {
    const std::string b = "u_base + " + std::to_string(i * kCellsPerTarget);
    s += "  o" + std::to_string(i) + " = uvec4(channel_bits(" + b + ", k, m), channel_bits(" + b +
         " + 32, k, m), channel_bits(" + b + " + 64, k, m), channel_bits(" + b + " + 96, k, m));\n";
  }
  s += "}\n";
  return s;
}

geom::Status gl_failure(const std::string& what) {
  const GLenum e = glGetError();
  char buf[32];
  std::snprintf(buf, sizeof buf, " (GL error 0x%04x)", unsigned(e));
  return geom::Status(geom::Error::kInternal, what + buf);
}

geom::Result<GLuint> compile(GLenum type, const std::string& src) {
  const GLuint sh = glCreateShader(type);
  const char* p = src.c_str();
  glShaderSource(sh, 1, &p, nullptr);
  glCompileShader(sh);
  GLint ok = 0;
  glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetShaderInfoLog(sh, sizeof log, nullptr, log);
    glDeleteShader(sh);
    return geom::Status(geom::Error::kInternal, std::string("GLSL compilation failed: ") + log);
  }
  return sh;
}

// The GL objects of one run, deleted on every path out.
struct Objects {
  GLuint vao = 0, vbo = 0, ebo = 0, program = 0, fbo = 0;
  std::vector<GLuint> textures;
  ~Objects() {
    if (!textures.empty()) glDeleteTextures(GLsizei(textures.size()), textures.data());
    if (fbo) glDeleteFramebuffers(1, &fbo);
    if (program) glDeleteProgram(program);
    if (ebo) glDeleteBuffers(1, &ebo);
    if (vbo) glDeleteBuffers(1, &vbo);
    if (vao) glDeleteVertexArrays(1, &vao);
  }
};

geom::Status build_program(Objects& o, int targets) {
  auto vs = compile(GL_VERTEX_SHADER, kVertexShader);
  if (!vs) return vs.status();
  auto fs = compile(GL_FRAGMENT_SHADER, fragment_shader(targets));
  if (!fs) {
    glDeleteShader(*vs);
    return fs.status();
  }
  o.program = glCreateProgram();
  glAttachShader(o.program, *vs);
  glAttachShader(o.program, *fs);
  glLinkProgram(o.program);
  glDeleteShader(*vs);
  glDeleteShader(*fs);
  GLint ok = 0;
  glGetProgramiv(o.program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetProgramInfoLog(o.program, sizeof log, nullptr, log);
    return geom::Status(geom::Error::kInternal, std::string("GLSL link failed: ") + log);
  }
  return geom::Status::ok();
}

// The largest power of two P with a (−P/2, −P/2, P, P) viewport the driver accepts.
int viewport_side(const DriverInfo& info) {
  int p = 1 << 30;
  while (p > 1 &&
         (p > info.max_viewport_dims[0] || p > info.max_viewport_dims[1] || -(p / 2) < info.viewport_bounds[0]))
    p /= 2;
  return p;
}

}  // namespace

geom::Result<Slicemap> voxelize(Context& context, const geom::Mesh& mesh, const GridSpec& grid,
                                const VoxelizeOptions& options, GlVoxelizeStats* stats) {
  VISCELL_RETURN_IF_ERROR(validate_grid(grid));
  if (grid.perspective)
    return geom::Status(geom::Error::kUnsupported, "the GLSL slicemap handles orthographic grids only");
  if (options.slicing != Slicing::kUniform)
    return geom::Status(geom::Error::kUnsupported, "the GLSL slicemap handles uniform slicing only");
  const bool solid = options.mode == VoxelMode::kSolid;
  if (!solid && options.mode != VoxelMode::kSurface)
    return geom::Status(
        geom::Error::kUnsupported,
        std::string("the GLSL slicemap handles the modes surface and solid, not ") + to_string(options.mode));
  const DriverInfo& info = context.info();
  const int W = grid.width(), H = grid.height(), N = grid.depth();
  const int P = viewport_side(info);
  if (W > P / 2 || H > P / 2 || W > info.max_texture_size || H > info.max_texture_size)
    return geom::Status(geom::Error::kUnsupported, "image " + std::to_string(W) + "x" + std::to_string(H) +
                                                       " beyond this driver's limits (viewport side " +
                                                       std::to_string(P) + ", texture size " +
                                                       std::to_string(info.max_texture_size) + ")");
  if (N >= (1 << 24))
    return geom::Status(geom::Error::kUnsupported, "more than 2^24 slices: binary32 cannot name every cell");
  for (const auto& t : mesh.triangles)
    for (uint32_t i : t)
      if (i >= mesh.positions.size()) return geom::Status(geom::Error::kInvalidArgument, "triangle index out of range");
  GlVoxelizeStats st;
  st.viewport = P;
  geom::Stopwatch clock;

  // Grid-space vertices in binary32, the same doubles as the CPU rasterizer's.
  std::vector<float> vertices(mesh.positions.size() * 3);
  const float half = float(P / 2);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const geom::Vec3d g = grid.to_grid_space(mesh.positions[i]);
    for (int c = 0; c < 3; ++c) vertices[3 * i + c] = float(g[c]);
    if (!(std::fabs(vertices[3 * i]) <= half) || !(std::fabs(vertices[3 * i + 1]) <= half) ||
        !std::isfinite(vertices[3 * i + 2]))
      return geom::Status(geom::Error::kInvalidArgument,
                          "vertex " + std::to_string(i) + " lies beyond ±" + std::to_string(P / 2) +
                              " pixels of the grid's origin (or is not finite): the driver would clip it");
  }
  std::vector<uint32_t> indices;
  indices.reserve(mesh.triangles.size() * 3);
  for (const auto& t : mesh.triangles) indices.insert(indices.end(), t.begin(), t.end());

  const int max_targets = std::min(8, info.max_draw_buffers);
  const int targets = std::clamp((N + kCellsPerTarget - 1) / kCellsPerTarget, 1, max_targets);
  const int cells_per_draw = targets * kCellsPerTarget;
  st.targets = targets;
  st.draws = (N + cells_per_draw - 1) / cells_per_draw;

  while (glGetError() != GL_NO_ERROR) {
  }
  Objects o;
  VISCELL_RETURN_IF_ERROR(build_program(o, targets));
  glGenVertexArrays(1, &o.vao);
  glBindVertexArray(o.vao);
  glGenBuffers(1, &o.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, o.vbo);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(float)), vertices.data(), GL_STATIC_DRAW);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
  glEnableVertexAttribArray(0);
  glGenBuffers(1, &o.ebo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, o.ebo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(indices.size() * sizeof(uint32_t)), indices.data(), GL_STATIC_DRAW);
  o.textures.resize(targets);
  glGenTextures(targets, o.textures.data());
  glGenFramebuffers(1, &o.fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, o.fbo);
  std::vector<GLenum> draw_buffers(targets);
  for (int i = 0; i < targets; ++i) {
    glBindTexture(GL_TEXTURE_2D, o.textures[i]);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32UI, W, H);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + i, GL_TEXTURE_2D, o.textures[i], 0);
    draw_buffers[i] = GL_COLOR_ATTACHMENT0 + i;
  }
  glDrawBuffers(targets, draw_buffers.data());
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    return gl_failure("incomplete framebuffer of " + std::to_string(targets) + " GL_RGBA32UI targets");
  if (glGetError() != GL_NO_ERROR) return gl_failure("setting up the buffers");
  glFinish();
  st.ms_upload = clock.lap_ms();

  glUseProgram(o.program);
  glUniform1f(glGetUniformLocation(o.program, "u_scale"), 2.0f / float(P));
  glUniform1i(glGetUniformLocation(o.program, "u_n"), N);
  glUniform1i(glGetUniformLocation(o.program, "u_solid"), solid ? 1 : 0);
  glViewport(-P / 2, -P / 2, P, P);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glDisable(GL_MULTISAMPLE);
  glEnable(GL_DEPTH_CLAMP);
  glEnable(GL_COLOR_LOGIC_OP);
  glLogicOp(solid ? GL_XOR : GL_OR);

  Slicemap out(grid, Slicing::kUniform);
  const int words = out.words_per_column();
  std::vector<uint32_t> pixels(size_t(W) * H * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  for (int d = 0; d < st.draws; ++d) {
    const int base = d * cells_per_draw;
    const GLuint zero[4] = {0, 0, 0, 0};
    for (int i = 0; i < targets; ++i) glClearBufferuiv(GL_COLOR, i, zero);
    glUniform1i(glGetUniformLocation(o.program, "u_base"), base);
    glDrawElements(GL_TRIANGLES, GLsizei(indices.size()), GL_UNSIGNED_INT, nullptr);
    glFinish();
    st.ms_draw += clock.lap_ms();
    if (glGetError() != GL_NO_ERROR) return gl_failure("drawing the mesh");
    // Channel c of the column holds cells 32c … 32c + 31: the low or high half of word c / 2.
    for (int i = 0; i < targets && base + i * kCellsPerTarget < N; ++i) {
      glReadBuffer(GL_COLOR_ATTACHMENT0 + i);
      glReadPixels(0, 0, W, H, GL_RGBA_INTEGER, GL_UNSIGNED_INT, pixels.data());
      if (glGetError() != GL_NO_ERROR) return gl_failure("reading back a target");
      for (int comp = 0; comp < 4; ++comp) {
        const int c = (base + i * kCellsPerTarget) / 32 + comp;
        if (c / 2 >= words) break;
        const int shift = (c & 1) * 32;
        for (int v = 0; v < H; ++v)
          for (int u = 0; u < W; ++u)
            out.column(u, v)[c / 2] |= uint64_t(pixels[(size_t(v) * W + u) * 4 + comp]) << shift;
      }
    }
    st.ms_readback += clock.lap_ms();
  }
  glDisable(GL_COLOR_LOGIC_OP);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (stats) *stats = st;
  return out;
}

}  // namespace vis::gl
