#include "dexpbd/core/error.hpp"
#include "synth_tasks_kit.hpp"
namespace dexpbd::capture::synth::internal {
std::unique_ptr<TaskScript> make_bottle_fridge(int, std::mt19937_64&, core::ObjectLibrary&) {
  throw InputError("task", "in progress");
}
}
