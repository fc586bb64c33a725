#pragma once
// What the GLSL passes share: shader compilation and linking, GL error
// reporting, the largest exact viewport.
#include <GL/glcorearb.h>

#include <string>
#include <utility>
#include <vector>

#include "geom/status.h"
#include "vis/gl/egl_context.h"

namespace vis::gl {

/// kInternal with `what` and the pending GL error code.
geom::Status gl_failure(const std::string& what);

/// Compiles the (stage, source) pairs and links them into `program`
/// (kInternal with the compiler's or linker's log).
geom::Status build_program(GLuint& program, const std::vector<std::pair<GLenum, std::string>>& stages);

/// The largest power of two P with a (−P/2, −P/2, P, P) viewport the driver accepts.
int viewport_side(const DriverInfo& info);

}  // namespace vis::gl
