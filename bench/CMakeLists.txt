# Benchmarks compare with the reference in the same run (see docs/BENCHMARKS.md).
# bench/voxelize: slicemap solid voxelization vs a fair Embree parity reference.
find_package(ZLIB REQUIRED)
add_executable(voxelize_bench voxelize_bench.cpp)
target_link_libraries(voxelize_bench PRIVATE vis geom embree TBB::tbb ZLIB::ZLIB viscell_flags)
target_compile_definitions(voxelize_bench PRIVATE VISCELL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
