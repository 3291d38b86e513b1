# libFuzzer targets (clang only; the library itself needs -fsanitize=fuzzer-no-link for coverage,
# which scripts/fuzz.sh sets): cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++
#   -DSRWAVE_BUILD_FUZZ=ON -DSRWAVE_BUILD_TESTS=OFF -DSRWAVE_BUILD_BENCH=OFF
# then e.g. build-fuzz/fuzz/fuzz_mesh_io -max_total_time=60 (scripts/fuzz.sh runs them all).
foreach(name fuzz_mesh_io fuzz_coefficient_file fuzz_container fuzz_mesh_decode)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE srwave)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
# The mesh decoder target edits the golden file and re-seals its CRCs (see the source).
target_compile_definitions(fuzz_mesh_decode PRIVATE
  SRWAVE_FUZZ_GOLDEN="${PROJECT_SOURCE_DIR}/tests/data/golden/mesh_v2.srw")
