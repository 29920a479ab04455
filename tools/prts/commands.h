// The prts subcommands, one file each: a file registers its subcommand and its flags on the prts
// app and says how to run it; main.cpp parses the command line and runs the one chosen. A run
// returns the process's exit code (0, or the failing Status's: 2 for bad input, 1 for a bug).
#pragma once

#include "tools/cli_common.h"

namespace prt::cli {

using Command = Subcommand;

// What the subcommands share: --threads (0: all cores), which main applies before a run.
struct Shared {
  unsigned threads = 0;
};

Command AddInfo(CLI::App& prts, Shared& shared);
Command AddVerify(CLI::App& prts, Shared& shared);
Command AddExtract(CLI::App& prts, Shared& shared);
Command AddExport(CLI::App& prts, Shared& shared);
Command AddRender(CLI::App& prts, Shared& shared);
Command AddCompare(CLI::App& prts, Shared& shared);
Command AddLight(CLI::App& prts, Shared& shared);
Command AddView(CLI::App& prts, Shared& shared);

}  // namespace prt::cli
