#include "dexpbd/generalize/planning_evaluator.hpp"

#include <algorithm>
#include <set>

#include "dexpbd/core/error.hpp"

namespace dexpbd::generalize {

planning::StrategyPlanningOptions PlanningEvaluatorOptions::default_planning() {
  planning::StrategyPlanningOptions o;
  o.cbirrt.max_iterations = 1500;
  o.cbirrt.shortcut_iterations = 0;  // success and statistics do not depend on path quality
  o.arc_time_limit = 30.0;
  o.time_limit = 120.0;
  return o;
}

PlanningEvaluator::PlanningEvaluator(const constraints::StrategyGraph& graph,
                                     const ProblemSet& problems, core::ObjectLibrary& objects,
                                     PlanningEvaluatorOptions options)
    : graph_(graph), options_(std::move(options)) {
  const core::Scene base = core::load_scene(problems.base_scene_path());
  for (const TestProblem& p : problems.problems) {
    const core::Scene scene = problem_scene(base, p);
    try {
      worlds_.push_back(std::make_unique<planning::PlanningWorld>(graph, scene, objects));
    } catch (const InputError& e) {
      throw InputError("problem " + p.name, e.what());
    }
  }
}

ProblemOutcome PlanningEvaluator::evaluate(const std::vector<int>& active_ids, int problem,
                                           std::uint64_t seed) const {
  DEXPBD_DEMAND(problem >= 0 && problem < problem_count(), "problem index " << problem);
  const planning::PlanningWorld& world = *worlds_[static_cast<std::size_t>(problem)];
  planning::StrategyPlanningOptions o = options_.planning;
  o.active_constraints = std::set<int>(active_ids.begin(), active_ids.end());
  o.active_constraints->insert(options_.always_active.begin(), options_.always_active.end());
  o.seed = seed;
  const planning::StrategyPlan plan = planning::plan_strategy(graph_, world, o);
  ProblemOutcome out;
  out.success = plan.success;
  out.message = plan.message;
  if (plan.success && options_.check) {
    const planning::PlanCheck check = planning::check_plan(plan, graph_, world);
    if (!check.ok) {
      out.success = false;
      out.message = "plan check failed: " +
                    (check.problems.empty() ? std::string("?") : check.problems.front());
    }
  }
  out.subgoals_reached = plan.subgoals_reached;
  out.subgoals_total = static_cast<int>(plan.subgoals.size());
  out.planning_time = plan.planning_time;
  out.hit_time_limit = plan.wall_clock_stops > 0;
  for (const planning::ConstraintPlanningStatistics& s : plan.statistics)
    out.statistics[s.id] = {s.attempts, s.failures};
  return out;
}

constraints::StrategyGraph filter_constraints(const constraints::StrategyGraph& graph,
                                              const std::vector<int>& keep) {
  const std::set<int> k(keep.begin(), keep.end());
  constraints::StrategyGraph g = graph;
  const auto drop = [&](std::vector<constraints::TaskConstraint>& cs) {
    cs.erase(std::remove_if(cs.begin(), cs.end(),
                            [&](const constraints::TaskConstraint& c) { return !k.count(c.id); }),
             cs.end());
  };
  for (constraints::StrategyNode& n : g.nodes) drop(n.constraints);
  for (constraints::StrategyArc& a : g.arcs) drop(a.constraints);
  return g;
}

}  // namespace dexpbd::generalize
