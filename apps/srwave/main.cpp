// srwave: progressive, patch-based wavelet compression of semi-regular triangle meshes.
#include <cstdio>
#include <exception>

#include "commands.h"

namespace srwave::cli {
namespace {

// Set once the command is known: it offers --repair (add_read_flags) and it was not given.
// Every non-manifold error of such a command then names the flag, whichever stage found the
// problem (the topology check before remeshing, or build_connectivity when the codec commands
// look for subdivision connectivity first and subdivide builds its hierarchy).
bool repair_hint = false;

}  // namespace

int report_error(const Error& error) {
  const bool hint = repair_hint && error.code == ErrorCode::kNonManifold &&
                    error.message.find("--repair") == std::string::npos;
  std::fprintf(
      stderr, "srwave: %s%s\n", error.message.c_str(),
      hint ? "; --repair orients the faces and splits non-manifold vertices and edges" : "");
  const bool usage =
      error.code == ErrorCode::kInvalidArgument || error.code == ErrorCode::kBudgetTooSmall;
  return usage ? kExitUsage : kExitBadData;
}

}  // namespace srwave::cli

int main(int argc, char** argv) {
  using namespace srwave::cli;
  CLI::App app{"srwave: patch-based progressive wavelet coding of semi-regular meshes"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "srwave 0.1.0");
  CommandList commands;
  add_info_command(app, commands);
  add_subdivide_command(app, commands);
  add_analyze_command(app, commands);
  add_synthesize_command(app, commands);
  add_distance_command(app, commands);
  add_msdm_command(app, commands);
  add_remesh_command(app, commands);
  add_segment_command(app, commands);
  add_experiment_command(app, commands);
  add_encode_command(app, commands);
  add_decode_command(app, commands);
  add_rd_command(app, commands);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  for (const Command& command : commands) {
    if (command.app->parsed()) {
      const CLI::Option* repair = command.app->get_option_no_throw("--repair");
      repair_hint = repair != nullptr && !repair->as<bool>();  // --repair=false counts as not given
      try {
        return command.run();
      } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "srwave: out of memory\n");
        return kExitBadData;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "srwave: internal error: %s\n", e.what());
        return kExitBadData;
      }
    }
  }
  return kExitUsage;
}
