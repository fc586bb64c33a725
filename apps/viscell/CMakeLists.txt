file(GLOB VISCELL_APP_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(viscell ${VISCELL_APP_SOURCES})
target_link_libraries(viscell PRIVATE geom vis viscell_check CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb OpenSSL::Crypto viscell_flags)
target_compile_definitions(viscell PRIVATE VISCELL_VERSION="${PROJECT_VERSION}")
# build/viscell, as SPEC.md promises.
set_target_properties(viscell PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS viscell RUNTIME DESTINATION bin)
