// Jerk-limited time parameterisation on the default 46-dof robot (issue 6): compute cost per
// re-timing of a 50-waypoint path (target < 1 ms), trajectory duration against the trapezoidal
// stop-at-every-waypoint baseline measured in the same run, and the cost of appending /
// changing waypoints on a running trajectory. docs/trajectory_timing.md.
#include <benchmark/benchmark.h>

#include <random>

#include "bench_util.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/planning/trajectory.hpp"

using namespace dexpbd;
using namespace dexpbd::planning;

namespace {

const core::KinematicModel& robot() {
  static const auto model =
      core::load_robot(std::string(DEXPBD_DATASETS_DIR) + "/robots/bimanual_lwr4_allegro.json");
  return *model;
}

const TimingLimits& limits() {
  static const TimingLimits l = robot_timing_limits(robot());
  return l;
}

// Random smooth walk within the joint limits: the direction of every dof changes gradually
// (AR(1) noise), each step moves a dof by up to a few percent of its range.
std::vector<Eigen::VectorXd> smooth_walk(int n, std::mt19937& rng) {
  const auto& m = robot();
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::VectorXd lo = m.lower_limits(), hi = m.upper_limits();
  Eigen::VectorXd q = m.neutral_configuration();
  Eigen::VectorXd dir = Eigen::VectorXd::Zero(q.size());
  std::vector<Eigen::VectorXd> path{q};
  for (int i = 1; i < n; ++i) {
    for (Eigen::Index j = 0; j < q.size(); ++j) dir[j] = 0.7 * dir[j] + 0.3 * g(rng);
    q = (q + 0.03 * dir.cwiseProduct(hi - lo)).cwiseMax(lo).cwiseMin(hi);
    path.push_back(q);
  }
  return path;
}

// Random waypoints anywhere in the joint range (large moves, frequent reversals).
std::vector<Eigen::VectorXd> random_jumps(int n, std::mt19937& rng) {
  std::mt19937_64 rng64(rng());
  std::vector<Eigen::VectorXd> path;
  for (int i = 0; i < n; ++i) path.push_back(robot().random_configuration(rng64));
  return path;
}

constexpr int kPaths = 16;
constexpr int kWaypoints = 50;

const std::vector<std::vector<Eigen::VectorXd>>& paths(int kind) {
  static const auto make = [](int k) {
    std::mt19937 rng(2026 + k);
    std::vector<std::vector<Eigen::VectorXd>> ps;
    for (int i = 0; i < kPaths; ++i) {
      ps.push_back(k == 0 ? smooth_walk(kWaypoints, rng) : random_jumps(kWaypoints, rng));
    }
    return ps;
  };
  static const std::vector<std::vector<Eigen::VectorXd>> smooth = make(0), jumps = make(1);
  return kind == 0 ? smooth : jumps;
}

// Mean durations of both methods on the same paths, as counters.
void duration_counters(benchmark::State& state, const std::vector<std::vector<Eigen::VectorXd>>& ps,
                       const TimingOptions& options) {
  double ours = 0.0, base = 0.0, worst = -1.0;
  for (const auto& p : ps) {
    const Trajectory t = time_parameterize(p, limits(), options);
    ours += t.duration();
    base += time_parameterize_trapezoidal(p, limits()).duration();
    const TrajectoryCheck c = check_trajectory_analytic(t, p, limits());
    worst =
        std::max({worst, c.worst_velocity_ratio, c.worst_acceleration_ratio, c.worst_jerk_ratio});
  }
  state.counters["duration_s"] = ours / static_cast<double>(ps.size());
  state.counters["baseline_duration_s"] = base / static_cast<double>(ps.size());
  state.counters["ratio"] = ours / base;
  state.counters["worst_limit_ratio"] = worst + 1.0;  // <= 1: all limits hold
}

// Arg 0: smooth walks (0) or random jumps (1). Arg 1: KnotRule (0 minimum jerk, 1 shape
// preserving, 2 shape preserving with zero knot accelerations).
void BM_TimeParameterize(benchmark::State& state) {
  const auto& ps = paths(static_cast<int>(state.range(0)));
  TimingOptions options;
  options.knot_rule = static_cast<KnotRule>(state.range(1));
  bench::CallTimes times;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& p = ps[i++ % ps.size()];
    times.time([&] { benchmark::DoNotOptimize(time_parameterize(p, limits(), options)); });
  }
  times.report(state);
  duration_counters(state, ps, options);
}
BENCHMARK(BM_TimeParameterize)
    ->ArgNames({"jumps", "rule"})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({0, 2})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Unit(benchmark::kMicrosecond);

void BM_Trapezoidal(benchmark::State& state) {
  const auto& ps = paths(static_cast<int>(state.range(0)));
  bench::CallTimes times;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& p = ps[i++ % ps.size()];
    times.time([&] { benchmark::DoNotOptimize(time_parameterize_trapezoidal(p, limits())); });
  }
  times.report(state);
}
BENCHMARK(BM_Trapezoidal)->ArgNames({"jumps"})->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// Running trajectory through the first 40 waypoints of a smooth walk; at 40 % of its duration
// the last 10 are appended (arg 0) or all not-yet-reached waypoints are replaced by the
// corresponding ones of another walk (arg 1).
void BM_ChangeWhileRunning(benchmark::State& state) {
  const auto& ps = paths(0);
  const bool replace = state.range(0) == 1;
  struct Case {
    Trajectory running;
    double t;
    std::vector<Eigen::VectorXd> remaining;
    std::size_t reached_plus_new;
  };
  std::vector<Case> cases;
  for (std::size_t k = 0; k < ps.size(); ++k) {
    const auto& p = ps[k];
    std::vector<Eigen::VectorXd> head(p.begin(), p.begin() + 40);
    Case c;
    c.running = time_parameterize(head, limits());
    c.t = 0.4 * c.running.duration();
    const auto& wt = c.running.waypoint_times();
    const auto next =
        static_cast<std::size_t>(std::upper_bound(wt.begin(), wt.end(), c.t) - wt.begin());
    if (replace) {
      // Another walk, shifted so that it continues from the first unreached waypoint.
      const auto& other = ps[(k + 1) % ps.size()];
      for (std::size_t i = next; i < 40; ++i) {
        c.remaining.push_back(head[next] + (other[i] - other[next]) * 0.5);
      }
    } else {
      c.remaining.assign(p.begin() + static_cast<long>(next), p.end());
    }
    c.reached_plus_new = next + c.remaining.size();
    cases.push_back(std::move(c));
  }
  bench::CallTimes times;
  std::size_t i = 0;
  int infeasible = 0;
  double worst = 0.0;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    RetimeResult r;
    times.time([&] { r = retime(c.running, c.t, c.remaining, limits()); });
    infeasible += r.feasible ? 0 : 1;
    worst = std::max(worst, r.worst_ratio);
    benchmark::DoNotOptimize(r);
  }
  times.report(state);
  state.counters["infeasible"] = infeasible;
  state.counters["worst_limit_ratio"] = worst;
  // Quality: mean duration of the re-timed trajectories (prefix up to the switch included).
  double duration = 0.0;
  for (const Case& c : cases)
    duration += retime(c.running, c.t, c.remaining, limits()).trajectory.duration();
  state.counters["duration_s"] = duration / static_cast<double>(cases.size());
}
BENCHMARK(BM_ChangeWhileRunning)
    ->ArgNames({"replace"})
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
