# Every dependency comes from Debian's packages (scripts/setup.sh installs them).
find_package(CGAL 5.5 REQUIRED)
# CGAL ships a FindOpenMesh module that shadows OpenMesh's own config: ask for CONFIG.
find_package(OpenMesh CONFIG REQUIRED)
find_package(embree 3.13 REQUIRED)
find_package(OpenEXR 3 REQUIRED)
find_package(Imath REQUIRED)
find_package(draco REQUIRED)
find_package(TBB REQUIRED)
# CONFIG: CGAL ships a FindEigen3 module that defines no target.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 QUIET)
find_package(nlohmann_json 3 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(PNG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(ZLIB REQUIRED)

# OpenVDB (libopenvdb-dev) for the .vdb voxel output. Not Debian's
# FindOpenVDB.cmake: it requires Boost.Iostreams' CMake config
# (libboost-iostreams-dev) for a library only libopenvdb.so itself links, and
# sets BUILD_SHARED_LIBS ON in the caller's scope. The headers need TBB and
# Imath (half), as that module's target declares.
find_path(OPENVDB_INCLUDE_DIR openvdb/openvdb.h REQUIRED)
find_library(OPENVDB_LIBRARY openvdb REQUIRED)
add_library(OpenVDB::openvdb UNKNOWN IMPORTED)
set_target_properties(OpenVDB::openvdb PROPERTIES
  IMPORTED_LOCATION ${OPENVDB_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${OPENVDB_INCLUDE_DIR}
  INTERFACE_LINK_LIBRARIES "TBB::tbb;Imath::Imath")

# TetGen has no CMake config in Debian: find the header and libtet, define TETLIBRARY.
find_path(TETGEN_INCLUDE_DIR tetgen.h REQUIRED)
find_library(TETGEN_LIBRARY tet REQUIRED)
add_library(tetgen::tetgen UNKNOWN IMPORTED)
set_target_properties(tetgen::tetgen PROPERTIES
  IMPORTED_LOCATION ${TETGEN_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${TETGEN_INCLUDE_DIR}
  INTERFACE_COMPILE_DEFINITIONS TETLIBRARY)

# CLI11 2.1 in Debian is header-only and ships no config on some versions.
if(NOT TARGET CLI11::CLI11)
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  set_target_properties(CLI11::CLI11 PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${CLI11_INCLUDE_DIR})
endif()

if(VISCELL_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(VISCELL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
