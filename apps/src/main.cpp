#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/core/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"dexpbd: programming by demonstration for dexterous manipulation"};
  app.set_version_flag("--version", DEXPBD_VERSION);
  app.require_subcommand(1);
  dexpbd::app::CommandBody body;
  dexpbd::app::register_info(app, body);
  dexpbd::app::register_check(app, body);
  dexpbd::app::register_ik(app, body);
  dexpbd::app::register_import(app, body);
  dexpbd::app::register_synth(app, body);
  dexpbd::app::register_rawlog(app, body);
  dexpbd::app::register_learn(app, body);
  dexpbd::app::register_show(app, body);
  dexpbd::app::register_relax(app, body);
  dexpbd::app::register_plan(app, body);
  dexpbd::app::register_bench(app, body);
  dexpbd::app::register_map(app, body);
  dexpbd::app::register_correspond(app, body);
  dexpbd::app::register_execute(app, body);
  dexpbd::app::register_problems(app, body);
  dexpbd::app::register_generalize(app, body);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return body ? body() : dexpbd::app::kExitBadInput;
  } catch (const dexpbd::InputError& e) {
    std::fprintf(stderr, "dexpbd: error: %s\n", e.what());
    return dexpbd::app::kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dexpbd: error: %s\n", e.what());
    return dexpbd::app::kExitFailure;
  }
}
