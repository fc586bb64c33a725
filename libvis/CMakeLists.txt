# libvis: the GL-free rasterizer, slicemaps, visibility sampling and image I/O.
file(GLOB VIS_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(vis ${VIS_SOURCES})
target_include_directories(vis PUBLIC include PRIVATE src)
target_link_libraries(vis
  PUBLIC geom viscell_flags
  PRIVATE OpenEXR::OpenEXR Imath::Imath PNG::PNG TBB::tbb CGAL::CGAL ${CMAKE_DL_LIBS})

# viscell_vdb.so: the OpenVDB writer of vis::write_slicemap_vdb, a module loaded
# on first use (src/slicemap_vdb_module.h): linked into viscell, Debian's
# libopenvdb (BIND_NOW, 69k symbol relocations) adds about 70 ms to the start
# of every process, whatever the command. Next to build/viscell in the build
# tree, in PREFIX/lib/viscell when installed.
add_library(viscell_vdb MODULE vdb/slicemap_vdb_module.cpp)
target_include_directories(viscell_vdb PRIVATE src)
target_link_libraries(viscell_vdb PRIVATE OpenVDB::openvdb TBB::tbb viscell_flags)
set_target_properties(viscell_vdb PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
add_dependencies(vis viscell_vdb)
target_compile_definitions(vis PRIVATE VISCELL_VDB_MODULE_PATH="$<TARGET_FILE:viscell_vdb>")
install(TARGETS viscell_vdb LIBRARY DESTINATION lib/viscell)
