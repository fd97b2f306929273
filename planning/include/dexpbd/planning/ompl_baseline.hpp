// OMPL baseline for constrained planning (issue 5): the same CbirrtProblem solved with OMPL's
// own constrained-planning framework (Kingston, Moll, Kavraki, "Exploring implicit spaces for
// constrained sampling-based planning", IJRR 2019) and RRTConnect, so that `dexpbd bench plan`
// can compare CBiRRT (planning/cbirrt.hpp) with an off-the-shelf planner on identical input.
//
// Mapping: the ambient space is a RealVectorStateSpace over the planned dofs (bounds = joint
// limits); the path constraints become one ompl::base::Constraint of ambient dimension = planned
// dofs and co-dimension = number of path constraints, whose function is each constraint's
// positive distance max(0, d) ("distance to the region, zero inside") and whose Jacobian rows are
// the evaluator's analytic gradients restricted to the planned dofs (zero rows inside the
// region). A ProjectedStateSpace + ConstrainedSpaceInformation project samples and interpolate
// along the manifold (geodesic steps of `delta`); validity = joint limits + core::in_collision.
// Without path constraints the planner is plain RRTConnect on the RealVectorStateSpace.
// Details, options and measured results against CBiRRT: docs/ompl_baseline.md.
#pragma once

#include <cstdint>

#include "dexpbd/planning/cbirrt.hpp"

namespace dexpbd::planning {

struct OmplBaselineOptions {
  double time_limit = 5.0;  ///< [s] for RRTConnect's solve()
  /// RRTConnect range (longest extension per step) [rad or m]; 0 = OMPL's default
  /// (0.2 x the maximum extent of the planned dofs' box).
  double range = 0.0;
  /// Constraint::setTolerance: a state is on the manifold when ||max(0, d)|| <= tolerance
  /// [m or rad] (so every constraint is within it). Same default as the Projector.
  double tolerance = 1e-4;
  /// Constraint::setMaxIterations: Newton iterations of OMPL's projection (OMPL default 50).
  int projection_iterations = 50;
  /// ConstrainedStateSpace::setDelta: step of the discrete geodesic between two states [rad or
  /// m]; every geodesic state is projected and validity-checked, so it is also the collision
  /// resolution of constrained motions (OMPL default 0.05).
  double delta = 0.05;
  /// ConstrainedStateSpace::setLambda (> 1): a geodesic step may be at most lambda x delta long
  /// and the whole geodesic at most lambda x the straight distance (OMPL default 2).
  double lambda = 2.0;
  /// Unconstrained problems: discrete motion-check resolution [rad or m]; 0 = 0.01 (CBiRRT's
  /// default, step_size / 5).
  double collision_resolution = 0.0;
  /// OMPL's PathSimplifier (shortcutting, smoothing) after a solution, with its own budget.
  /// Off by default so the planning times compare with CBiRRT's tree search; it draws from an
  /// OMPL RNG that `seed` does not control (see docs).
  bool simplify = false;
  double simplify_time_limit = 1.0;  ///< [s]
  /// PathGeometric::interpolate(): insert states so that no edge is longer than the space's
  /// validity resolution (constrained: geodesic states, `delta` apart). Off: the tree nodes.
  bool interpolate = false;
  /// Seeds the state samplers (their RNG local seed); see docs/ompl_baseline.md on
  /// determinism and why ompl::RNG::setSeed (process-global) is not used.
  std::uint64_t seed = 1;
};

/// Plans problem.start.q -> one of problem.goals with OMPL (ProjectedStateSpace + RRTConnect).
/// Fills of CbirrtResult: status, message (dropped goals, OMPL status), path (full robot,
/// start first, a goal last), goal_index, planning_time, shortcut_time (= simplification),
/// start_tree_size / goal_tree_size (PlannerData), length_before_shortcut, length,
/// validity_checks, projections / projection_failures (calls of the constraint's projection)
/// and projection_statistics (per constraint: attempts = projections, failures = failed
/// projections that ended with it violated). iterations stays 0 (RRTConnect does not report
/// it). Throws InputError for what plan_cbirrt rejects in the problem (missing evaluator, sizes,
/// dofs, one-sided collision input, unknown attached objects or links, no goals) and for invalid
/// options (time limits <= 0, range < 0, tolerance <= 0, projection_iterations <= 0, delta <= 0,
/// lambda <= 1, collision_resolution < 0). An invalid start, no valid goal and the time limit
/// end in a result status. Not thread-safe with respect to OMPL's global state (its log and
/// seed generator); the problem's evaluator is only read.
CbirrtResult plan_ompl_baseline(const CbirrtProblem& problem,
                                const OmplBaselineOptions& options = {});

}  // namespace dexpbd::planning
