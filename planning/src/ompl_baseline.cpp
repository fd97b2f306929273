#include "dexpbd/planning/ompl_baseline.hpp"

#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/Constraint.h>
#include <ompl/base/PlannerData.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

#include "dexpbd/core/error.hpp"
#include "state_collision.hpp"

namespace dexpbd::planning {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
constexpr char kWhere[] = "plan_ompl_baseline";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The planned dofs' values of an OMPL state of either space (plain or constrained).
const double* state_values(const ob::State* state, bool constrained) {
  if (constrained) return state->as<ob::ConstrainedStateSpace::StateType>()->data();
  return state->as<ob::RealVectorStateSpace::StateType>()->values;
}
double* state_values(ob::State* state, bool constrained) {
  if (constrained) return state->as<ob::ConstrainedStateSpace::StateType>()->data();
  return state->as<ob::RealVectorStateSpace::StateType>()->values;
}

// Full robot configuration = the start's unplanned dofs + x on the planned ones.
class DofMap {
 public:
  DofMap(const Eigen::VectorXd& q_start, std::vector<int> dofs)
      : q_start_(q_start), dofs_(std::move(dofs)) {}
  int size() const { return static_cast<int>(dofs_.size()); }
  const std::vector<int>& dofs() const { return dofs_; }
  void scatter(const double* x, Eigen::VectorXd& q) const {
    for (std::size_t i = 0; i < dofs_.size(); ++i) q[dofs_[i]] = x[i];
  }
  Eigen::VectorXd full(const double* x) const {
    Eigen::VectorXd q = q_start_;
    scatter(x, q);
    return q;
  }
  Eigen::VectorXd reduce(const Eigen::VectorXd& q) const {
    Eigen::VectorXd x(dofs_.size());
    for (std::size_t i = 0; i < dofs_.size(); ++i) x[i] = q[dofs_[i]];
    return x;
  }

 private:
  Eigen::VectorXd q_start_;
  std::vector<int> dofs_;
};

// The path constraints as one OMPL constraint: out_i = max(0, d_i), rows = gradients over the
// planned dofs where d_i > 0. Counts projections (OMPL's Newton, Constraint::project).
class RegionConstraint : public ob::Constraint {
 public:
  RegionConstraint(const CbirrtProblem& problem, const DofMap& map, double tolerance)
      : ob::Constraint(map.size(), rows(problem, map), tolerance),
        problem_(problem),
        map_(map),
        data_(problem.evaluator->robot()),
        state_(problem.start),
        statistics_(problem.path_constraints.size()) {
    state_.q = problem.start.q;
  }

  using ob::Constraint::function;
  using ob::Constraint::jacobian;
  using ob::Constraint::project;

  void function(const Eigen::Ref<const Eigen::VectorXd>& x,
                Eigen::Ref<Eigen::VectorXd> out) const override {
    map_.scatter(x.data(), state_.q);
    if (folded()) {
      double sum = 0.0;
      for (std::size_t i = 0; i < problem_.path_constraints.size(); ++i)
        sum += std::pow(std::max(0.0, evaluate(i, false).distance), 2);
      out[0] = std::sqrt(sum);
      return;
    }
    for (std::size_t i = 0; i < problem_.path_constraints.size(); ++i)
      out[static_cast<Eigen::Index>(i)] = std::max(0.0, evaluate(i, false).distance);
  }

  void jacobian(const Eigen::Ref<const Eigen::VectorXd>& x,
                Eigen::Ref<Eigen::MatrixXd> out) const override {
    map_.scatter(x.data(), state_.q);
    out.setZero();
    double sum = 0.0;  // folded: sum of d_i^2; row 0 = sum_i d_i g_i / ||d||
    for (std::size_t i = 0; i < problem_.path_constraints.size(); ++i) {
      const auto e = evaluate(i, true);
      if (e.distance <= 0.0) continue;
      const Eigen::Index row = folded() ? 0 : static_cast<Eigen::Index>(i);
      const double w = folded() ? e.distance : 1.0;
      sum += e.distance * e.distance;
      for (int j = 0; j < map_.size(); ++j) out(row, j) += w * e.gradient[map_.dofs()[j]];
    }
    if (folded() && sum > 0.0) out.row(0) /= std::sqrt(sum);
  }

  bool project(Eigen::Ref<Eigen::VectorXd> x) const override {
    ++projections_;
    const bool ok = ob::Constraint::project(x);
    if (!ok) {
      ++failures_;
      map_.scatter(x.data(), state_.q);
      for (std::size_t i = 0; i < statistics_.size(); ++i)
        statistics_[i].failures += evaluate(i, false).distance > getTolerance();
    }
    return ok;
  }

  // Positive distance of each constraint at a full configuration.
  std::vector<double> distances(const Eigen::VectorXd& q) const {
    state_.q = q;
    std::vector<double> d;
    for (std::size_t i = 0; i < problem_.path_constraints.size(); ++i)
      d.push_back(std::max(0.0, evaluate(i, false).distance));
    state_.q = problem_.start.q;
    return d;
  }

  // OMPL needs a positive manifold dimension (ambient - co-dimension): with as many path
  // constraints as planned dofs or more, they are folded into one row ||max(0, d)|| (same
  // tolerance test, since the projection compares the norm of the function with it).
  static unsigned rows(const CbirrtProblem& problem, const DofMap& map) {
    const std::size_t m = problem.path_constraints.size();
    return m < static_cast<std::size_t>(map.size()) ? static_cast<unsigned>(m) : 1u;
  }
  bool folded() const { return getCoDimension() != problem_.path_constraints.size(); }

  int projections() const { return projections_; }
  int failures() const { return failures_; }
  std::vector<ConstraintStatistics> statistics() const {
    std::vector<ConstraintStatistics> s = statistics_;
    for (ConstraintStatistics& c : s) c.attempts = projections_;
    return s;
  }

 private:
  constraints::ConstraintEvaluator::Evaluation evaluate(std::size_t i, bool gradient) const {
    return std::visit(
        [&](const auto* c) { return problem_.evaluator->evaluate(*c, state_, data_, gradient); },
        problem_.path_constraints[i]);
  }

  const CbirrtProblem& problem_;
  const DofMap& map_;
  mutable constraints::EvaluationData data_;
  mutable constraints::WorldState state_;
  mutable std::vector<ConstraintStatistics> statistics_;
  mutable int projections_ = 0;
  mutable int failures_ = 0;
};

// Joint limits (state space bounds) + core::in_collision of the full configuration; held objects
// posed at their link and allowed to touch it and attached_touch_links.
class Validity : public ob::StateValidityChecker {
 public:
  Validity(ob::SpaceInformation* si, const CbirrtProblem& problem, const DofMap& map,
           bool constrained)
      : ob::StateValidityChecker(si),
        problem_(problem),
        map_(map),
        constrained_(constrained),
        q_(problem.start.q) {
    if (problem.collision_model == nullptr) return;
    collision_ = std::make_unique<internal::StateCollision>(
        *problem.collision_model, *problem.collision_world, problem.start,
        problem.attached_touch_links, problem.allowed_contacts, problem.collision_options);
  }

  bool isValid(const ob::State* state) const override {
    ++checks_;
    if (!si_->satisfiesBounds(state)) return false;
    map_.scatter(state_values(state, constrained_), q_);
    return collision_free(q_);
  }

  // Limits are checked by the caller (satisfiesBounds); collision of a full configuration.
  bool collision_free(const Eigen::VectorXd& q) const { return !collision_ || collision_->free(q); }

  int checks() const { return checks_; }

 private:
  const CbirrtProblem& problem_;
  const DofMap& map_;
  bool constrained_;
  mutable Eigen::VectorXd q_;
  mutable std::unique_ptr<internal::StateCollision> collision_;
  mutable int checks_ = 0;
};

// A uniform sampler whose RNG is seeded locally (independent of OMPL's global seed generator).
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint_fast32_t seed)
      : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

// splitmix64 step: distinct, well-mixed 32-bit seeds per allocated sampler (never 0).
std::uint_fast32_t mix_seed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (index + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<std::uint_fast32_t>(z & 0x7fffffffULL) | 1u;
}

void validate(const CbirrtProblem& problem, const OmplBaselineOptions& options) {
  if (problem.evaluator == nullptr) throw InputError(kWhere, "problem.evaluator is null");
  const core::KinematicModel& robot = problem.evaluator->robot();
  const int n = robot.num_dofs();
  if (problem.start.robot != nullptr && problem.start.robot != &robot)
    throw InputError(kWhere, "problem.start.robot is not the evaluator's robot");
  auto check_size = [&](const std::string& what, const Eigen::VectorXd& q) {
    if (q.size() == n) return;
    std::ostringstream s;
    s << what << " has " << q.size() << " values, robot '" << robot.name() << "' has " << n
      << " dofs";
    throw InputError(kWhere, s.str());
  };
  check_size("problem.start.q", problem.start.q);
  if (problem.goals.empty()) throw InputError(kWhere, "problem.goals is empty: give at least one");
  for (std::size_t g = 0; g < problem.goals.size(); ++g)
    check_size("problem.goals[" + std::to_string(g) + "]", problem.goals[g]);
  std::set<int> seen;
  for (const int d : problem.dofs) {
    if (d < 0 || d >= n)
      throw InputError(kWhere, "problem.dofs: dof " + std::to_string(d) + " out of range");
    if (!seen.insert(d).second)
      throw InputError(kWhere, "problem.dofs: dof " + std::to_string(d) + " repeated");
  }
  for (const ProjectionConstraint& c : problem.path_constraints) {
    if (std::visit([](const auto* p) { return p == nullptr; }, c))
      throw InputError(kWhere, "problem.path_constraints holds a null constraint");
  }
  if ((problem.collision_model == nullptr) != (problem.collision_world == nullptr))
    throw InputError(kWhere, "collision_model and collision_world: give both or neither");
  if (problem.collision_model != nullptr && problem.collision_model->kinematics().num_dofs() != n)
    throw InputError(kWhere, "collision_model is for another robot (dof count differs)");
  if (problem.collision_world != nullptr) {
    internal::validate_state_collision(kWhere, *problem.collision_model, *problem.collision_world,
                                       problem.start, problem.attached_touch_links,
                                       problem.allowed_contacts);
  }
  const std::size_t planned = problem.dofs.empty() ? n : problem.dofs.size();
  if (!problem.path_constraints.empty() && planned < 2)
    throw InputError(kWhere,
                     "path constraints need at least 2 planned dofs (OMPL's constrained space "
                     "needs a positive manifold dimension)");
  if (!(options.time_limit > 0.0)) throw InputError(kWhere, "options.time_limit must be > 0 [s]");
  if (options.simplify && !(options.simplify_time_limit > 0.0))
    throw InputError(kWhere, "options.simplify_time_limit must be > 0 [s]");
  if (!(options.range >= 0.0)) throw InputError(kWhere, "options.range must be >= 0");
  if (!(options.tolerance > 0.0)) throw InputError(kWhere, "options.tolerance must be > 0");
  if (options.projection_iterations <= 0)
    throw InputError(kWhere, "options.projection_iterations must be > 0");
  if (!(options.delta > 0.0)) throw InputError(kWhere, "options.delta must be > 0");
  if (!(options.lambda > 1.0)) throw InputError(kWhere, "options.lambda must be > 1");
  if (!(options.collision_resolution >= 0.0))
    throw InputError(kWhere, "options.collision_resolution must be >= 0");
}

std::string describe(const ProjectionConstraint& c) {
  return std::visit([](const auto* p) { return p->id(); }, c);
}

}  // namespace

CbirrtResult plan_ompl_baseline(const CbirrtProblem& problem, const OmplBaselineOptions& options) {
  validate(problem, options);
  const core::KinematicModel& robot = problem.evaluator->robot();
  std::vector<int> dofs = problem.dofs;
  if (dofs.empty()) {
    for (int d = 0; d < robot.num_dofs(); ++d) dofs.push_back(d);
  }
  const DofMap map(problem.start.q, dofs);
  const int n = map.size();
  const bool constrained = !problem.path_constraints.empty();

  // Ambient space: the planned dofs within their limits (continuous joints in [-pi, pi]).
  auto ambient = std::make_shared<ob::RealVectorStateSpace>(n);
  ob::RealVectorBounds bounds(n);
  for (int i = 0; i < n; ++i) {
    const int d = dofs[i];
    const bool continuous = robot.dof_is_continuous(d);
    bounds.setLow(i, continuous ? -std::numbers::pi : robot.lower_limits()[d]);
    bounds.setHigh(i, continuous ? std::numbers::pi : robot.upper_limits()[d]);
  }
  ambient->setBounds(bounds);
  auto allocated = std::make_shared<std::uint64_t>(0);
  const std::uint64_t seed = options.seed;
  ambient->setStateSamplerAllocator([seed, allocated](const ob::StateSpace* space) {
    return std::make_shared<SeededSampler>(space, mix_seed(seed, (*allocated)++));
  });

  std::shared_ptr<RegionConstraint> constraint;
  ob::SpaceInformationPtr si;
  if (constrained) {
    constraint = std::make_shared<RegionConstraint>(problem, map, options.tolerance);
    constraint->setMaxIterations(static_cast<unsigned>(options.projection_iterations));
    auto space = std::make_shared<ob::ProjectedStateSpace>(ambient, constraint);
    space->setDelta(options.delta);
    space->setLambda(options.lambda);
    si = std::make_shared<ob::ConstrainedSpaceInformation>(space);
  } else {
    si = std::make_shared<ob::SpaceInformation>(ambient);
    const double resolution =
        options.collision_resolution > 0.0 ? options.collision_resolution : 0.01;
    const double extent = ambient->getMaximumExtent();
    si->setStateValidityCheckingResolution(extent > 0.0 ? std::min(1.0, resolution / extent) : 1.0);
  }
  auto validity = std::make_shared<Validity>(si.get(), problem, map, constrained);
  si->setStateValidityChecker(validity);

  og::SimpleSetup setup(si);
  auto planner = std::make_shared<og::RRTConnect>(si);
  if (options.range > 0.0) planner->setRange(options.range);
  setup.setPlanner(planner);

  CbirrtResult result;
  std::ostringstream message;
  auto within_bounds = [&](const Eigen::VectorXd& q) {
    for (int i = 0; i < n; ++i) {
      const double v = q[dofs[i]];
      if (v < bounds.low[i] || v > bounds.high[i]) return false;
    }
    return true;
  };
  // Why a full configuration is not a valid path state ("" when it is).
  auto invalid = [&](const Eigen::VectorXd& q) -> std::string {
    if (!within_bounds(q)) return "outside the joint limits";
    if (!validity->collision_free(q)) return "in collision";
    if (constraint) {
      const std::vector<double> d = constraint->distances(q);
      for (std::size_t i = 0; i < d.size(); ++i) {
        if (d[i] > options.tolerance) {
          std::ostringstream s;
          s << "violates path constraint " << describe(problem.path_constraints[i]) << " (distance "
            << d[i] << ")";
          return s.str();
        }
      }
    }
    return "";
  };

  const std::string start_problem = invalid(problem.start.q);
  if (!start_problem.empty()) {
    result.status = CbirrtStatus::kNoPlan;
    result.message = "start " + start_problem;
    return result;
  }
  std::vector<int> goal_ids;
  std::vector<Eigen::VectorXd> goals;
  for (std::size_t g = 0; g < problem.goals.size(); ++g) {
    Eigen::VectorXd q = problem.start.q;
    map.scatter(map.reduce(problem.goals[g]).data(), q);
    const std::string why = invalid(q);
    if (!why.empty()) {
      message << "goal " << g << " dropped: " << why << "; ";
      continue;
    }
    goal_ids.push_back(static_cast<int>(g));
    goals.push_back(q);
  }
  if (goals.empty()) {
    result.status = CbirrtStatus::kNoPlan;
    message << "no valid goal";
    result.message = message.str();
    return result;
  }

  auto to_state = [&](const Eigen::VectorXd& q, ob::State* s) {
    const Eigen::VectorXd x = map.reduce(q);
    std::copy(x.data(), x.data() + n, state_values(s, constrained));
  };
  ob::ScopedState<> start(si);
  to_state(problem.start.q, start.get());
  setup.setStartState(start);
  auto goal_states = std::make_shared<ob::GoalStates>(si);
  for (const Eigen::VectorXd& q : goals) {
    ob::ScopedState<> g(si);
    to_state(q, g.get());
    goal_states->addState(g);
  }
  setup.setGoal(goal_states);

  const auto t0 = std::chrono::steady_clock::now();
  const ob::PlannerStatus status = setup.solve(options.time_limit);
  result.planning_time = seconds_since(t0);

  ob::PlannerData data(si);
  planner->getPlannerData(data);
  for (unsigned v = 0; v < data.numVertices(); ++v) {
    const int tag = data.getVertex(v).getTag();
    result.start_tree_size += tag == 1;
    result.goal_tree_size += tag == 2;
  }

  if (status == ob::PlannerStatus::EXACT_SOLUTION && setup.haveExactSolutionPath()) {
    result.status = CbirrtStatus::kSolved;
    auto collect = [&](const og::PathGeometric& path) {
      std::vector<Eigen::VectorXd> out;
      for (std::size_t i = 0; i < path.getStateCount(); ++i)
        out.push_back(map.full(state_values(path.getState(i), constrained)));
      return out;
    };
    result.length_before_shortcut = path_length(collect(setup.getSolutionPath()), dofs);
    if (options.simplify) {
      const auto t1 = std::chrono::steady_clock::now();
      setup.simplifySolution(options.simplify_time_limit);
      result.shortcut_time = seconds_since(t1);
    }
    og::PathGeometric& path = setup.getSolutionPath();
    if (options.interpolate) path.interpolate();
    result.path = collect(path);
    // RRTConnect keeps both roots exactly: the path starts at the start and ends at a goal.
    for (std::size_t g = 0; g < goals.size(); ++g) {
      if (result.path.back() == goals[g]) result.goal_index = goal_ids[g];
    }
    if (result.goal_index < 0) {
      // Not expected; report the nearest goal.
      double best = INFINITY;
      for (std::size_t g = 0; g < goals.size(); ++g) {
        const double d = (result.path.back() - goals[g]).norm();
        if (d < best) best = d, result.goal_index = goal_ids[g];
      }
    }
    result.length = path_length(result.path, dofs);
  } else if (status == ob::PlannerStatus::TIMEOUT ||
             status == ob::PlannerStatus::APPROXIMATE_SOLUTION) {
    result.status = CbirrtStatus::kTimeout;
    message << "time limit reached (OMPL: " << status.asString() << ")";
  } else {
    result.status = CbirrtStatus::kNoPlan;
    message << "OMPL: " << status.asString();
  }
  result.message = message.str();
  result.validity_checks = validity->checks();
  if (constraint) {
    result.projections = constraint->projections();
    result.projection_failures = constraint->failures();
    result.projection_statistics = constraint->statistics();
  }
  return result;
}

}  // namespace dexpbd::planning
