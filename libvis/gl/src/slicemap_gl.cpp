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
#include "gl_program.h"
#include "vis/perspective_camera.h"

namespace vis::gl {
namespace {

constexpr int kCellsPerTarget = 128;  // 4 channels of 32 bits

const char* kVertexShader = R"(#version 450 core
layout(location = 0) in vec3 g;  // pixel u, pixel v, depth attribute (slice coordinate, or q = 1/depth)
uniform float u_scale;           // 2 / P: window coordinates equal (u, v) exactly
noperspective out float a;
void main() {
  a = g.z;
  gl_Position = vec4(g.x * u_scale, g.y * u_scale, 0.0, 1.0);
}
)";

// The slice coordinate of the interpolated attribute, shared by both passes:
// orthographic grids carry it; perspective grids carry q = 1/depth, affine in
// screen space, and t = (1/q − near) · N/(far − near) in binary32.
const char* kSliceOfAttribute = R"(#version 450 core
noperspective in float a;
uniform bool u_persp;
uniform float u_near;
uniform float u_inv_slice;
float base_t() {
  if (!u_persp) return a;
  if (isnan(a)) return a;
  if (a <= 0.0) return uintBitsToFloat(0x7f800000u);
  return (1.0 / a - u_near) * u_inv_slice;
}
)";

// Local slicing's first pass: per column the min of t and of −t (blending
// GL_MIN into a GL_RG32F target), the near and far depth of §3.3.
std::string range_shader() {
  return std::string(kSliceOfAttribute) + R"(
layout(location = 0) out vec2 o;
void main() {
  float t = base_t();
  if (isnan(t) || isinf(t)) discard;
  o = vec2(t, -t);
}
)";
}

// The fragment shader for `targets` attachments.
std::string fragment_shader(int targets) {
  std::string s = std::string(kSliceOfAttribute) + R"(
uniform int u_n;      // cells per column
uniform int u_base;   // first cell of this draw
uniform bool u_solid;
uniform bool u_local;          // local slicing: t mapped to the column's [near, far]
uniform sampler2D u_range;     // (near, −far) per column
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
// The slice coordinate: t, or with local slicing (t − near) · N / (far − near)
// in binary32 (0 for a column whose fragments share one depth).
float slice_coordinate() {
  float t = base_t();
  if (!u_local) return t;
  vec2 r = texelFetch(u_range, ivec2(gl_FragCoord.xy), 0).rg;
  float near = r.x;
  float far = -r.y;
  float scale = far > near ? float(u_n) / (far - near) : 0.0;
  return (t - near) * scale;
}
void main() {
  float t = slice_coordinate();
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

// The GL objects of one run, deleted on every path out.
struct Objects {
  GLuint vao = 0, vbo = 0, ebo = 0, program = 0, fbo = 0;
  GLuint range_program = 0, range_fbo = 0, range_texture = 0;  // local slicing
  std::vector<GLuint> textures;
  ~Objects() {
    if (!textures.empty()) glDeleteTextures(GLsizei(textures.size()), textures.data());
    if (fbo) glDeleteFramebuffers(1, &fbo);
    if (program) glDeleteProgram(program);
    if (range_texture) glDeleteTextures(1, &range_texture);
    if (range_fbo) glDeleteFramebuffers(1, &range_fbo);
    if (range_program) glDeleteProgram(range_program);
    if (ebo) glDeleteBuffers(1, &ebo);
    if (vbo) glDeleteBuffers(1, &vbo);
    if (vao) glDeleteVertexArrays(1, &vao);
  }
};

// The uniforms of the vertex shader and of base_t().
void set_attribute_uniforms(GLuint program, int P, const PerspectiveCamera& cam, bool perspective) {
  glUniform1f(glGetUniformLocation(program, "u_scale"), 2.0f / float(P));
  glUniform1i(glGetUniformLocation(program, "u_persp"), perspective ? 1 : 0);
  glUniform1f(glGetUniformLocation(program, "u_near"), float(cam.near));
  glUniform1f(glGetUniformLocation(program, "u_inv_slice"), float(cam.inv_slice));
}

}  // namespace

geom::Result<Slicemap> voxelize(Context& context, const geom::Mesh& mesh, const GridSpec& grid,
                                const VoxelizeOptions& options, GlVoxelizeStats* stats) {
  VISCELL_RETURN_IF_ERROR(validate_grid(grid));
  const bool local = options.slicing == Slicing::kLocal;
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

  // The CPU rasterizer's grid-space vertices (perspective: projected (px, py,
  // q), triangles crossing the plane at the eye replaced by their clipped
  // pieces), rounded to binary32.
  std::vector<geom::Vec3d> attr(mesh.positions.size());
  std::vector<uint32_t> indices;
  indices.reserve(mesh.triangles.size() * 3);
  const PerspectiveCamera cam(grid.perspective ? grid : GridSpec());
  if (!grid.perspective) {
    for (size_t i = 0; i < attr.size(); ++i) attr[i] = grid.to_grid_space(mesh.positions[i]);
    for (const auto& t : mesh.triangles) indices.insert(indices.end(), t.begin(), t.end());
  } else {
    std::vector<geom::Vec3d> c(attr.size());
    for (size_t i = 0; i < attr.size(); ++i) {
      c[i] = cam.f.to_camera(mesh.positions[i]);
      attr[i] = c[i][2] >= cam.clip_z ? cam.project(c[i]) : geom::Vec3d{NAN, NAN, NAN};
    }
    for (const auto& t : mesh.triangles) {
      if (c[t[0]][2] >= cam.clip_z && c[t[1]][2] >= cam.clip_z && c[t[2]][2] >= cam.clip_z) {
        indices.insert(indices.end(), t.begin(), t.end());
        continue;
      }
      std::array<std::array<geom::Vec3d, 3>, 2> pieces;
      const int np = clip_and_project(cam, {c[t[0]], c[t[1]], c[t[2]]}, pieces);
      for (int k = 0; k < np; ++k)
        for (const geom::Vec3d& q : pieces[k]) {
          indices.push_back(uint32_t(attr.size()));
          attr.push_back(q);
        }
    }
  }
  std::vector<float> vertices(attr.size() * 3);
  for (size_t i = 0; i < attr.size(); ++i)
    for (int k = 0; k < 3; ++k) vertices[3 * i + k] = float(attr[i][k]);
  const float half = float(P / 2);
  for (uint32_t i : indices)
    if (!(std::fabs(vertices[3 * i]) <= half) || !(std::fabs(vertices[3 * i + 1]) <= half) ||
        !std::isfinite(vertices[3 * i + 2]))
      return geom::Status(geom::Error::kInvalidArgument,
                          "a vertex lies (or projects) beyond ±" + std::to_string(P / 2) +
                              " pixels of the grid's origin (or is not finite): the driver would clip it");

  const int max_targets = std::min(8, info.max_draw_buffers);
  const int targets = std::clamp((N + kCellsPerTarget - 1) / kCellsPerTarget, 1, max_targets);
  const int cells_per_draw = targets * kCellsPerTarget;
  st.targets = targets;
  st.draws = (N + cells_per_draw - 1) / cells_per_draw;

  while (glGetError() != GL_NO_ERROR) {
  }
  Objects o;
  VISCELL_RETURN_IF_ERROR(
      build_program(o.program, {{GL_VERTEX_SHADER, kVertexShader}, {GL_FRAGMENT_SHADER, fragment_shader(targets)}}));
  if (local)
    VISCELL_RETURN_IF_ERROR(
        build_program(o.range_program, {{GL_VERTEX_SHADER, kVertexShader}, {GL_FRAGMENT_SHADER, range_shader()}}));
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

  glViewport(-P / 2, -P / 2, P, P);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_MULTISAMPLE);
  glEnable(GL_DEPTH_CLAMP);
  Slicemap out(grid, options.slicing);
  if (local) {
    // §3.3's first pass: near and far depth of every column (min of t and of −t).
    glGenTextures(1, &o.range_texture);
    glBindTexture(GL_TEXTURE_2D, o.range_texture);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_RG32F, W, H);
    glGenFramebuffers(1, &o.range_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, o.range_fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, o.range_texture, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      return gl_failure("incomplete GL_RG32F framebuffer of the depth range pass");
    const GLfloat inf[4] = {INFINITY, INFINITY, 0, 0};
    glClearBufferfv(GL_COLOR, 0, inf);
    glUseProgram(o.range_program);
    set_attribute_uniforms(o.range_program, P, cam, grid.perspective);
    glEnable(GL_BLEND);
    glBlendEquation(GL_MIN);
    glBlendFunc(GL_ONE, GL_ONE);
    glDrawElements(GL_TRIANGLES, GLsizei(indices.size()), GL_UNSIGNED_INT, nullptr);
    glDisable(GL_BLEND);
    std::vector<float> range(size_t(W) * H * 2);
    glReadPixels(0, 0, W, H, GL_RG, GL_FLOAT, range.data());
    if (glGetError() != GL_NO_ERROR) return gl_failure("the depth range pass");
    for (size_t i = 0; i < size_t(W) * H; ++i) {
      const float nr = range[2 * i], fr = -range[2 * i + 1];
      if (!(nr <= fr)) continue;  // no fragment: NaN, as the CPU leaves it
      out.near_depth()[i] = nr;
      out.far_depth()[i] = fr;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, o.fbo);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, o.range_texture);
    glFinish();
    st.ms_draw += clock.lap_ms();
  }

  glUseProgram(o.program);
  set_attribute_uniforms(o.program, P, cam, grid.perspective);
  glUniform1i(glGetUniformLocation(o.program, "u_local"), local ? 1 : 0);
  glUniform1i(glGetUniformLocation(o.program, "u_range"), 0);
  glUniform1i(glGetUniformLocation(o.program, "u_n"), N);
  glUniform1i(glGetUniformLocation(o.program, "u_solid"), solid ? 1 : 0);
  glEnable(GL_COLOR_LOGIC_OP);
  glLogicOp(solid ? GL_XOR : GL_OR);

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
