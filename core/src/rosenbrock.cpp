#include "dexpbd/core/rosenbrock.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "dexpbd/core/error.hpp"

namespace dexpbd::core {
namespace {

constexpr const char* kWhere = "RosenbrockOptions";

void require(bool ok, const std::string& field, const std::string& rule) {
  if (!ok) throw InputError(std::string(kWhere) + "." + field, rule);
}

bool all_finite(const Eigen::VectorXd& v) { return v.allFinite(); }

// Rotates the directions towards the stage's progress (Rosenbrock 1960, eq. 1) and
// re-orthonormalises them by Gram-Schmidt. A direction along which nothing was gained makes
// A_i equal to A_{i+1}; such a dependent vector is replaced by the old direction, then by a
// coordinate axis, so that the set always stays a basis.
void rotate_directions(const Eigen::VectorXd& lambda, Eigen::MatrixXd& D) {
  const Eigen::Index n = D.cols();
  Eigen::MatrixXd A(n, n);
  Eigen::VectorXd tail = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    tail += lambda(i) * D.col(i);
    A.col(i) = tail;
  }
  const double scale = std::max(A.col(0).norm(), 1e-300);
  Eigen::MatrixXd Q(n, n);
  const auto orthogonalise = [&](Eigen::VectorXd v, Eigen::Index i, double reference) {
    // Two passes of classical Gram-Schmidt keep the basis orthogonal to round-off.
    for (int pass = 0; pass < 2; ++pass) {
      for (Eigen::Index k = 0; k < i; ++k) v -= Q.col(k).dot(v) * Q.col(k);
    }
    const double norm = v.norm();
    return std::make_pair(v, norm > 1e-10 * reference ? norm : 0.0);
  };
  for (Eigen::Index i = 0; i < n; ++i) {
    auto [v, norm] = orthogonalise(A.col(i), i, scale);
    if (norm == 0.0) std::tie(v, norm) = orthogonalise(D.col(i), i, 1.0);
    for (Eigen::Index k = 0; norm == 0.0 && k < n; ++k) {
      std::tie(v, norm) = orthogonalise(Eigen::VectorXd::Unit(n, k), i, 1.0);
    }
    DEXPBD_DEMAND(norm > 0.0, "Rosenbrock: no independent direction left at " << i);
    Q.col(i) = v / norm;
  }
  D = Q;
}

}  // namespace

std::string_view to_string(RosenbrockStatus status) {
  switch (status) {
    case RosenbrockStatus::kConverged:
      return "converged";
    case RosenbrockStatus::kMaxEvaluations:
      return "max_evaluations";
    case RosenbrockStatus::kMaxStages:
      return "max_stages";
    case RosenbrockStatus::kNonFiniteStart:
      return "non_finite_start";
  }
  return "unknown";
}

RosenbrockResult minimize_rosenbrock(const Objective& f, const Eigen::VectorXd& x0,
                                     const RosenbrockOptions& options) {
  DEXPBD_DEMAND(static_cast<bool>(f), "minimize_rosenbrock: the objective is empty");
  const Eigen::Index n = x0.size();
  if (n == 0) throw InputError("minimize_rosenbrock: x0", "expected at least one coordinate");
  if (!all_finite(x0)) throw InputError("minimize_rosenbrock: x0", "expected finite numbers");

  Eigen::VectorXd step0;
  if (options.initial_step.size() == 0) {
    step0 = Eigen::VectorXd::Constant(n, 0.1);
  } else if (options.initial_step.size() == 1) {
    step0 = Eigen::VectorXd::Constant(n, options.initial_step(0));
  } else {
    require(options.initial_step.size() == n, "initial_step",
            "expected 0, 1 or " + std::to_string(n) + " entries, got " +
                std::to_string(options.initial_step.size()));
    step0 = options.initial_step;
  }
  require(all_finite(step0) && (step0.array() > 0.0).all(), "initial_step",
          "every initial step must be a finite number > 0");
  require(std::isfinite(options.expansion) && options.expansion > 1.0, "expansion",
          "must be > 1 (Rosenbrock: 3)");
  require(
      std::isfinite(options.contraction) && options.contraction > 0.0 && options.contraction < 1.0,
      "contraction", "must lie in (0, 1) (Rosenbrock: 0.5)");
  require(std::isfinite(options.step_tolerance) && options.step_tolerance > 0.0, "step_tolerance",
          "must be a finite number > 0");
  require(std::isfinite(options.function_tolerance) && options.function_tolerance >= 0.0,
          "function_tolerance", "must be a finite number >= 0");
  require(options.max_evaluations >= 1, "max_evaluations", "must be >= 1");
  require(options.max_stages >= 1, "max_stages", "must be >= 1");
  const bool bounded = options.lower.size() != 0 || options.upper.size() != 0;
  if (bounded) {
    require(options.lower.size() == n && options.upper.size() == n, "lower/upper",
            "expected both empty or both with " + std::to_string(n) + " entries");
    require(!options.lower.hasNaN() && !options.upper.hasNaN() &&
                (options.lower.array() <= options.upper.array()).all(),
            "lower/upper", "expected lower <= upper in every coordinate (no NaN)");
    require(
        (x0.array() >= options.lower.array()).all() && (x0.array() <= options.upper.array()).all(),
        "lower/upper", "the start x0 lies outside the bounds");
  }

  RosenbrockResult result;
  result.x = x0;
  result.f = f(x0);
  result.evaluations = 1;
  if (!std::isfinite(result.f)) {
    result.status = RosenbrockStatus::kNonFiniteStart;
    return result;
  }

  // Search in scaled coordinates y, x = x0 + step0 .* y: every initial step is 1.
  Eigen::MatrixXd D = Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd step = Eigen::VectorXd::Ones(n);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd y_trial(n);
  Eigen::VectorXd x_trial(n);
  Eigen::VectorXd lambda(n);
  std::vector<char> succeeded(static_cast<std::size_t>(n));
  std::vector<char> failed_after_success(static_cast<std::size_t>(n));

  const auto small_steps = [&] { return (step.array().abs() < options.step_tolerance).all(); };

  while (true) {
    lambda.setZero();
    std::fill(succeeded.begin(), succeeded.end(), 0);
    std::fill(failed_after_success.begin(), failed_after_success.end(), 0);
    const double f_stage_start = result.f;
    Eigen::Index finished = 0;  // directions with a success followed by a failure
    while (finished < n) {
      if (small_steps()) {
        result.status = RosenbrockStatus::kConverged;
        return result;
      }
      for (Eigen::Index i = 0; i < n; ++i) {
        if (result.evaluations >= options.max_evaluations) {
          result.status = RosenbrockStatus::kMaxEvaluations;
          return result;
        }
        y_trial = y + step(i) * D.col(i);
        x_trial = x0 + step0.cwiseProduct(y_trial);
        bool success = false;
        double f_trial = std::numeric_limits<double>::infinity();
        const bool inside = !bounded || ((x_trial.array() >= options.lower.array()).all() &&
                                         (x_trial.array() <= options.upper.array()).all());
        if (inside) {
          f_trial = f(x_trial);
          ++result.evaluations;
          success = std::isfinite(f_trial) && f_trial <= result.f;
        }
        const auto k = static_cast<std::size_t>(i);
        if (success) {
          // An equal value moves without expanding, so a flat objective drifts linearly
          // instead of overflowing.
          lambda(i) += step(i);
          if (f_trial < result.f) step(i) *= options.expansion;
          y = y_trial;
          result.x = x_trial;
          result.f = f_trial;
          succeeded[k] = 1;
        } else {
          step(i) *= -options.contraction;
          if (succeeded[k] && !failed_after_success[k]) {
            failed_after_success[k] = 1;
            ++finished;
          }
        }
      }
    }
    ++result.stages;
    if (options.function_tolerance > 0.0 && f_stage_start - result.f < options.function_tolerance) {
      result.status = RosenbrockStatus::kConverged;
      return result;
    }
    if (result.stages >= options.max_stages) {
      result.status = RosenbrockStatus::kMaxStages;
      return result;
    }
    rotate_directions(lambda, D);
    step = step.cwiseAbs();
  }
}

}  // namespace dexpbd::core
