// Helpers every command-line tool shares: the progress bar and error reporting.
#pragma once

#include <string>

#include "pipeline/progress.h"
#include "prts/status.h"

namespace prt {

// Progress on stderr when `enabled`, with an ETA: a bar redrawn every 1% on a terminal, a line
// every 10% otherwise (logs of batch bakes). Safe to call from worker threads.
ProgressFn MakeProgressBar(bool enabled);
// Ends the bar's line if one was drawn.
void FinishProgress();

// Prints "prog: message" to stderr and returns the status's exit code.
int ReportError(const std::string& program, const Status& status);

}  // namespace prt
