# libcheck (check::): the verification layer. Everything that compares our
# results with a reference (Embree ray casting, exact classification of each
# disagreement) lives here; `viscell check`, the reference tests and the
# benchmarks call the same functions. The product (libgeom, libvis) never
# links it.
file(GLOB CHECK_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(viscell_check ${CHECK_SOURCES})
target_include_directories(viscell_check PUBLIC include)
target_link_libraries(viscell_check PUBLIC geom vis viscell_flags PRIVATE embree TBB::tbb CGAL::CGAL)
