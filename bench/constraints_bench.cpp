// Constraint regions (issue 4). Targets: contains / signed distance per call < 50 ns for box,
// sphere and cylinder, < 100 ns for the cone cut; fitting one region (500 points) < 1 ms.
//
// Per-call costs of a few nanoseconds are below the clock's resolution, so the query benchmarks
// time batches of kBatch calls through the `Region` variant (the planner's path) and report the
// median, p95 and worst batch divided by kBatch, in nanoseconds per call. The fits are timed one
// call at a time (median_us, p95_us, worst_us). Points: a demonstration-like set, a smooth
// random 3-D trajectory with noise, fixed seed.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "bench_util.hpp"
#include "dexpbd/constraints/region_fit.hpp"
#include "dexpbd/constraints/regions.hpp"

using namespace dexpbd;
using namespace dexpbd::constraints;
using Eigen::Vector3d;

namespace {

constexpr std::uint64_t kSeed = 1;
constexpr int kBatch = 256;
constexpr int kQueryPoints = 4096;

std::vector<Vector3d> trajectory(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Vector3d amplitude, frequency, phase;
  for (int k = 0; k < 3; ++k) {
    amplitude(k) = 0.05 + 0.1 * std::abs(g(rng));
    frequency(k) = 1.0 + std::abs(g(rng));
    phase(k) = g(rng);
  }
  std::vector<Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    const double s = static_cast<double>(i) / n;
    Vector3d p;
    for (int k = 0; k < 3; ++k) {
      p(k) = amplitude(k) * std::sin(2 * M_PI * frequency(k) * s + phase(k)) + 0.005 * g(rng);
    }
    pts.push_back(p + Vector3d(0.4, -0.1, 0.2));
  }
  return pts;
}

struct Fixture {
  std::vector<Vector3d> demo;     // 500 fitting points
  std::vector<Region> regions;    // fitted to demo, one per type
  std::vector<Vector3d> queries;  // mixed inside / outside
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture f;
    f.demo = trajectory(500, kSeed);
    for (const RegionType t :
         {RegionType::kBox, RegionType::kSphere, RegionType::kCylinder, RegionType::kConeCut}) {
      f.regions.push_back(fit_region(t, f.demo));
    }
    std::mt19937_64 rng(kSeed + 1);
    std::normal_distribution<double> g(0.0, 0.15);
    for (int i = 0; i < kQueryPoints; ++i) {
      f.queries.push_back(Vector3d(0.4, -0.1, 0.2) + Vector3d(g(rng), g(rng), g(rng)));
    }
    return f;
  }();
  return f;
}

// Batch timings reported per call in nanoseconds.
void report_per_call(benchmark::State& state, std::vector<double>& batch_ns) {
  if (batch_ns.empty()) return;
  std::sort(batch_ns.begin(), batch_ns.end());
  const auto at = [&](double q) {
    return batch_ns[std::min(batch_ns.size() - 1,
                             static_cast<std::size_t>(q * (batch_ns.size() - 1) + 0.5))] /
           kBatch;
  };
  state.counters["median_ns"] = at(0.5);
  state.counters["p95_ns"] = at(0.95);
  state.counters["worst_ns"] = batch_ns.back() / kBatch;
  state.SetItemsProcessed(static_cast<std::int64_t>(batch_ns.size()) * kBatch);
}

template <typename Query>
void run_queries(benchmark::State& state, Query query) {
  const Fixture& f = fixture();
  const Region& region = f.regions[static_cast<std::size_t>(state.range(0))];
  state.SetLabel(std::string(to_string(region.type())));
  std::vector<double> batch_ns;
  batch_ns.reserve(1 << 20);
  std::size_t offset = 0;
  double sink = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kBatch; ++i) {
      sink += query(region, f.queries[(offset + static_cast<std::size_t>(i)) % kQueryPoints]);
    }
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(sink);
    batch_ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    offset += kBatch;
  }
  report_per_call(state, batch_ns);
}

void BM_Contains(benchmark::State& state) {
  run_queries(state, [](const Region& r, const Vector3d& p) { return r.contains(p) ? 1.0 : 0.0; });
}
BENCHMARK(BM_Contains)->DenseRange(0, 3);

void BM_SignedDistance(benchmark::State& state) {
  run_queries(state, [](const Region& r, const Vector3d& p) { return r.signed_distance(p); });
}
BENCHMARK(BM_SignedDistance)->DenseRange(0, 3);

void BM_SignedDistanceGradient(benchmark::State& state) {
  run_queries(state, [](const Region& r, const Vector3d& p) {
    Vector3d g;
    const double d = r.signed_distance(p, &g);
    return d + g.x();
  });
}
BENCHMARK(BM_SignedDistanceGradient)->DenseRange(0, 3);

void BM_Project(benchmark::State& state) {
  run_queries(state, [](const Region& r, const Vector3d& p) { return r.project(p).x(); });
}
BENCHMARK(BM_Project)->DenseRange(0, 3);

// Fitting one region: args (type, number of points).
void BM_Fit(benchmark::State& state) {
  const auto type = static_cast<RegionType>(state.range(0));
  const std::vector<Vector3d> pts = trajectory(static_cast<int>(state.range(1)), kSeed);
  state.SetLabel(std::string(to_string(type)));
  bench::CallTimes times;
  times.reserve(1 << 16);
  double volume = 0.0;
  for (auto _ : state) {
    times.time([&] { volume = fit_region(type, pts).volume(); });
    benchmark::DoNotOptimize(volume);
  }
  times.report(state);
  state.counters["volume"] = volume;
}
BENCHMARK(BM_Fit)->ArgsProduct({{0, 1, 2, 3}, {100, 500, 2000}})->Unit(benchmark::kMicrosecond);

// The exact reference of the sphere fit.
void BM_MinimumEnclosingBall(benchmark::State& state) {
  const std::vector<Vector3d> pts = trajectory(static_cast<int>(state.range(0)), kSeed);
  bench::CallTimes times;
  times.reserve(1 << 16);
  for (auto _ : state) {
    double r = 0.0;
    times.time([&] { r = minimum_enclosing_ball(pts).radius(); });
    benchmark::DoNotOptimize(r);
  }
  times.report(state);
}
BENCHMARK(BM_MinimumEnclosingBall)->Arg(500)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
