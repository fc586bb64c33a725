# libgeom: meshes, I/O, diagnostics and the exact-predicate preprocessing
# algorithms. CGAL, TetGen, OpenMesh and Draco stay inside src/ (internal/ bridges).
file(GLOB GEOM_SOURCES CONFIGURE_DEPENDS src/*.cpp src/internal/*.cpp)
add_library(geom ${GEOM_SOURCES})
# fast_float (Debian libfast-float-dev, header only) for the parallel text readers.
find_path(FAST_FLOAT_INCLUDE_DIR fast_float/fast_float.h)
if(NOT FAST_FLOAT_INCLUDE_DIR)
  message(FATAL_ERROR "fast_float/fast_float.h not found: install libfast-float-dev (scripts/setup.sh does)")
endif()
target_include_directories(geom PUBLIC include PRIVATE src ${FAST_FLOAT_INCLUDE_DIR})
target_link_libraries(geom
  PUBLIC viscell_flags
  # TinyGLTF must come before draco: Debian's libdraco.so exports its own,
  # different copy of tinygltf under the same symbol names, and the first
  # library on the link line wins (io_gltf.cpp checks it at run time).
  PRIVATE TinyGLTF::TinyGLTF CGAL::CGAL Eigen3::Eigen OpenMeshCore OpenMeshTools draco::draco tetgen::tetgen
          nlohmann_json::nlohmann_json TBB::tbb meshoptimizer::meshoptimizer ZLIB::ZLIB)
