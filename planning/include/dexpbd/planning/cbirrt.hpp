// CBiRRT: constrained bidirectional RRT (seed paper section 8; Berenson, Srinivasa, Ferguson,
// Kuffner, "Manipulation planning on constraint manifolds", ICRA 2009). Two trees, rooted at the
// start and at the goal configurations, grow towards uniform samples by constrained extension:
// small joint-space steps, each projected onto the path constraints' manifold (Projector, damped
// Newton by default) and checked for joint limits and collision along the motion. After each
// extension of one tree the other greedily extends towards the new node; the trees swap roles.
// A found path is shortened by constrained shortcutting (the same extension between two
// waypoints, kept when it arrives and is shorter).
//
// Built on OMPL's infrastructure: a RealVectorStateSpace over the planned dofs (bounds = joint
// limits), a StateValidityChecker (limits + core::in_collision), SpaceInformation's discrete
// motion validator (or core's certified check_motion), NearestNeighbors structures for the
// trees and a PlannerTerminationCondition for the time limit. Algorithm, options and measured
// results: docs/cbirrt.md.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "dexpbd/constraints/evaluation.hpp"
#include "dexpbd/core/collision.hpp"
#include "dexpbd/planning/projection.hpp"

namespace dexpbd::planning {

/// What to plan. Pointers are not owned and must outlive plan_cbirrt().
struct CbirrtProblem {
  /// Evaluates the path constraints (and owns the robot model). Required.
  const constraints::ConstraintEvaluator* evaluator = nullptr;
  /// Constraints every waypoint must satisfy (within CbirrtOptions::projection.tolerance).
  /// Empty: unconstrained planning (plain bidirectional RRT with connect).
  std::vector<ProjectionConstraint> path_constraints;
  /// Start state: q (full robot, size num_dofs) and the base pose, objects and table the
  /// constraints refer to. Dofs not planned keep their start value along the whole path.
  constraints::WorldState start;
  /// Goal configurations (full robot, size num_dofs), e.g. from a goal sampler: they must
  /// already satisfy the goal constraints; the planner checks them against the path
  /// constraints, limits and collision and drops invalid ones (reported in the result message).
  /// Their non-planned dofs are replaced by the start's.
  std::vector<Eigen::VectorXd> goals;
  /// Planned dofs (indices into q, unique), e.g. dof_groups().at("right_arm") + "right_hand";
  /// empty = all dofs.
  std::vector<int> dofs;
  /// Collision geometry of the evaluator's robot and the static world (table, objects,
  /// obstacles). Both null: no collision checking (limits only). Free objects are obstacles at
  /// start.X_WO (by body name; bodies not listed there keep their CollisionWorld pose). Held
  /// objects: every start.attached entry names a body of the collision world, which then moves with
  /// its link (X_WO = X_WL X_LO) and is not checked against that link nor the links in
  /// attached_touch_links (e.g. the fingers holding it). The held body is checked against the robot
  /// only, not against other world bodies.
  const core::CollisionModel* collision_model = nullptr;
  const core::CollisionWorld* collision_world = nullptr;
  core::CollisionOptions collision_options;  ///< self / world / padding
  std::vector<int> attached_touch_links;     ///< robot link indices
  /// (robot link, world body name) pairs not checked for collision, e.g. the finger pushing a
  /// free object during the arc (physics, not the planner, decides how the object moves).
  std::vector<std::pair<int, std::string>> allowed_contacts;
};

struct CbirrtOptions {
  /// Longest edge between consecutive waypoints, Euclidean over the planned dofs [rad or m].
  /// An extension step moves at most this far before projection; a projected step that ends
  /// farther than this from its parent is retried with half the step (twice), then rejected.
  double step_size = 0.05;
  /// A projected step shorter than this fraction of step_size (and not arriving) ends the
  /// extension: without it a tree crawls along a constraint boundary in tiny steps.
  double min_step_ratio = 0.1;
  /// How an edge is checked: kDiscrete = states at most collision_resolution apart (OMPL
  /// DiscreteMotionValidator, through the validity checker); kContinuous = core::check_motion
  /// (certified conservative advancement, no contact missed; not with held objects).
  enum class MotionCheck { kDiscrete, kContinuous };
  MotionCheck motion_check = MotionCheck::kDiscrete;
  /// kDiscrete resolution [rad or m]. 0 = step_size / 5.
  double collision_resolution = 0.0;
  /// kContinuous: clearance and step limit of core::check_motion.
  core::MotionCheckOptions continuous;
  double time_limit = 5.0;  ///< [s] for the tree search (shortcutting has its own budget)
  int max_iterations = 0;   ///< tree-search iterations (sample + extend + connect); 0 = unlimited
  /// Constrained shortcutting after a solution: attempts (0 = off) and its own time budget [s].
  int shortcut_iterations = 100;
  double shortcut_time_limit = 1.0;
  /// Nearest-neighbour structure of the trees (both exact; GNAT for large trees).
  enum class NearestNeighbors { kGnat, kLinear };
  NearestNeighbors nearest_neighbors = NearestNeighbors::kGnat;
  /// Projection onto the path constraints (method, tolerance, budget). `dofs` is overwritten by
  /// the planned dofs and `restarts` by 0 (an extension step is a local projection).
  ProjectionOptions projection;
  /// Seed of the planner's std::mt19937_64 (samples, shortcut picks). OMPL's global RNG is not
  /// used for any decision: nearest-neighbour queries are exact, so the GNAT's internal random
  /// pivots do not change the result. Same seed, same problem: same path.
  std::uint64_t seed = 1;
};

enum class CbirrtStatus {
  kSolved,   ///< path found
  kTimeout,  ///< time limit reached without a path
  kNoPlan,   ///< no valid start or goal, or iteration limit reached; see message
};
std::string to_string(CbirrtStatus status);

struct CbirrtResult {
  CbirrtStatus status = CbirrtStatus::kNoPlan;
  std::string message;  ///< reason (no plan, timeout) and dropped goals
  /// Waypoints (full robot configurations, start first, a goal last); empty unless solved.
  std::vector<Eigen::VectorXd> path;
  int goal_index = -1;                  ///< which of CbirrtProblem::goals the path reaches
  double planning_time = 0.0;           ///< [s] tree search
  double shortcut_time = 0.0;           ///< [s]
  int iterations = 0;                   ///< tree-search iterations
  int start_tree_size = 0;              ///< nodes, including the root
  int goal_tree_size = 0;               ///< nodes, including the goal roots
  double length_before_shortcut = 0.0;  ///< Euclidean over the planned dofs
  double length = 0.0;                  ///< final path length
  int shortcuts_accepted = 0;
  /// Extension steps: projections run, projections failed, steps rejected (projection too far
  /// or moved back, invalid state, invalid motion).
  int projections = 0;
  int projection_failures = 0;
  int rejected_steps = 0;
  int validity_checks = 0;  ///< StateValidityChecker calls (states along edges included)
  /// Per path constraint (problem order), from the Projector: attempts and failures.
  std::vector<ConstraintStatistics> projection_statistics;
};

/// Plans from problem.start.q to one of problem.goals. Throws InputError for a missing
/// evaluator, sizes that do not match the robot, dofs out of range or repeated, only one of
/// collision_model / collision_world, an attached object that is not a world body or a bad link, no
/// goals, or invalid options (step_size <= 0, min_step_ratio outside [0, 1), collision_resolution <
/// 0, time limits <= 0, negative iteration counts), and as the Projector does for bad constraints.
/// An invalid start, no valid goal, the time or the iteration limit end in a result status, never
/// an exception.
CbirrtResult plan_cbirrt(const CbirrtProblem& problem, const CbirrtOptions& options = {});

/// Sum of Euclidean distances between consecutive waypoints over `dofs` (empty = all).
double path_length(const std::vector<Eigen::VectorXd>& path, const std::vector<int>& dofs = {});

}  // namespace dexpbd::planning
