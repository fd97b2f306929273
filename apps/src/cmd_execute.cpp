// Scaffolding; replaced by the command's source as it lands.
#include "dexpbd/app/commands.hpp"
namespace dexpbd::app {
void register_execute(CLI::App&, CommandBody&) {}
}  // namespace dexpbd::app
