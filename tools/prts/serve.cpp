// prts view: runs the web viewer's server (Node.js, tools/viewer/server/serve.js) on one file,
// with this prts as the projector of its lights. The server binds the loopback address unless
// told otherwise and prints the URL; see tools/viewer/README.md.
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "tools/cli_common.h"
#include "tools/prts/commands.h"

namespace prt::cli {

namespace {

struct ServeArgs {
  std::string path;
  int port = 8750;
  std::string host = "127.0.0.1";
  double throttle = 0;            // bytes per second for the .prts, 0: unthrottled
  std::vector<std::string> envs;  // NAME=SPEC, more lights to choose from
};

int Serve(const std::string& path, const ServeArgs& a) {
  const char* prog = "prts view";
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  // PRTS_VIEWER, else the viewer installed beside this prts (P/bin/prts, P/share/prtbake/viewer),
  // else the checkout this prts was built from.
  const fs::path installed =
      ec ? fs::path() : self.parent_path().parent_path() / "share" / "prtbake" / "viewer";
  const char* override_dir = std::getenv("PRTS_VIEWER");
  const fs::path viewer = override_dir                                            ? fs::path(override_dir)
                          : !installed.empty() && fs::is_directory(installed, ec) ? installed
                                                                                  : fs::path(PRTS_VIEWER_DIR);
  const fs::path script = viewer / "server" / "serve.js";
  if (!fs::is_regular_file(script, ec))
    return ReportError(prog, prt::IoError(script.string() + ": the viewer is not there (set PRTS_VIEWER)"));
  if (!fs::is_directory(viewer / "node_modules" / "three", ec))
    return ReportError(prog, prt::IoError("the viewer's npm packages are missing from " + viewer.string() +
                                          ": run npm ci --omit=dev --prefix " + viewer.string() +
                                          " (README, 'In a browser')"));
  if (!fs::is_regular_file(path, ec)) return ReportError(prog, prt::IoError(path + ": not a regular file"));
  std::vector<std::string> args = {"node",   script.string(), path, "--port", std::to_string(a.port),
                                   "--host", a.host};
  if (!self.empty()) args.insert(args.end(), {"--prts", self.string()});
  if (a.throttle > 0) args.insert(args.end(), {"--throttle", std::to_string(a.throttle)});
  for (const std::string& e : a.envs) args.insert(args.end(), {"--env", e});
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  ::execvp("node", argv.data());
  return ReportError(prog, prt::IoError(std::string("cannot run node (Node.js): ") + std::strerror(errno)));
}

}  // namespace

Command AddView(CLI::App& prts, Shared&) {
  auto a = std::make_shared<ServeArgs>();
  CLI::App* cmd = prts.add_subcommand(
      "view", "serve the web viewer and FILE on http://127.0.0.1:PORT/ (relight it in a browser)");
  cmd->add_option("file", a->path, ".prts file")->required();
  cmd->add_option("--port", a->port, "port (0: any free one)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  cmd->add_option("--host", a->host, "address to bind (the default serves this machine only)")
      ->capture_default_str();
  cmd->add_option("--env", a->envs, "NAME=SPEC: one more light to choose from (sky | constant:V | MAP.exr)");
  cmd->add_option("--throttle", a->throttle, "send the file at this many bytes/s, chunked (0: at once)")
      ->check(CLI::NonNegativeNumber);
  return {cmd, [=] { return Serve(a->path, *a); }};
}

}  // namespace prt::cli
