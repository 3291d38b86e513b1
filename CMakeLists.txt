cmake_minimum_required(VERSION 3.20)
project(srwave VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SRWAVE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SRWAVE_BUILD_BENCH "Build the Google Benchmark targets" ON)
option(SRWAVE_BUILD_FUZZ "Build the libFuzzer targets (clang)" OFF)
option(SRWAVE_WERROR "Treat warnings as errors" OFF)

find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(TBB REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
find_package(draco REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(JEMALLOC REQUIRED IMPORTED_TARGET jemalloc)

add_compile_options(-Wall -Wextra)
# No fused multiply-add, whatever -march a user adds: the encoder's closed loop and the decoder
# must compute every frame and prediction with the same roundings, on every path (the SSE2
# frame pairs and the scalar frames give the same bits only without contraction).
add_compile_options(-ffp-contract=off)
if(SRWAVE_WERROR)
  add_compile_options(-Werror)
endif()

# The sample meshes: Debian's libcgal-demo ships them in data.tar.gz; extract once into the
# build tree so tests and the demo find them without touching the system.
set(SRWAVE_CGAL_DATA_ARCHIVE "/usr/share/doc/libcgal-demo/data.tar.gz" CACHE FILEPATH
    "CGAL sample data archive")
set(SRWAVE_DATA_DIR "${CMAKE_BINARY_DIR}/data-cache")
if(EXISTS "${SRWAVE_CGAL_DATA_ARCHIVE}" AND NOT EXISTS "${SRWAVE_DATA_DIR}/data/meshes")
  file(MAKE_DIRECTORY "${SRWAVE_DATA_DIR}")
  file(ARCHIVE_EXTRACT INPUT "${SRWAVE_CGAL_DATA_ARCHIVE}" DESTINATION "${SRWAVE_DATA_DIR}")
endif()
set(SRWAVE_SAMPLE_MESHES "${SRWAVE_DATA_DIR}/data/meshes")

# One library per pipeline stage; each links only the stages below it.
add_library(srwave_mesh
  src/mesh/trimesh.cpp
  src/mesh/file_util.cpp
  src/mesh/mesh_io.cpp
  src/mesh/io_ply.cpp
  src/mesh/io_off_obj.cpp
  src/mesh/io_stl.cpp
  src/mesh/topology.cpp
  src/mesh/creases.cpp
  src/mesh/checksum.cpp
  src/mesh/shapes.cpp
  src/mesh/triangulate.cpp
  src/mesh/repair.cpp)
target_include_directories(srwave_mesh PUBLIC include PRIVATE src)
# CGAL only for triangulating polygon faces on load (ReadOptions::triangulate_polygons) and the
# repair (ReadOptions::repair).
target_link_libraries(srwave_mesh PUBLIC fmt::fmt PRIVATE CGAL::CGAL)

# Quality metrics (surface distance, MSDM2): only meshes below them.
add_library(srwave_metrics
  src/metrics/surface_index.cpp
  src/metrics/bvh_build.cpp
  src/metrics/surface_distance.cpp
  src/metrics/vertex_psnr.cpp
  src/metrics/curvature.cpp
  src/metrics/msdm2.cpp)
target_include_directories(srwave_metrics PRIVATE src)
target_link_libraries(srwave_metrics PUBLIC srwave_mesh PRIVATE CGAL::CGAL TBB::tbb Eigen3::Eigen)

add_library(srwave_hierarchy
  src/hierarchy/sr_hierarchy.cpp
  src/hierarchy/detect.cpp)
target_include_directories(srwave_hierarchy PRIVATE src)
target_link_libraries(srwave_hierarchy PUBLIC srwave_mesh)

add_library(srwave_wavelet
  src/wavelet/stencils.cpp
  src/wavelet/stencil_rules.cpp
  src/wavelet/lifting.cpp
  src/wavelet/local_frame.cpp
  src/wavelet/synthesis_gain.cpp
  src/wavelet/coefficient_file.cpp)
target_include_directories(srwave_wavelet PRIVATE src)
target_link_libraries(srwave_wavelet PUBLIC srwave_hierarchy TBB::tbb)

add_library(srwave_segment
  src/segment/roughness.cpp
  src/segment/kmeans.cpp
  src/segment/region_growing.cpp
  src/segment/segment.cpp
  src/segment/creases.cpp)
target_include_directories(srwave_segment PRIVATE src)
target_link_libraries(srwave_segment PUBLIC srwave_wavelet)

# Remeshing (irregular -> normal-mesh-like SR): wavelet stencils and metrics below it.
add_library(srwave_remesh
  src/remesh/base_complex.cpp
  src/remesh/capture.cpp
  src/remesh/maps.cpp
  src/remesh/regions.cpp
  src/remesh/refine.cpp
  src/remesh/remesh.cpp
  src/remesh/untangle.cpp)
target_include_directories(srwave_remesh PRIVATE src)
target_link_libraries(srwave_remesh PUBLIC srwave_wavelet srwave_metrics PRIVATE CGAL::CGAL TBB::tbb)

# Patch-based transform (NoPB / PB / PB-SYM): Butterfly rules on patches.
add_library(srwave_patch src/patch/patch_transform.cpp)
target_include_directories(srwave_patch PRIVATE src)
target_link_libraries(srwave_patch PUBLIC srwave_wavelet)

# Codec: entropy coding, base mesh (Draco), container, rate allocation (docs/codec.md). Every
# src/codec/*.cpp belongs to it.
file(GLOB SRWAVE_CODEC_SOURCES CONFIGURE_DEPENDS src/codec/*.cpp)
add_library(srwave_codec ${SRWAVE_CODEC_SOURCES})
target_include_directories(srwave_codec PRIVATE src)
target_link_libraries(srwave_codec PUBLIC srwave_patch srwave_segment srwave_metrics PRIVATE draco::draco TBB::tbb)

add_library(srwave INTERFACE)
target_link_libraries(srwave INTERFACE srwave_wavelet srwave_patch srwave_codec srwave_segment srwave_metrics srwave_remesh)

# Linked into every executable (apps/allocator/large_pages.cpp), never into the library.
add_library(srwave_allocator OBJECT apps/allocator/large_pages.cpp)
target_link_libraries(srwave_allocator PUBLIC PkgConfig::JEMALLOC)

file(GLOB SRWAVE_CLI_SOURCES CONFIGURE_DEPENDS apps/srwave/*.cpp experiments/*.cpp)
add_executable(srwave_cli ${SRWAVE_CLI_SOURCES})
target_include_directories(srwave_cli PRIVATE experiments)
set_target_properties(srwave_cli PROPERTIES OUTPUT_NAME srwave)
target_link_libraries(srwave_cli PRIVATE srwave_allocator srwave CLI11::CLI11 nlohmann_json::nlohmann_json)

if(SRWAVE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SRWAVE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SRWAVE_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
