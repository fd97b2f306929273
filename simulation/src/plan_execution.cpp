// Executing a plan: every segment timed by planning::time_parameterize, then tracked in Bullet.
#include <memory>

#include "dexpbd/core/error.hpp"
#include "dexpbd/planning/trajectory.hpp"
#include "dexpbd/simulation/execution.hpp"

namespace dexpbd::simulation {
namespace {

// Points of an object (its frame's origin and 5 cm along each of its axes, both ways) whose
// displacements measure how far the object has moved along a predicted rigid motion.
std::vector<Eigen::Vector3d> probe_points() {
  std::vector<Eigen::Vector3d> out{Eigen::Vector3d::Zero()};
  for (int a = 0; a < 3; ++a) {
    for (const double s : {-0.05, 0.05}) out.push_back(s * Eigen::Vector3d::Unit(a));
  }
  return out;
}

// The press guard of a press segment (ExecutionOptions::press_guard): true once every object
// the plan predicts to move has made its predicted motion, measured from where it was when the
// segment began: progress = sum_i (d_sim_i . d_pred_i) / sum_i |d_pred_i|^2 over the probe
// points' displacements reaches 1. No guard (empty) when no object is predicted to move.
std::function<bool(const World&)> press_guard(const planning::PlanSegment& seg,
                                              const World& world) {
  struct Pushed {
    int index = -1;
    std::vector<Eigen::Vector3d> d_pred;  // per probe point
    double scale = 0.0;                   // sum |d_pred|^2
  };
  std::vector<Pushed> pushed;
  const std::vector<Eigen::Vector3d> probes = probe_points();
  for (int i = 0; i < world.num_objects(); ++i) {
    const auto before = seg.X_WO.find(world.object_name(i));
    const auto after = seg.X_WO_after.find(world.object_name(i));
    if (before == seg.X_WO.end() || after == seg.X_WO_after.end()) continue;
    Pushed p;
    p.index = i;
    for (const Eigen::Vector3d& x : probes) {
      p.d_pred.push_back(after->second * x - before->second * x);
      p.scale += p.d_pred.back().squaredNorm();
    }
    if (p.scale > 1e-10) pushed.push_back(std::move(p));  // moves by more than ~4 um
  }
  if (pushed.empty()) return {};
  // The objects' poses at the first control step of the segment.
  auto start = std::make_shared<std::vector<Eigen::Isometry3d>>();
  return [pushed, probes, start](const World& w) {
    if (start->empty()) {
      for (const Pushed& p : pushed) start->push_back(w.object_pose(p.index));
      return false;
    }
    for (std::size_t k = 0; k < pushed.size(); ++k) {
      const Eigen::Isometry3d X_now = w.object_pose(pushed[k].index);
      double along = 0.0;
      for (std::size_t i = 0; i < probes.size(); ++i) {
        along += (X_now * probes[i] - (*start)[k] * probes[i]).dot(pushed[k].d_pred[i]);
      }
      if (along < pushed[k].scale) return false;
    }
    return true;
  };
}

// Waypoints timed by planning::time_parameterize; one waypoint: held there for no time.
TimedPath timed_path(const std::vector<Eigen::VectorXd>& waypoints,
                     const planning::TimingLimits& limits) {
  TimedPath p;
  if (waypoints.size() == 1) {
    const Eigen::VectorXd q = waypoints.front();
    p.sample = [q](double, Eigen::VectorXd& qo, Eigen::VectorXd& qdo) {
      qo = q;
      qdo.setZero(q.size());
    };
    return p;
  }
  const planning::Trajectory trajectory = planning::time_parameterize(waypoints, limits);
  p.duration = trajectory.duration();
  p.sample = [trajectory](double t, Eigen::VectorXd& qo, Eigen::VectorXd& qdo) {
    trajectory.sample(t, qo, &qdo);
  };
  return p;
}

}  // namespace

SimulatedRun execute_plan(const planning::StrategyPlan& plan, const WorldDescription& description,
                          const ExecutionOptions& options,
                          const std::function<void(int, int)>& progress) {
  if (!description.robot) throw InputError("execute_plan", "the world has no robot");
  const core::KinematicModel& robot = *description.robot;
  if (plan.segments.empty()) throw InputError("plan", "has no segments to execute");
  if (plan.dof_names.size() != static_cast<std::size_t>(robot.num_dofs())) {
    throw InputError("plan: dof_names", "has " + std::to_string(plan.dof_names.size()) +
                                            " dofs, the robot '" + robot.name() + "' " +
                                            std::to_string(robot.num_dofs()));
  }
  for (int d = 0; d < robot.num_dofs(); ++d) {
    if (plan.dof_names[d] != robot.dof_name(d)) {
      throw InputError(
          "plan: dof_names[" + std::to_string(d) + "]",
          "'" + plan.dof_names[d] + "' but the robot's dof is '" + robot.dof_name(d) + "'");
    }
  }
  if (!(options.velocity_scale > 0)) {
    throw InputError("execution options", "velocity_scale must be positive");
  }
  planning::TimingLimits limits = planning::robot_timing_limits(robot, options.default_velocity,
                                                                options.acceleration_per_velocity,
                                                                options.jerk_per_acceleration);
  // The same motions slowed down by 1 / s: v s, a s^2, j s^3.
  const double s = options.velocity_scale;
  limits.velocity *= s;
  limits.acceleration *= s * s;
  limits.jerk *= s * s * s;
  std::vector<TimedPath> paths;
  for (std::size_t i = 0; i < plan.segments.size(); ++i) {
    const planning::PlanSegment& seg = plan.segments[i];
    const std::string where = "plan: segments[" + std::to_string(i) + "]";
    if (seg.waypoints.empty()) throw InputError(where + ".waypoints", "no waypoints");
    for (std::size_t k = 0; k < seg.waypoints.size(); ++k) {
      if (seg.waypoints[k].size() != robot.num_dofs() || !seg.waypoints[k].allFinite()) {
        throw InputError(where + ".waypoints[" + std::to_string(k) + "]",
                         "expected " + std::to_string(robot.num_dofs()) + " finite values");
      }
    }
    TimedPath p = timed_path(seg.waypoints, limits);
    p.retimed_from = [waypoints = seg.waypoints, limits](const Eigen::VectorXd& q) {
      std::vector<Eigen::VectorXd> from = waypoints;
      if ((q - from.front()).cwiseAbs().maxCoeff() > 1e-9) from.insert(from.begin(), q);
      return timed_path(from, limits);
    };
    paths.push_back(std::move(p));
  }
  WorldDescription d = description;
  d.q = plan.segments.front().waypoints.front();
  World world(d, options.world);
  if (options.press_guard) {
    // Presses riding with the object, and with guard_searched_pushes the pushes planned by
    // goal sampling and the tree search (segments predicting no free object's motion get none).
    for (std::size_t i = 0; i < plan.segments.size(); ++i)
      if (plan.segments[i].press || options.guard_searched_pushes)
        paths[i].stop = press_guard(plan.segments[i], world);
  }
  return execute_paths(world, paths, options, &plan.segments, progress);
}

}  // namespace dexpbd::simulation
