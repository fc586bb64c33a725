file(GLOB VISCELL_APP_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(viscell ${VISCELL_APP_SOURCES})
target_link_libraries(viscell PRIVATE geom vis viscell_check CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb OpenSSL::Crypto viscell_flags)
target_compile_definitions(viscell PRIVATE VISCELL_VERSION="${PROJECT_VERSION}")
# `viscell gpu ...` runs the GLSL passes when the harness is built (VISCELL_HAVE_GL).
if(TARGET vis_gl)
  target_link_libraries(viscell PRIVATE vis_gl)
endif()
# Unity build, 8 sources a batch: every command includes CLI11 and
# nlohmann/json, both header-only, and compiled on its own each source
# instantiated and optimized its own copy of them. Sources must stay
# unity-safe: names in their anonymous namespaces are shared within a batch
# (a clash fails the build, or turns two helpers into overloads).
set_target_properties(viscell PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
# build/viscell, as SPEC.md promises.
set_target_properties(viscell PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS viscell RUNTIME DESTINATION bin)
