// srwave decode IN.srw -o OUT.ply [--bytes N | --bpv B] [--patches SPEC] [--undecoded ...]
#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "codec_cli.h"
#include "commands.h"
#include "srwave/file_util.h"
#include "srwave/mesh_codec.h"
#include "srwave/mesh_io.h"

namespace srwave::cli {
namespace {

struct DecodeArgs {
  std::string input, output, patches, undecoded = "butterfly";
  uint64_t bytes = 0;
  double bpv = 0;
  int threads = 0;
  bool json = false;
};

int run_decode(const DecodeArgs& a) {
  if (a.bytes && a.bpv > 0)
    return report_error(make_error(ErrorCode::kInvalidArgument, "give --bytes or --bpv, not both"));
  DecodeOptions o;
  o.threads = a.threads;
  if (a.undecoded == "none")
    o.undecoded = UndecodedPrediction::kMidpoint;
  else if (a.undecoded != "butterfly")
    return report_error(
        make_error(ErrorCode::kInvalidArgument,
                   "--undecoded: expected 'none' or 'butterfly', got '" + a.undecoded + "'"));
  if (!a.patches.empty())
    if (auto s = parse_patch_budgets(a.patches, o); !s) return report_error(s.error());
  auto file = read_file_bytes(a.input);
  if (!file) return report_error(file.error());
  const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(file->data()),
                                       file->size());
  if (a.bytes) o.max_bytes = a.bytes;
  if (a.bpv > 0) {
    // Bits per vertex of the original mesh, whose vertex count the header records.
    auto summary = summarize_mesh_file(bytes, a.input);
    if (!summary) return report_error(summary.error());
    o.max_bytes =
        static_cast<uint64_t>(std::floor(a.bpv * double(summary->reference_vertex_count) / 8));
  }
  auto decoded = decode_mesh(bytes, o, a.input);
  if (!decoded) return report_error(decoded.error());
  const TriMesh mesh = decoded->mesh();
  if (Status s = write_mesh(a.output, mesh); !s) return report_error(s.error());
  const DecodedMesh& d = *decoded;
  if (a.json) {
    nlohmann::json streams = nlohmann::json::array();
    for (const StreamSummary& s : d.streams) streams.push_back(stream_json(s));
    nlohmann::json j = {{"input", a.input},
                        {"output", a.output},
                        {"bytes_used", d.bytes_used},
                        {"file_bytes", file->size()},
                        {"truncated", d.truncated},
                        {"levels", d.hierarchy.levels()},
                        {"vertices", mesh.vertex_count()},
                        {"faces", mesh.face_count()},
                        {"border_rule", border_rule_name(d.border)},
                        {"patches", d.patch_cluster.size()},
                        {"streams", streams},
                        {"seconds",
                         {{"parse", d.seconds.parse},
                          {"entropy", d.seconds.entropy},
                          {"synthesis", d.seconds.synthesis},
                          {"total", d.seconds.total}}}};
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print("{}: {} vertices, {} faces, {} levels, from {} of {} bytes{}\n", a.output,
             mesh.vertex_count(), mesh.face_count(), d.hierarchy.levels(), d.bytes_used,
             file->size(), d.truncated ? " (a prefix)" : "");
  fmt::print("seconds: parse {:.3f}, entropy {:.3f}, synthesis {:.3f}, total {:.3f}\n",
             d.seconds.parse, d.seconds.entropy, d.seconds.synthesis, d.seconds.total);
  return kExitOk;
}

}  // namespace

void add_decode_command(CLI::App& app, CommandList& commands) {
  auto a = std::make_shared<DecodeArgs>();
  CLI::App* sub = app.add_subcommand(
      "decode", "Decode a .srw file, or a prefix of it, or each patch at its own budget");
  sub->add_option("IN", a->input, ".srw file")->required();
  sub->add_option("-o,--output", a->output, "output SR mesh (.ply, .obj, .off, .stl)")->required();
  sub->add_option("--bytes", a->bytes, "decode only the first N bytes (a partial download)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--bpv", a->bpv, "decode only the first B bits per original vertex")
      ->check(CLI::PositiveNumber);
  sub->add_option("--patches", a->patches,
                  "per-patch byte budgets, e.g. '0:all,3:500,*:0' (* = every other patch)");
  sub->add_option("--undecoded", a->undecoded,
                  "prediction of patches without data: butterfly, or none (midpoints)")
      ->capture_default_str();
  sub->add_option("--threads", a->threads, "worker threads, 0 = all cores")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--json", a->json, "print the report as JSON");
  commands.push_back({sub, [a] { return run_decode(*a); }});
}

}  // namespace srwave::cli
