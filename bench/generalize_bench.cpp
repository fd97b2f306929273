// The generalisation search's parallel speed-up: the whole search on the hand-written graph of
// tests/generalize/known_world.hpp (real planning, 3 training problems, the inconsistent
// constraint removed), once with 1 and once with 2 planning threads. Every search plans the same
// states (the result depends on the seed only), so the wall-time ratio is the speed-up.
//
//   build/bench/generalize_bench --benchmark_repetitions=1
//   build/bench/generalize_bench --write-known-world DIR   # graph.json, train.json, held.json
//                                                           # for dexpbd generalize / mpirun
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>

#include "dexpbd/generalize/planning_evaluator.hpp"
#include "dexpbd/generalize/search.hpp"
#include "known_world.hpp"

namespace dexpbd::generalize {
namespace {

void BM_GeneralizeSearch(benchmark::State& state) {
  const known::World& w = known::world();
  PlanningEvaluatorOptions eo;
  eo.planning.goal_rounds = 3;
  const PlanningEvaluator train(w.graph, w.train, *w.objects, eo);
  const auto runner = make_thread_runner(train, static_cast<int>(state.range(0)));
  SearchOptions o;
  o.population = 3;
  o.stall_iterations = 4;
  o.max_iterations = 30;
  o.seed = 2;
  int plans = 0, kept = 0;
  for (auto _ : state) {
    const SearchResult r = run_search({1, 2, 3, 4, 10}, *runner, train.problem_count(), o);
    plans = r.evaluations;
    kept = r.best.set_bits;
    if (r.time_limited_outcomes > 0) state.SkipWithError("a planning run hit a wall-clock limit");
  }
  state.counters["plans"] = plans;
  state.counters["kept"] = kept;
  state.counters["plans_per_s"] = benchmark::Counter(
      plans * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_GeneralizeSearch)
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);

}  // namespace
}  // namespace dexpbd::generalize

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--write-known-world") == 0) {
    namespace fs = std::filesystem;
    const fs::path dir = argv[2];
    fs::create_directories(dir);
    const auto& w = dexpbd::generalize::known::world();
    dexpbd::constraints::save_strategy_graph(w.graph, dir / "graph.json");
    dexpbd::generalize::save_problems(w.train, dir / "train.json");
    dexpbd::generalize::save_problems(w.held, dir / "held.json");
    std::printf("%s: graph.json, train.json, held.json\n", dir.c_str());
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
