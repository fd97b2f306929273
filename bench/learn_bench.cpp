// The whole `learn` (issue 4): six spoon-lift demonstrations stretched to 20 s each (the
// scripted teacher at a slower pace), recorded by the simulated devices and imported, then
// segmented and turned into a strategy graph with all four region types. Counters: constraints
// and fits per second; the 1-thread run is the baseline of the all-threads run (same process,
// same demonstrations), so the speed-up is a ratio measured on the same machine state.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <thread>

#include "dexpbd/capture/import.hpp"
#include "dexpbd/capture/synth.hpp"
#include "dexpbd/constraints/learn.hpp"

namespace fs = std::filesystem;
using namespace dexpbd;

namespace {

constexpr double kDemoSeconds = 20.0;

// A task script played `factor` times slower: same path, same contacts, longer rests.
class SlowedScript final : public capture::synth::TaskScript {
 public:
  SlowedScript(std::unique_ptr<capture::synth::TaskScript> inner, double factor)
      : inner_(std::move(inner)), factor_(factor) {
    for (capture::synth::TrueSegment s : inner_->segments()) {
      s.begin_s *= factor_;
      s.end_s *= factor_;
      segments_.push_back(std::move(s));
    }
  }
  std::string task() const override { return inner_->task(); }
  double duration() const override { return inner_->duration() * factor_; }
  capture::synth::TrueState state(double t) const override { return inner_->state(t / factor_); }
  const std::vector<capture::synth::TrueHandInfo>& hands() const override {
    return inner_->hands();
  }
  const std::vector<capture::synth::TrueObjectInfo>& objects() const override {
    return inner_->objects();
  }
  const core::SceneTable& table() const override { return inner_->table(); }
  const std::vector<core::SceneObstacle>& obstacles() const override { return inner_->obstacles(); }
  const std::vector<capture::synth::TrueSegment>& segments() const override { return segments_; }
  core::Json parameters() const override {
    core::Json p = inner_->parameters();
    p["slowed_by"] = factor_;
    return p;
  }

 private:
  std::unique_ptr<capture::synth::TaskScript> inner_;
  double factor_;
  std::vector<capture::synth::TrueSegment> segments_;
};

struct Demos {
  std::vector<capture::Demonstration> demos;
  std::size_t truth_segments = 0;
};

const Demos& demos() {
  static const Demos d = [] {
    Demos out;
    const fs::path objects_root = fs::path(DEXPBD_DATASETS_DIR) / "objects";
    core::ObjectLibrary objects(objects_root);
    capture::synth::SynthOptions options;
    options.task = "spoon-lift";
    options.objects_root = objects_root;
    const fs::path dir = fs::temp_directory_path() / "dexpbd_learn_bench";
    fs::remove_all(dir);
    capture::ImportOptions import_options;
    import_options.objects_root = objects_root;
    for (int i = 0; i < 6; ++i) {
      std::mt19937_64 rng(options.seed * 1000003ULL + static_cast<std::uint64_t>(i));
      auto script = capture::synth::make_task_script("spoon-lift", i, rng, objects);
      const double factor = kDemoSeconds / script->duration();
      SlowedScript slowed(std::move(script), factor);
      out.truth_segments = slowed.segments().size();
      const std::string name = "spoon-lift_" + std::to_string(i);
      const auto demo = capture::synth::record_demo(slowed, name, i, options, objects, dir / name);
      out.demos.push_back(capture::import_session_file(demo.session, import_options));
    }
    fs::remove_all(dir);
    return out;
  }();
  return d;
}

void run_learn(benchmark::State& state, int threads, std::vector<constraints::RegionType> regions) {
  const Demos& d = demos();
  core::ObjectLibrary objects(fs::path(DEXPBD_DATASETS_DIR) / "objects");
  constraints::LearnOptions options;
  options.threads = threads;
  options.regions = std::move(regions);
  std::size_t constraints = 0, segments = 0;
  for (auto _ : state) {
    const constraints::LearnResult r = constraints::learn_strategy(d.demos, objects, options);
    constraints = r.graph.num_constraints();
    segments = r.graph.arcs.size();
    benchmark::DoNotOptimize(constraints);
  }
  state.counters["constraints"] = static_cast<double>(constraints);
  state.counters["segments"] = static_cast<double>(segments);
  state.counters["truth_segments"] = static_cast<double>(d.truth_segments);
  state.counters["constraints_per_s"] = benchmark::Counter(
      static_cast<double>(constraints), benchmark::Counter::kIsIterationInvariantRate);
}

const std::vector<constraints::RegionType> kAll = {
    constraints::RegionType::kBox, constraints::RegionType::kSphere,
    constraints::RegionType::kCylinder, constraints::RegionType::kConeCut};

void BM_LearnSixSpoonDemos_AllRegions_1Thread(benchmark::State& s) { run_learn(s, 1, kAll); }
void BM_LearnSixSpoonDemos_AllRegions_AllThreads(benchmark::State& s) { run_learn(s, 0, kAll); }
void BM_LearnSixSpoonDemos_BoxOnly_AllThreads(benchmark::State& s) {
  run_learn(s, 0, {constraints::RegionType::kBox});
}

BENCHMARK(BM_LearnSixSpoonDemos_AllRegions_1Thread)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_LearnSixSpoonDemos_AllRegions_AllThreads)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_LearnSixSpoonDemos_BoxOnly_AllThreads)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
