// What `srwave rd` reports: the measured points, where srwave's curve meets Draco's points,
// and the CSV, text, JSON and gnuplot plot of them.
#pragma once

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "srwave/metrics.h"
#include "srwave/result.h"

namespace srwave::cli {

inline constexpr double kRdNaN = std::numeric_limits<double>::quiet_NaN();

// One measured point of a curve.
struct RdPoint {
  std::string codec;  // "srwave" or "draco"
  std::string param;  // srwave: the asked bits per input vertex ("full": no budget); draco: bits
  uint64_t bytes = 0;
  double bpv = 0;               // bits per vertex of the original input
  double psnr_input = 0;        // dB, of the surface distance against the original input
  double hausdorff_rel = 0;     // against the input, fraction of its bbox diagonal
  double psnr_sr = kRdNaN;      // srwave: vertex PSNR against the SR mesh it coded
  double decode_deviation = 0;  // srwave: max |decoded - encoder's reconstruction| / diagonal
  double encode_s = 0, decode_s = 0;
  bool lifted = false;         // srwave: the transform coded (EncodedMesh::lifted)
  uint32_t base_vertices = 0;  // srwave: the SR mesh coded (the base search's choice)
  int levels = 0;
};

// Where srwave's curve reaches the PSNR of one Draco point.
struct Match {
  const RdPoint* draco = nullptr;
  double target_ratio = kRdNaN;  // the targets: 1/3 at 8 bits, 2/3 at 10 bits
  bool reached = false;
  bool upper_bound = false;  // reached at srwave's lowest rate already: bytes is an upper bound
  double srwave_bytes = kRdNaN, ratio = kRdNaN;
  double best_psnr = kRdNaN;   // srwave's best PSNR against the input
  bool floor_limited = false;  // Draco's PSNR is above the remeshing floor
};

// Sets m.reached, upper_bound, srwave_bytes and ratio (m.draco set, the other fields left) from
// srwave's points in order of bytes: log(bytes) interpolated linearly in PSNR
// between the two points around Draco's PSNR; the first crossing.
void find_crossing(const std::vector<const RdPoint*>& curve, Match& m);

// `x` with `digits` decimals; "" for NaN, "inf" / "-inf".
std::string number(double x, int digits);

// The CSV of `points`, the remeshing floor (the SR mesh against the input) first.
std::string rd_csv(const std::vector<RdPoint>& points, const DistanceReport& floor);

// "at Draco's 8-bit PSNR (...): srwave ... bytes, ratio ... (target ...: pass)".
std::string match_text(const Match& m, double floor_psnr);
nlohmann::json match_json(const Match& m);

// The PNG plot of the curves (gnuplot), written atomically to `output`.
Status write_plot(const std::string& output, const std::string& title,
                  const std::vector<RdPoint>& points, double floor_psnr);

}  // namespace srwave::cli
