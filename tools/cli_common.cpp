#include "tools/cli_common.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <memory>
#include <mutex>

namespace prt {
namespace {
std::atomic<bool> g_drawn{false};
std::mutex g_mutex;
}  // namespace

ProgressFn MakeProgressBar(bool enabled) {
  if (!enabled || !isatty(STDERR_FILENO)) return {};
  auto last = std::make_shared<std::atomic<int>>(-1);
  return [last](std::string_view stage, size_t done, size_t total) {
    const int percent = total ? int(100 * done / total) : 100;
    if (percent == last->exchange(percent)) return;
    std::unique_lock lock(g_mutex, std::try_to_lock);
    if (!lock) return;
    const int width = 40, filled = width * percent / 100;
    std::fprintf(stderr, "\r%-10.*s [%.*s%*s] %3d%%", int(stage.size()), stage.data(), filled,
                 "########################################", width - filled, "", percent);
    g_drawn = true;
  };
}

void FinishProgress() {
  if (g_drawn.exchange(false)) std::fprintf(stderr, "\n");
}

int ReportError(const std::string& program, const Status& status) {
  FinishProgress();
  std::fprintf(stderr, "%s: error: %s\n", program.c_str(), status.message().c_str());
  return status.exit_code();
}

}  // namespace prt
