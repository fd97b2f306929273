// Time parameterisation of joint-space paths: jerk-limited, synchronised across all dofs,
// near time-optimal, and extendable while it runs (waypoints appended at the end or the
// not-yet-reached ones changed). Issue 6; docs/trajectory_timing.md.
//
// Method: a C2 piecewise-quintic (Hermite) spline through every waypoint. Knot velocities and
// accelerations minimise the integral of squared jerk for the given segment durations (or, as
// an option, are shape-preserving); they are homogeneous in the segment durations, so scaling all
// durations by c scales velocity by 1/c, acceleration by 1/c^2 and jerk by 1/c^3. The durations are
// optimised segment by segment (each one shrunk or stretched until one of its limits is exactly
// active) and a final global scale guarantees every limit, evaluated analytically (exact extrema of
// the polynomials).
//
// Model/data split: `TimingLimits` + `TimingOptions` in, `Trajectory` out. All quantities SI
// (rad, rad/s, rad/s^2, rad/s^3; metres for prismatic dofs).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "dexpbd/core/model.hpp"

namespace dexpbd::planning {

/// Per-dof kinematic limits (all entries > 0).
struct TimingLimits {
  Eigen::VectorXd velocity;
  Eigen::VectorXd acceleration;
  Eigen::VectorXd jerk;
};

/// Limits of a robot: velocity from its URDF (`KinematicModel::velocity_limits()`; a dof
/// without one gets `default_velocity`), acceleration = `acceleration_per_velocity` x velocity,
/// jerk = `jerk_per_acceleration` x acceleration (configurable; defaults documented in
/// docs/trajectory_timing.md).
TimingLimits robot_timing_limits(const core::KinematicModel& robot, double default_velocity = 1.0,
                                 double acceleration_per_velocity = 4.0,
                                 double jerk_per_acceleration = 10.0);

/// How the spline's velocities and accelerations at the interior waypoints are chosen (both
/// rules are homogeneous in the segment durations, see the top of this file).
enum class KnotRule {
  /// Minimise the integral of squared jerk over the whole spline for the current durations
  /// (a block-tridiagonal solve; default, shortest trajectories). A dof may overshoot its
  /// waypoint values between two waypoints.
  kMinimumJerk,
  /// Shape-preserving: PCHIP velocities (zero where a dof reverses), accelerations as finite
  /// differences of the knot velocities. Each dof stays (almost) between its neighbouring
  /// waypoint values; slower.
  kShapePreserving,
  /// As kShapePreserving with zero acceleration at every waypoint.
  kShapePreservingZeroAcceleration,
};

struct TimingOptions {
  /// Waypoints are passed exactly (the trajectory goes through every one of them).
  /// Rest at the first and last waypoint (zero velocity and acceleration).
  /// Sampling step of the limit check in `check_trajectory` [s].
  double check_step = 1e-3;
  /// Local duration-optimisation sweeps (each sweep: every segment rescaled so that its most
  /// constrained limit is exactly active); stops earlier when all segments are within
  /// `tolerance` of active. The final global scale makes the result feasible regardless.
  int max_iterations = 12;
  double tolerance = 1e-2;
  KnotRule knot_rule = KnotRule::kMinimumJerk;
  /// Limits are met with this relative margin (>= 0): the trajectory uses at most
  /// limit / (1 + margin).
  double limit_margin = 1e-9;
};

/// A timed trajectory q(t), t in [0, duration()]; passes through every waypoint, respects
/// the limits at every instant. Piecewise polynomial (degree <= 5), all pieces share their
/// breakpoints across dofs. Cheap to copy (flat arrays).
class Trajectory {
 public:
  Trajectory() = default;

  double duration() const;
  int dofs() const;
  /// Times at which the waypoints are passed (first 0, last duration()).
  const std::vector<double>& waypoint_times() const;

  /// Position, and optionally velocity / acceleration / jerk, at time t (clamped to
  /// [0, duration()]).
  void sample(double t, Eigen::VectorXd& q, Eigen::VectorXd* qd = nullptr,
              Eigen::VectorXd* qdd = nullptr, Eigen::VectorXd* qddd = nullptr) const;

  /// Number of polynomial pieces and their breakpoints (size num_pieces() + 1; first 0, last
  /// duration()). Phase boundaries of the profile are breakpoints.
  int num_pieces() const { return static_cast<int>(breaks_.size()) - 1; }
  const std::vector<double>& breakpoints() const { return breaks_; }
  /// Coefficients of piece p for dof j: q(t) = sum_k c[k] (t - breaks[p])^k, k = 0..5.
  const double* coefficients(int piece, int dof) const {
    return coeffs_.data() + (static_cast<std::size_t>(piece) * dofs_ + dof) * 6;
  }

 private:
  friend struct TrajectoryBuilder;
  std::vector<double> breaks_;
  std::vector<double> coeffs_;  // piece-major, then dof, 6 coefficients each
  std::vector<double> waypoint_times_;
  int dofs_ = 0;
};

/// Times a path of joint-space waypoints (>= 2, all of size limits.velocity.size(), no NaN;
/// otherwise InputError naming the waypoint). Starts and ends at rest.
Trajectory time_parameterize(const std::vector<Eigen::VectorXd>& waypoints,
                             const TimingLimits& limits, const TimingOptions& options = {});

/// Baseline for bench/: per segment a synchronised trapezoidal velocity profile (velocity and
/// acceleration limits, infinite jerk), stopping at every waypoint.
Trajectory time_parameterize_trapezoidal(const std::vector<Eigen::VectorXd>& waypoints,
                                         const TimingLimits& limits);

/// Re-times a running trajectory from time `t_switch` on (appending waypoints, or changing the
/// ones not reached yet): the result equals `running` on [0, t_switch], continues from its
/// state (q, qd, qdd) at t_switch (position, velocity and acceleration continuous), passes
/// through `remaining` (>= 1 waypoint, in order) and ends at rest there. Its waypoint_times()
/// are those of `running` up to t_switch followed by the times of `remaining`. `feasible` is
/// false when no spline from that state met all limits (then the limits are exceeded by the
/// reported ratio; never happens when running was timed with the same limits in tests).
struct RetimeResult {
  Trajectory trajectory;
  bool feasible = true;
  double worst_ratio = 0.0;   ///< largest |value| / limit over the new part (<= 1 when feasible)
  int reached_waypoints = 0;  ///< waypoints of `running` passed at or before t_switch
};
RetimeResult retime(const Trajectory& running, double t_switch,
                    const std::vector<Eigen::VectorXd>& remaining, const TimingLimits& limits,
                    const TimingOptions& options = {});

/// Convenience wrapper that keeps the waypoint list of a running trajectory: `append` adds
/// waypoints at the end, `replace_remaining` swaps the ones not reached yet, both re-timing
/// from the current time t with q, qd, qdd continuous.
class OnlineTimer {
 public:
  OnlineTimer(std::vector<Eigen::VectorXd> waypoints, TimingLimits limits,
              TimingOptions options = {});
  const Trajectory& trajectory() const { return trajectory_; }
  /// Waypoints passed so far plus the planned ones, in order (matches waypoint_times()).
  const std::vector<Eigen::VectorXd>& waypoints() const { return waypoints_; }
  /// Index of the first waypoint not yet reached at time t.
  int next_waypoint(double t) const;
  /// Returns false when the re-timed part could not meet the limits (see RetimeResult).
  bool append(double t, const std::vector<Eigen::VectorXd>& more);
  bool replace_remaining(double t, const std::vector<Eigen::VectorXd>& remaining);

 private:
  std::vector<Eigen::VectorXd> waypoints_;
  TimingLimits limits_;
  TimingOptions options_;
  Trajectory trajectory_;
};

/// Largest limit violation over a dense sampling (ratio |value| / limit - 1; <= 0 means all
/// limits hold) and the largest distance of the trajectory from a waypoint at its time.
/// The breakpoints are sampled too (from both sides); an acceleration jump at a breakpoint
/// (infinite jerk, e.g. the trapezoidal baseline) gives worst_jerk_ratio = +infinity.
struct TrajectoryCheck {
  double worst_velocity_ratio = 0.0;
  double worst_acceleration_ratio = 0.0;
  double worst_jerk_ratio = 0.0;
  double max_waypoint_error = 0.0;
  bool ok(double tolerance = 1e-6) const;
};
TrajectoryCheck check_trajectory(const Trajectory& trajectory,
                                 const std::vector<Eigen::VectorXd>& waypoints,
                                 const TimingLimits& limits, double step = 1e-3);

/// The same ratios computed exactly: the extrema of every polynomial piece (roots of its
/// derivatives), no sampling. Waypoint error as in check_trajectory.
TrajectoryCheck check_trajectory_analytic(const Trajectory& trajectory,
                                          const std::vector<Eigen::VectorXd>& waypoints,
                                          const TimingLimits& limits);

}  // namespace dexpbd::planning
