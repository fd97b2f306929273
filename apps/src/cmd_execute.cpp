// `dexpbd execute`: a plan (dexpbd plan) executed in the Bullet world of its scene
// (docs/simulation.md): every segment timed, tracked by the joint motors at 1 kHz and recorded;
// the run validated against the strategy graph's constraints on the simulated robot and object
// poses; when an object constraint is violated the graph is planned again with another seed,
// up to --max-attempts.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <set>
#include <string>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/app/progress.hpp"
#include "dexpbd/app/world_loading.hpp"
#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/planning/strategy_planner.hpp"
#include "dexpbd/simulation/execution.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;

struct ExecuteArgs {
  std::string plan;
  std::string graph;
  std::string scene;
  std::string output;
  std::string report;
  std::string datasets;
  bool realtime = false;
  bool no_press_guard = false;
  bool guard_searched_pushes = false;
  std::uint64_t seed = 0;  // 0: the plan's seed + 1 for the first replan
  int max_attempts = 3;
  int record_every = 10;  // 100 Hz samples of the 1 kHz physics (~4 MB per 16 s run)
  double settle_time = 0.3;
  double hold_time = 0.3;
  double velocity_scale = 0.5;
  double time_step = 1e-3;
  int solver_iterations = simulation::WorldOptions{}.solver_iterations;
  double tolerance = 0.0;
  double arc_check_step = 0.01;
  bool plan_constraints_only = false;
  double replan_time_limit = 60.0;
};

// The options the plan was made with, as far as the plan file tells: the constraint ids it
// lists and its arc range.
planning::StrategyPlanningOptions replanning_options(const planning::StrategyPlan& plan,
                                                     double time_limit) {
  planning::StrategyPlanningOptions o;
  std::set<int> ids;
  int first = -1, last = -1;
  for (const planning::PlanSegment& s : plan.segments) {
    for (const auto* list : {&s.path_constraints, &s.goal_constraints, &s.object_constraints}) {
      ids.insert(list->begin(), list->end());
    }
    if (s.kind == "arc" && s.arc >= 0) {
      first = first < 0 ? s.arc : std::min(first, s.arc);
      last = std::max(last, s.arc);
    }
  }
  if (!ids.empty()) o.active_constraints = ids;
  if (first >= 0) {
    o.first_arc = first;
    o.last_arc = last;
  }
  o.time_limit = time_limit;
  return o;
}

core::Json checks_json(const simulation::Validation& v, bool object_and_force_only) {
  core::Json full = simulation::to_json(v);
  if (!object_and_force_only) return full["checks"];
  core::Json out = core::Json::array();
  for (const core::Json& c : full["checks"]) {
    if (c["class"] != "robot") out.push_back(c);
  }
  return out;
}

void print_validation(const simulation::Validation& v) {
  std::printf(
      "  validation: %s: %d/%d object constraints violated, %d/%d constraints violated "
      "overall, %d not evaluable\n",
      v.success ? "success" : "FAILED", v.object_violated, v.object_constraints, v.violated,
      v.evaluated, v.skipped);
  // The violated object and force constraints, worst first (all of them in the report).
  std::vector<const simulation::ConstraintCheck*> violated;
  for (const simulation::ConstraintCheck& c : v.checks) {
    if (c.cls != simulation::ConstraintClass::kRobot && c.evaluated && !c.held) {
      violated.push_back(&c);
    }
  }
  std::stable_sort(violated.begin(), violated.end(),
                   [](const auto* a, const auto* b) { return a->distance > b->distance; });
  if (!violated.empty()) {
    std::printf("    %-66s %4s %-5s %-6s %10s\n", "violated object/force constraint", "arc",
                "where", "class", "by");
  }
  for (std::size_t i = 0; i < violated.size() && i < 20; ++i) {
    const simulation::ConstraintCheck& c = *violated[i];
    std::printf("    %-66s %4d %-5s %-6s %10.4f\n", c.name.substr(0, 66).c_str(), c.arc,
                c.node ? "node" : "arc", simulation::to_string(c.cls).c_str(), c.distance);
  }
  if (violated.size() > 20) std::printf("    ... %zu more in the report\n", violated.size() - 20);
  for (const simulation::FrameMotion& m : v.motions) {
    std::printf(
        "    %s/%s over arc %d: simulated dz %+.1f mm, demonstrated %+.1f mm "
        "(|d| %.1f vs %.1f mm)\n",
        m.object.c_str(), m.label.c_str(), m.arc, 1e3 * m.simulated.z(), 1e3 * m.demonstrated.z(),
        1e3 * m.simulated.norm(), 1e3 * m.demonstrated.norm());
  }
}

int run_execute(const ExecuteArgs& args) {
  if (args.max_attempts < 1) throw InputError("--max-attempts", "must be at least 1");
  const constraints::StrategyGraph graph = constraints::load_strategy_graph(args.graph);
  const core::Scene scene = core::load_scene(args.scene);
  core::ObjectLibrary objects(
      resolve_objects_root(args.datasets, fs::path(args.scene).parent_path()));
  const planning::PlanningWorld world(graph, scene, objects);
  planning::StrategyPlan plan = planning::load_plan(args.plan);

  simulation::WorldDescription description = simulation::describe_scene(scene, objects);
  description.robot = world.robot_ptr();
  simulation::ExecutionOptions eo;
  eo.world.time_step = args.time_step;
  eo.world.solver_iterations = args.solver_iterations;
  eo.settle_time = args.settle_time;
  eo.hold_time = args.hold_time;
  eo.record_every = args.record_every;
  eo.velocity_scale = args.velocity_scale;
  eo.realtime = args.realtime;
  eo.press_guard = !args.no_press_guard;
  eo.guard_searched_pushes = args.guard_searched_pushes;
  simulation::ValidationOptions vo;
  vo.tolerance = args.tolerance;
  vo.arc_check_step = args.arc_check_step;
  vo.plan_constraints_only = args.plan_constraints_only;
  const planning::StrategyPlanningOptions replan = replanning_options(plan, args.replan_time_limit);
  const std::uint64_t seed0 = args.seed != 0 ? args.seed : plan.seed + 1;

  fs::create_directories(args.output);
  core::Json attempts = core::Json::array();
  bool success = false;
  core::Json final_validation;
  std::string plan_file = args.plan;
  for (int attempt = 0; attempt < args.max_attempts; ++attempt) {
    core::Json a;
    a["attempt"] = attempt;
    if (attempt > 0) {
      planning::StrategyPlanningOptions o = replan;
      o.seed = seed0 + static_cast<std::uint64_t>(attempt - 1);
      std::printf("attempt %d: replanning with seed %llu\n", attempt,
                  static_cast<unsigned long long>(o.seed));
      plan = planning::plan_strategy(graph, world, o);
      plan_file =
          (fs::path(args.output) / ("attempt_" + std::to_string(attempt) + "_plan.json")).string();
      planning::save_plan(plan, plan_file);
      a["seed"] = o.seed;
      a["planned"] = plan.success;
      a["planning_time_s"] = plan.planning_time;
      if (!plan.success) {
        std::printf("  no plan: %s\n", plan.message.c_str());
        a["message"] = plan.message;
        a["plan"] = plan_file;
        attempts.push_back(a);
        continue;
      }
    } else {
      a["seed"] = plan.seed;
      a["planned"] = plan.success;
    }
    a["plan"] = plan_file;
    simulation::SimulatedRun run;
    {
      Progress progress("execute", static_cast<long>(plan.segments.size()), "segments");
      run = simulation::execute_plan(plan, description, eo,
                                     [&](int done, int) { progress.update(done); });
    }
    const fs::path run_file =
        fs::path(args.output) / ("attempt_" + std::to_string(attempt) + "_run.json");
    simulation::save_run(run, run_file);
    const simulation::Validation v = simulation::validate_run(run, plan, graph, world.evaluator(),
                                                              scene.table, scene.robot->X_WB, vo);
    const fs::path validation_file =
        fs::path(args.output) / ("attempt_" + std::to_string(attempt) + "_validation.json");
    core::write_json_file_atomic(simulation::to_json(v), validation_file);
    std::printf("attempt %d: %s, %.2f s simulated in %.2f s (%.1fx real time), %zu samples\n",
                attempt, run_file.string().c_str(), run.simulated_time, run.wall_time,
                run.wall_time > 0 ? run.simulated_time / run.wall_time : 0.0, run.samples.size());
    for (const simulation::SegmentRun& s : run.segments) {
      std::printf("  %-8s %2d: %.2f s motion + %.2f s hold, max tracking error %.4f%s\n",
                  s.kind.c_str(), s.arc, s.t_motion_end - s.t_begin, s.t_end - s.t_motion_end,
                  s.max_tracking_error,
                  s.stopped_early ? " (press guard: the object made its predicted motion)" : "");
    }
    print_validation(v);
    const core::Json vj = simulation::to_json(v);
    a["run"] = run_file.string();
    a["validation_file"] = validation_file.string();
    a["simulated_time_s"] = run.simulated_time;
    a["wall_time_s"] = run.wall_time;
    a["success"] = v.success;
    a["object_constraints"] = v.object_constraints;
    a["object_violated"] = v.object_violated;
    a["evaluated"] = v.evaluated;
    a["violated"] = v.violated;
    a["skipped"] = v.skipped;
    a["worst_object_violation"] = v.worst_object_violation;
    a["frame_motions"] = vj["frame_motions"];
    core::Json segs = core::Json::array();
    for (const simulation::SegmentRun& s : run.segments) {
      segs.push_back({{"kind", s.kind},
                      {"arc", s.arc},
                      {"motion_s", s.t_motion_end - s.t_begin},
                      {"hold_s", s.t_end - s.t_motion_end},
                      {"max_tracking_error", s.max_tracking_error},
                      {"stopped_early", s.stopped_early}});
    }
    a["segments"] = segs;
    // The validation table: object and force constraints in full, robot ones in the file.
    a["checks"] = checks_json(v, true);
    attempts.push_back(a);
    final_validation = vj;
    if (v.success) {
      success = true;
      break;
    }
  }
  std::printf("%s after %zu attempt(s)\n", success ? "SUCCESS" : "FAILED", attempts.size());

  core::Json report;
  report["status"] = success ? "ok" : "failed";
  report["plan"] = args.plan;
  report["graph"] = args.graph;
  report["scene"] = args.scene;
  report["output"] = args.output;
  report["success"] = success;
  report["attempts"] = attempts;
  report["options"] = {{"time_step_s", args.time_step},
                       {"solver_iterations", args.solver_iterations},
                       {"record_every", args.record_every},
                       {"settle_time_s", args.settle_time},
                       {"hold_time_s", args.hold_time},
                       {"velocity_scale", args.velocity_scale},
                       {"tolerance", args.tolerance},
                       {"arc_check_step_s", args.arc_check_step},
                       {"plan_constraints_only", args.plan_constraints_only},
                       {"max_attempts", args.max_attempts},
                       {"realtime", args.realtime},
                       {"press_guard", !args.no_press_guard},
                       {"guard_searched_pushes", args.guard_searched_pushes}};
  write_report(args.report, "execute", report);
  return success ? kExitOk : kExitFailure;
}

}  // namespace

void register_execute(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<ExecuteArgs>();
  CLI::App* cmd = add_command(
      app, "execute",
      "Execute a plan in the Bullet world of its scene: timed segments tracked by the joint "
      "motors, the run recorded and validated against the strategy graph; replans with another "
      "seed while an object constraint is violated",
      slot, [args]() { return run_execute(*args); });
  cmd->add_option("plan", args->plan, "Plan file (dexpbd plan)")->required();
  cmd->add_option("--graph", args->graph, "The relaxed strategy graph the plan was made from")
      ->required();
  cmd->add_option("--scene", args->scene, "Scene the plan was made in")->required();
  cmd->add_option("-o,--output", args->output,
                  "Output folder: attempt_<k>_run.json (time series), attempt_<k>_validation.json, "
                  "attempt_<k>_plan.json (replans)")
      ->required();
  cmd->add_option("--report", args->report, "Write a JSON report");
  cmd->add_flag("--realtime", args->realtime,
                "Step at wall-clock speed (default: as fast as "
                "possible)");
  cmd->add_flag("--no-press-guard", args->no_press_guard,
                "Run every press to its last waypoint (default: a press stops once the pushed "
                "object has made its predicted motion)");
  cmd->add_flag("--guard-searched-pushes", args->guard_searched_pushes,
                "Also guard pushes planned by goal sampling and tree search (default: only "
                "presses planned as riding with the object)");
  cmd->add_option("--seed", args->seed, "Seed of the first replan (default: the plan's seed + 1)");
  cmd->add_option("--max-attempts", args->max_attempts,
                  "Executions at most (the plan, then replans)")
      ->capture_default_str();
  cmd->add_option("--record-every", args->record_every,
                  "Record a sample every N physics steps (1: every 1 ms control step)")
      ->capture_default_str();
  cmd->add_option("--settle", args->settle_time, "Objects settle before the motion [s]")
      ->capture_default_str();
  cmd->add_option("--hold", args->hold_time, "Hold after each segment [s]")->capture_default_str();
  cmd->add_option("--velocity-scale", args->velocity_scale,
                  "Execution speed relative to the URDF velocity limits")
      ->capture_default_str();
  cmd->add_option("--time-step", args->time_step, "Physics step [s]")->capture_default_str();
  cmd->add_option("--solver-iterations", args->solver_iterations, "Constraint solver iterations")
      ->capture_default_str();
  cmd->add_option("--tolerance", args->tolerance, "A constraint holds up to this distance")
      ->capture_default_str();
  cmd->add_option("--arc-check-step", args->arc_check_step,
                  "Arc constraints are evaluated every this many seconds")
      ->capture_default_str();
  cmd->add_flag("--plan-constraints-only", args->plan_constraints_only,
                "Validate only the constraints the plan lists (default: every constraint of the "
                "executed arcs and nodes)");
  cmd->add_option("--replan-time-limit", args->replan_time_limit, "Per replan [s]")
      ->capture_default_str();
  cmd->add_option("--datasets", args->datasets, "datasets folder (default: the nearest one)");
}

}  // namespace dexpbd::app
