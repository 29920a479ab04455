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

int Serve(const std::string& path, const ServeArgs& a) {
  const char* prog = "prts view";
  namespace fs = std::filesystem;
  const char* override_dir = std::getenv("PRTS_VIEWER");
  const fs::path viewer = override_dir ? fs::path(override_dir) : fs::path(PRTS_VIEWER_DIR);
  const fs::path script = viewer / "server" / "serve.js";
  std::error_code ec;
  if (!fs::is_regular_file(script, ec))
    return ReportError(prog, prt::IoError(script.string() + ": the viewer is not there (set PRTS_VIEWER)"));
  if (!fs::is_directory(viewer / "node_modules" / "three", ec))
    return ReportError(
        prog, prt::IoError("the viewer's npm packages are missing: run npm ci --prefix " + viewer.string()));
  if (!fs::is_regular_file(path, ec)) return ReportError(prog, prt::IoError(path + ": not a regular file"));
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  std::vector<std::string> args = {"node",   script.string(), path, "--port", std::to_string(a.port),
                                   "--host", a.host};
  if (!ec) args.insert(args.end(), {"--prts", self.string()});
  if (a.throttle > 0) args.insert(args.end(), {"--throttle", std::to_string(a.throttle)});
  for (const std::string& e : a.envs) args.insert(args.end(), {"--env", e});
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  ::execvp("node", argv.data());
  return ReportError(prog, prt::IoError(std::string("cannot run node (Node.js): ") + std::strerror(errno)));
}

}  // namespace prt::cli
