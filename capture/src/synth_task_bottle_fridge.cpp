// Task "bottle-fridge" (right hand carries a bottle into a fridge-door shelf): not scripted yet.
// The task name is registered so that callers get a clear message; see docs/synth_tasks.md.
#include "dexpbd/core/error.hpp"
#include "synth_tasks_kit.hpp"

namespace dexpbd::capture::synth::internal {

std::unique_ptr<TaskScript> make_bottle_fridge(int index, std::mt19937_64&, core::ObjectLibrary&) {
  throw InputError("task script 'bottle-fridge' (demonstration " + std::to_string(index) + ")",
                   "this task is not scripted yet (docs/synth_tasks.md); available now: "
                   "spoon-lift, bottle-open");
}

}  // namespace dexpbd::capture::synth::internal
