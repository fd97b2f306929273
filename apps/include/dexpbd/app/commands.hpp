// The dexpbd command line: each subcommand registers itself on the CLI11 app and returns its
// exit code through the runner. main() only parses arguments and dispatches.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "dexpbd/core/json_io.hpp"

namespace dexpbd::app {

/// A registered subcommand's body; returns the process exit code.
using CommandBody = std::function<int()>;

/// Parses a whole dexpbd command line (args[0] is the program name), runs the subcommand and
/// returns its exit code; input errors are printed and give kExitBadInput. main() and the
/// stages of `dexpbd run` go through it.
int run_command_line(const std::vector<std::string>& args);

/// Adds a subcommand; its callback stores the body to run after parsing.
CLI::App* add_command(CLI::App& app, const std::string& name, const std::string& description,
                      CommandBody& slot, CommandBody body);

void register_info(CLI::App& app, CommandBody& slot);
void register_check(CLI::App& app, CommandBody& slot);
void register_ik(CLI::App& app, CommandBody& slot);
void register_import(CLI::App& app, CommandBody& slot);
void register_synth(CLI::App& app, CommandBody& slot);
void register_rawlog(CLI::App& app, CommandBody& slot);
void register_learn(CLI::App& app, CommandBody& slot);
void register_show(CLI::App& app, CommandBody& slot);
void register_relax(CLI::App& app, CommandBody& slot);
void register_plan(CLI::App& app, CommandBody& slot);
void register_bench(CLI::App& app, CommandBody& slot);
// Later stages (cmd_map.cpp, cmd_execute.cpp, cmd_generalize.cpp).
void register_map(CLI::App& app, CommandBody& slot);
void register_correspond(CLI::App& app, CommandBody& slot);
void register_execute(CLI::App& app, CommandBody& slot);
void register_problems(CLI::App& app, CommandBody& slot);
void register_generalize(CLI::App& app, CommandBody& slot);
// The whole pipeline (cmd_run.cpp) and its HTML report (cmd_report.cpp).
void register_run(CLI::App& app, CommandBody& slot);
void register_report(CLI::App& app, CommandBody& slot);
/// `dexpbd bench correspond` (cmd_map.cpp), added under the `bench` subcommand.
void register_bench_correspond(CLI::App& bench, CommandBody& slot);

/// Writes a `--report` JSON file atomically (no-op for an empty path). Every report carries
/// {"command", "version", "status"} plus the command's fields.
void write_report(const std::filesystem::path& path, const std::string& command, core::Json report);

/// Exit codes: 0 success, 1 expected failure (e.g. collision found with --fail-on-collision,
/// IK not converged), 2 bad input.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

}  // namespace dexpbd::app
