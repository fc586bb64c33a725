# libvis: the GL-free rasterizer, slicemaps, visibility sampling and image I/O.
file(GLOB VIS_SOURCES CONFIGURE_DEPENDS src/*.cpp src/internal/*.cpp)
add_library(vis ${VIS_SOURCES})
target_include_directories(vis PUBLIC include PRIVATE src)
target_link_libraries(vis
  PUBLIC geom viscell_flags
  PRIVATE OpenEXR::OpenEXR Imath::Imath PNG::PNG TBB::tbb CGAL::CGAL)

# The Embree ground truth, kept beside libvis (tests, benchmarks, `viscell check`).
file(GLOB VIS_REFERENCE_SOURCES CONFIGURE_DEPENDS reference/*.cpp)
add_library(vis_reference ${VIS_REFERENCE_SOURCES})
target_include_directories(vis_reference PUBLIC reference)
target_link_libraries(vis_reference PUBLIC geom vis viscell_flags PRIVATE embree TBB::tbb)
