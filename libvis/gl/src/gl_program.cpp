// Shader compilation and linking with their logs, GL errors as statuses.
#include "gl_program.h"

#include <cstdio>

namespace vis::gl {

geom::Status gl_failure(const std::string& what) {
  const GLenum e = glGetError();
  char buf[32];
  std::snprintf(buf, sizeof buf, " (GL error 0x%04x)", unsigned(e));
  return geom::Status(geom::Error::kInternal, what + buf);
}

namespace {
geom::Result<GLuint> compile(GLenum type, const std::string& src) {
  const GLuint sh = glCreateShader(type);
  const char* p = src.c_str();
  glShaderSource(sh, 1, &p, nullptr);
  glCompileShader(sh);
  GLint ok = 0;
  glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096] = {0};
    glGetShaderInfoLog(sh, sizeof log, nullptr, log);
    glDeleteShader(sh);
    return geom::Status(geom::Error::kInternal, std::string("GLSL compilation failed: ") + log);
  }
  return sh;
}
}  // namespace

geom::Status build_program(GLuint& program, const std::vector<std::pair<GLenum, std::string>>& stages) {
  std::vector<GLuint> shaders;
  auto release = [&] {
    for (GLuint s : shaders) glDeleteShader(s);
  };
  for (const auto& [type, src] : stages) {
    auto sh = compile(type, src);
    if (!sh) {
      release();
      return sh.status();
    }
    shaders.push_back(*sh);
  }
  program = glCreateProgram();
  for (GLuint s : shaders) glAttachShader(program, s);
  glLinkProgram(program);
  release();
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096] = {0};
    glGetProgramInfoLog(program, sizeof log, nullptr, log);
    return geom::Status(geom::Error::kInternal, std::string("GLSL link failed: ") + log);
  }
  return geom::Status::ok();
}

int viewport_side(const DriverInfo& info) {
  int p = 1 << 30;
  while (p > 1 &&
         (p > info.max_viewport_dims[0] || p > info.max_viewport_dims[1] || -(p / 2) < info.viewport_bounds[0]))
    p /= 2;
  return p;
}

}  // namespace vis::gl
