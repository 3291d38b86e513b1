// A one-line progress bar on stderr for long stages, when stderr is a terminal.
#pragma once

#include <functional>

namespace srwave::cli {

using ProgressCallback = std::function<void(const char* stage, double fraction)>;

// A bar "[#####     ]  50% <prefix><stage>" redrawn in place; empty when stderr is not a
// terminal (logs and pipes stay clean).
ProgressCallback terminal_progress(const char* prefix = "");

// Erases the bar (does nothing when stderr is not a terminal).
void clear_progress();

}  // namespace srwave::cli
