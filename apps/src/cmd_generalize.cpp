// Scaffolding; replaced by the command's source as it lands.
#include "dexpbd/app/commands.hpp"
