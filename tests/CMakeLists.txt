# One GoogleTest executable per folder; ctest sees every test (gtest_discover_tests).
include(GoogleTest)

set(VISCELL_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the shared real meshes")
add_library(test_support INTERFACE)
target_include_directories(test_support INTERFACE support)
target_compile_definitions(test_support INTERFACE
  VISCELL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  VISCELL_SHARED_DATA="${VISCELL_SHARED_DATA}"
  VISCELL_BINARY="$<TARGET_FILE:viscell>")

function(viscell_test_exe name label glob)
  file(GLOB srcs CONFIGURE_DEPENDS ${glob})
  if(NOT srcs)
    return()
  endif()
  add_executable(${name} ${srcs})
  target_link_libraries(${name} PRIVATE ${ARGN} test_support GTest::gtest_main viscell_flags)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

viscell_test_exe(geom_unit_tests unit "unit/geom/*_test.cpp" geom CGAL::CGAL OpenMeshCore tetgen::tetgen)
# The reader tests compare the parallel text readers with the line-by-line ones (libgeom/src/internal).
target_include_directories(geom_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/libgeom/src)
viscell_test_exe(vis_unit_tests unit "unit/vis/*_test.cpp" vis geom Imath::Imath OpenVDB::openvdb)
viscell_test_exe(reference_tests reference "reference/*_test.cpp" viscell_check vis geom)
viscell_test_exe(cli_tests cli "cli/*_test.cpp" geom vis nlohmann_json::nlohmann_json OpenVDB::openvdb)
if(TARGET cli_tests)
  add_dependencies(cli_tests viscell)
endif()
# The GL harness against the CPU rasterizer (libvis/gl; skipped with a message when no EGL device exists).
if(TARGET vis_gl)
  viscell_test_exe(gl_tests gl "gl/*_test.cpp" vis_gl viscell_check vis geom)
endif()

# The asset pipelines end to end (Snakemake, viscell_step.py, report.py, headless
# Chromium): Debian's python3, which has numpy and matplotlib. Skipped, with
# the reason, where snakemake is not installed.
add_test(NAME pipeline.end_to_end COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/test_pipeline.py)
set_tests_properties(pipeline.end_to_end PROPERTIES LABELS pipeline TIMEOUT 900 SKIP_REGULAR_EXPRESSION "skipped '"
  ENVIRONMENT "VISCELL=$<TARGET_FILE:viscell>;VISCELL_SHARED_DATA=${VISCELL_SHARED_DATA}")

# The generated-table markers of the docs stay balanced and well-formed
# (scripts/regenerate_docs.sh regenerates what they mark).
add_test(NAME docs.regenerate_markers COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/regenerate_docs.py --check
  ${PROJECT_SOURCE_DIR}/docs/ACCURACY.md ${PROJECT_SOURCE_DIR}/docs/BENCHMARKS.md)
set_tests_properties(docs.regenerate_markers PROPERTIES LABELS docs)
