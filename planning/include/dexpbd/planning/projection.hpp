// Projection of a robot configuration onto the manifold of a conjunction of task constraints
// (seed paper section 8: the motion planner samples and extends in configuration space and
// projects every new configuration onto the constraint manifold, as CBiRRT does; Berenson,
// Srinivasa, Ferguson, Kuffner, "Manipulation planning on constraint manifolds", ICRA 2009).
// Two methods:
//   - randomized gradient descent (RGD; Stilman, "Task constrained motion planning in robot
//     joint space", IROS 2007, the "RGD" CBiRRT's authors compare against): random perturbations
//     of q, kept when they reduce the violation, with an adaptive step size;
//   - Newton (Berenson et al. 2009, ConstrainConfig): the violated constraints' distances and
//     gradients stacked into a residual and a Jacobian, dq = -J^+ d by damped least squares,
//     backtracking line search, joint-limit clamping with saturated dofs deactivated.
// Both minimise the violation V(q) = sum_i max(0, d_i(q))^2 over the constraints' signed
// distances d_i (squared positive parts: V is C1 where a constraint becomes active, so a
// satisfied constraint's kink does not block the search).
// Method, defaults and measured comparison: docs/projection.md.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "dexpbd/constraints/evaluation.hpp"
#include "dexpbd/constraints/pose_constraints.hpp"
#include "dexpbd/constraints/segment_constraints.hpp"

namespace dexpbd::planning {

/// A constraint taking part in a projection (not owned: it must outlive the Projector).
using ProjectionConstraint =
    std::variant<const constraints::PoseConstraint*, const constraints::ContactConstraint*>;

struct ProjectionOptions {
  enum class Method { kRandomizedGradientDescent, kNewton };
  /// Newton: 2.8-42x faster than RGD at equal or better success on every measured problem
  /// (docs/projection.md).
  Method method = Method::kNewton;
  /// A constraint counts as satisfied at distance <= tolerance [m or rad, the constraint's].
  double tolerance = 1e-4;
  /// Iteration budget per run (a restart starts a new run): 0 = the method's default (Newton 100,
  /// RGD 20000). Newton iterations evaluate gradients and line-search; RGD iterations are one
  /// evaluation without gradient.
  int max_iterations = 0;
  /// When a run ends unsuccessfully (stall, budget), restart from a uniform draw of the moving
  /// dofs (from `rng`), up to this many times. 0: the result stays a local projection of the
  /// start (tree extension); > 0 for goal sampling, where any solution will do.
  int restarts = 0;
  /// Dofs that may move (indices into q, unique); empty = all. The others keep their start value.
  std::vector<int> dofs;
  /// Seed of the Projector's own generator (the project() overload without a generator).
  std::uint64_t seed = 1;

  struct Newton {
    /// Smallest DLS lambda [m or rad]: dq = -J^T (J J^T + lambda^2 I)^-1 e.
    double damping = 1e-3;
    double max_step = 0.3;  ///< largest change of one dof per iteration [rad or m]
    /// Damping search: a step that does not decrease the violation is retried with 4x
    /// the damping, up to this many times, before the projection stalls.
    int line_search_steps = 10;
  } newton;

  struct Rgd {
    double initial_step = 0.1;  ///< perturbation size: each moving dof changes by U(-s, s)
    double max_step = 0.5;      ///< the step never grows beyond [rad or m]
    double min_step = 1e-7;     ///< the projection stalls (fails) when the step shrinks below
    double grow = 2.0;          ///< step factor after an improvement
    double shrink = 0.84;       ///< step factor after a failed perturbation (~1/5 success rule)
  } rgd;
};

/// Per constraint, accumulated over a Projector's calls.
struct ConstraintStatistics {
  int attempts = 0;  ///< projections the constraint took part in
  int failures = 0;  ///< failed projections that ended with this constraint violated
};

struct ProjectionResult {
  bool success = false;           ///< every constraint at distance <= tolerance
  Eigen::VectorXd q;              ///< final configuration (within joint limits), size num_dofs
  int iterations = 0;             ///< summed over restarts
  int restarts = 0;               ///< restarts used
  double max_distance = 0.0;      ///< max over constraints of the final distance
  std::vector<double> distances;  ///< final distance per constraint (constructor order)
  std::string message;            ///< why it stopped, naming the violated constraints on failure
};

/// Projects configurations onto the set where all its constraints hold. Constraints sharing no
/// moving dof are projected as independent groups. Joint limits: each
/// iterate is clamped to the model's position limits; continuous joints are wrapped to
/// [-pi, pi). Dofs on which no constraint depends at the start (all-zero gradient columns) are
/// not moved. Not thread-safe (statistics and workspace): one Projector per thread.
class Projector {
 public:
  /// Throws InputError for a null constraint, a pose constraint whose frames do not resolve on
  /// the robot, or invalid options (tolerance < 0, max_iterations < 0, dofs out of range or
  /// repeated, non-positive step sizes or damping).
  Projector(const constraints::ConstraintEvaluator& evaluator,
            std::vector<ProjectionConstraint> constraints, ProjectionOptions options = {});

  /// Projects start.q (clamped into the limits first); the rest of `start` (base pose, objects)
  /// is held fixed. `rng` drives RGD (Newton does not draw). Precondition (DEXPBD_DEMAND):
  /// start.q.size() == num_dofs. Failure (conflicting or unreachable constraints, iteration
  /// budget, stall) is reported in the result, never thrown.
  ProjectionResult project(const constraints::WorldState& start, constraints::EvaluationData& data,
                           std::mt19937_64& rng);
  /// As above with the Projector's generator (seeded by options.seed at construction).
  ProjectionResult project(const constraints::WorldState& start, constraints::EvaluationData& data);

  /// Per constraint (constructor order), accumulated over all project() calls.
  const std::vector<ConstraintStatistics>& statistics() const { return statistics_; }
  void reset_statistics();

  const ProjectionOptions& options() const { return options_; }
  const std::vector<ProjectionConstraint>& constraints() const { return constraints_; }
  /// Distances of every constraint at `state` (no gradient), constructor order.
  std::vector<double> distances(const constraints::WorldState& state,
                                constraints::EvaluationData& data) const;

 private:
  // Evaluates the constraints of group_ at state_.q into distance_ (and gradient_ rows when asked);
  // returns the violation V.
  double evaluate(constraints::EvaluationData& data, bool with_gradient);
  double worst() const;  // max distance over group_ (-inf when empty)
  void enforce_limits(Eigen::VectorXd& q) const;
  void robot_randomize(std::mt19937_64& rng);
  // Newton rows of the violated constraints into rows_J_ / e_; returns their number.
  int newton_rows(constraints::EvaluationData& data);
  // The damped least-squares step on the active dofs into dq_.
  void newton_step(int m, double lambda);
  void newton(constraints::EvaluationData& data, ProjectionResult& result);
  void rgd(constraints::EvaluationData& data, std::mt19937_64& rng, ProjectionResult& result);

  // Pose constraint i at `state`: distance, and (gradient != nullptr) its gradient row, from
  // the frame cache (learned graphs: thousands of constraints on a few dozen frames).
  double pose_distance(int i, const constraints::WorldState& state,
                       constraints::EvaluationData& data, Eigen::RowVectorXd* gradient) const;
  // World pose (and Jacobian when asked) of unique frame f at the cache's configuration.
  const Eigen::Isometry3d& cached_pose(int f, const constraints::WorldState& state,
                                       constraints::EvaluationData& data, bool jacobian) const;
  void invalidate_frames() const { ++epoch_; }

  const constraints::ConstraintEvaluator& evaluator_;
  std::vector<ProjectionConstraint> constraints_;
  // Unique resolved frames of the pose constraints and each constraint's (a, b) indices
  // (-1 for contacts), with per-configuration caches stamped by epoch_.
  std::vector<constraints::ResolvedFrame> frames_;
  std::vector<std::pair<int, int>> frame_of_;
  mutable std::vector<Eigen::Isometry3d> X_WF_;
  mutable std::vector<core::Matrix6X> J_WF_;
  mutable std::vector<long> pose_epoch_, jacobian_epoch_;
  mutable long epoch_ = 0;
  Eigen::RowVectorXd gradient_row_;
  Eigen::VectorXd cache_q_;  // configuration the cache was filled at (evaluate())
  ProjectionOptions options_;
  std::vector<ConstraintStatistics> statistics_;
  std::mt19937_64 rng_;
  std::vector<int> movable_;  // options dofs (all when empty)

  // Workspace (sized at construction).
  constraints::WorldState state_;
  Eigen::VectorXd distance_;  // per constraint
  Eigen::MatrixXd gradient_;  // constraints x num_dofs
  std::vector<int> group_;    // constraints being projected (one independent group)
  std::vector<int> active_;   // dofs the group moves
  std::vector<std::pair<constraints::ResolvedFrame, constraints::ResolvedFrame>> resolved_;
  Eigen::MatrixXd rows_J_, J_, JJt_, JtJ_;  // Newton rows (all dofs), active columns, J J^T, J^T J
  core::Matrix6X J_a_, J_b_;
  Eigen::VectorXd e_, y_, step_, dq_, q_try_;
  std::vector<int> cols_, kept_;
};

}  // namespace dexpbd::planning
