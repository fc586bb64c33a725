# libvis: the GL-free rasterizer, slicemaps, visibility sampling and image I/O.
file(GLOB VIS_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(vis ${VIS_SOURCES})
target_include_directories(vis PUBLIC include PRIVATE src)
target_link_libraries(vis
  PUBLIC geom viscell_flags
  PRIVATE OpenEXR::OpenEXR Imath::Imath PNG::PNG TBB::tbb CGAL::CGAL)
