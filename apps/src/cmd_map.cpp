// Scaffolding; replaced by the command's source as it lands.
#include "dexpbd/app/commands.hpp"
namespace dexpbd::app {
void register_map(CLI::App&, CommandBody&) {}
void register_correspond(CLI::App&, CommandBody&) {}
void register_bench_correspond(CLI::App&, CommandBody&) {}
}  // namespace dexpbd::app
