#include "dexpbd/planning/cbirrt.hpp"

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/datastructures/NearestNeighbors.h>
#include <ompl/datastructures/NearestNeighborsGNATNoThreadSafety.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <utility>

#include "dexpbd/core/error.hpp"
#include "state_collision.hpp"

namespace dexpbd::planning {
namespace {

namespace ob = ompl::base;
constexpr char kWhere[] = "plan_cbirrt";

// Joint limits (the state space bounds) and collision of the full configuration made of the
// start's fixed dofs and the state's planned dofs.
class ValidityChecker : public ob::StateValidityChecker {
 public:
  ValidityChecker(ob::SpaceInformation* si, const CbirrtProblem& problem,
                  const std::vector<int>& dofs)
      : ob::StateValidityChecker(si), problem_(problem), dofs_(dofs), q_(problem.start.q) {
    if (problem.collision_model != nullptr) {
      collision_ = std::make_unique<internal::StateCollision>(
          *problem.collision_model, *problem.collision_world, problem.start,
          problem.attached_touch_links, problem.allowed_contacts, problem.collision_options);
    }
  }

  bool isValid(const ob::State* state) const override {
    ++checks_;
    if (!si_->satisfiesBounds(state)) return false;
    if (!collision_) return true;
    const auto* values = state->as<ob::RealVectorStateSpace::StateType>()->values;
    for (std::size_t i = 0; i < dofs_.size(); ++i) q_[dofs_[i]] = values[i];
    return collision_->free(q_);
  }

  int checks() const { return checks_; }

  // Certified check of the straight motion between two full configurations (no held objects).
  bool motion_free(const Eigen::VectorXd& q0, const Eigen::VectorXd& q1,
                   const core::MotionCheckOptions& options) const {
    ++checks_;
    return core::check_motion(*problem_.collision_model, *problem_.collision_world,
                              collision_->data(), q0, q1, options)
               .status == core::MotionStatus::kFree;
  }

 private:
  const CbirrtProblem& problem_;
  const std::vector<int>& dofs_;
  mutable Eigen::VectorXd q_;
  mutable std::unique_ptr<internal::StateCollision> collision_;
  mutable int checks_ = 0;
};

struct Node {
  Eigen::VectorXd x;  // planned dofs
  const Node* parent = nullptr;
  int root = -1;  // goal index for the goal tree's nodes, -1 in the start tree
};

using NodeNn = ompl::NearestNeighbors<const Node*>;

struct Tree {
  std::vector<std::unique_ptr<Node>> nodes;
  std::unique_ptr<NodeNn> nn;
};

std::string constraint_id(const ProjectionConstraint& c) {
  return std::visit([](const auto* p) { return p->id(); }, c);
}

class Planner {
 public:
  Planner(const CbirrtProblem& problem, const CbirrtOptions& options, std::vector<int> dofs)
      : problem_(problem),
        options_(options),
        robot_(problem.evaluator->robot()),
        dofs_(std::move(dofs)),
        data_(robot_),
        rng_(options.seed) {
    const int n = static_cast<int>(dofs_.size());
    auto space = std::make_shared<ob::RealVectorStateSpace>(n);
    ob::RealVectorBounds bounds(n);
    lower_.resize(n);
    upper_.resize(n);
    for (int i = 0; i < n; ++i) {
      const int d = dofs_[i];
      const bool continuous = robot_.dof_is_continuous(d);
      lower_[i] = continuous ? -std::numbers::pi : robot_.lower_limits()[d];
      upper_[i] = continuous ? std::numbers::pi : robot_.upper_limits()[d];
      bounds.setLow(i, lower_[i]);
      bounds.setHigh(i, upper_[i]);
    }
    space->setBounds(bounds);
    si_ = std::make_shared<ob::SpaceInformation>(space);
    auto checker = std::make_shared<ValidityChecker>(si_.get(), problem_, dofs_);
    checker_ = checker.get();
    si_->setStateValidityChecker(checker);
    const double resolution =
        options.collision_resolution > 0.0 ? options.collision_resolution : options.step_size / 5.0;
    const double extent = space->getMaximumExtent();
    si_->setStateValidityCheckingResolution(extent > 0.0 ? std::min(1.0, resolution / extent)
                                                         : 1.0);
    si_->setup();
    from_ = si_->allocState();
    to_ = si_->allocState();

    if (!problem.path_constraints.empty()) {
      ProjectionOptions po = options.projection;
      po.dofs = dofs_;
      po.restarts = 0;
      po.seed = options.seed;
      projector_.emplace(*problem.evaluator, problem.path_constraints, po);
    }
    world_ = problem.start;
    world_.q = problem.start.q;
  }

  ~Planner() {
    si_->freeState(from_);
    si_->freeState(to_);
  }
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  CbirrtResult run() {
    CbirrtResult result;
    const auto t0 = std::chrono::steady_clock::now();
    search(result);
    result.planning_time = seconds_since(t0);
    if (result.status == CbirrtStatus::kSolved) {
      const auto t1 = std::chrono::steady_clock::now();
      result.length_before_shortcut = length(path_);
      shortcut(result);
      result.length = length(path_);
      result.shortcut_time = seconds_since(t1);
      for (const Eigen::VectorXd& x : path_) result.path.push_back(full(x));
    }
    result.start_tree_size = static_cast<int>(trees_[0].nodes.size());
    result.goal_tree_size = static_cast<int>(trees_[1].nodes.size());
    result.validity_checks = checker_->checks();
    result.projections = projections_;
    result.projection_failures = projection_failures_;
    result.rejected_steps = rejected_;
    if (projector_) result.projection_statistics = projector_->statistics();
    return result;
  }

 private:
  static double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  Eigen::VectorXd reduce(const Eigen::VectorXd& q) const {
    Eigen::VectorXd x(dofs_.size());
    for (std::size_t i = 0; i < dofs_.size(); ++i) x[i] = q[dofs_[i]];
    return x;
  }
  Eigen::VectorXd full(const Eigen::VectorXd& x) const {
    Eigen::VectorXd q = problem_.start.q;
    for (std::size_t i = 0; i < dofs_.size(); ++i) q[dofs_[i]] = x[i];
    return q;
  }
  void to_state(const Eigen::VectorXd& x, ob::State* s) const {
    auto* values = s->as<ob::RealVectorStateSpace::StateType>()->values;
    for (int i = 0; i < x.size(); ++i) values[i] = x[i];
  }
  static double length(const std::vector<Eigen::VectorXd>& path) {
    double l = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) l += (path[i] - path[i - 1]).norm();
    return l;
  }

  // Why a configuration cannot be a tree root; empty when it can.
  std::string invalid_reason(const Eigen::VectorXd& x) {
    to_state(x, to_);
    if (!si_->satisfiesBounds(to_)) return "outside the joint limits";
    if (!si_->isValid(to_)) return "in collision";
    if (projector_) {
      world_.q = full(x);
      const std::vector<double> d = projector_->distances(world_, data_);
      for (std::size_t i = 0; i < d.size(); ++i) {
        if (d[i] > options_.projection.tolerance) {
          std::ostringstream s;
          s << "violates path constraint " << constraint_id(problem_.path_constraints[i])
            << " (distance " << d[i] << " > tolerance " << options_.projection.tolerance << ")";
          return s.str();
        }
      }
    }
    return {};
  }

  std::unique_ptr<NodeNn> make_nn() const {
    std::unique_ptr<NodeNn> nn;
    if (options_.nearest_neighbors == CbirrtOptions::NearestNeighbors::kGnat) {
      nn = std::make_unique<ompl::NearestNeighborsGNATNoThreadSafety<const Node*>>();
    } else {
      nn = std::make_unique<ompl::NearestNeighborsLinear<const Node*>>();
    }
    nn->setDistanceFunction([](const Node* a, const Node* b) { return (a->x - b->x).norm(); });
    return nn;
  }

  const Node* add(Tree& tree, Eigen::VectorXd x, const Node* parent, int root) {
    auto node = std::make_unique<Node>();
    node->x = std::move(x);
    node->parent = parent;
    node->root = parent != nullptr ? parent->root : root;
    const Node* raw = node.get();
    tree.nodes.push_back(std::move(node));
    tree.nn->add(raw);
    return raw;
  }

  // One constrained step from x_from towards target into x_new: at most step_size, projected
  // onto the path constraints (unless it lands on a target already on the manifold), no
  // farther than step_size from x_from, closer to the target, valid and reachable by a valid
  // motion. False when the step is rejected.
  bool step(const Eigen::VectorXd& x_from, const Eigen::VectorXd& target, bool target_on_manifold,
            Eigen::VectorXd& x_new) {
    const double d = (target - x_from).norm();
    double h = std::min(options_.step_size, d);
    bool accepted = false;
    for (int attempt = 0; attempt < 3 && !accepted; ++attempt, h *= 0.5) {
      const bool at_target = h >= d;
      x_new = at_target ? target : Eigen::VectorXd(x_from + (h / d) * (target - x_from));
      if (projector_ && !(at_target && target_on_manifold)) {
        ++projections_;
        world_.q = full(x_new);
        const ProjectionResult r = projector_->project(world_, data_);
        if (!r.success) {
          ++projection_failures_;
          return false;
        }
        x_new = reduce(r.q);
      }
      // The Projector clamps into the limits but a step may still overshoot when projected.
      accepted = (x_new - x_from).norm() <= options_.step_size * (1.0 + 1e-9);
    }
    const bool arrives = (target - x_new).norm() <= 1e-12;
    if (!accepted || (target - x_new).norm() >= d - 1e-9 * (1.0 + d) ||
        (!arrives && (x_new - x_from).norm() < options_.min_step_ratio * options_.step_size)) {
      ++rejected_;
      return false;
    }
    to_state(x_from, from_);
    to_state(x_new, to_);
    const bool free =
        options_.motion_check == CbirrtOptions::MotionCheck::kContinuous
            ? si_->satisfiesBounds(to_) &&
                  checker_->motion_free(full(x_from), full(x_new), options_.continuous)
            : si_->checkMotion(from_, to_);
    if (!free) {
      ++rejected_;
      return false;
    }
    return true;
  }

  // Constrained extension of `tree` from `from` towards `target` until it arrives, is stopped
  // or time runs out. Returns the last node added (`from` when none) and whether it is target.
  std::pair<const Node*, bool> extend(Tree& tree, const Node* from, const Eigen::VectorXd& target,
                                      bool target_on_manifold,
                                      const ob::PlannerTerminationCondition& ptc) {
    const Node* current = from;
    Eigen::VectorXd x_new;
    while (!ptc) {
      if ((target - current->x).norm() <= 1e-12) return {current, true};
      if (!step(current->x, target, target_on_manifold, x_new)) return {current, false};
      current = add(tree, x_new, current, -1);
      if ((target - current->x).norm() <= 1e-12) return {current, true};
    }
    return {current, false};
  }

  Eigen::VectorXd sample() {
    Eigen::VectorXd x(dofs_.size());
    for (int i = 0; i < x.size(); ++i)
      x[i] = std::uniform_real_distribution<double>(lower_[i], upper_[i])(rng_);
    return x;
  }

  void search(CbirrtResult& result) {
    std::ostringstream dropped;
    const Eigen::VectorXd x_start = reduce(problem_.start.q);
    if (const std::string why = invalid_reason(x_start); !why.empty()) {
      result.status = CbirrtStatus::kNoPlan;
      result.message = "start " + why;
      return;
    }
    for (Tree& t : trees_) t.nn = make_nn();
    add(trees_[0], x_start, nullptr, -1);
    for (std::size_t g = 0; g < problem_.goals.size(); ++g) {
      const Eigen::VectorXd x_goal = reduce(problem_.goals[g]);
      if (const std::string why = invalid_reason(x_goal); !why.empty()) {
        dropped << "goal " << g << " dropped: " << why << "; ";
        continue;
      }
      add(trees_[1], x_goal, nullptr, static_cast<int>(g));
    }
    if (trees_[1].nodes.empty()) {
      result.status = CbirrtStatus::kNoPlan;
      result.message = dropped.str() + "no valid goal";
      return;
    }
    const ob::PlannerTerminationCondition ptc =
        ob::timedPlannerTerminationCondition(options_.time_limit);
    int a = 0;
    Node query;
    for (;;) {
      if (ptc) {
        result.status = CbirrtStatus::kTimeout;
        result.message = dropped.str() + "time limit reached without a path";
        return;
      }
      if (options_.max_iterations > 0 && result.iterations >= options_.max_iterations) {
        result.status = CbirrtStatus::kNoPlan;
        result.message = dropped.str() + "iteration limit reached without a path";
        return;
      }
      ++result.iterations;
      query.x = sample();
      const Node* near_a = trees_[a].nn->nearest(&query);
      [[maybe_unused]] const auto [reached_a, arrived] =
          extend(trees_[a], near_a, query.x, false, ptc);
      if (reached_a != near_a) {
        const Node* near_b = trees_[1 - a].nn->nearest(reached_a);
        const auto [last_b, connected] = extend(trees_[1 - a], near_b, reached_a->x, true, ptc);
        if (connected) {
          const Node* in_start = a == 0 ? reached_a : last_b;
          const Node* in_goal = a == 0 ? last_b : reached_a;
          for (const Node* n = in_start; n != nullptr; n = n->parent) path_.push_back(n->x);
          std::reverse(path_.begin(), path_.end());
          // The connection node appears in both trees: skip its goal-tree copy.
          for (const Node* n = in_goal->parent; n != nullptr; n = n->parent) path_.push_back(n->x);
          result.goal_index = in_goal->root;
          result.status = CbirrtStatus::kSolved;
          result.message = dropped.str() + "solved";
          return;
        }
      }
      a = 1 - a;
    }
  }

  // Constrained shortcutting: replace the waypoints between i and j by a constrained extension
  // from i to j when it arrives and is shorter.
  void shortcut(CbirrtResult& result) {
    if (options_.shortcut_iterations == 0) return;
    const ob::PlannerTerminationCondition ptc =
        ob::timedPlannerTerminationCondition(options_.shortcut_time_limit);
    Eigen::VectorXd x_new;
    for (int it = 0; it < options_.shortcut_iterations && !ptc; ++it) {
      const int n = static_cast<int>(path_.size());
      if (n < 3) return;
      const int i = std::uniform_int_distribution<int>(0, n - 3)(rng_);
      const int j = std::uniform_int_distribution<int>(i + 2, n - 1)(rng_);
      double old_length = 0.0;
      for (int k = i + 1; k <= j; ++k) old_length += (path_[k] - path_[k - 1]).norm();
      if ((path_[j] - path_[i]).norm() >= old_length - 1e-9) continue;
      std::vector<Eigen::VectorXd> segment;
      Eigen::VectorXd current = path_[i];
      double new_length = 0.0;
      bool arrived = false;
      while (!ptc && new_length < old_length) {
        if (!step(current, path_[j], true, x_new)) break;
        new_length += (x_new - current).norm();
        current = x_new;
        if ((path_[j] - current).norm() <= 1e-12) {
          arrived = true;
          break;
        }
        segment.push_back(current);
      }
      if (!arrived || new_length >= old_length - 1e-9) continue;
      path_.erase(path_.begin() + i + 1, path_.begin() + j);
      path_.insert(path_.begin() + i + 1, segment.begin(), segment.end());
      ++result.shortcuts_accepted;
    }
  }

  const CbirrtProblem& problem_;
  const CbirrtOptions& options_;
  const core::KinematicModel& robot_;
  std::vector<int> dofs_;
  Eigen::VectorXd lower_, upper_;
  ob::SpaceInformationPtr si_;
  const ValidityChecker* checker_ = nullptr;
  ob::State* from_ = nullptr;
  ob::State* to_ = nullptr;
  std::optional<Projector> projector_;
  constraints::WorldState world_;
  constraints::EvaluationData data_;
  std::mt19937_64 rng_;
  Tree trees_[2];
  std::vector<Eigen::VectorXd> path_;
  int projections_ = 0, projection_failures_ = 0, rejected_ = 0;
};

void validate(const CbirrtProblem& problem, const CbirrtOptions& options) {
  if (problem.evaluator == nullptr) throw InputError(kWhere, "problem.evaluator is null");
  const core::KinematicModel& robot = problem.evaluator->robot();
  const int n = robot.num_dofs();
  if (problem.start.robot != nullptr && problem.start.robot != &robot)
    throw InputError(kWhere, "problem.start.robot is not the evaluator's robot");
  auto size_error = [&](const std::string& what, Eigen::Index size) {
    std::ostringstream s;
    s << what << " has " << size << " values, the robot '" << robot.name() << "' has " << n
      << " dofs";
    return InputError(kWhere, s.str());
  };
  if (problem.start.q.size() != n) throw size_error("problem.start.q", problem.start.q.size());
  if (problem.goals.empty()) throw InputError(kWhere, "problem.goals is empty: give at least one");
  for (std::size_t g = 0; g < problem.goals.size(); ++g) {
    if (problem.goals[g].size() != n)
      throw size_error("problem.goals[" + std::to_string(g) + "]", problem.goals[g].size());
  }
  std::set<int> seen;
  for (const int d : problem.dofs) {
    if (d < 0 || d >= n)
      throw InputError(kWhere, "problem.dofs: dof " + std::to_string(d) + " out of range [0, " +
                                   std::to_string(n) + ")");
    if (!seen.insert(d).second)
      throw InputError(kWhere, "problem.dofs: dof " + std::to_string(d) + " listed twice");
  }
  if ((problem.collision_model == nullptr) != (problem.collision_world == nullptr))
    throw InputError(kWhere, "give both collision_model and collision_world, or neither");
  if (problem.collision_model != nullptr && problem.collision_model->kinematics().num_dofs() != n)
    throw InputError(kWhere, "collision_model describes another robot (dof count differs)");
  if (problem.collision_world != nullptr) {
    internal::validate_state_collision(kWhere, *problem.collision_model, *problem.collision_world,
                                       problem.start, problem.attached_touch_links,
                                       problem.allowed_contacts);
  }
  if (options.motion_check == CbirrtOptions::MotionCheck::kContinuous) {
    if (problem.collision_model == nullptr)
      throw InputError(kWhere, "options.motion_check kContinuous needs collision_model/world");
    if (!problem.start.attached.empty())
      throw InputError(kWhere,
                       "options.motion_check kContinuous does not support held objects "
                       "(start.attached): use kDiscrete");
    if (!(options.continuous.clearance > 0.0) || options.continuous.max_steps <= 0)
      throw InputError(kWhere, "options.continuous: clearance and max_steps must be > 0");
  }
  if (!(options.step_size > 0.0)) throw InputError(kWhere, "options.step_size must be > 0");
  if (!(options.min_step_ratio >= 0.0 && options.min_step_ratio < 1.0))
    throw InputError(kWhere, "options.min_step_ratio must be in [0, 1)");
  if (!(options.collision_resolution >= 0.0))
    throw InputError(kWhere, "options.collision_resolution must be >= 0");
  if (!(options.time_limit > 0.0) || !(options.shortcut_time_limit > 0.0))
    throw InputError(kWhere, "options.time_limit and shortcut_time_limit must be > 0 [s]");
  if (options.max_iterations < 0 || options.shortcut_iterations < 0)
    throw InputError(kWhere, "options.max_iterations and shortcut_iterations must be >= 0");
}

}  // namespace

std::string to_string(CbirrtStatus status) {
  switch (status) {
    case CbirrtStatus::kSolved:
      return "solved";
    case CbirrtStatus::kTimeout:
      return "timeout";
    case CbirrtStatus::kNoPlan:
      return "no_plan";
  }
  return "unknown";
}

CbirrtResult plan_cbirrt(const CbirrtProblem& problem, const CbirrtOptions& options) {
  validate(problem, options);
  std::vector<int> dofs = problem.dofs;
  if (dofs.empty()) {
    for (int i = 0; i < problem.evaluator->robot().num_dofs(); ++i) dofs.push_back(i);
  }
  Planner planner(problem, options, std::move(dofs));
  return planner.run();
}

double path_length(const std::vector<Eigen::VectorXd>& path, const std::vector<int>& dofs) {
  double l = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    DEXPBD_DEMAND(path[i].size() == path[i - 1].size(), "waypoints of different sizes");
    if (dofs.empty()) {
      l += (path[i] - path[i - 1]).norm();
      continue;
    }
    double s = 0.0;
    for (const int d : dofs) {
      DEXPBD_DEMAND(d >= 0 && d < path[i].size(), "dof " << d << " out of range");
      s += (path[i][d] - path[i - 1][d]) * (path[i][d] - path[i - 1][d]);
    }
    l += std::sqrt(s);
  }
  return l;
}

}  // namespace dexpbd::planning
