#include "dexpbd/core/rosenbrock.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>

#include "dexpbd/core/error.hpp"

using namespace dexpbd;
using namespace dexpbd::core;

namespace {

double banana(const Eigen::VectorXd& x) {
  double f = 0.0;
  for (Eigen::Index i = 0; i + 1 < x.size(); ++i) {
    f += 100.0 * std::pow(x(i + 1) - x(i) * x(i), 2) + std::pow(1.0 - x(i), 2);
  }
  return f;
}

RosenbrockOptions tight_options() {
  RosenbrockOptions o;
  o.step_tolerance = 1e-10;
  o.max_evaluations = 200000;
  return o;
}

}  // namespace

TEST(Rosenbrock, BananaTwoDimensionsFromStandardStart) {
  const Eigen::Vector2d x0(-1.2, 1.0);
  const RosenbrockResult r = minimize_rosenbrock(banana, x0, tight_options());
  EXPECT_EQ(r.status, RosenbrockStatus::kConverged) << to_string(r.status);
  EXPECT_NEAR(r.x(0), 1.0, 1e-5);
  EXPECT_NEAR(r.x(1), 1.0, 1e-5);
  EXPECT_LT(r.f, 1e-10);
  EXPECT_GT(r.stages, 5);  // the valley forces many rotations
  EXPECT_LE(r.evaluations, 200000);
}

// Two standard higher-dimensional forms. The chained function sum_i 100 (x_{i+1} - x_i^2)^2 +
// (1 - x_i)^2 has, for n >= 4, a second local minimum near (-1, 1, ..., 1) that the alternating
// start (-1.2, 1, -1.2, ...) falls into; its standard start is CUTEst GENROSE's x_i = i/(n+1).
// The extended (Moré-Garbow-Hillstrom) form sums independent pairs and starts at
// (-1.2, 1, -1.2, 1, ...).
TEST(Rosenbrock, BananaHigherDimensions) {
  const auto extended = [](const Eigen::VectorXd& x) {
    double f = 0.0;
    for (Eigen::Index i = 0; i + 1 < x.size(); i += 2) {
      f += 100.0 * std::pow(x(i + 1) - x(i) * x(i), 2) + std::pow(1.0 - x(i), 2);
    }
    return f;
  };
  for (const int n : {3, 4, 6, 10}) {
    Eigen::VectorXd x0(n);
    for (int i = 0; i < n; ++i) x0(i) = (i + 1.0) / (n + 1.0);
    const RosenbrockResult r = minimize_rosenbrock(banana, x0, tight_options());
    EXPECT_EQ(r.status, RosenbrockStatus::kConverged) << "chained, n = " << n;
    EXPECT_LT((r.x - Eigen::VectorXd::Ones(n)).norm(), 1e-4)
        << "chained, n = " << n << " x = " << r.x.transpose();
    EXPECT_LT(r.f, 1e-8) << "chained, n = " << n;
  }
  for (const int n : {4, 6, 10}) {
    Eigen::VectorXd x0(n);
    for (int i = 0; i < n; ++i) x0(i) = (i % 2 == 0) ? -1.2 : 1.0;
    const RosenbrockResult r = minimize_rosenbrock(extended, x0, tight_options());
    EXPECT_EQ(r.status, RosenbrockStatus::kConverged) << "extended, n = " << n;
    EXPECT_LT((r.x - Eigen::VectorXd::Ones(n)).norm(), 1e-4)
        << "extended, n = " << n << " x = " << r.x.transpose();
  }
}

TEST(Rosenbrock, SphereAndBooth) {
  const auto sphere = [](const Eigen::VectorXd& x) { return (x.array() - 2.0).square().sum(); };
  const RosenbrockResult s = minimize_rosenbrock(sphere, Eigen::VectorXd::Zero(6), tight_options());
  EXPECT_EQ(s.status, RosenbrockStatus::kConverged);
  EXPECT_LT((s.x.array() - 2.0).abs().maxCoeff(), 1e-6);

  const auto booth = [](const Eigen::VectorXd& x) {
    return std::pow(x(0) + 2 * x(1) - 7, 2) + std::pow(2 * x(0) + x(1) - 5, 2);
  };
  const RosenbrockResult b = minimize_rosenbrock(booth, Eigen::Vector2d(-5, 8), tight_options());
  EXPECT_EQ(b.status, RosenbrockStatus::kConverged);
  EXPECT_NEAR(b.x(0), 1.0, 1e-6);
  EXPECT_NEAR(b.x(1), 3.0, 1e-6);
}

TEST(Rosenbrock, RotatedIllConditionedQuadratic) {
  // Condition number 1e6, axes rotated away from the coordinates: only a method that rotates
  // its directions gets there in a reasonable number of evaluations.
  const int n = 4;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n * n; ++i) M(i) = g(rng);
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(M).householderQ();
  Eigen::VectorXd eig(n);
  eig << 1.0, 1e2, 1e4, 1e6;
  const Eigen::MatrixXd H = Q * eig.asDiagonal() * Q.transpose();
  const Eigen::VectorXd x_star = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0);
  const auto quad = [&](const Eigen::VectorXd& x) {
    const Eigen::VectorXd d = x - x_star;
    return 0.5 * d.dot(H * d);
  };
  RosenbrockOptions o = tight_options();
  o.step_tolerance = 1e-12;
  const RosenbrockResult r = minimize_rosenbrock(quad, Eigen::VectorXd::Zero(n), o);
  EXPECT_EQ(r.status, RosenbrockStatus::kConverged) << "seed 11";
  EXPECT_LT((r.x - x_star).norm(), 1e-4) << "seed 11, x = " << r.x.transpose();
  EXPECT_LT(r.f, 1e-9);
}

TEST(Rosenbrock, HimmelblauReachesOneOfItsMinima) {
  const auto himmelblau = [](const Eigen::VectorXd& x) {
    return std::pow(x(0) * x(0) + x(1) - 11, 2) + std::pow(x(0) + x(1) * x(1) - 7, 2);
  };
  const Eigen::Vector2d minima[] = {
      {3.0, 2.0}, {-2.805118, 3.131312}, {-3.779310, -3.283186}, {3.584428, -1.848126}};
  for (const Eigen::Vector2d& start :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(-4, 4), Eigen::Vector2d(-4, -4),
        Eigen::Vector2d(4, -4), Eigen::Vector2d(1, 1)}) {
    const RosenbrockResult r = minimize_rosenbrock(himmelblau, start, tight_options());
    EXPECT_EQ(r.status, RosenbrockStatus::kConverged);
    EXPECT_LT(r.f, 1e-10) << "start " << start.transpose();
    double nearest = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector2d& m : minima) nearest = std::min(nearest, (r.x - m).norm());
    EXPECT_LT(nearest, 1e-5) << "start " << start.transpose() << " x " << r.x.transpose();
  }
}

TEST(Rosenbrock, NonSmoothMaxAbs) {
  const auto max_abs = [](const Eigen::VectorXd& x) { return (x.array() - 0.5).abs().maxCoeff(); };
  // The start ties two coordinates: no single coordinate step lowers the maximum, so only
  // equal-value successes (Rosenbrock's rule) get the search moving.
  Eigen::VectorXd x0(6);
  x0 << 3.0, -2.0, 1.0, 4.0, 0.0, -1.0;
  const RosenbrockResult r = minimize_rosenbrock(max_abs, x0, tight_options());
  EXPECT_EQ(r.status, RosenbrockStatus::kConverged);
  EXPECT_LT(r.f, 1e-6) << "x = " << r.x.transpose();
}

TEST(Rosenbrock, EvaluationBudgetIsRespected) {
  int calls = 0;
  const auto counted = [&](const Eigen::VectorXd& x) {
    ++calls;
    return banana(x);
  };
  for (const int budget : {1, 2, 7, 100, 300}) {
    calls = 0;
    RosenbrockOptions o;
    o.max_evaluations = budget;
    o.step_tolerance = 1e-15;
    const RosenbrockResult r = minimize_rosenbrock(counted, Eigen::Vector2d(-1.2, 1.0), o);
    EXPECT_EQ(calls, r.evaluations);
    EXPECT_LE(r.evaluations, budget);
    EXPECT_EQ(r.status, RosenbrockStatus::kMaxEvaluations) << "budget " << budget;
    EXPECT_LE(r.f, banana(Eigen::Vector2d(-1.2, 1.0)));
  }
}

TEST(Rosenbrock, StageBudgetAndFunctionTolerance) {
  RosenbrockOptions o;
  o.max_stages = 3;
  const RosenbrockResult r = minimize_rosenbrock(banana, Eigen::Vector2d(-1.2, 1.0), o);
  EXPECT_EQ(r.status, RosenbrockStatus::kMaxStages);
  EXPECT_EQ(r.stages, 3);

  RosenbrockOptions ft;
  ft.function_tolerance = 1e-3;
  const auto sphere = [](const Eigen::VectorXd& x) { return x.squaredNorm(); };
  const RosenbrockResult s = minimize_rosenbrock(sphere, Eigen::Vector2d(1.0, 1.0), ft);
  EXPECT_EQ(s.status, RosenbrockStatus::kConverged);
  EXPECT_LT(s.f, 0.1);
}

TEST(Rosenbrock, BoundsAndInfeasibleValuesAreFailures) {
  // The unconstrained minimum (2, 2) lies outside [-1, 1]^2: the result stays inside and ends
  // at the corner.
  const auto sphere = [](const Eigen::VectorXd& x) { return (x.array() - 2.0).square().sum(); };
  RosenbrockOptions o = tight_options();
  o.lower = Eigen::Vector2d(-1, -1);
  o.upper = Eigen::Vector2d(1, 1);
  int outside = 0;
  const auto watched = [&](const Eigen::VectorXd& x) {
    if ((x.array().abs() > 1.0).any()) ++outside;
    return sphere(x);
  };
  const RosenbrockResult r = minimize_rosenbrock(watched, Eigen::Vector2d(0, 0), o);
  EXPECT_EQ(outside, 0);
  EXPECT_NEAR(r.x(0), 1.0, 1e-6);
  EXPECT_NEAR(r.x(1), 1.0, 1e-6);

  // +inf marks infeasible points (here x0 + x1 > 1), the objective's own way of constraining.
  const auto feasible = [&](const Eigen::VectorXd& x) {
    return x(0) + x(1) > 1.0 ? std::numeric_limits<double>::infinity() : sphere(x);
  };
  const RosenbrockResult c = minimize_rosenbrock(feasible, Eigen::Vector2d(0, 0), tight_options());
  EXPECT_LE(c.x(0) + c.x(1), 1.0);
  EXPECT_NEAR(c.x(0) + c.x(1), 1.0, 1e-4);
  EXPECT_NEAR(c.x(0), 0.5, 1e-2);

  const auto nan_start = [](const Eigen::VectorXd&) { return std::nan(""); };
  const RosenbrockResult ns = minimize_rosenbrock(nan_start, Eigen::Vector2d(0, 0));
  EXPECT_EQ(ns.status, RosenbrockStatus::kNonFiniteStart);
  EXPECT_EQ(ns.evaluations, 1);
}

TEST(Rosenbrock, IsDeterministic) {
  const RosenbrockResult a = minimize_rosenbrock(banana, Eigen::Vector3d(-1.2, 1, -1.2));
  const RosenbrockResult b = minimize_rosenbrock(banana, Eigen::Vector3d(-1.2, 1, -1.2));
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.evaluations, b.evaluations);
  EXPECT_EQ(a.stages, b.stages);
}

TEST(Rosenbrock, PerCoordinateStepsHandleBadScaling) {
  // Coordinates scaled by 1e-3 and 1e3: per-coordinate initial steps make it a round bowl.
  const auto f = [](const Eigen::VectorXd& x) {
    return std::pow(x(0) * 1e3 - 1.0, 2) + std::pow(x(1) * 1e-3 - 1.0, 2);
  };
  RosenbrockOptions o = tight_options();
  o.initial_step = Eigen::Vector2d(1e-4, 1e2);
  const RosenbrockResult r = minimize_rosenbrock(f, Eigen::Vector2d(0, 0), o);
  EXPECT_EQ(r.status, RosenbrockStatus::kConverged);
  EXPECT_NEAR(r.x(0), 1e-3, 1e-9);
  EXPECT_NEAR(r.x(1), 1e3, 1e-3);
}

TEST(Rosenbrock, BadOptionsThrowInputError) {
  const auto f = [](const Eigen::VectorXd& x) { return x.squaredNorm(); };
  const Eigen::Vector2d x0(1, 1);
  const auto expect_bad = [&](RosenbrockOptions o, const std::string& field) {
    try {
      minimize_rosenbrock(f, x0, o);
      ADD_FAILURE() << "no InputError for " << field;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  RosenbrockOptions o;
  o.expansion = 1.0;
  expect_bad(o, "expansion");
  o = {};
  o.contraction = 1.0;
  expect_bad(o, "contraction");
  o = {};
  o.contraction = 0.0;
  expect_bad(o, "contraction");
  o = {};
  o.initial_step = Eigen::Vector3d(1, 1, 1);
  expect_bad(o, "initial_step");
  o = {};
  o.initial_step = Eigen::Vector2d(1, -1);
  expect_bad(o, "initial_step");
  o = {};
  o.step_tolerance = 0.0;
  expect_bad(o, "step_tolerance");
  o = {};
  o.max_evaluations = 0;
  expect_bad(o, "max_evaluations");
  o = {};
  o.max_stages = 0;
  expect_bad(o, "max_stages");
  o = {};
  o.lower = Eigen::Vector2d(2, 2);
  o.upper = Eigen::Vector2d(3, 3);
  expect_bad(o, "lower/upper");  // x0 outside
  o = {};
  o.lower = Eigen::Vector2d(0, 0);
  expect_bad(o, "lower/upper");  // only one bound
  EXPECT_THROW(minimize_rosenbrock(f, Eigen::VectorXd()), InputError);
  EXPECT_THROW(minimize_rosenbrock(f, Eigen::Vector2d(std::nan(""), 0)), InputError);
}

TEST(RosenbrockDeathTest, EmptyObjectiveIsAProgrammingError) {
  EXPECT_DEATH(minimize_rosenbrock(Objective{}, Eigen::Vector2d(0, 0)), "objective");
}

TEST(Rosenbrock, FlatObjectiveStaysFinite) {
  // Every trial ties: equal values are successes but do not expand the step, so the search
  // drifts linearly and ends on the budget with finite x.
  const auto flat = [](const Eigen::VectorXd&) { return 1.0; };
  RosenbrockOptions o;
  o.max_evaluations = 5000;
  const RosenbrockResult r = minimize_rosenbrock(flat, Eigen::Vector2d(0, 0), o);
  EXPECT_EQ(r.status, RosenbrockStatus::kMaxEvaluations);
  EXPECT_TRUE(r.x.allFinite());
  EXPECT_LT(r.x.norm(), 1e3);
}
