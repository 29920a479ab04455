// Helpers every command-line tool shares: the progress bar and error reporting.
#pragma once

#include <string>

#include "prts/status.h"
#include "pipeline/progress.h"

namespace prt {

// A progress bar on stderr, drawn only when stderr is a terminal and `enabled`. Safe to call from
// worker threads; redraws at most every 1%.
ProgressFn MakeProgressBar(bool enabled);
// Ends the bar's line if one was drawn.
void FinishProgress();

// Prints "prog: message" to stderr and returns the status's exit code.
int ReportError(const std::string& program, const Status& status);

}  // namespace prt
