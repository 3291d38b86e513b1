// Loading what the codec commands take: an SR mesh as it is, or any manifold mesh remeshed.
#pragma once

#include <CLI/CLI.hpp>

#include <cstddef>
#include <iterator>
#include <string>
#include <vector>

#include "srwave/hierarchy.h"
#include "srwave/mesh_io.h"
#include "srwave/remesh.h"

namespace srwave::cli {

// One SR mesh the codec may code: the input as it is, or a remeshing of it.
struct SrMesh {
  SrHierarchy hierarchy;
  std::vector<Vec3d> positions;  // hierarchy order
};

struct SrInput {
  TriMesh original;  // the file as read (and repaired, under --repair: ReadOptions::repair)
  // First the SR mesh (the input as it is, or remeshed with the codec's base), then the base
  // search's other remeshings, coded instead when one comes nearer the input under the byte
  // budget or as the whole stream (encode_best; not under a PSNR target).
  std::vector<SrMesh> sr_meshes;
  const SrMesh& sr() const { return sr_meshes.front(); }
  bool remeshed = false;
  double crease_angle_degrees = 0;  // the remeshing's creases (after its automatic choice)
  double seconds_read = 0, seconds_detect = 0, seconds_remesh = 0;  // remesh: all remeshings
};

// The base size the codec asks the remesher for when the user gives none. Every base vertex
// costs about 5 bytes of the file (Draco, 12 bits), so the codec wants the smallest base that
// still remeshes well: it starts at V / 64 (at least 64) and doubles (up to V / 4) while the
// base complex is farther than kCodecBaseTolerance of the diagonal from some input vertex.
// Measured: fandisk 101 vertices (1.24 %, 5 levels, 80.8 dB; the remesher's own default, 1200
// vertices, gives 78.4 dB), bunny00 512 (1.16 %, 88.5 dB); camel at 152 (5.6 %) or armadillo at
// 406 (4.0 %) fall to 51-59 dB, elephant at 256 (2.6 %) to 63.9 dB, at 400 (0.97 %) 74.1 dB.
inline constexpr double kCodecBaseTolerance = 0.015;
Result<uint32_t> codec_base_vertices(const TriMesh& input, const RemeshOptions& options,
                                     const std::string& name);

enum class RemeshPolicy {
  kAuto,    // SR meshes of at least kMinCodecLevels levels as they are, anything else remeshed
  kAlways,  // remesh even an SR mesh
  kNever,   // SR meshes only (any level count); an irregular mesh is an error
};
// Fewer levels leave most vertices in the base, which codes poorly (the CGAL camel is an SR
// mesh of 1 level over 2444 base vertices).
inline constexpr int kMinCodecLevels = 3;
Result<RemeshPolicy> parse_remesh_policy(const std::string& name);

// --creases: "auto" (-1, the automatic choice), "off" (0) or an angle in [0, 180) degrees.
Result<double> parse_crease_angle(const std::string& text);
// The same as a CLI11 check (a usage error, exit 2).
CLI::Validator crease_angle_validator();

// The base search: under a byte budget the codec's base size (codec_base_vertices, sized so that
// the base stays within kCodecBaseTolerance of the input) is often larger than the rate can
// afford: the bytes it takes starve the details. So the input is also remeshed to a quarter and to
// a half of that base size at one level more (for the targets, the same SR size and twice it),
// both with the remesher's error bound kDefaultBaseMaxError unless the user gave one (it keeps
// the thin parts that a small base would give away, and may keep more vertices than the target).
// At high rates the opposite holds: a base twice the codec's, at its levels, lowers the
// remeshing floor and the finest coefficients' energy (it takes the codec's own bound), and so
// does the whole stream (no budget). The codec keeps the file that comes nearest the input
// (encode_best in codec_cli.h).
// Measured with `srwave rd` and the default options (ratio to Draco's bytes at its 8- / 10-bit
// PSNR): camel 0.610 / 0.764 -> <= 0.298 / 0.725, homer 0.462 / 0.695 -> 0.334 / 0.630 (the
// smaller bases); armadillo's 10-bit ratio 0.758 -> 0.648, elephant's 5.142 -> 1.720 (the
// larger); docs/codec.md, encoder step 1, and docs/rd_sweep.md.
struct BaseSearchTarget {
  uint32_t numerator, denominator;  // of the codec's base size
  int extra_levels;                 // over the codec's levels
  bool error_bound;                 // kDefaultBaseMaxError when the user gave no bound
  const char* label;                // of its progress bar (terminal_progress keeps the pointer)
  constexpr bool smaller() const { return numerator < denominator; }
};
// The smaller targets ascending: the skip rule in load_sr_input needs the smaller first.
inline constexpr BaseSearchTarget kBaseSearchTargets[] = {
    {1, 4, 1, true, "remesh, base/4: "},
    {1, 2, 1, true, "remesh, base/2: "},
    {2, 1, 0, false, "remesh, base*2: "},
};
static_assert([] {
  for (size_t i = 1; i < std::size(kBaseSearchTargets); ++i) {
    const BaseSearchTarget &a = kBaseSearchTargets[i - 1], &b = kBaseSearchTargets[i];
    if (a.smaller() && b.smaller() && a.numerator * b.denominator >= b.numerator * a.denominator)
      return false;
  }
  return true;
}());
// Smaller bases are not tried: only inputs of under 256 vertices (whose codec base is V / 4 <
// 64) get such targets, and so coarse a base no longer carries their shape.
inline constexpr uint32_t kMinSearchBaseVertices = 16;
// Nor larger ones than half the input's vertices (such a base would be most of the input). The
// codec's base is at most V / 4, so this only stops a target over a base that a bound the user
// gave held above V / 4; twice the automatic base is always tried (elephant: 1024 of its 2775
// vertices, which still gains at 10 bits).
inline constexpr uint32_t kMaxSearchBaseFraction = 2;

// Reads `path`; SR meshes are used as they are, others remeshed with `options` (base size
// codec_base_vertices when 0; a progress bar on a terminal), as `policy` says. With
// `base_search`, and when `options` leave the base size and the levels automatic, also the
// base search's SR meshes (a remeshing that fails is left out).
Result<SrInput> load_sr_input(const std::string& path, RemeshOptions options,
                              RemeshPolicy policy = RemeshPolicy::kAuto,
                              const ReadOptions& read = {}, bool base_search = false);

}  // namespace srwave::cli
