#include <string>
#include <vector>

#include "dexpbd/app/commands.hpp"

int main(int argc, char** argv) {
  return dexpbd::app::run_command_line(std::vector<std::string>(argv, argv + argc));
}
