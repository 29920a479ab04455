// prts: inspects, validates, converts and renders .prts files; each subcommand registers its
// flags and runs from its own file beside this one (commands.h).
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <CLI/CLI.hpp>
#include <vector>

#include "tools/cli_common.h"
#include "tools/prts/commands.h"

using namespace prt::cli;

int main(int argc, char** argv) {
  CLI::App app{"prts: inspect, verify and convert .prts baked-transfer files"};
  app.require_subcommand(1);
  Shared shared;
  const std::vector<Command> commands = {
      AddInfo(app, shared),   AddVerify(app, shared),  AddExtract(app, shared), AddExport(app, shared),
      AddRender(app, shared), AddCompare(app, shared), AddLight(app, shared),   AddView(app, shared)};
  if (const std::optional<int> ended = prt::ParseOrExit(app, argc, argv)) return *ended;
  tbb::global_control limit(
      tbb::global_control::max_allowed_parallelism,
      shared.threads ? size_t(shared.threads) : size_t(tbb::info::default_concurrency()));
  const Command* chosen = prt::Chosen(commands);
  return chosen ? prt::RunReportingExceptions("prts", chosen->run) : 2;  // CLI11 requires one subcommand
}
