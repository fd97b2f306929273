// Executing a plan: every segment timed by planning::time_parameterize, then tracked in Bullet.
#include "dexpbd/core/error.hpp"
#include "dexpbd/planning/trajectory.hpp"
#include "dexpbd/simulation/execution.hpp"

namespace dexpbd::simulation {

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
    TimedPath p;
    if (seg.waypoints.size() == 1) {
      const Eigen::VectorXd q = seg.waypoints.front();
      p.duration = 0.0;
      p.sample = [q](double, Eigen::VectorXd& qo, Eigen::VectorXd& qdo) {
        qo = q;
        qdo.setZero(q.size());
      };
    } else {
      const planning::Trajectory trajectory = planning::time_parameterize(seg.waypoints, limits);
      p.duration = trajectory.duration();
      p.sample = [trajectory](double t, Eigen::VectorXd& qo, Eigen::VectorXd& qdo) {
        trajectory.sample(t, qo, &qdo);
      };
    }
    paths.push_back(std::move(p));
  }
  WorldDescription d = description;
  d.q = plan.segments.front().waypoints.front();
  World world(d, options.world);
  return execute_paths(world, paths, options, &plan.segments, progress);
}

}  // namespace dexpbd::simulation
