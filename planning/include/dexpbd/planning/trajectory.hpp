// Time parameterisation of joint-space paths: jerk-limited, synchronised across all dofs,
// near time-optimal, and extendable while it runs (waypoints appended at the end or the
// not-yet-reached ones changed). Issue 6; docs/trajectory_timing.md.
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

struct TimingOptions {
  /// Waypoints are passed exactly (the trajectory goes through every one of them).
  /// Rest at the first and last waypoint (zero velocity and acceleration).
  /// Sampling step of the limit check in `check_trajectory` [s].
  double check_step = 1e-3;
};

/// A timed trajectory q(t), t in [0, duration()]; passes through every waypoint, respects
/// the limits at every instant. Cheap to copy.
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

  // Implementation data (piecewise polynomial segments); see trajectory.cpp.
  struct Piece;
  std::vector<Piece> pieces_;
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

/// Largest limit violation over a dense sampling (ratio |value| / limit - 1; <= 0 means all
/// limits hold) and the largest distance of the trajectory from a waypoint at its time.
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

}  // namespace dexpbd::planning
