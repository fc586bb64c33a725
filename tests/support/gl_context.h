#pragma once
// The GL tests' one context per executable; a missing EGL device skips, loudly.
#include <gtest/gtest.h>

#include <string>

#include "vis/gl/egl_context.h"

namespace gl_context {

inline vis::gl::Context* context() {
  static auto c = vis::gl::Context::create();
  return c ? c->get() : nullptr;
}
inline std::string no_context_reason() {
  auto c = vis::gl::Context::create();
  return c ? "" : c.status().to_string();
}

}  // namespace gl_context

#define SKIP_WITHOUT_GL()                                                                                          \
  do {                                                                                                             \
    if (!gl_context::context()) GTEST_SKIP() << "no EGL device / OpenGL 4.5: " << gl_context::no_context_reason(); \
  } while (0)
