// Shared helpers for the test executables.
#pragma once

#include <string>
#include <vector>

#include "shapes.h"
#include "srwave/mesh.h"

namespace srwave::testing {

// Path of a CGAL sample mesh, e.g. sample_mesh("bunny00.off").
std::string sample_mesh(const std::string& name);

// A fresh empty folder under the system temp dir, removed at process exit.
std::string temp_dir();

struct CliResult {
  int exit_code = -1;
  std::string out, err;
};
// Runs the srwave binary with arguments (no shell quoting needed: each is passed as is).
CliResult run_cli(const std::vector<std::string>& args);

// Expects a failure on bad data: exit status 1 and one line on stderr naming `file` and
// containing `words`.
void expect_bad_data(const CliResult& r, const std::string& file, const std::string& words);

}  // namespace srwave::testing
