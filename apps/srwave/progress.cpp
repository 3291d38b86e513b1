// Terminal progress bar (progress.h).
#include "progress.h"

#include <unistd.h>

#include <cstdio>
#include <string>

namespace srwave::cli {

ProgressCallback terminal_progress(const char* prefix) {
  if (!isatty(STDERR_FILENO)) return {};
  return [prefix](const char* stage, double f) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(f * kWidth + 0.5);
    std::fprintf(stderr, "\r[%-*s] %3d%% %s%-14s", kWidth, std::string(filled, '#').c_str(),
                 static_cast<int>(100 * f + 0.5), prefix, stage);
    std::fflush(stderr);
  };
}

void clear_progress() {
  if (isatty(STDERR_FILENO)) std::fprintf(stderr, "\r%*s\r", 70, "");
}

}  // namespace srwave::cli
