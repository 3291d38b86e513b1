find_package(benchmark REQUIRED)

# Every bench/bench_*.cpp is one Google Benchmark executable (not run by the test suite).
file(GLOB SRWAVE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source ${SRWAVE_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE srwave_allocator srwave benchmark::benchmark CGAL::CGAL TBB::tbb)
  target_compile_definitions(${name} PRIVATE SRWAVE_SAMPLE_MESHES="${SRWAVE_SAMPLE_MESHES}")
endforeach()
