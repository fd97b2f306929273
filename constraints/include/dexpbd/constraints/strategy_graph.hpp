// The strategy graph (seed 003, section 4): the planning model a set of demonstrations of one
// task is learned into. Nodes are (sub)goals, arcs the transitions between them; every node and
// arc carries a temporal constraint (a closed duration interval) and a conjunction of task
// constraints. Arc constraints define the search space of the arc's motion planning problem,
// the target node's constraints its goal set. File format (versioned JSON):
// docs/strategy_graph.md, schema docs/strategy_graph.schema.json.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "dexpbd/constraints/pose_constraints.hpp"
#include "dexpbd/constraints/segment_constraints.hpp"
#include "dexpbd/core/hand_map.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/scene.hpp"

namespace dexpbd::constraints {

inline constexpr int kStrategyGraphSchemaVersion = 1;

enum class ConstraintType { kPosition, kOrientation, kContact, kConfiguration, kForce };
/// "position", "orientation", "contact", "configuration", "force".
std::string to_string(ConstraintType type);

/// One task constraint of a node or an arc.
struct TaskConstraint {
  /// Unique in the graph and stable through relaxation, generalisation and mapping (removed
  /// constraints leave gaps): the generalisation's bit index refers to it.
  int id = 0;
  std::variant<PoseConstraint, ContactConstraint, ConfigurationConstraint, ForceConstraint> value;
  /// How much the correspondence relaxation enlarged the region (metres for positions, radians
  /// for orientations; 0 when untouched).
  double relaxed_by = 0.0;

  ConstraintType type() const;
  /// The constraint's own name, e.g. "position(right/index_tip, spoon/com)/box".
  std::string name() const;
  /// The region of a position/orientation/contact constraint; nullptr for the others.
  const Region* region() const;
};

/// A closed interval [min_s, max_s] of seconds.
struct DurationInterval {
  double min_s = 0.0;
  double max_s = 0.0;
  bool contains(double t) const { return t >= min_s && t <= max_s; }
};

/// A (sub)goal. Node 0 is the start of the task (no task constraints, duration [0, 0]); node i
/// is reached at the end of segment i. Its temporal constraint bounds the time from the start of
/// the task at which it is reached (a time point of the temporal constraint network).
struct StrategyNode {
  std::string name;  ///< "start", then "subgoal_1", ... (or the names given by the user)
  DurationInterval reached_after;
  std::vector<TaskConstraint> constraints;
};

/// A transition: segment i of the demonstrations, from node i-1 to node i. Its temporal
/// constraint bounds the segment's duration.
struct StrategyArc {
  int from = 0;
  int to = 0;
  DurationInterval duration;
  std::vector<TaskConstraint> constraints;
  /// Contacts held through the whole segment ("a<>b" names), for reading and planning.
  std::vector<std::string> held_contacts;
};

/// The demonstrator's hand the human-frame constraints refer to.
struct GraphHand {
  std::string name;  ///< "left" / "right"
  core::HumanHandParameters parameters;
};

/// An object the task involves.
struct GraphObject {
  std::string name;       ///< instance name (constraints' frames use it)
  std::string object_id;  ///< object library id (datasets/objects/<id>)
  /// Its pose at the start of each kept demonstration (world = table frame of the recording).
  std::vector<Eigen::Isometry3d> X_WO_start;
};

/// A demonstration the graph was learned from.
struct GraphDemonstration {
  std::string name;
  std::vector<int> segment_begin;  ///< sample index of each segment's first sample
  std::vector<int> segment_end;    ///< one past the last
  double rate_hz = 0.0;
};

/// The embodiment the constraints are written for. After learning: the human demonstrator.
/// After correspondence relaxation: a robot with its hand map (human frame names stay; the map
/// says which robot frame/link stands for each).
struct Embodiment {
  std::string kind = "human";  ///< "human" or "robot"
  std::string robot;           ///< robot model name (kind == "robot")
  std::string robot_file;      ///< the robot file the relaxation used, as given
  std::optional<core::HandMap> hand_map;
  /// The relaxation's report (per-finger workspace distances, margins, dropped constraints).
  core::Json relaxation;
};

struct StrategyGraph {
  int schema_version = kStrategyGraphSchemaVersion;
  std::string task;
  std::vector<GraphHand> hands;
  std::vector<GraphObject> objects;
  std::optional<core::SceneTable> table;
  std::vector<core::SceneObstacle> obstacles;
  std::vector<GraphDemonstration> demonstrations;
  std::vector<StrategyNode> nodes;
  std::vector<StrategyArc> arcs;
  Embodiment embodiment;
  /// How it was made: command, options, input digests (free-form, kept verbatim).
  core::Json provenance = core::Json::object();

  /// Every constraint of nodes then arcs, in file order.
  std::vector<const TaskConstraint*> all_constraints() const;
  std::size_t num_constraints() const;
  /// The next free constraint id (one more than the largest in use, 0 for none).
  int next_constraint_id() const;
};

/// Structural rules (docs/strategy_graph.md): at least a start node, arcs i-1 -> i for a
/// linear graph or any from/to in range, unique constraint ids, intervals min <= max and
/// finite, frames naming hands and objects the graph lists, etc. InputError naming `where`
/// and the element ("strategy.json: arcs[2].constraints[17].a: unknown object 'fork'").
void validate(const StrategyGraph& graph, const std::string& where);

core::Json to_json(const StrategyGraph& graph);
core::Json to_json(const TaskConstraint& constraint);
StrategyGraph strategy_graph_from_json(const core::Json& j, const std::string& where);
TaskConstraint task_constraint_from_json(const core::Json& j, const std::string& where);

/// Validates, then writes atomically (temporary file, then rename).
void save_strategy_graph(const StrategyGraph& graph, const std::filesystem::path& path);
/// InputError naming the file and element on malformed input, unknown fields, an unsupported
/// schema version or a broken rule of validate().
StrategyGraph load_strategy_graph(const std::filesystem::path& path);

/// Counts for reports and `dexpbd show`: per node/arc and per constraint type (and region
/// type for pose constraints).
core::Json constraint_counts(const StrategyGraph& graph);

/// Graphviz DOT of the graph: nodes and arcs labelled with their durations and constraint
/// counts per type.
std::string to_dot(const StrategyGraph& graph);

}  // namespace dexpbd::constraints
