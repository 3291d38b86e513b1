#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for SECONDS (default 60),
# seeded with the golden files, a few CGAL samples and fuzz/seeds. Not part of the test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
bash scripts/setup.sh
if ! command -v clang++ >/dev/null; then
  apt-get install -y -qq clang libclang-rt-14-dev >/dev/null
fi
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DSRWAVE_BUILD_FUZZ=ON -DSRWAVE_BUILD_TESTS=OFF -DSRWAVE_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer" >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target fuzz_mesh_io fuzz_coefficient_file fuzz_container \
  fuzz_mesh_decode >/dev/null
corpus=build-fuzz/corpus
mkdir -p "$corpus/mesh" "$corpus/coefficients" "$corpus/container" "$corpus/mesh_decode"
cp tests/data/golden/*.srw "$corpus/container/"
cp tests/data/golden/mesh_v*.srw "$corpus/mesh_decode/"
cp tests/data/golden/*.srwc "$corpus/coefficients/"
# The mesh target's first byte picks the format (0 off, 1 obj, 2 ply, 3 stl).
samples=build-fuzz/data-cache/data/meshes
{ printf '\x00'; cat "$samples/cube.off"; } >"$corpus/mesh/cube"
{ printf '\x02'; cat "$samples/colored_tetra.ply"; } >"$corpus/mesh/tetra"
# Polygons, triangulated (bit 2 of the first byte): an OFF of quads, an OFF of 9-gons.
{ printf '\x04'; cat "$samples/cube_quad.off"; } >"$corpus/mesh/cube_quad"
{ printf '\x04'; cat "$samples/mpi.off"; } >"$corpus/mesh/mpi"
# Repaired (bit 3): two tetrahedra on one vertex, one face flipped, one repeated.
{ printf '\x08'; cat fuzz/seeds/bowtie_flipped.off; } >"$corpus/mesh/bowtie_flipped"
# An SR mesh in hierarchy order (srwave subdivide cube.off --levels 2 --scheme midpoint).
{ printf '\x01'; cat fuzz/seeds/cube_sr2.obj; } >"$corpus/mesh/cube_sr2"
build-fuzz/fuzz/fuzz_mesh_io -max_total_time="$seconds" -max_len=65536 "$corpus/mesh"
build-fuzz/fuzz/fuzz_coefficient_file -max_total_time="$seconds" "$corpus/coefficients"
build-fuzz/fuzz/fuzz_container -max_total_time="$seconds" "$corpus/container"
build-fuzz/fuzz/fuzz_mesh_decode -max_total_time="$seconds" -max_len=8192 "$corpus/mesh_decode"
