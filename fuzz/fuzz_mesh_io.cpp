// libFuzzer target: the mesh readers on arbitrary bytes, each format in turn (the first byte's
// low two bits), with polygons triangulated when its bit 2 is set and the mesh repaired when its
// bit 3 is. They must return a mesh or an error, never crash, hang or read out of bounds (run
// with ASan/UBSan).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "srwave/hierarchy.h"
#include "srwave/mesh_io.h"
#include "srwave/topology.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string dir = [] {
    char pattern[] = "/tmp/srwave-fuzz-XXXXXX";
    return std::string(::mkdtemp(pattern));
  }();
  if (size == 0) return 0;
  static const char* kExtensions[] = {"off", "obj", "ply", "stl"};
  const std::string path = dir + "/input." + kExtensions[data[0] % 4];
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data + 1, 1, size - 1, f);
    std::fclose(f);
  }
  auto mesh = srwave::read_mesh(
      path, {.triangulate_polygons = (data[0] & 4) != 0, .repair = (data[0] & 8) != 0});
  if (mesh.ok()) {
    // Whatever the reader accepts, the later stages' entry points must handle.
    (void)srwave::find_face_defects(*mesh);
    (void)srwave::analyze_topology(mesh->triangles, static_cast<uint32_t>(mesh->positions.size()));
    (void)srwave::build_connectivity(mesh->triangles,
                                     static_cast<uint32_t>(mesh->positions.size()));
    // The detection: in hierarchy order where the input is (the corpus has such a mesh,
    // fuzz/seeds), else the general search.
    (void)srwave::detect_hierarchy(*mesh);
  }
  return 0;
}
