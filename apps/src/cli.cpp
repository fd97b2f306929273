// The dexpbd command line as a function: main() and `dexpbd run` (its stages) parse and run
// command lines through it.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::app {

int run_command_line(const std::vector<std::string>& args) {
  CLI::App app{"dexpbd: programming by demonstration for dexterous manipulation"};
  app.set_version_flag("--version", DEXPBD_VERSION);
  app.require_subcommand(1);
  CommandBody body;
  register_info(app, body);
  register_check(app, body);
  register_ik(app, body);
  register_import(app, body);
  register_synth(app, body);
  register_rawlog(app, body);
  register_learn(app, body);
  register_show(app, body);
  register_relax(app, body);
  register_plan(app, body);
  register_bench(app, body);
  register_map(app, body);
  register_correspond(app, body);
  register_execute(app, body);
  register_problems(app, body);
  register_generalize(app, body);
  register_run(app, body);
  register_report(app, body);
  std::vector<const char*> argv;
  argv.reserve(args.size());
  for (const std::string& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return body ? body() : kExitBadInput;
  } catch (const InputError& e) {
    std::fprintf(stderr, "dexpbd: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dexpbd: error: %s\n", e.what());
    return kExitFailure;
  }
}

}  // namespace dexpbd::app
