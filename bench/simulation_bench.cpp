// Simulation speed (issue 6): the 46-dof bimanual robot and the three objects of
// datasets/scenes/table_three_objects.json at a 1 kHz physics step on one core. Reported as
// counters: sim_s_per_wall_s (simulated seconds per wall-clock second; target > 10) and the
// contact points per step. Two loads: holding the scene's configuration (objects resting on the
// table), and every dof tracking a sinusoid (motors and gravity compensation busy).
#include <benchmark/benchmark.h>

#include <cmath>

#include "dexpbd/core/object.hpp"
#include "dexpbd/core/scene.hpp"
#include "dexpbd/simulation/world.hpp"

namespace {

using dexpbd::simulation::World;

std::unique_ptr<World> make_world(int iterations) {
  const std::filesystem::path datasets = DEXPBD_DATASETS_DIR;
  const dexpbd::core::Scene scene =
      dexpbd::core::load_scene(datasets / "scenes" / "table_three_objects.json");
  dexpbd::core::ObjectLibrary library(datasets / "objects");
  dexpbd::simulation::WorldOptions o;
  o.solver_iterations = iterations;
  return std::make_unique<World>(dexpbd::simulation::describe_scene(scene, library), o);
}

void run(benchmark::State& state, bool moving) {
  auto world = make_world(static_cast<int>(state.range(0)));
  const int steps = 1000;  // one simulated second per iteration
  const Eigen::VectorXd q0 = world->q();
  const int n = world->num_dofs();
  long contacts = 0, total_steps = 0;
  for (auto _ : state) {
    for (int k = 0; k < steps; ++k) {
      if (moving) {
        const double t = world->time();
        Eigen::VectorXd q = q0, qd = Eigen::VectorXd::Zero(n);
        for (int d = 0; d < n; ++d) {
          q[d] += 0.1 * std::sin(2.0 * t + d);
          qd[d] = 0.2 * std::cos(2.0 * t + d);
        }
        world->set_targets(q, qd);
      }
      world->step();
    }
    contacts += static_cast<long>(world->contacts().size());
    total_steps += steps;
  }
  const double dt = world->options().time_step;
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(static_cast<double>(total_steps) * dt, benchmark::Counter::kIsRate);
  state.counters["contacts"] =
      benchmark::Counter(static_cast<double>(contacts) / static_cast<double>(state.iterations()));
  state.counters["dofs"] = n;
  state.counters["objects"] = world->num_objects();
}

void BM_SimulateHold(benchmark::State& state) { run(state, false); }
void BM_SimulateTracking(benchmark::State& state) { run(state, true); }

}  // namespace

// Argument: solver iterations (20 = the default WorldOptions; 50 = the former default).
BENCHMARK(BM_SimulateHold)->Arg(50)->Arg(20)->Arg(10)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_SimulateTracking)
    ->Arg(50)
    ->Arg(20)
    ->Arg(10)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);
BENCHMARK_MAIN();
