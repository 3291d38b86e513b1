find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/test_*.cpp is one GoogleTest executable, registered test by test with CTest.
add_library(srwave_test_support STATIC test_support.cpp)
target_link_libraries(srwave_test_support PUBLIC srwave GTest::gtest nlohmann_json::nlohmann_json)
target_compile_definitions(srwave_test_support PUBLIC
  SRWAVE_SAMPLE_MESHES="${SRWAVE_SAMPLE_MESHES}"
  SRWAVE_CLI_PATH="$<TARGET_FILE:srwave_cli>"
  SRWAVE_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_include_directories(srwave_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)

file(GLOB SRWAVE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source ${SRWAVE_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE srwave_allocator srwave_test_support GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endforeach()

# The index's brute-force peer: CGAL's point-triangle distance and segment-triangle test.
target_link_libraries(test_surface_index PRIVATE CGAL::CGAL)
