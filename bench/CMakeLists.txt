# Benchmarks compare with the reference in the same run (see docs/BENCHMARKS.md).
# bench/voxelize: slicemap solid voxelization vs a fair Embree parity reference.
find_package(ZLIB REQUIRED)
add_executable(voxelize_bench voxelize_bench.cpp)
target_link_libraries(voxelize_bench PRIVATE vis viscell_check geom TBB::tbb ZLIB::ZLIB viscell_flags)
target_compile_definitions(voxelize_bench PRIVATE VISCELL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")

# Validity regions (issue 3): throughput, and the stiff-case accuracy study
# of docs/ACCURACY.md (through geom/validity_study.h and geom/mpfr.h).
add_executable(validity_bench validity_bench.cpp)
target_link_libraries(validity_bench PRIVATE geom TBB::tbb viscell_flags)
add_executable(validity_accuracy validity_accuracy.cpp)
target_link_libraries(validity_accuracy PRIVATE geom viscell_flags)

# Watertightness repair (issue 5): bench/repair over the real broken meshes.
add_executable(repair_bench repair_bench.cpp)
target_link_libraries(repair_bench PRIVATE geom viscell_flags)
target_compile_definitions(repair_bench PRIVATE VISCELL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
# Why the arrangement fallback fails on a mesh: its stages replayed and diagnosed (issue 14).
add_executable(repair_arrangement_causes repair_arrangement_causes.cpp)
target_link_libraries(repair_arrangement_causes PRIVATE geom viscell_flags)
target_include_directories(repair_arrangement_causes PRIVATE ${PROJECT_SOURCE_DIR}/libgeom/src)
target_compile_definitions(repair_arrangement_causes PRIVATE VISCELL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")

# Penumbra regions (issue 4): regions per second per bound with their
# tightness, and the stiff-case accuracy study against MPFR (docs/ACCURACY.md).
add_executable(penumbra_bench penumbra_bench.cpp)
target_link_libraries(penumbra_bench PRIVATE geom TBB::tbb viscell_flags)
target_compile_definitions(penumbra_bench PRIVATE VISCELL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
add_executable(penumbra_accuracy penumbra_accuracy.cpp)
target_link_libraries(penumbra_accuracy PRIVATE geom viscell_flags)

# Bitmask visibility sampling (issue 7): ours (hough, exact) against Embree
# segment occlusion on the same pairs, in one run (docs/BENCHMARKS.md), and
# the error-against-run-time study of the Hough lookup (docs/ACCURACY.md,
# scripts/visibility_error_vs_time.sh). Both share visibility_scenes.h.
add_executable(visibility_bench visibility_bench.cpp)
target_link_libraries(visibility_bench PRIVATE vis viscell_check geom TBB::tbb viscell_flags)
target_compile_definitions(visibility_bench PRIVATE VISCELL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
add_executable(visibility_accuracy visibility_accuracy.cpp)
target_link_libraries(visibility_accuracy PRIVATE vis geom TBB::tbb viscell_flags)
target_compile_definitions(visibility_accuracy PRIVATE VISCELL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")

# The llvmpipe rules (issue 17): per-fragment fingerprints of llvmpipe against
# the CPU model with one rule changed at a time (docs/ACCURACY.md).
if(TARGET vis_gl)
  add_executable(llvmpipe_rules llvmpipe_rules.cpp)
  target_link_libraries(llvmpipe_rules PRIVATE vis_gl vis geom OpenGL::OpenGL viscell_flags)
  target_compile_definitions(llvmpipe_rules PRIVATE GL_GLEXT_PROTOTYPES
                             VISCELL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
endif()

# Slicemap applications (issue 19): density, morphology and CSG against their
# naive references and CGAL's exact volume, in one run.
add_executable(slicemap_ops_bench slicemap_ops.cpp)
target_link_libraries(slicemap_ops_bench PRIVATE vis viscell_check geom TBB::tbb viscell_flags)
target_compile_definitions(slicemap_ops_bench PRIVATE VISCELL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")

# Text mesh readers (issue 13): the parallel readers against the line-by-line
# ones and against a plain copy of the same bytes, in MB/s, in one run.
add_executable(mesh_read_bench mesh_read_bench.cpp)
target_link_libraries(mesh_read_bench PRIVATE geom TBB::tbb viscell_flags)
target_include_directories(mesh_read_bench PRIVATE ${PROJECT_SOURCE_DIR}/libgeom/src)
target_compile_definitions(mesh_read_bench PRIVATE VISCELL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")

# Billboard clouds (issue 16): planes and time of the view-dependent method
# against theta and the size of a generated city, measured independently.
add_executable(billboard_cloud_bench billboard_cloud_bench.cpp)
target_link_libraries(billboard_cloud_bench PRIVATE viscell_check geom TBB::tbb viscell_flags)

# Soft shadows seen from a camera (issue 20): ours (exact, lut at several table
# sizes) against Embree shadow rays on the same view and light samples, in one
# run; the error-against-time table of docs/ACCURACY.md and docs/BENCHMARKS.md.
add_executable(shadows_bench shadows_bench.cpp)
target_link_libraries(shadows_bench PRIVATE vis viscell_check geom TBB::tbb viscell_flags)
target_compile_definitions(shadows_bench PRIVATE VISCELL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
