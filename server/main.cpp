// The `subflow` executable: `subflow run` (offline jobs, API.md "Offline use") and
// `subflow serve` (the HTTP service, API.md).

#include <iostream>
#include <string_view>
#include <vector>

#include "server/run_command.h"
#include "server/serve_command.h"

#ifndef SUBFLOW_VERSION
#define SUBFLOW_VERSION "0.0.0"
#endif

namespace {

constexpr std::string_view kHelp =
    "Subflow " SUBFLOW_VERSION ": hybrid subdivision surface design with geometric PDEs\n"
    "usage:\n"
    "  subflow run JOB.json [-o OUT.(glb|gltf|obj)] [--level N] [--surface limit|control]\n"
    "  subflow serve [--host H] [--port N] [--workers N] ... (subflow serve --help)\n"
    "  subflow --version | --help\n"
    "Job format: proto-schemas/job.schema.json; examples in examples/.\n";

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string_view> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kHelp;
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "--version") {
    std::cout << "subflow " SUBFLOW_VERSION "\n";
    return 0;
  }
  if (args[0] == "run") return subflow::run_command(std::span(args).subspan(1), std::cout, std::cerr);
  if (args[0] == "serve") return subflow::serve_command(std::span(args).subspan(1), std::cout, std::cerr);
  std::cerr << "subflow: unknown command '" << args[0] << "'\n" << kHelp;
  return 2;
}
