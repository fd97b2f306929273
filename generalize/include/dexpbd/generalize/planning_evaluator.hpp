// The generalisation's state evaluator: plans the strategy graph with a subset of its
// constraints on one test problem (planning/strategy_planner.hpp) and returns success, subgoals
// reached and the per-constraint projection statistics.
#pragma once

#include <memory>
#include <vector>

#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/generalize/problems.hpp"
#include "dexpbd/generalize/search.hpp"
#include "dexpbd/planning/strategy_planner.hpp"

namespace dexpbd::generalize {

struct PlanningEvaluatorOptions {
  /// The planner's options; active_constraints and seed are set per evaluation.
  planning::StrategyPlanningOptions planning = default_planning();
  /// A run counts as a success only when planning::check_plan accepts the plan too.
  bool check = true;
  /// Constraint ids that take part in every evaluation besides the state's (not searched over:
  /// `dexpbd generalize --keep`).
  std::vector<int> always_active;

  /// Budgets for reproducible searches: every tree search is bounded by an iteration count
  /// (cbirrt.max_iterations 1500, OMPL baseline not used) and the wall-clock limits are
  /// generous safety nets (arc 30 s, run 120 s), so an outcome depends on the seed only unless
  /// a safety net stops it (counted: ProblemOutcome::hit_time_limit).
  static planning::StrategyPlanningOptions default_planning();
};

class PlanningEvaluator final : public StateEvaluator {
 public:
  /// One planning world per problem (the base scene with the problem's placements). InputError
  /// for a problem whose scene does not fit the graph.
  PlanningEvaluator(const constraints::StrategyGraph& graph, const ProblemSet& problems,
                    core::ObjectLibrary& objects, PlanningEvaluatorOptions options = {});

  int problem_count() const override { return static_cast<int>(worlds_.size()); }
  ProblemOutcome evaluate(const std::vector<int>& active_ids, int problem,
                          std::uint64_t seed) const override;

 private:
  const constraints::StrategyGraph& graph_;
  std::vector<std::unique_ptr<planning::PlanningWorld>> worlds_;
  PlanningEvaluatorOptions options_;
};

/// The graph without the constraints whose ids are not in `keep` (node and arc constraints
/// alike); ids keep their values.
constraints::StrategyGraph filter_constraints(const constraints::StrategyGraph& graph,
                                              const std::vector<int>& keep);

}  // namespace dexpbd::generalize
