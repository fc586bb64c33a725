#pragma once
/// A headless OpenGL 4.5 core context through EGL, without any window
/// system: EGL_PLATFORM_SURFACELESS_MESA (falling back to the default
/// display), eglBindAPI(EGL_OPENGL_API), and eglMakeCurrent with no surface
/// at all. Rendering goes to framebuffer objects only.
///
/// One context per object, current on the creating thread while the object
/// lives; GL calls must stay on that thread. Not copyable.

#include <memory>
#include <string>

#include "geom/status.h"

namespace vis::gl {

/// What the driver says about itself, for reports and for the checks of the
/// passes (limits they depend on).
struct DriverInfo {
  std::string vendor, renderer, version, glsl_version;
  std::string egl_vendor, egl_version;
  int subpixel_bits = 0;
  int max_draw_buffers = 0;
  int max_viewport_dims[2] = {0, 0};
  int viewport_bounds[2] = {0, 0};  ///< GL_VIEWPORT_BOUNDS_RANGE
  int max_texture_size = 0;
  bool llvmpipe() const { return renderer.find("llvmpipe") != std::string::npos; }
};

class Context {
 public:
  /// Creates and makes current a 4.5 core context. Errors: kUnsupported
  /// with EGL's reason when no display, config or 4.5 context is available
  /// (the caller skips GL work then: no EGL device is not a failure of ours).
  static geom::Result<std::unique_ptr<Context>> create();
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const DriverInfo& info() const { return info_; }

 private:
  Context() = default;
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  DriverInfo info_;
};

}  // namespace vis::gl
