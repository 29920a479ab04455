// Helpers every command-line tool shares: the progress bar and error reporting.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pipeline/core/environment.h"
#include "pipeline/core/progress.h"
#include "pipeline/core/scene.h"
#include "prts/status.h"

namespace prt {

// The work a run's stages are expected to take, by the label each reports its progress under, in
// one unit for all (points traced): with it, the bar also shows the whole run's share and the time
// left across the stages still to come.
using ProgressPlan = std::map<std::string, double, std::less<>>;

// Progress on stderr when `enabled`, with an ETA: a bar redrawn every 1% on a terminal, a line
// every 10% otherwise (logs of batch bakes). Safe to call from worker threads.
ProgressFn MakeProgressBar(bool enabled, ProgressPlan plan = {});
// Ends the bar's line if one was drawn.
void FinishProgress();

// printf into a string (a table row, a message line).
template <class... Args>
std::string Format(const char* fmt, Args... args) {
  char buf[2048];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

// A lower layer's error about a value (which names the quantity), said as the flag that gave it:
// "FLAG: message". Ok stays ok.
Status WithFlag(const std::string& flag, const Status& status);

// Fails, naming both, when an output would overwrite an input (the same file, however it is
// spelled: links and relative paths included) or two outputs are the same file. Empty names and
// names of inputs that are not files (builtin:..., sky) are skipped. Call before writing anything.
Status CheckOutputsAreNotInputs(const std::vector<std::pair<std::string, std::string>>& inputs,
                                const std::vector<std::pair<std::string, std::string>>& outputs);

// --env-centre, for every tool that takes --env.
inline constexpr const char* kEnvCentreHelp =
    "where an EXR map's image centre looks: +x (Blender, three.js) or -z (prtbake before 2026-12)";

// The environment of the flags --env and --env-centre, failing with the flag's name.
Result<Environment> LoadEnvironmentFlags(const std::string& env, const std::string& env_centre);

// A CLI11 check that the number is finite (CLI11's own range checks let NaN through).
CLI::Validator FiniteNumber();
// Finite and > 0, resp. >= 0, saying so (CLI11's own print DBL_MAX's 309 digits).
CLI::Validator PositiveNumber();
CLI::Validator NonNegativeNumber();
// A count given plainly or with a k (thousand) or M (million) suffix: 5000, 5k, 2.5M. Transforms
// the text to the whole number; fails saying so otherwise (CLI11 alone said "not in range").
CLI::Validator Count();
// One of `choices`, checked when the command line is parsed whether or not the option it belongs
// to is used; a near miss is suggested ("did you mean sampled?").
CLI::Validator OneOf(std::vector<std::string> choices);
// The one of `candidates` closest to `word` by edit distance, when close enough to be a slip (at
// most a third of its letters, and at most 3), else empty.
std::string Nearest(const std::string& word, const std::vector<std::string>& candidates);

// A picture's file name: .png or .exr (any case), since those are the formats written.
CLI::Validator ImageFile();

// Fails naming `flag` and `text` unless `text` is min_count to max_count finite numbers separated
// by commas, which go to `out`.
Status ParseNumbers(const std::string& flag, const std::string& text, std::vector<double>& out,
                    size_t min_count, size_t max_count);
// YAW[,PITCH] in degrees (pitch 0 when absent), as --light-rotate and --rotate take them.
struct YawPitch {
  double yaw = 0, pitch = 0;
};
Result<YawPitch> ParseYawPitch(const std::string& flag, const std::string& text);

// "auto" (empty: the caller's automatic camera) or EYE,TARGET,UP[,FOV]: 9 or 10 numbers making a
// camera CheckCamera accepts.
Result<std::optional<Camera>> ParseCamera(const std::string& text);

// A subcommand a tool registered (its flags on `app`) and what runs it; chosen when `*app` is true
// after parsing.
struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;
};
// The one the command line chose, or null.
const Subcommand* Chosen(const std::vector<Subcommand>& commands);

// Parses the command line into `app`'s options. Returns the exit code to end with when parsing
// ends the run: 0 after --help (printed), 2 after a usage error (said, when `speak`); nothing when
// the tool goes on.
std::optional<int> ParseOrExit(CLI::App& app, int argc, char** argv, bool speak = true);

// Prints "prog: message" to stderr and returns the status's exit code.
int ReportError(const std::string& program, const Status& status);

// Runs a tool's body and turns an exception that escapes it into a message and an exit code
// instead of std::terminate: std::bad_alloc (memory ran out: exit 2, like --max-memory's refusal)
// or any other std::exception (a bug: exit 1). The stack unwinds first, so temporary output files
// are removed and no partial file is left.
// `out_of_memory_hint` is appended to the out-of-memory message.
int RunReportingExceptions(const std::string& program, const std::function<int()>& body,
                           const std::string& out_of_memory_hint = "");

// body(), with an exception that escapes it turned into its Status the way RunReportingExceptions
// reports it (out of memory, or an unexpected failure): one input of a batch that meets one fails
// alone.
Status StatusOfExceptions(const std::function<Status()>& body, const std::string& out_of_memory_hint = "");

}  // namespace prt
