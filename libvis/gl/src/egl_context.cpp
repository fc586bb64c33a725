// The headless EGL harness: display, config, 4.5 core context, no surface.
// Based on: the EGL 1.5 and EGL_MESA_platform_surfaceless specifications.
#include "vis/gl/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>

#include <cstring>

namespace vis::gl {
namespace {

std::string egl_error(const char* what) {
  char buf[64];
  std::snprintf(buf, sizeof buf, " (EGL error 0x%04x)", unsigned(eglGetError()));
  return std::string(what) + buf;
}

std::string gl_string(GLenum name) {
  const GLubyte* s = glGetString(name);
  return s ? reinterpret_cast<const char*>(s) : "";
}

}  // namespace

geom::Result<std::unique_ptr<Context>> Context::create() {
  // The surfaceless platform needs no device node, X or Wayland; where the
  // extension is missing, the default display may still work.
  EGLDisplay dpy = EGL_NO_DISPLAY;
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client && std::strstr(client, "EGL_MESA_platform_surfaceless"))
    dpy = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (dpy == EGL_NO_DISPLAY) dpy = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (dpy == EGL_NO_DISPLAY) return geom::Status(geom::Error::kUnsupported, egl_error("no EGL display"));
  EGLint major = 0, minor = 0;
  if (!eglInitialize(dpy, &major, &minor))
    return geom::Status(geom::Error::kUnsupported, egl_error("eglInitialize failed"));
  auto fail = [&](const char* what) {
    std::string m = egl_error(what);
    eglTerminate(dpy);
    return geom::Status(geom::Error::kUnsupported, m);
  };
  if (!eglBindAPI(EGL_OPENGL_API)) return fail("eglBindAPI(EGL_OPENGL_API) failed");
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config;
  EGLint count = 0;
  if (!eglChooseConfig(dpy, config_attribs, &config, 1, &count) || count < 1) return fail("no EGL config for OpenGL");
  const EGLint context_attribs[] = {
      EGL_CONTEXT_MAJOR_VERSION,           4,       EGL_CONTEXT_MINOR_VERSION, 5, EGL_CONTEXT_OPENGL_PROFILE_MASK,
      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext ctx = eglCreateContext(dpy, config, EGL_NO_CONTEXT, context_attribs);
  if (ctx == EGL_NO_CONTEXT) return fail("no OpenGL 4.5 core context");
  if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
    eglDestroyContext(dpy, ctx);
    return fail("eglMakeCurrent without a surface failed");
  }
  std::unique_ptr<Context> c(new Context());
  c->display_ = dpy;
  c->context_ = ctx;
  DriverInfo& i = c->info_;
  i.vendor = gl_string(GL_VENDOR);
  i.renderer = gl_string(GL_RENDERER);
  i.version = gl_string(GL_VERSION);
  i.glsl_version = gl_string(GL_SHADING_LANGUAGE_VERSION);
  const char* ev = eglQueryString(dpy, EGL_VENDOR);
  const char* ever = eglQueryString(dpy, EGL_VERSION);
  i.egl_vendor = ev ? ev : "";
  i.egl_version = ever ? ever : "";
  glGetIntegerv(GL_SUBPIXEL_BITS, &i.subpixel_bits);
  glGetIntegerv(GL_MAX_DRAW_BUFFERS, &i.max_draw_buffers);
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, i.max_viewport_dims);
  glGetIntegerv(GL_VIEWPORT_BOUNDS_RANGE, i.viewport_bounds);
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &i.max_texture_size);
  return c;
}

Context::~Context() {
  if (!display_) return;
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (context_) eglDestroyContext(display_, context_);
  eglTerminate(display_);
}

}  // namespace vis::gl
