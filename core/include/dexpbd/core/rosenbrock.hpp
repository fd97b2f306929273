// Rosenbrock's method of rotating coordinates: a derivative-free local minimiser.
//
// H. H. Rosenbrock, "An automatic method for finding the greatest or least value of a
// function", The Computer Journal 3(3), 175-184, 1960. The seed (003, section 6) fits the
// constraint regions and aligns the human and robot hand workspaces with it.
//
// Each stage tries a step s_i along every search direction d_i in turn: a success (a value not
// above the current one, as in the paper; equal values let the search cross plateaus and
// ties of non-smooth functions such as max_i |x_i|) keeps the trial point and multiplies the step
// by the expansion alpha, a failure multiplies it by -beta (contraction and reversal). A stage ends
// when every direction has seen a success followed by a failure; the directions are then rotated
// towards the total progress of the stage, A_i = sum_{j >= i} lambda_j d_j (lambda_j the summed
// successful steps along d_j), and re-orthonormalised by Gram-Schmidt.
//
// The search runs in coordinates scaled by the initial steps (x = x0 + diag(initial_step) y),
// so the rotation and the step tolerance are free of the coordinates' units. Non-finite values
// of the objective and trial points outside the optional bounds count as failed steps, which
// is how Rosenbrock treated constraints; the objective may therefore return +infinity for
// infeasible points. The method is deterministic.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string_view>

namespace dexpbd::core {

struct RosenbrockOptions {
  /// Initial step length per coordinate (units of x), all > 0. Empty: 0.1 for every coordinate.
  /// A single entry applies to every coordinate.
  Eigen::VectorXd initial_step;
  /// Step multiplier after a success, > 1 (Rosenbrock: 3).
  double expansion = 3.0;
  /// Step multiplier magnitude after a failure, in (0, 1) (Rosenbrock: 0.5).
  double contraction = 0.5;
  /// Converged when every step length is below step_tolerance times its initial length
  /// (dimensionless, > 0).
  double step_tolerance = 1e-8;
  /// Converged when a whole stage lowers f by less than this (units of f, >= 0; 0 disables).
  double function_tolerance = 0.0;
  /// Hard budget of objective evaluations, including the one at the start (>= 1).
  int max_evaluations = 10000;
  /// Budget of stages (rotations of the directions), >= 1.
  int max_stages = 100000;
  /// Optional box bounds on x (both empty, or both of x's size with lower <= upper). Trials
  /// outside count as failures; the start must lie inside.
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;
};

enum class RosenbrockStatus {
  kConverged,       ///< step_tolerance or function_tolerance met
  kMaxEvaluations,  ///< evaluation budget used up
  kMaxStages,       ///< stage budget used up
  kNonFiniteStart,  ///< f(x0) is not finite; x = x0 is returned
};

std::string_view to_string(RosenbrockStatus status);

struct RosenbrockResult {
  RosenbrockStatus status = RosenbrockStatus::kConverged;
  Eigen::VectorXd x;    ///< best point found
  double f = 0.0;       ///< f(x)
  int evaluations = 0;  ///< objective evaluations used (<= max_evaluations)
  int stages = 0;       ///< completed stages (direction rotations)
};

using Objective = std::function<double(const Eigen::VectorXd&)>;

/// Minimises `f` from `x0` with Rosenbrock's method.
/// Throws InputError (element "RosenbrockOptions.<field>") if an option breaks its rule above
/// or x0 is empty, non-finite or outside the bounds. Precondition (DEXPBD_DEMAND): f is
/// callable.
RosenbrockResult minimize_rosenbrock(const Objective& f, const Eigen::VectorXd& x0,
                                     const RosenbrockOptions& options = {});

}  // namespace dexpbd::core
