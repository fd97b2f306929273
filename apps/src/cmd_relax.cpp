// `dexpbd relax`: a human strategy graph -> the robot's (correspondence relaxation,
// docs/relaxation.md): compare each human hand's fingertip workspace with its robot hand's,
// enlarge the hand-frame constraints by the per-finger distances (wrist: fixed margins), drop
// what the robot cannot do (its missing finger, the human joint-space constraints).
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "dexpbd/app/commands.hpp"
#include "dexpbd/app/world_loading.hpp"
#include "dexpbd/constraints/hand_workspace.hpp"
#include "dexpbd/constraints/relaxation.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/robot_loader.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

struct RelaxArgs {
  std::string graph;
  std::string output;
  std::string report;
  std::string robot;
  std::string hand_map;
  std::string datasets;
  std::string human_range = "model";
  double wrist_margin = 0.040;
  double wrist_orientation_deg = 15.0;
  double finger_orientation_deg = 0.0;
  double object_margin = 0.0;
  double object_orientation_deg = 0.0;
  std::vector<std::string> finger_margins;  ///< finger=metres, overrides the comparison
  int samples = 20000;
  int robot_samples = 200000;
  std::uint64_t seed = 1;
};

int run_relax(const RelaxArgs& args) {
  if (args.human_range != "model" && args.human_range != "demonstrated") {
    throw InputError("--human-range " + args.human_range, "expected model or demonstrated");
  }
  const constraints::StrategyGraph human = constraints::load_strategy_graph(args.graph);
  const fs::path datasets =
      resolve_objects_root(args.datasets, fs::path(args.graph).parent_path()).parent_path();
  const fs::path robot_file = args.robot.empty()
                                  ? datasets / "robots" / "bimanual_lwr4_allegro.json"
                                  : fs::path(args.robot);
  const fs::path map_file = args.hand_map.empty()
                                ? datasets / "robots" / "bimanual_lwr4_allegro_hand_map.json"
                                : fs::path(args.hand_map);
  const auto robot = core::load_robot(robot_file);
  const core::HandMap map = core::load_hand_map(map_file);
  if (map.robot != robot->name()) {
    throw InputError(map_file.string(), "hand map is for robot '" + map.robot + "', " +
                                            robot_file.string() + " is '" + robot->name() + "'");
  }

  constraints::RelaxationOptions options;
  options.wrist_position_margin = args.wrist_margin;
  options.wrist_orientation_margin = args.wrist_orientation_deg * kPi / 180.0;
  options.finger_orientation_margin = args.finger_orientation_deg * kPi / 180.0;
  options.object_position_margin = args.object_margin;
  options.object_orientation_margin = args.object_orientation_deg * kPi / 180.0;
  std::map<std::string, double> overrides;
  for (const std::string& item : args.finger_margins) {
    const auto eq = item.find('=');
    double value = std::nan("");
    try {
      if (eq != std::string::npos) value = std::stod(item.substr(eq + 1));
    } catch (const std::exception&) {
    }
    const std::string finger = item.substr(0, eq);
    if (eq == std::string::npos || !std::isfinite(value) || value < 0.0 ||
        !core::human_finger_of(finger + "_")) {
      throw InputError("--finger-margin " + item,
                       "expected <finger>=<metres >= 0>, finger one "
                       "of thumb, index, middle, ring, little");
    }
    overrides[finger] = value;
  }

  // The workspace comparison per hand (skipped when every mapped finger's margin is given).
  core::Json comparisons = core::Json::array();
  constraints::WorkspaceOptions ws;
  ws.samples_per_finger = args.samples;
  ws.robot_samples_per_finger = args.robot_samples;
  ws.seed = args.seed;
  for (const constraints::GraphHand& hand : human.hands) {
    const core::HandCorrespondence* c = map.find(hand.name);
    if (c == nullptr) {
      throw InputError(map_file.string(),
                       "no robot hand for the demonstrator's hand '" + hand.name + "'");
    }
    bool all_given = true;
    for (const auto& [finger, robot_finger] : c->fingers) {
      if (robot_finger && !overrides.count(finger)) all_given = false;
    }
    std::map<std::string, double> margins = overrides;
    if (!all_given) {
      constraints::HumanJointRange range;
      std::string range_source = args.human_range;
      if (args.human_range == "demonstrated" &&
          !constraints::graph_joint_range(human, hand.name, range.lower, range.upper)) {
        throw InputError(args.graph, "hand '" + hand.name +
                                         "' has no configuration constraints (no joint angles "
                                         "recorded): use --human-range model");
      }
      if (args.human_range == "model") {
        range = constraints::model_joint_range(core::build_human_hand(hand.parameters));
      }
      std::fprintf(stderr, "relax: comparing the %s hand's workspace with the %s ...\n",
                   hand.name.c_str(), c->robot_hand.c_str());
      const constraints::WorkspaceComparison w =
          constraints::compare_hand_workspaces(hand.parameters, range, *robot, *c, ws);
      std::printf("%s hand vs %s (%s joint range): objective %.2f -> %.2f mm\n", hand.name.c_str(),
                  c->robot_hand.c_str(), range_source.c_str(), w.before_objective * 1e3,
                  w.objective * 1e3);
      for (const auto& f : w.fingers) {
        std::printf("  %-6s %.2f mm (%.1f %% of the human points outside)\n", f.finger.c_str(),
                    f.mean_distance_m * 1e3, 100.0 * f.fraction_outside);
        if (!margins.count(f.finger)) margins[f.finger] = f.mean_distance_m;
      }
      core::Json j = constraints::to_json(w);
      j["human_range"] = range_source;
      comparisons.push_back(j);
    }
    options.hand_finger_position_margins[hand.name] = margins;
  }

  core::Json relaxation = {{"robot_file", robot_file.string()},
                           {"hand_map_file", map_file.string()},
                           {"workspace_comparisons", comparisons},
                           {"finger_margin_overrides", overrides}};
  const constraints::RelaxationResult r =
      constraints::relax_strategy(human, map, robot_file.string(), options, relaxation);
  constraints::StrategyGraph graph = r.graph;
  graph.provenance["relaxed_from"] = {{"path", args.graph},
                                      {"sha256", capture::sha256_file(args.graph)}};
  constraints::save_strategy_graph(graph, args.output);
  std::printf("%s: %zu -> %zu constraints, %d enlarged, %zu dropped", args.output.c_str(),
              human.num_constraints(), graph.num_constraints(), r.enlarged, r.dropped.size());
  const core::Json summary = constraints::to_json(r, options);
  for (const auto& [reason, n] : summary["dropped_by_reason"].items()) {
    std::printf("\n  dropped %d: %s", n.get<int>(), reason.c_str());
  }
  std::printf("\n");
  core::Json report = summary;
  report["status"] = "ok";
  report["input"] = args.graph;
  report["output"] = args.output;
  report["workspace_comparisons"] = comparisons;
  report["constraints_before"] = constraints::constraint_counts(human);
  report["constraints_after"] = constraints::constraint_counts(graph);
  write_report(args.report, "relax", report);
  return kExitOk;
}

}  // namespace

void register_relax(CLI::App& app, CommandBody& slot) {
  auto args = std::make_shared<RelaxArgs>();
  CLI::App* cmd =
      add_command(app, "relax",
                  "Correspondence relaxation: rewrite a human strategy graph for the robot's "
                  "hands (workspace comparison, enlarged hand constraints, dropped fingers)",
                  slot, [args]() { return run_relax(*args); });
  cmd->add_option("graph", args->graph, "Strategy graph from dexpbd learn")->required();
  cmd->add_option("-o,--output", args->output, "Relaxed strategy graph to write")->required();
  cmd->add_option("--report", args->report, "Write a JSON report");
  cmd->add_option("--robot", args->robot,
                  "Robot file (default: datasets/robots/bimanual_lwr4_allegro.json)");
  cmd->add_option("--hand-map", args->hand_map,
                  "Human-to-robot hand table (default: the bundled Allegro table)");
  cmd->add_option("--human-range", args->human_range,
                  "Human joint box for the workspace: model (the hand model's limits) or "
                  "demonstrated (the graph's joint ranges)")
      ->capture_default_str();
  cmd->add_option("--wrist-margin", args->wrist_margin, "Wrist position margin [m]")
      ->capture_default_str();
  cmd->add_option("--wrist-orientation-margin", args->wrist_orientation_deg,
                  "Wrist orientation margin [deg]")
      ->capture_default_str();
  cmd->add_option("--finger-orientation-margin", args->finger_orientation_deg,
                  "Finger orientation margin [deg]")
      ->capture_default_str();
  cmd->add_option("--object-margin", args->object_margin,
                  "Position margin of frames on objects: the object localisation's uncertainty [m]")
      ->capture_default_str();
  cmd->add_option("--object-orientation-margin", args->object_orientation_deg,
                  "Orientation margin of frames on objects [deg]")
      ->capture_default_str();
  cmd->add_option("--finger-margin", args->finger_margins,
                  "Finger position margin, overrides the comparison: <finger>=<metres>");
  cmd->add_option("--samples", args->samples, "Human samples per finger")->capture_default_str();
  cmd->add_option("--robot-samples", args->robot_samples, "Robot samples per finger")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of the workspace sampling")->capture_default_str();
  cmd->add_option("--datasets", args->datasets, "datasets folder (default: the nearest one)");
}

}  // namespace dexpbd::app
