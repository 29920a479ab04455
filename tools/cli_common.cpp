#include "tools/cli_common.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <new>
#include <string>

#include "io/image_io.h"
#include "pipeline/core/stopwatch.h"

namespace prt {
namespace {
std::atomic<bool> g_drawn{false};
std::mutex g_mutex;
}  // namespace

ProgressFn MakeProgressBar(bool enabled, ProgressPlan plan) {
  if (!enabled) return {};
  // On a terminal: a bar redrawn every 1%; in a log: a line every 10%. Both with an ETA from the
  // stage's rate so far and, with a plan, the run's share and time left from its rate so far.
  const bool terminal = isatty(STDERR_FILENO);
  struct State {
    std::atomic<int> last{-1};
    std::string stage;
    Stopwatch clock, run;
    ProgressPlan plan;
    double planned = 0, finished = 0;  // all the plan's work; that of the stages gone by
  };
  auto state = std::make_shared<State>();
  for (const auto& [label, work] : plan) state->planned += work;
  state->plan = std::move(plan);
  return [state, terminal](std::string_view stage, size_t done, size_t total) {
    const int percent = total ? int(100 * done / total) : 100;
    const int step = terminal ? percent : percent / 10 * 10;
    std::unique_lock lock(g_mutex, std::try_to_lock);
    if (!lock) return;
    if (state->stage != stage) {
      if (const auto it = state->plan.find(state->stage); it != state->plan.end())
        state->finished += it->second;
      state->stage = std::string(stage);
      state->clock.Restart();
      state->last = -1;
    }
    if (step == state->last.exchange(step)) return;
    const double elapsed = state->clock.Seconds();
    char eta[32] = "", overall[48] = "";
    if (done > 0 && done < total)
      std::snprintf(eta, sizeof eta, "  ETA %.0f s", elapsed * double(total - done) / double(done));
    if (const auto it = state->plan.find(stage); it != state->plan.end() && state->planned > 0) {
      const double share =
          std::min(1.0, (state->finished + it->second * (total ? double(done) / double(total) : 1.0)) /
                            state->planned);
      const double so_far = state->run.Seconds();
      if (share > 0.01 && share < 1)
        std::snprintf(overall, sizeof overall, "  | all %.0f%%, %.0f s left", 100 * share,
                      so_far * (1 - share) / share);
    }
    if (terminal) {
      const int width = 30, filled = width * percent / 100;
      std::fprintf(stderr, "\r%-16.*s [%.*s%*s] %3d%%%-12s%-28s", int(stage.size()), stage.data(), filled,
                   "##############################", width - filled, "", percent, eta, overall);
      g_drawn = true;
    } else {
      std::fprintf(stderr, "%.*s: %d%% (%zu of %zu)%s%s\n", int(stage.size()), stage.data(), step, done,
                   total, eta, overall);
    }
  };
}

void FinishProgress() {
  if (g_drawn.exchange(false)) std::fprintf(stderr, "\n");
}

Status CheckOutputsAreNotInputs(const std::vector<std::pair<std::string, std::string>>& inputs,
                                const std::vector<std::pair<std::string, std::string>>& outputs) {
  namespace fs = std::filesystem;
  // Two names are one file when both exist and are equivalent, or when they resolve to the same
  // absolute path (an output that does not exist yet).
  const auto same = [](const std::string& a, const std::string& b) {
    std::error_code e1, e2;
    if (fs::exists(a, e1) && fs::exists(b, e2)) return fs::equivalent(a, b, e1) && !e1;
    return fs::weakly_canonical(a, e1) == fs::weakly_canonical(b, e2) && !e1 && !e2;
  };
  for (size_t i = 0; i < outputs.size(); ++i) {
    const auto& [flag, path] = outputs[i];
    if (path.empty() || path == "-") continue;
    for (const auto& [input_flag, input] : inputs) {
      std::error_code ec;
      if (input.empty() || !fs::is_regular_file(input, ec)) continue;
      if (same(path, input))
        return InvalidInput(flag + " " + path + ": is the input " + input_flag + " " + input +
                            "; writing it would destroy the input");
    }
    for (size_t j = 0; j < i; ++j)
      if (!outputs[j].second.empty() && same(path, outputs[j].second))
        return InvalidInput(flag + " " + path + ": is also the output of " + outputs[j].first);
  }
  return Status::Ok();
}

Status ParseNumbers(const std::string& flag, const std::string& text, std::vector<double>& out,
                    size_t min_count, size_t max_count) {
  out.clear();
  size_t at = 0;
  while (at <= text.size()) {
    const size_t comma = std::min(text.find(',', at), text.size());
    const std::string part = text.substr(at, comma - at);
    char* end = nullptr;
    const double v = std::strtod(part.c_str(), &end);
    if (part.empty() || *end != '\0' || !std::isfinite(v))
      return InvalidInput(flag + " " + text + ": expected numbers separated by commas");
    out.push_back(v);
    at = comma + 1;
  }
  if (out.size() < min_count || out.size() > max_count)
    return InvalidInput(flag + " " + text + ": expected " + std::to_string(min_count) +
                        (max_count > min_count ? " to " + std::to_string(max_count) : std::string()) +
                        " numbers");
  return Status::Ok();
}

Result<YawPitch> ParseYawPitch(const std::string& flag, const std::string& text) {
  std::vector<double> n;
  PRT_RETURN_IF_ERROR(ParseNumbers(flag, text, n, 1, 2));
  return YawPitch{n[0], n.size() > 1 ? n[1] : 0.0};
}

Result<std::optional<Camera>> ParseCamera(const std::string& text) {
  if (text == "auto") return std::optional<Camera>();
  std::vector<double> n;
  PRT_RETURN_IF_ERROR(ParseNumbers("--camera", text, n, 9, 10));
  Camera c;
  for (int i = 0; i < 3; ++i)
    c.eye[i] = float(n[i]), c.target[i] = float(n[3 + i]), c.up[i] = float(n[6 + i]);
  if (n.size() == 10) c.fov_degrees = float(n[9]);
  PRT_RETURN_IF_ERROR(WithFlag("--camera " + text, CheckCamera(c)));
  return std::optional<Camera>(c);
}

namespace {

// A check that the whole text is one finite number for which `accept` holds; else "expected
// `expected`, got TEXT".
CLI::Validator NumberCheck(bool (*accept)(double), const std::string& expected, const std::string& name) {
  return CLI::Validator(
      [accept, expected](std::string& text) {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        return std::isfinite(v) && end && *end == '\0' && accept(v)
                   ? std::string()
                   : "expected " + expected + ", got " + text;
      },
      name);
}

}  // namespace

CLI::Validator PositiveNumber() {
  return NumberCheck([](double v) { return v > 0; }, "a finite number greater than 0", "POSITIVE");
}

CLI::Validator NonNegativeNumber() {
  return NumberCheck([](double v) { return v >= 0; }, "a finite number of at least 0", "NONNEGATIVE");
}

CLI::Validator ImageFile() {
  return CLI::Validator(
      [](std::string& text) {
        std::string ext = std::filesystem::path(text).extension().string();
        for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
        return ext == ".png" || ext == ".exr" ? std::string()
                                              : text +
                                                    ": pictures are written as .png (tone-mapped sRGB) or "
                                                    ".exr (linear); name the file so";
      },
      "PNG|EXR");
}

CLI::Validator FiniteNumber() {
  return NumberCheck([](double) { return true; }, "a finite number", "FINITE");
}

Result<Environment> LoadEnvironmentFlags(const std::string& env, const std::string& env_centre) {
  Result<LatLongCentre> centre = ParseLatLongCentre(env_centre);
  if (!centre.ok()) return WithFlag("--env-centre", centre.status());
  Result<Environment> loaded = LoadEnvironment(env, centre.value());
  if (!loaded.ok()) return WithFlag("--env", loaded.status());
  return loaded;
}

Status WithFlag(const std::string& flag, const Status& status) {
  return status.ok() ? status : Status(status.code(), flag + ": " + status.message());
}

int ReportError(const std::string& program, const Status& status) {
  FinishProgress();
  std::fprintf(stderr, "%s: error: %s\n", program.c_str(), status.message().c_str());
  return status.exit_code();
}

Status StatusOfExceptions(const std::function<Status()>& body, const std::string& out_of_memory_hint) {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::kOutOfMemory, "out of memory" + out_of_memory_hint);
  } catch (const std::exception& e) {
    return Internal(std::string("unexpected failure: ") + e.what());
  }
}

int RunReportingExceptions(const std::string& program, const std::function<int()>& body,
                           const std::string& out_of_memory_hint) {
  int code = 0;
  const Status s = StatusOfExceptions(
      [&] {
        code = body();
        return Status::Ok();
      },
      out_of_memory_hint);
  return s.ok() ? code : ReportError(program, s);
}

const Subcommand* Chosen(const std::vector<Subcommand>& commands) {
  for (const Subcommand& c : commands)
    if (*c.app) return &c;
  return nullptr;
}

std::string Nearest(const std::string& word, const std::vector<std::string>& candidates) {
  const auto distance = [](const std::string& a, const std::string& b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
      size_t diagonal = row[0];
      row[0] = i;
      for (size_t j = 1; j <= b.size(); ++j) {
        const size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
        diagonal = up;
      }
    }
    return row[b.size()];
  };
  std::string best;
  size_t best_distance = std::min<size_t>(3, std::max<size_t>(1, word.size() / 3)) + 1;
  for (const std::string& c : candidates)
    if (const size_t d = distance(word, c); d < best_distance) best = c, best_distance = d;
  return best;
}

CLI::Validator Count() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double scale = 1;
        std::string digits = text;
        if (!digits.empty() && (digits.back() == 'k' || digits.back() == 'K')) scale = 1e3, digits.pop_back();
        if (!digits.empty() && digits.back() == 'M') scale = 1e6, digits.pop_back();
        char* end = nullptr;
        const double value = digits.empty() ? NAN : std::strtod(digits.c_str(), &end) * scale;
        if (digits.empty() || *end || !(value >= 0) || value > 1e18 || value != std::floor(value))
          return "expected a whole number such as 5000, 5k or 2.5M, got " + text;
        text = std::to_string(uint64_t(value));
        return {};
      },
      "COUNT");
}

CLI::Validator OneOf(std::vector<std::string> choices) {
  std::string joined;
  for (const std::string& c : choices) joined += (joined.empty() ? "" : " | ") + c;
  return CLI::Validator(
      [choices, joined](std::string& text) -> std::string {
        if (std::find(choices.begin(), choices.end(), text) != choices.end()) return {};
        const std::string near = Nearest(text, choices);
        return "'" + text + "' is not one of " + joined +
               (near.empty() ? "" : "; did you mean " + near + "?");
      },
      "");
}

std::optional<int> ParseOrExit(CLI::App& app, int argc, char** argv, bool speak) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ExtrasError& e) {
    if (!speak) return 2;
    // An option nobody registered: the nearest one that is, among the chosen subcommand's and the app's.
    std::vector<std::string> names;
    const CLI::App* chosen = &app;
    for (const CLI::App* sub : app.get_subcommands()) chosen = sub;
    for (const CLI::App* a : std::initializer_list<const CLI::App*>{&app, chosen})
      for (const CLI::Option* o : a->get_options())
        for (const std::string& n : o->get_lnames()) names.push_back("--" + n);
    std::string suggestion;
    for (int i = 1; i < argc && suggestion.empty(); ++i) {
      const std::string arg = argv[i];
      if (arg.rfind("--", 0) != 0) continue;
      const std::string flag = arg.substr(0, arg.find('='));
      if (std::find(names.begin(), names.end(), flag) != names.end()) continue;
      if (const std::string near = Nearest(flag, names); !near.empty())
        suggestion = flag + ": did you mean " + near + "?";
    }
    const int code = app.exit(e);
    if (!suggestion.empty()) std::fprintf(stderr, "%s\n", suggestion.c_str());
    return code == 0 ? 0 : 2;
  } catch (const CLI::ParseError& e) {
    if (!speak) return e.get_exit_code() == 0 ? 0 : 2;
    return app.exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

}  // namespace prt
