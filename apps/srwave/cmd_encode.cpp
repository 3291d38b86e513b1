// srwave encode IN -o OUT.srw [--bpv B | --bytes N | --psnr DB] [--border ...] [--json]
#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "codec_cli.h"
#include "commands.h"
#include "sr_input.h"
#include "srwave/file_util.h"
#include "srwave/mesh_codec.h"
#include "srwave/mesh_io.h"

namespace srwave::cli {
namespace {

struct EncodeArgs {
  std::string input, output, border = "pbsym", remesh = "auto", sr_output;
  double bpv = 0, psnr = 0;
  uint64_t bytes = 0;
  int clusters = 2, segment_level = -1, threads = 0, layers = 0;
  size_t min_patch_faces = 0;  // 0: a sixteenth of the segmented level's faces (at least 16)
  int quantization_bits = 16, base_bits = 0;
  int levels = 0;
  uint32_t base_vertices = 0;
  bool json = false, no_table = false;
};

double vertex_psnr(std::span<const Vec3d> a, std::span<const Vec3d> b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += squared_norm(a[i] - b[i]);
  const double rms = std::sqrt(sum / double(std::max<size_t>(a.size(), 1)));
  const double diagonal = bounding_box(std::vector<Vec3d>(b.begin(), b.end())).diagonal();
  return rms > 0 ? 20 * std::log10(diagonal / rms) : INFINITY;
}

int run_encode(const EncodeArgs& a) {
  const int budgets = (a.bpv > 0) + (a.bytes > 0) + (a.psnr > 0);
  if (budgets > 1)
    return report_error(
        make_error(ErrorCode::kInvalidArgument, "give at most one of --bpv, --bytes, --psnr"));
  auto border = parse_border_rule(a.border);
  if (!border) return report_error(border.error());
  RemeshOptions remesh;
  remesh.levels = a.levels;
  remesh.base_vertices = a.base_vertices;
  remesh.evaluate = false;
  remesh.threads = a.threads;
  auto policy = parse_remesh_policy(a.remesh);
  if (!policy) return report_error(policy.error());
  auto in = load_sr_input(a.input, remesh, *policy);
  if (!in) return report_error(in.error());
  EncodeOptions o;
  o.border = *border;
  o.segment.clusters = a.clusters;
  o.segment.level = a.segment_level;
  if (a.min_patch_faces) {
    o.segment.min_patch_faces = a.min_patch_faces;
    o.min_patch_share = 0;
  }
  o.quantization_bits = a.quantization_bits;
  o.base_position_bits = a.base_bits;
  o.layers = a.layers;
  o.rd_table = !a.no_table;
  o.threads = a.threads;
  o.reference_vertex_count = static_cast<uint32_t>(in->original.vertex_count());
  o.max_bytes = a.bytes;
  if (a.bpv > 0)
    o.max_bytes =
        static_cast<uint64_t>(std::floor(a.bpv * double(in->original.vertex_count()) / 8));
  o.target_psnr = a.psnr;
  auto encoded = encode_mesh(in->hierarchy, in->positions, o);
  if (!encoded)
    return report_error(make_error(encoded.error().code, a.input + ": " + encoded.error().message));
  if (Status s = write_file_atomically(a.output, encoded->file); !s) return report_error(s.error());
  if (!a.sr_output.empty())
    if (Status s = write_mesh(a.sr_output, finest_mesh(in->hierarchy, in->positions)); !s)
      return report_error(s.error());
  const EncodedMesh& e = *encoded;
  const double psnr = vertex_psnr(e.reconstruction, e.sr_positions);
  const double bpv = 8.0 * double(e.file.size()) / double(in->original.vertex_count());
  if (a.json) {
    nlohmann::json j = encoded_json(e);
    j["input"] = {{"path", a.input},
                  {"vertices", in->original.vertex_count()},
                  {"faces", in->original.face_count()},
                  {"remeshed", in->remeshed}};
    j["output"] = a.output;
    j["bits_per_input_vertex"] = bpv;
    j["psnr_vs_sr_db"] = finite_or_null(psnr);
    j["seconds"]["read"] = in->seconds_read;
    j["seconds"]["detect"] = in->seconds_detect;
    j["seconds"]["remesh"] = in->seconds_remesh;
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print("{}: {} bytes ({:.3f} bits per input vertex), {} levels, {} SR vertices, {} patches\n",
             a.output, e.file.size(), bpv, e.hierarchy.levels(), e.hierarchy.total_vertex_count(),
             e.patch_count);
  fmt::print(
      "parts:   header {} B, base mesh {} B, segmentation {} B, coefficients {} B, "
      "container {} B, {} layers\n",
      e.header_bytes, e.base_bytes, e.segmentation_bytes, e.coefficient_bytes, e.container_bytes,
      e.layers);
  fmt::print(
      "quality: PSNR {:.2f} dB against the SR mesh{}\n", psnr,
      in->remeshed ? " (remeshed input: see `srwave rd` for the error against the input)" : "");
  fmt::print(
      "seconds: {}base {:.3f}, segment {:.3f}, analyze {:.3f}, entropy {:.3f}, allocate "
      "{:.3f}, encode total {:.3f}\n",
      in->remeshed ? fmt::format("remesh {:.3f}, ", in->seconds_remesh) : "", e.seconds.base,
      e.seconds.segment, e.seconds.analyze, e.seconds.entropy, e.seconds.allocate, e.seconds.total);
  return kExitOk;
}

}  // namespace

void add_encode_command(CLI::App& app, CommandList& commands) {
  auto a = std::make_shared<EncodeArgs>();
  CLI::App* sub = app.add_subcommand(
      "encode",
      "Compress a mesh into a progressive .srw file (an irregular mesh is remeshed first)");
  sub->add_option("IN", a->input, "input mesh: SR (used as it is) or irregular manifold")
      ->required();
  sub->add_option("-o,--output", a->output, "output .srw file")->required();
  sub->add_option("--bpv", a->bpv, "budget in bits per input vertex")->check(CLI::PositiveNumber);
  sub->add_option("--bytes", a->bytes, "budget in bytes of the whole file")
      ->check(CLI::PositiveNumber);
  sub->add_option("--psnr", a->psnr,
                  "smallest file whose PSNR against the SR mesh reaches this many dB")
      ->check(CLI::PositiveNumber);
  sub->add_option("--border", a->border, "patch border rule: nopb, pb or pbsym")
      ->capture_default_str();
  sub->add_option("--clusters", a->clusters, "roughness clusters (K-means k)")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxClusters));
  sub->add_option("--segment-level", a->segment_level,
                  "coarse level segmented into patches [default: J - 3, at least 0]")
      ->check(CLI::Range(0, kMaxLevels - 1));
  sub->add_option("--min-patch-faces", a->min_patch_faces,
                  "smaller patches (faces of the segmented level) merge into a neighbour "
                  "[default: a sixteenth of that level's faces, at least 16]");
  sub->add_option("--quantization-bits", a->quantization_bits,
                  "quantisation floor: finest step = bbox diagonal / 2^bits")
      ->capture_default_str()
      ->check(CLI::Range(4, 24));
  sub->add_option("--base-bits", a->base_bits,
                  "Draco quantisation bits of the base mesh [default: automatic, 10 to 16 by the "
                  "rate allocation]")
      ->check(CLI::Range(4, 24));
  sub->add_option("--layers", a->layers, "quality layers [default: from the coded size]")
      ->check(CLI::Range(1, 64));
  sub->add_option("--levels", a->levels, "remeshing: subdivision levels")
      ->check(CLI::Range(1, kMaxLevels));
  sub->add_option("--base-vertices", a->base_vertices,
                  "remeshing: base complex vertices [default: the smallest of V/64, 2V/64, ... (at "
                  "least 64, at most V/4) within 1.5 % of the diagonal of every input vertex]")
      ->check(CLI::Range(4u, 1u << 24));
  sub->add_option("--remesh", a->remesh,
                  "auto: SR meshes of at least 3 levels as they are, others remeshed; always; "
                  "never (SR input only)")
      ->capture_default_str();
  sub->add_option("--sr-output", a->sr_output,
                  "also write the SR mesh that was coded (the remeshed input), vertices coarse to "
                  "fine, to reuse it");
  sub->add_flag("--no-rd-table", a->no_table, "omit the table of estimated distortions");
  sub->add_option("--threads", a->threads, "worker threads, 0 = all cores")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--json", a->json, "print the report as JSON");
  commands.push_back({sub, [a] { return run_encode(*a); }});
}

}  // namespace srwave::cli
