// `dexpbd plan`: a relaxed strategy graph + a scene -> a plan (docs/strategy_planning.md): arc
// after arc, goal sampling on the target node's constraints, contact projection, CBiRRT on the
// arc's constraints, backtracking; the plan re-checked independently of the planner.
#include <cstdio>
#include <memory>
#include <set>
#include <string>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/app/world_loading.hpp"
#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/planning/strategy_planner.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;

struct PlanArgs {
  std::string graph;
  std::string scene;
  std::string output;
  std::string report;
  std::string datasets;
  std::string active;  // file with {"active": [ids]} (e.g. from dexpbd generalize)
  std::string select;  // ECMAScript regex on constraint names
  int first_arc = 0;
  int last_arc = -1;
  int goals = 3;
  int rounds = 6;
  int backtracks = 4;
  double time_limit = 60.0;
  double arc_time_limit = 1.0;
  std::string projection = "newton";
  bool no_contact_projection = false;
  bool no_goal_repair = false;
  double push_contact_threshold = 0.001;
  double press_depth = -0.001;
  double touch_clearance = 0.002;
  bool no_press_path = false;
  bool no_touch_placement = false;
  bool no_support_pivot = false;
  bool no_push_rules = false;
  std::uint64_t seed = 1;
};

int run_plan(const PlanArgs& args) {
  const constraints::StrategyGraph graph = constraints::load_strategy_graph(args.graph);
  const core::Scene scene = core::load_scene(args.scene);
  core::ObjectLibrary objects(
      resolve_objects_root(args.datasets, fs::path(args.scene).parent_path()));
  const planning::PlanningWorld world(graph, scene, objects);

  planning::StrategyPlanningOptions o;
  o.first_arc = args.first_arc;
  o.last_arc = args.last_arc;
  o.goals_per_round = args.goals;
  o.goal_rounds = args.rounds;
  o.max_backtracks = args.backtracks;
  o.time_limit = args.time_limit;
  o.arc_time_limit = args.arc_time_limit;
  o.contact_projection = !args.no_contact_projection;
  o.repair_colliding_goals = !args.no_goal_repair;
  o.push_contact_threshold = args.push_contact_threshold;
  o.press_depth = args.press_depth;
  o.touch_clearance = args.touch_clearance;
  o.press_rides_object = !args.no_press_path;
  o.place_touch_contacts = !args.no_touch_placement;
  o.support_pivot = !args.no_support_pivot;
  if (args.no_push_rules) o.disable_push_rules();
  o.seed = args.seed;
  if (args.projection == "rgd") {
    o.goal_sampling.projection.method =
        planning::ProjectionOptions::Method::kRandomizedGradientDescent;
    o.cbirrt.projection.method = planning::ProjectionOptions::Method::kRandomizedGradientDescent;
  } else if (args.projection != "newton") {
    throw InputError("--projection " + args.projection, "expected newton or rgd");
  }
  o.active_constraints = select_constraints(graph, args.active, args.select);
  const planning::StrategyPlan plan = planning::plan_strategy(graph, world, o);
  const planning::PlanCheck check = planning::check_plan(plan, graph, world);
  planning::save_plan(plan, args.output);

  std::printf("%s: %s in %.2f s, %d/%zu subgoals reached, %d backtracks\n", args.output.c_str(),
              plan.success ? "planned" : "NO PLAN", plan.planning_time, plan.subgoals_reached,
              plan.subgoals.size(), plan.backtracks);
  if (!plan.success) std::printf("  %s\n", plan.message.c_str());
  for (const planning::PlanSegment& s : plan.segments) {
    std::printf(
        "  %-8s %s: %3zu waypoints, %zu path + %zu goal constraints planned, %zu object "
        "constraints left to physics, %.2f s%s\n",
        s.kind.c_str(),
        s.kind == "arc" ? (std::to_string(s.from) + " -> " + std::to_string(s.to)).c_str()
                        : ("-> " + std::to_string(s.to)).c_str(),
        s.waypoints.size(), s.path_constraints.size(), s.goal_constraints.size(),
        s.object_constraints.size(), s.planning_time,
        s.held.empty() ? "" : (", holding " + s.held.front().object).c_str());
    if (s.press) std::printf("    planned as a press riding with the pushed object\n");
    if (!s.press_note.empty()) std::printf("    no press path: %s\n", s.press_note.c_str());
  }
  std::printf(
      "  check: %s (%d waypoints, %d constraint evaluations, max distance %.2e, %d in "
      "collision)\n",
      check.ok ? "ok" : "FAILED", check.waypoints, check.constraint_evaluations, check.max_distance,
      check.collisions);
  for (const std::string& p : check.problems) std::printf("    %s\n", p.c_str());

  core::Json report;
  report["status"] = plan.success && check.ok ? "ok" : "failed";
  report["graph"] = args.graph;
  report["scene"] = args.scene;
  report["output"] = args.output;
  report["success"] = plan.success;
  report["message"] = plan.message;
  report["planning_time_s"] = plan.planning_time;
  report["subgoals_reached"] = plan.subgoals_reached;
  const core::Json pj = planning::to_json(plan);
  report["subgoals"] = pj["subgoals"];
  report["backtracks"] = plan.backtracks;
  core::Json segs = core::Json::array();
  for (const planning::PlanSegment& s : plan.segments) {
    segs.push_back({{"kind", s.kind},
                    {"arc", s.arc},
                    {"waypoints", s.waypoints.size()},
                    {"path_constraints", s.path_constraints.size()},
                    {"goal_constraints", s.goal_constraints.size()},
                    {"object_constraints", s.object_constraints.size()},
                    {"planning_time_s", s.planning_time},
                    {"attempts", s.attempts},
                    {"press", s.press},
                    {"press_note", s.press_note}});
  }
  report["segments"] = segs;
  report["statistics"] = pj["statistics"];
  report["check"] = {{"ok", check.ok},
                     {"waypoints", check.waypoints},
                     {"constraint_evaluations", check.constraint_evaluations},
                     {"max_distance", check.max_distance},
                     {"collisions", check.collisions},
                     {"problems", check.problems}};
  report["seed"] = args.seed;
  write_report(args.report, "plan", report);
  return plan.success && check.ok ? kExitOk : kExitFailure;
}

}  // namespace

void register_plan(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* cmd = add_command(
      app, "plan",
      "Plan a relaxed strategy graph in a scene: goal sampling, contact projection and CBiRRT "
      "arc after arc with backtracking; writes the plan and checks it independently",
      slot, [args]() { return run_plan(*args); });
  cmd->add_option("graph", args->graph, "Relaxed strategy graph (dexpbd relax)")->required();
  cmd->add_option("--scene", args->scene,
                  "Scene: robot, table, objects (instance names as in the graph)")
      ->required();
  cmd->add_option("-o,--output", args->output, "Plan file to write")->required();
  cmd->add_option("--report", args->report, "Write a JSON report");
  cmd->add_option("--active", args->active,
                  "JSON file {\"active\": [ids]}: plan with these constraints only");
  cmd->add_option("--select", args->select,
                  "Plan only constraints whose name matches this regex (ECMAScript), e.g. "
                  "'^contact|^position\\(right/wrist, spoon/com\\)/box'; with --active: both");
  cmd->add_option("--first-arc", args->first_arc, "First arc to plan")->capture_default_str();
  cmd->add_option("--last-arc", args->last_arc, "Last arc to plan (-1: the last)")
      ->capture_default_str();
  cmd->add_option("--goals", args->goals, "Goals sampled per goal round")->capture_default_str();
  cmd->add_option("--rounds", args->rounds, "Goal rounds per arc")->capture_default_str();
  cmd->add_option("--backtracks", args->backtracks, "Backtracks over the run")
      ->capture_default_str();
  cmd->add_option("--time-limit", args->time_limit, "Whole run [s]")->capture_default_str();
  cmd->add_option("--arc-time-limit", args->arc_time_limit, "Tree search per arc attempt [s]")
      ->capture_default_str();
  cmd->add_option("--projection", args->projection, "newton or rgd")->capture_default_str();
  cmd->add_flag("--no-contact-projection", args->no_contact_projection,
                "Skip contact projection of sampled goals");
  cmd->add_flag("--no-goal-repair", args->no_goal_repair,
                "Drop sampled goals in collision instead of repairing them by contact projection");
  cmd->add_option("--push-contact-threshold", args->push_contact_threshold,
                  "Goal contacts with pushed objects come this close to the object at its "
                  "predicted pose [m] (0: the contact's own threshold)")
      ->check(CLI::Range(0.0, 0.1))
      ->capture_default_str();
  cmd->add_option("--press-depth", args->press_depth,
                  "A press's closing motion stops this far into the pushed object's mesh [m] "
                  "(negative: short of it)")
      ->check(CLI::Range(-0.01, 0.01))
      ->capture_default_str();
  cmd->add_option("--touch-clearance", args->touch_clearance,
                  "Goals of an arc that touches an object it does not push keep this far from "
                  "it [m] (0: off)")
      ->check(CLI::Range(0.0, 0.05))
      ->capture_default_str();
  cmd->add_flag("--no-touch-placement", args->no_touch_placement,
                "Do not slide the reach's touching links over the demonstrated contact points");
  cmd->add_flag("--no-support-pivot", args->no_support_pivot,
                "Keep predicted poses of pushed objects that sink into the table or lift off it "
                "(default: turn them about their support)");
  cmd->add_flag("--no-press-path", args->no_press_path,
                "Plan pushes by goal sampling and tree search only, not as a press riding with "
                "the object");
  cmd->add_flag(
      "--no-push-rules", args->no_push_rules,
      "Plan pushes and touches like any contact: 5 mm contact band, sampled targets, goals "
      "anywhere near the start, touching links pass into the object, no press path, no touch "
      "clearance (for comparison)");
  cmd->add_option("--seed", args->seed, "Seed of every random choice")->capture_default_str();
  cmd->add_option("--datasets", args->datasets, "datasets folder (default: the nearest one)");
}

}  // namespace dexpbd::app
