// srwave encode IN -o OUT.srw [--bpv B | --bytes N | --psnr DB] [--border ...] [--no-psnr] [--json]
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include "codec_cli.h"
#include "commands.h"
#include "sr_input.h"
#include "srwave/file_util.h"
#include "srwave/mesh_codec.h"
#include "srwave/mesh_io.h"
#include "srwave/metrics.h"

namespace srwave::cli {
namespace {

struct EncodeArgs : CodecArgs {
  std::string output, sr_output;
  double bpv = 0, psnr = 0;
  uint64_t bytes = 0;
  int layers = 0;
  size_t min_patch_faces = 0;  // 0: a sixteenth of the segmented level's faces (at least 16)
  bool json = false, no_table = false;
  bool no_psnr = false;  // skip the reconstruction the PSNR is measured on (same file, faster)
};

int run_encode(const EncodeArgs& a) {
  const int budgets = (a.bpv > 0) + (a.bytes > 0) + (a.psnr > 0);
  if (budgets > 1)
    return report_error(
        make_error(ErrorCode::kInvalidArgument, "give at most one of --bpv, --bytes, --psnr"));
  auto loaded = load_codec_input(a, /*searched=*/a.psnr <= 0);
  if (!loaded) return report_error(loaded.error());
  const SrInput* in = &loaded->sr;
  EncodeOptions& o = loaded->encode;
  if (a.min_patch_faces) {
    o.segment.min_patch_faces = a.min_patch_faces;
    o.min_patch_share = 0;
  }
  o.layers = a.layers;
  o.rd_table = !a.no_table;
  o.max_bytes = a.bytes;
  if (a.bpv > 0)  // at least 1 byte, as in srwave rd: a budget, however small
    o.max_bytes = std::max<uint64_t>(
        1, static_cast<uint64_t>(std::floor(a.bpv * double(in->original.vertex_count()) / 8)));
  o.target_psnr = a.psnr;
  o.reconstruct = !a.no_psnr;
  const auto started = std::chrono::steady_clock::now();
  auto best = encode_best(*in, o, base_search_metric(a.threads));
  const double seconds_coding =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (!best)
    return report_error(make_error(best.error().code, a.input + ": " + best.error().message));
  if (Status s = write_file_atomically(a.output, best->encoded.file); !s)
    return report_error(s.error());
  if (!a.sr_output.empty()) {
    const SrMesh& sr = in->sr_meshes[best->chosen];
    if (Status s = write_mesh(a.sr_output, finest_mesh(sr.hierarchy, sr.positions)); !s)
      return report_error(s.error());
  }
  const EncodedMesh& e = best->encoded;
  const bool searched = best->trials.size() > 1;
  // The base search reconstructs every file it measures; --no-psnr still reports no PSNR.
  const bool measured = !a.no_psnr && !e.reconstruction.empty();
  const double psnr = measured ? vertex_psnr_db(e.sr_positions, e.reconstruction) : NAN;
  const double bpv = 8.0 * double(e.file.size()) / double(in->original.vertex_count());
  if (a.json) {
    nlohmann::json j = encoded_json(e);
    j["input"] = {{"path", a.input},
                  {"vertices", in->original.vertex_count()},
                  {"faces", in->original.face_count()},
                  {"remeshed", in->remeshed}};
    j["base_search"] = trials_json(*best);  // one SR mesh when nothing was searched
    j["output"] = a.output;
    j["bits_per_input_vertex"] = bpv;
    j["psnr_vs_sr_db"] = finite_or_null(psnr);  // null when not measured
    j["seconds"]["read"] = in->seconds_read;
    j["seconds"]["detect"] = in->seconds_detect;
    j["seconds"]["remesh"] = in->seconds_remesh;
    if (searched) j["seconds"]["base_search"] = seconds_coding;  // every SR mesh coded, measured
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print("{}: {} bytes ({:.3f} bits per input vertex), {} levels, {} SR vertices, {} patches\n",
             a.output, e.file.size(), bpv, e.hierarchy.levels(), e.hierarchy.total_vertex_count(),
             e.patch_count);
  if (searched) {
    std::string tried;
    for (size_t i = 0; i < best->trials.size(); ++i) {
      const BestEncoding::Trial& t = best->trials[i];
      tried += fmt::format("{}{} base vertices at {} levels {}{}", i ? ", " : "", t.base_vertices,
                           t.levels,
                           !t.refused.empty()      ? "(not coded: " + t.refused + ")"
                           : !t.unmeasured.empty() ? "(not measured: " + t.unmeasured + ")"
                                                   : fmt::format("{:.2f} dB", t.psnr_input_db),
                           i == best->chosen ? " (kept)" : "");
    }
    fmt::print("base search: {} (PSNR against the input; --base-search off: the first only)\n",
               tried);
  }
  fmt::print(
      "parts:   header {} B, base mesh {} B, segmentation {} B, coefficients {} B, "
      "container {} B, {} layers\n",
      e.header_bytes, e.base_bytes, e.segmentation_bytes, e.coefficient_bytes, e.container_bytes,
      e.layers);
  fmt::print(
      "coding:  {}{}, {}border rule {}, tangent weight {:g}, base mesh at {} Draco bits{}\n",
      e.lifted ? "lifted Butterfly" : "Butterfly",
      o.transform == WaveletTransform::kAuto ? " (chosen by --transform auto)" : "",
      e.crease_angle_degrees > 0
          ? fmt::format("patches between creases of {:g} degrees, ", e.crease_angle_degrees)
          : "",
      border_rule_name(o.border), e.tangent_weight, e.base_position_bits,
      e.base_normal_bits ? fmt::format(", normals refined by {} bits", e.base_normal_bits) : "");
  if (measured)
    fmt::print("quality: PSNR {:.2f} dB against the SR mesh{}\n", psnr,
               searched       ? fmt::format(", {:.2f} dB against the input",
                                            best->trials[best->chosen].psnr_input_db)
               : in->remeshed ? " (remeshed input: see `srwave rd` for the error against the input)"
                              : "");
  else
    fmt::print("quality: not measured (--no-psnr)\n");
  fmt::print(
      "seconds: {}base {:.3f}, segment {:.3f}, analyze {:.3f}, entropy {:.3f}, allocate "
      "{:.3f}, encode total {:.3f}{}\n",
      in->remeshed ? fmt::format("remesh {:.3f}, ", in->seconds_remesh) : "", e.seconds.base,
      e.seconds.segment, e.seconds.analyze, e.seconds.entropy, e.seconds.allocate, e.seconds.total,
      searched ? fmt::format(" (the base search's codings and measures: {:.3f})", seconds_coding)
               : "");
  return kExitOk;
}

}  // namespace

void add_encode_command(CLI::App& app, CommandList& commands) {
  auto a = std::make_shared<EncodeArgs>();
  CLI::App* sub = app.add_subcommand(
      "encode",
      "Compress a mesh into a progressive .srw file (an irregular mesh is remeshed first)");
  sub->add_option("-o,--output", a->output, "output .srw file")->required();
  add_codec_options(sub, a.get());
  sub->add_option("--bpv", a->bpv, "budget in bits per input vertex")->check(CLI::PositiveNumber);
  sub->add_option("--bytes", a->bytes, "budget in bytes of the whole file")
      ->check(CLI::PositiveNumber);
  sub->add_option("--psnr", a->psnr,
                  "smallest file whose PSNR against the SR mesh reaches this many dB")
      ->check(CLI::PositiveNumber);
  sub->add_option("--min-patch-faces", a->min_patch_faces,
                  "smaller patches (faces of the segmented level) merge into a neighbour "
                  "[default: a sixteenth of that level's faces, at least 16]");
  sub->add_option("--layers", a->layers, "quality layers [default: from the coded size]")
      ->check(CLI::Range(1, 64));
  sub->add_option("--sr-output", a->sr_output,
                  "also write the SR mesh that was coded (the remeshed input), vertices coarse to "
                  "fine, to reuse it");
  sub->add_flag("--no-rd-table", a->no_table, "omit the table of estimated distortions");
  sub->add_flag("--no-psnr", a->no_psnr,
                "do not reconstruct the mesh to report its PSNR (the same file, encoded faster; "
                "the base search still reconstructs the files it compares)");
  sub->add_flag("--json", a->json, "print the report as JSON");
  commands.push_back({sub, [a] { return run_encode(*a); }});
}

}  // namespace srwave::cli
