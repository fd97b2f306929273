// Jerk-limited time parameterisation (issue 6): limits on every sample (dense 1 ms and exact
// per-piece extrema), every waypoint passed, rest at both ends, the trapezoidal baseline,
// re-timing while running (q, qd, qdd continuous), bad input.
#include "dexpbd/planning/trajectory.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/robot_loader.hpp"

using namespace dexpbd;
using namespace dexpbd::planning;

namespace {

const core::KinematicModel& robot() {
  static const auto model =
      core::load_robot(std::string(DEXPBD_DATASETS_DIR) + "/robots/bimanual_lwr4_allegro.json");
  return *model;
}

TimingLimits uniform_limits(int dofs, double v, double a, double j) {
  TimingLimits l;
  l.velocity = Eigen::VectorXd::Constant(dofs, v);
  l.acceleration = Eigen::VectorXd::Constant(dofs, a);
  l.jerk = Eigen::VectorXd::Constant(dofs, j);
  return l;
}

// Random smooth walk within the robot's joint limits (direction changes gradually).
std::vector<Eigen::VectorXd> smooth_walk(const core::KinematicModel& m, int n, std::mt19937& rng,
                                         double step = 0.15) {
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::VectorXd lo = m.lower_limits(), hi = m.upper_limits();
  Eigen::VectorXd q = m.neutral_configuration();
  Eigen::VectorXd dir = Eigen::VectorXd::Zero(q.size());
  std::vector<Eigen::VectorXd> path{q};
  for (int i = 1; i < n; ++i) {
    for (Eigen::Index j = 0; j < q.size(); ++j) dir[j] = 0.7 * dir[j] + 0.3 * g(rng);
    Eigen::VectorXd next = q + step * dir.cwiseProduct(hi - lo) * 0.2;
    next = next.cwiseMax(lo).cwiseMin(hi);
    path.push_back(next);
    q = next;
  }
  return path;
}

// Uniformly random waypoints (large jumps, many direction changes).
std::vector<Eigen::VectorXd> random_path(int dofs, int n, std::mt19937& rng, double range) {
  std::uniform_real_distribution<double> u(-range, range);
  std::vector<Eigen::VectorXd> path;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd q(dofs);
    for (int j = 0; j < dofs; ++j) q[j] = u(rng);
    path.push_back(q);
  }
  return path;
}

void expect_valid(const Trajectory& tr, const std::vector<Eigen::VectorXd>& wps,
                  const TimingLimits& l, bool jerk_limited = true) {
  ASSERT_EQ(tr.waypoint_times().size(), wps.size());
  const TrajectoryCheck dense = check_trajectory(tr, wps, l, 1e-3);
  const TrajectoryCheck exact = check_trajectory_analytic(tr, wps, l);
  for (const TrajectoryCheck* c : {&dense, &exact}) {
    EXPECT_LE(c->worst_velocity_ratio, 1e-9);
    EXPECT_LE(c->worst_acceleration_ratio, 1e-9);
    if (jerk_limited) {
      EXPECT_LE(c->worst_jerk_ratio, 1e-9);
    }
    EXPECT_LE(c->max_waypoint_error, 1e-9);
  }
  // The exact extrema are never below the sampled ones.
  EXPECT_GE(exact.worst_velocity_ratio, dense.worst_velocity_ratio - 1e-12);
  EXPECT_GE(exact.worst_acceleration_ratio, dense.worst_acceleration_ratio - 1e-12);
  // Waypoint times increase, first 0, last duration.
  EXPECT_EQ(tr.waypoint_times().front(), 0.0);
  EXPECT_NEAR(tr.waypoint_times().back(), tr.duration(), 1e-12);
  for (std::size_t i = 1; i < tr.waypoint_times().size(); ++i) {
    EXPECT_GE(tr.waypoint_times()[i], tr.waypoint_times()[i - 1]);
  }
}

void expect_rest_at_ends(const Trajectory& tr) {
  Eigen::VectorXd q, qd, qdd;
  for (double t : {0.0, tr.duration()}) {
    tr.sample(t, q, &qd, &qdd);
    EXPECT_LE(qd.lpNorm<Eigen::Infinity>(), 1e-12) << "t = " << t;
    EXPECT_LE(qdd.lpNorm<Eigen::Infinity>(), 1e-9) << "t = " << t;
  }
}

// Largest jump of q, qd, qdd across any breakpoint, relative to the limits.
double max_c2_jump(const Trajectory& tr, const TimingLimits& l) {
  double worst = 0.0;
  const auto& b = tr.breakpoints();
  for (int p = 1; p < tr.num_pieces(); ++p) {
    const double Tp = b[p] - b[p - 1];
    for (int j = 0; j < tr.dofs(); ++j) {
      const double* L = tr.coefficients(p - 1, j);
      const double* R = tr.coefficients(p, j);
      const double qL = L[0] + Tp * (L[1] + Tp * (L[2] + Tp * (L[3] + Tp * (L[4] + Tp * L[5]))));
      const double vL = L[1] + Tp * (2 * L[2] + Tp * (3 * L[3] + Tp * (4 * L[4] + Tp * 5 * L[5])));
      const double aL = 2 * L[2] + Tp * (6 * L[3] + Tp * (12 * L[4] + Tp * 20 * L[5]));
      worst = std::max({worst, std::abs(qL - R[0]), std::abs(vL - R[1]) / l.velocity[j],
                        std::abs(aL - 2 * R[2]) / l.acceleration[j]});
    }
  }
  return worst;
}

// The switch at ts is continuous in position, velocity and acceleration.
void expect_continuous_switch(const Trajectory& before, const Trajectory& after, double ts) {
  Eigen::VectorXd q0, v0, a0, q1, v1, a1;
  before.sample(ts, q0, &v0, &a0);
  after.sample(ts, q1, &v1, &a1);
  EXPECT_LE((q0 - q1).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_LE((v0 - v1).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LE((a0 - a1).lpNorm<Eigen::Infinity>(), 1e-9);
}

}  // namespace

TEST(RobotTimingLimits, DefaultsFromUrdf) {
  const auto& m = robot();
  const TimingLimits l = robot_timing_limits(m);
  ASSERT_EQ(l.velocity.size(), 46);
  for (int j = 0; j < 46; ++j) {
    EXPECT_GT(l.velocity[j], 0.0);
    if (m.velocity_limits()[j] > 0.0) {
      EXPECT_EQ(l.velocity[j], m.velocity_limits()[j]);
    }
    EXPECT_DOUBLE_EQ(l.acceleration[j], 4.0 * l.velocity[j]);
    EXPECT_DOUBLE_EQ(l.jerk[j], 40.0 * l.velocity[j]);
  }
  EXPECT_THROW(robot_timing_limits(m, 1.0, -1.0), InputError);
}

TEST(TimeParameterize, RandomSmoothWalks46DofRespectLimitsAndPassWaypoints) {
  const auto& m = robot();
  const TimingLimits l = robot_timing_limits(m);
  std::mt19937 rng(6);
  for (int trial = 0; trial < 4; ++trial) {
    const auto wps = smooth_walk(m, 30, rng);
    const Trajectory tr = time_parameterize(wps, l);
    EXPECT_EQ(tr.dofs(), 46);
    EXPECT_GT(tr.duration(), 0.0);
    expect_valid(tr, wps, l);
    expect_rest_at_ends(tr);
    EXPECT_LE(max_c2_jump(tr, l), 1e-9);
  }
}

TEST(TimeParameterize, RandomJumpsRespectLimits) {
  std::mt19937 rng(61);
  for (int trial = 0; trial < 6; ++trial) {
    const int dofs = 1 + trial * 9;
    TimingLimits l = uniform_limits(dofs, 1.0, 4.0, 40.0);
    std::uniform_real_distribution<double> u(0.5, 2.0);
    for (int j = 0; j < dofs; ++j) {  // different limits per dof
      l.velocity[j] *= u(rng);
      l.acceleration[j] *= u(rng);
      l.jerk[j] *= u(rng);
    }
    const auto wps = random_path(dofs, 12, rng, 1.5);
    const Trajectory tr = time_parameterize(wps, l);
    expect_valid(tr, wps, l);
    expect_rest_at_ends(tr);
  }
}

TEST(TimeParameterize, EverySegmentHasAnActiveLimit) {
  // Near time-optimality: after the optimisation the tightest limit is (almost) reached.
  std::mt19937 rng(7);
  const auto& m = robot();
  const TimingLimits l = robot_timing_limits(m);
  const auto wps = smooth_walk(m, 20, rng);
  const TrajectoryCheck c = check_trajectory_analytic(time_parameterize(wps, l), wps, l);
  EXPECT_GT(std::max({c.worst_velocity_ratio, c.worst_acceleration_ratio, c.worst_jerk_ratio}),
            -1e-6);
}

TEST(TimeParameterize, RepeatedAndCollinearWaypoints) {
  const int d = 5;
  const TimingLimits l = uniform_limits(d, 1.0, 4.0, 40.0);
  Eigen::VectorXd a = Eigen::VectorXd::Zero(d), b = Eigen::VectorXd::LinSpaced(d, 0.2, 1.0);
  std::vector<Eigen::VectorXd> wps{a, a, 0.25 * b, 0.5 * b, 0.5 * b, 0.75 * b, b, b, a};
  const Trajectory tr = time_parameterize(wps, l);
  expect_valid(tr, wps, l);
  expect_rest_at_ends(tr);
  const auto& wt = tr.waypoint_times();
  EXPECT_EQ(wt[0], wt[1]);
  EXPECT_EQ(wt[3], wt[4]);
  EXPECT_EQ(wt[6], wt[7]);
  // Collinear interior waypoints are passed without stopping.
  Eigen::VectorXd q, qd;
  tr.sample(wt[3], q, &qd);
  EXPECT_GT(qd.norm(), 0.1);
  // With the shape-preserving rule a reversal (at b) stops; minimum jerk may pass it moving.
  TimingOptions o;
  o.knot_rule = KnotRule::kShapePreserving;
  const Trajectory sp = time_parameterize(wps, l, o);
  expect_valid(sp, wps, l);
  sp.sample(sp.waypoint_times()[6], q, &qd);
  EXPECT_LE(qd.norm(), 1e-12);
  sp.sample(sp.waypoint_times()[3], q, &qd);
  EXPECT_GT(qd.norm(), 0.1);
  // Straight line stays on the line: q(t) is a multiple of b on [wt[1], wt[6]].
  for (double t = wt[1]; t <= wt[6]; t += 0.01) {
    tr.sample(t, q);
    const double s = q.dot(b) / b.squaredNorm();
    EXPECT_LE((q - s * b).norm(), 1e-9) << "t = " << t;
    EXPECT_GE(s, -1e-9);
    EXPECT_LE(s, 1.0 + 1e-9);
  }
}

TEST(TimeParameterize, AllWaypointsEqualGivesZeroDuration) {
  const TimingLimits l = uniform_limits(3, 1.0, 4.0, 40.0);
  const Eigen::VectorXd a = Eigen::VectorXd::Constant(3, 0.3);
  const Trajectory tr = time_parameterize({a, a, a}, l);
  EXPECT_EQ(tr.duration(), 0.0);
  Eigen::VectorXd q;
  tr.sample(0.5, q);
  EXPECT_EQ(q, a);
}

TEST(TimeParameterize, SingleDofMoveOnlyMovesThatDof) {
  const auto& m = robot();
  const TimingLimits l = robot_timing_limits(m);
  Eigen::VectorXd a = m.neutral_configuration(), b = a;
  b[3] += 0.8;
  const std::vector<Eigen::VectorXd> wps{a, b};
  const Trajectory tr = time_parameterize(wps, l);
  expect_valid(tr, wps, l);
  Eigen::VectorXd q;
  for (double t = 0.0; t <= tr.duration(); t += 0.01) {
    tr.sample(t, q);
    for (int j = 0; j < 46; ++j) {
      if (j != 3) {
        EXPECT_EQ(q[j], a[j]);
      }
    }
  }
  // Rest to rest in one dof: at least the jerk-limited minimum time, and not far from it.
  const double D = 0.8, v = l.velocity[3], acc = l.acceleration[3], jk = l.jerk[3];
  const double lower = std::max({D / v, 2.0 * std::sqrt(D / acc), std::cbrt(32.0 * D / jk)});
  EXPECT_GE(tr.duration(), lower);
  EXPECT_LE(tr.duration(), 1.6 * (D / v + v / acc + acc / jk));
}

TEST(TimeParameterize, FasterThanTrapezoidalBaselineOnSmoothPaths) {
  const auto& m = robot();
  const TimingLimits l = robot_timing_limits(m);
  std::mt19937 rng(8);
  const auto wps = smooth_walk(m, 50, rng);
  const Trajectory fast = time_parameterize(wps, l);
  const Trajectory base = time_parameterize_trapezoidal(wps, l);
  EXPECT_LT(fast.duration(), 0.8 * base.duration());
}

TEST(TimeParameterize, ShapePreservingRulesAlsoValid) {
  const auto& m = robot();
  const TimingLimits l = robot_timing_limits(m);
  std::mt19937 rng(9);
  const auto wps = smooth_walk(m, 25, rng);
  TimingOptions o;
  o.knot_rule = KnotRule::kShapePreserving;
  expect_valid(time_parameterize(wps, l, o), wps, l);
  o.knot_rule = KnotRule::kShapePreservingZeroAcceleration;
  const Trajectory tr = time_parameterize(wps, l, o);
  expect_valid(tr, wps, l);
  Eigen::VectorXd q, qd, qdd;
  for (std::size_t i = 1; i + 1 < wps.size(); ++i) {
    tr.sample(tr.waypoint_times()[i], q, &qd, &qdd);
    EXPECT_LE(qdd.lpNorm<Eigen::Infinity>(), 1e-9);
  }
}

TEST(TrapezoidalBaseline, RespectsVelocityAndAccelerationAndStopsAtEveryWaypoint) {
  const auto& m = robot();
  const TimingLimits l = robot_timing_limits(m);
  std::mt19937 rng(10);
  auto wps = smooth_walk(m, 15, rng);
  wps.insert(wps.begin() + 5, wps[5]);  // a repeated waypoint
  const Trajectory tr = time_parameterize_trapezoidal(wps, l);
  expect_valid(tr, wps, l, /*jerk_limited=*/false);
  const TrajectoryCheck c = check_trajectory(tr, wps, l);
  EXPECT_TRUE(std::isinf(c.worst_jerk_ratio));  // acceleration jumps: infinite jerk
  Eigen::VectorXd q, qd;
  for (double t : tr.waypoint_times()) {
    tr.sample(t, q, &qd);
    EXPECT_LE(qd.lpNorm<Eigen::Infinity>(), 1e-12);
  }
  // Some dof reaches its velocity or acceleration limit on each long segment.
  EXPECT_GT(std::max(c.worst_velocity_ratio, c.worst_acceleration_ratio), -1e-9);
}

TEST(CheckTrajectory, DetectsViolations) {
  const TimingLimits l = uniform_limits(2, 1.0, 4.0, 40.0);
  const std::vector<Eigen::VectorXd> wps{Eigen::Vector2d(0, 0), Eigen::Vector2d(1, -1),
                                         Eigen::Vector2d(2, 0.5)};
  const Trajectory tr = time_parameterize(wps, l);
  ASSERT_TRUE(check_trajectory(tr, wps, l).ok());
  TimingLimits tight = l;
  tight.velocity *= 0.9;
  EXPECT_GT(check_trajectory(tr, wps, tight).worst_velocity_ratio, 0.01);
  EXPECT_GT(check_trajectory_analytic(tr, wps, tight).worst_velocity_ratio, 0.01);
  // Some limit is active, so 10 % tighter limits are violated somewhere.
  tight = l;
  tight.velocity *= 0.9;
  tight.acceleration *= 0.9;
  tight.jerk *= 0.9;
  EXPECT_FALSE(check_trajectory(tr, wps, tight).ok());
  EXPECT_FALSE(check_trajectory_analytic(tr, wps, tight).ok());
  auto moved = wps;
  moved[1][0] += 0.01;
  EXPECT_NEAR(check_trajectory(tr, moved, l).max_waypoint_error, 0.01, 1e-9);
}

TEST(Retime, AppendWhileRunningKeepsStateContinuous) {
  const auto& m = robot();
  const TimingLimits l = robot_timing_limits(m);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    auto all = smooth_walk(m, 24, rng);
    std::vector<Eigen::VectorXd> first(all.begin(), all.begin() + 12);
    std::vector<Eigen::VectorXd> more(all.begin() + 12, all.end());
    OnlineTimer timer(first, l);
    const Trajectory before = timer.trajectory();
    std::uniform_real_distribution<double> u(0.1, 0.9);
    const double ts = u(rng) * before.duration();
    ASSERT_TRUE(timer.append(ts, more));
    const Trajectory& after = timer.trajectory();
    EXPECT_EQ(timer.waypoints().size(), all.size());
    expect_valid(after, timer.waypoints(), l);
    expect_rest_at_ends(after);
    EXPECT_LE(max_c2_jump(after, l), 1e-9);
    // Same motion up to the switch, continuous q, qd, qdd across it.
    Eigen::VectorXd q0, v0, a0, q1, v1, a1;
    for (double t : {0.0, 0.5 * ts, ts}) {
      before.sample(t, q0, &v0, &a0);
      after.sample(t, q1, &v1, &a1);
      EXPECT_LE((q0 - q1).lpNorm<Eigen::Infinity>(), 1e-12);
      EXPECT_LE((v0 - v1).lpNorm<Eigen::Infinity>(), 1e-9);
      EXPECT_LE((a0 - a1).lpNorm<Eigen::Infinity>(), 1e-9);
    }
    for (double dt : {1e-6, 1e-4}) {  // just after the switch
      after.sample(ts + dt, q1, &v1, &a1);
      before.sample(ts, q0, &v0, &a0);
      EXPECT_LE(((q1 - q0).array() / l.velocity.array()).abs().maxCoeff(), dt * (1 + 1e-6));
      EXPECT_LE(((a1 - a0).array() / l.jerk.array()).abs().maxCoeff(), dt * (1 + 1e-6));
    }
    EXPECT_GT(after.duration(), before.duration());
  }
}

TEST(Retime, ReplaceNotYetReachedWaypoints) {
  const TimingLimits l = uniform_limits(7, 1.5, 6.0, 60.0);
  std::mt19937 rng(12);
  for (int trial = 0; trial < 8; ++trial) {
    const auto wps = random_path(7, 8, rng, 1.0);
    OnlineTimer timer(wps, l);
    const Trajectory before = timer.trajectory();
    std::uniform_real_distribution<double> u(0.05, 0.95);
    const double ts = u(rng) * before.duration();
    const int next = timer.next_waypoint(ts);
    const auto changed = random_path(7, 4, rng, 1.0);
    ASSERT_TRUE(timer.replace_remaining(ts, changed)) << "trial " << trial;
    const Trajectory& after = timer.trajectory();
    ASSERT_EQ(timer.waypoints().size(), static_cast<std::size_t>(next) + changed.size());
    expect_valid(after, timer.waypoints(), l);
    EXPECT_LE(max_c2_jump(after, l), 1e-9);
    expect_continuous_switch(before, after, ts);
    Eigen::VectorXd q1;
    after.sample(after.duration(), q1);
    EXPECT_LE((q1 - changed.back()).lpNorm<Eigen::Infinity>(), 1e-12);
  }
}

TEST(Retime, RepeatedSwitchesStayFeasible) {
  const auto& m = robot();
  const TimingLimits l = robot_timing_limits(m);
  std::mt19937 rng(13);
  auto wps = smooth_walk(m, 40, rng);
  OnlineTimer timer({wps.begin(), wps.begin() + 5}, l);
  double t = 0.0;
  for (std::size_t i = 5; i < wps.size(); i += 5) {
    t = 0.5 * (t + timer.trajectory().duration());
    ASSERT_TRUE(timer.append(t, {wps.begin() + i, wps.begin() + std::min(wps.size(), i + 5)}));
  }
  expect_valid(timer.trajectory(), timer.waypoints(), l);
  EXPECT_LE(max_c2_jump(timer.trajectory(), l), 1e-9);
  EXPECT_EQ(timer.waypoints().size(), wps.size());
}

// While moving, only 1-3 waypoints remain (2-4 knots: no, one and two interior knots; the
// search over the first duration handles each case separately).
TEST(Retime, FewRemainingWaypointsWhileMoving) {
  const auto& m = robot();
  const TimingLimits l = robot_timing_limits(m);
  std::mt19937 rng(14);
  int feasible = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const auto wps = smooth_walk(m, 12, rng);
    const Trajectory before = time_parameterize(wps, l);
    const double ts = (0.2 + 0.15 * trial) * before.duration();
    const auto& wt = before.waypoint_times();
    const auto next =
        static_cast<std::size_t>(std::upper_bound(wt.begin(), wt.end(), ts) - wt.begin());
    for (std::size_t count = 1; count <= 3 && next + count <= wps.size(); ++count) {
      const std::vector<Eigen::VectorXd> remaining(wps.begin() + static_cast<long>(next),
                                                   wps.begin() + static_cast<long>(next + count));
      const RetimeResult r = retime(before, ts, remaining, l);
      const Trajectory& after = r.trajectory;
      ASSERT_EQ(r.reached_waypoints, static_cast<int>(next));
      EXPECT_LE(max_c2_jump(after, l), 1e-9) << "trial " << trial << ", " << count;
      expect_continuous_switch(before, after, ts);
      Eigen::VectorXd q1, v1, a1;
      after.sample(after.duration(), q1, &v1, &a1);
      EXPECT_LE((q1 - remaining.back()).lpNorm<Eigen::Infinity>(), 1e-12);
      EXPECT_LE(v1.lpNorm<Eigen::Infinity>(), 1e-12);
      // The reported ratio is the exact one of the result.
      std::vector<Eigen::VectorXd> all(wps.begin(), wps.begin() + static_cast<long>(next));
      all.insert(all.end(), remaining.begin(), remaining.end());
      const TrajectoryCheck exact = check_trajectory_analytic(after, all, l);
      EXPECT_EQ(r.feasible, exact.ok(1e-9)) << "trial " << trial << ", " << count;
      if (r.feasible) {
        ++feasible;
        expect_valid(after, all, l);
      }
    }
  }
  EXPECT_GE(feasible, 6);
}

TEST(TimeParameterize, BitForBitDeterministic) {
  const auto& m = robot();
  const TimingLimits l = robot_timing_limits(m);
  std::mt19937 rng(15);
  const auto wps = smooth_walk(m, 30, rng);
  const Trajectory a = time_parameterize(wps, l), b = time_parameterize(wps, l);
  ASSERT_EQ(a.num_pieces(), b.num_pieces());
  EXPECT_EQ(a.breakpoints(), b.breakpoints());
  for (int p = 0; p < a.num_pieces(); ++p) {
    for (int j = 0; j < a.dofs(); ++j) {
      for (int k = 0; k < 6; ++k) ASSERT_EQ(a.coefficients(p, j)[k], b.coefficients(p, j)[k]);
    }
  }
  const std::vector<Eigen::VectorXd> more(wps.begin() + 10, wps.end());
  const RetimeResult r1 = retime(a, 0.3 * a.duration(), more, l);
  const RetimeResult r2 = retime(b, 0.3 * b.duration(), more, l);
  EXPECT_EQ(r1.trajectory.breakpoints(), r2.trajectory.breakpoints());
  EXPECT_EQ(r1.worst_ratio, r2.worst_ratio);
}

TEST(Retime, AfterTheEndStartsFromRest) {
  const TimingLimits l = uniform_limits(2, 1.0, 4.0, 40.0);
  std::vector<Eigen::VectorXd> wps{Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0)};
  OnlineTimer timer(wps, l);
  const double T0 = timer.trajectory().duration();
  ASSERT_TRUE(timer.append(T0 + 1.0, {Eigen::Vector2d(1, 1)}));
  EXPECT_EQ(timer.waypoints().size(), 3u);
  expect_valid(timer.trajectory(), timer.waypoints(), l);
  EXPECT_NEAR(timer.trajectory().waypoint_times()[1], T0, 1e-12);
}

TEST(BadInput, ThrowsInputErrorNamingTheProblem) {
  const TimingLimits l = uniform_limits(3, 1.0, 4.0, 40.0);
  const Eigen::VectorXd a = Eigen::VectorXd::Zero(3), b = Eigen::VectorXd::Ones(3);
  const auto message = [&](const std::vector<Eigen::VectorXd>& w, const TimingLimits& lim) {
    try {
      time_parameterize(w, lim);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(message({a}, l).find("at least 2 waypoints"), std::string::npos) << message({a}, l);
  EXPECT_NE(message({}, l).find("got 0"), std::string::npos);
  EXPECT_NE(message({a, b, Eigen::VectorXd::Zero(4)}, l).find("waypoint 2 has 4 entries"),
            std::string::npos);
  Eigen::VectorXd nan = b;
  nan[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message({a, nan}, l).find("waypoint 1, dof 1"), std::string::npos)
      << message({a, nan}, l);
  nan[1] = std::numeric_limits<double>::infinity();
  EXPECT_NE(message({a, nan}, l).find("waypoint 1, dof 1"), std::string::npos);
  TimingLimits bad = l;
  bad.acceleration[2] = 0.0;
  EXPECT_NE(message({a, b}, bad).find("acceleration limit of dof 2"), std::string::npos)
      << message({a, b}, bad);
  bad = l;
  bad.jerk[0] = -1.0;
  EXPECT_NE(message({a, b}, bad).find("jerk limit of dof 0"), std::string::npos);
  bad = l;
  bad.velocity[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message({a, b}, bad).find("velocity limit of dof 1"), std::string::npos);
  bad = l;
  bad.jerk.resize(2);
  EXPECT_THROW(time_parameterize({a, b}, bad), InputError);
  EXPECT_THROW(time_parameterize_trapezoidal({a}, l), InputError);
  EXPECT_THROW(time_parameterize_trapezoidal({a, nan}, l), InputError);
  const Trajectory tr = time_parameterize({a, b}, l);
  EXPECT_THROW(retime(tr, 0.1, {}, l), InputError);
  EXPECT_THROW(retime(tr, -1.0, {b}, l), InputError);
  EXPECT_THROW(retime(tr, 0.1, {Eigen::VectorXd::Zero(2)}, l), InputError);
  EXPECT_THROW(check_trajectory(tr, {a}, l), InputError);  // waypoint count mismatch
}
