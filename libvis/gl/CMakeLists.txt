# libvis/gl (vis::gl): the headless EGL harness and the GLSL reference
# implementations of the thesis' GPU passes. Optional (VISCELL_GL): nothing
# else in the tree needs it; the app and the tests see VISCELL_HAVE_GL.
add_library(vis_gl src/egl_context.cpp src/gl_program.cpp src/slicemap_gl.cpp src/visibility_gl.cpp)
target_include_directories(vis_gl PUBLIC include PRIVATE src)
target_link_libraries(vis_gl PUBLIC vis geom viscell_flags PRIVATE OpenGL::OpenGL OpenGL::EGL)
target_compile_definitions(vis_gl PRIVATE GL_GLEXT_PROTOTYPES)
target_compile_definitions(vis_gl INTERFACE VISCELL_HAVE_GL=1)
