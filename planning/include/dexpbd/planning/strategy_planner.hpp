// Planning a whole strategy graph (seed paper section 8): the robot executes the learned graph
// arc after arc. For arc k (node f -> node t) the arc's constraints define the search space and
// node t's constraints the goal set:
//   1. the world state at the arc's start: the configuration reached so far, the free objects'
//      poses, the held objects (attached to a hand's palm link) and the start frames (every
//      "start:" frame the constraints use, posed at the arc's start);
//   2. the constraints split into planned ones (at least one frame moves with the robot: a
//      robot frame or a held object) and object constraints (neither does: a pushed spoon's
//      pose relative to the table, forces). Object constraints need physics (issue 6): they
//      are listed in the plan and not planned;
//   3. goal sampling on node t's planned constraints plus arc k's (the goal ends the arc) and
//      arc k+1's without start frames (the goal starts the next arc), then contact projection
//      for the goal's contacts with the object, then CBiRRT from the arc's start to the goals;
//   4. when an arc fails, new goals are drawn (goal rounds); when those fail too, the planner
//      backtracks to the previous arc and draws another goal for it.
// Objects: an object is held during an arc when, in that arc, one hand has at least two
// contact constraints with it, one of them a thumb link, and the object has no contact with the
// table or another object; it is attached to the hand's palm link at the pose it has at the
// arc's start. A free object the robot touches during an arc (pushed) moves, at the target
// node, by the displacement the demonstrations show: the centre of the box regions of the
// node's position/orientation constraints of the object relative to its own start frame
// (a kinematic prediction; physics validates it in simulation).
// The robot's configuration given by the scene usually violates the first arc's constraints (a
// robot does not start where the human hand did): an unconstrained approach motion to a
// configuration projected onto them comes first.
// Algorithm, options, plan file and measured results: docs/strategy_planning.md.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "dexpbd/constraints/evaluation.hpp"
#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/collision.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/scene.hpp"
#include "dexpbd/planning/cbirrt.hpp"
#include "dexpbd/planning/goal_sampling.hpp"
#include "dexpbd/planning/ompl_baseline.hpp"

namespace dexpbd::planning {

/// The world a graph is planned in: the robot, its evaluator (with the graph's hand map and the
/// scene's objects), collision model and world. Immutable after construction; shareable by
/// threads (each plan_strategy call keeps its own data).
class PlanningWorld {
 public:
  /// Loads the robot named by the scene (scene.robot required) and the scene's objects from
  /// `objects`. The graph must be relaxed for a robot (embodiment kind "robot" with a hand
  /// map) and every graph object must be a scene instance of the same object id. InputError
  /// naming the graph/scene otherwise. Contact constraints are evaluated against the objects'
  /// convex pieces (their collision representation, ~100x faster than the full mesh and
  /// conservative: a contact within the threshold of the pieces may be farther from the scanned
  /// surface) unless full_mesh_contacts.
  PlanningWorld(const constraints::StrategyGraph& graph, const core::Scene& scene,
                core::ObjectLibrary& objects, bool full_mesh_contacts = false);

  const core::Scene& scene() const { return scene_; }
  const core::KinematicModel& robot() const { return *robot_; }
  std::shared_ptr<const core::KinematicModel> robot_ptr() const { return robot_; }
  const constraints::ConstraintEvaluator& evaluator() const { return *evaluator_; }
  const core::CollisionModel& collision_model() const { return *collision_; }
  const core::CollisionWorld& collision_world() const { return world_; }
  /// The scene's start configuration (neutral + the scene's named joint values).
  const Eigen::VectorXd& q_start() const { return q_start_; }
  /// The library model of a scene object instance; nullptr for an unknown name.
  std::shared_ptr<const core::ObjectModel> object_model(const std::string& instance) const;

 private:
  core::Scene scene_;
  std::map<std::string, std::shared_ptr<const core::ObjectModel>> object_models_;
  std::shared_ptr<const core::KinematicModel> robot_;
  std::shared_ptr<const core::CollisionModel> collision_;
  std::unique_ptr<constraints::ConstraintEvaluator> evaluator_;
  core::CollisionWorld world_;
  Eigen::VectorXd q_start_;
};

struct StrategyPlanningOptions {
  /// Constraint ids taking part (the generalisation's bit vector); nullopt = all. Ids not in
  /// the graph are an InputError.
  std::optional<std::set<int>> active_constraints;
  /// Arcs to plan: first_arc .. last_arc (inclusive; -1 = the last arc). Planning a later
  /// sub-range starts at the scene as given (e.g. the grasp arcs of a spoon already tipped).
  int first_arc = 0;
  int last_arc = -1;
  /// Goals sampled per goal round and goal rounds per arc (each with fresh samples).
  int goals_per_round = 3;
  int goal_rounds = 6;
  /// Backtracks to an earlier arc over the whole run.
  int max_backtracks = 4;
  /// Whole-run wall-clock limit [s]; one tree search gets at most arc_time_limit: sampling-based
  /// search times are heavy-tailed, so short searches with fresh goals (goal rounds) finish
  /// sooner than long ones (measured: docs/benchmarks.md#strategy-planning-issue-5).
  double time_limit = 60.0;
  double arc_time_limit = 1.0;
  /// Contact projection of sampled goals (planning/contact_projection.hpp).
  bool contact_projection = true;
  /// Sampled goals in collision on arcs with contacts are repaired by contact projection
  /// (GoalSamplingOptions::repair) instead of being dropped; needs contact_projection.
  bool repair_colliding_goals = true;
  /// Predict pushed objects' poses at the target node from the node's constraints.
  bool predict_object_motion = true;
  /// A pushed object resting on the table whose predicted pose sinks into the table or lifts off
  /// it by more than support_tolerance [m] (its lowest convex-piece vertex against the start's:
  /// the demonstrated displacement of a frame of another object's geometry, after `dexpbd map`)
  /// keeps the predicted rotation but turns about the start support that keeps every vertex
  /// above the table: the pivot of a see-saw (docs/strategy_planning.md, "Pushes").
  bool support_pivot = true;
  double support_tolerance = 0.003;
  /// Goal contacts with an object the arc pushes must come within this distance of the object at
  /// its predicted pose [m] (0: the contact's own threshold). A press ends where the link stops:
  /// a fingertip anywhere within the 5 mm contact threshold of the predicted, already turned
  /// object would turn it by anything between nothing and the prediction
  /// (docs/strategy_planning.md, "pushed objects").
  double push_contact_threshold = 0.001;
  /// Goal sampling aims hand frames constrained relative to an object the arc touches (pushed or
  /// not) at the middle of their regions (GoalSamplingOptions::centred_targets): the relaxed
  /// regions are wider than the demonstrated points of application, and the reach then puts the
  /// fingertip where the press starts from.
  bool centre_push_targets = true;
  /// Goal sampling of an arc that pushes an object draws within +-this of the arc's start
  /// [rad or m] (at most goal_sampling.random_radius): a press is a short motion from where the
  /// hand touched the object, not a new posture that sweeps the hand across it.
  double push_random_radius = 0.05;
  /// Hand links may pass into a free object they have a contact with (collision unchecked for
  /// the pair) only when the arc pushes it; a link that only touches an object stops at its
  /// surface (the contact's threshold is a band outside it), so the path of a reach cannot
  /// sweep through the object and shove it before the press.
  bool touch_without_penetration = true;
  /// An arc that pushes one object with free hands is first planned as a press that rides with
  /// it: the pushing links close their gap to the object, then follow the object's predicted
  /// motion rigidly (IK per press_step of travel), as the demonstrator's hand did, with the palm
  /// held, riding with the object, or free (tried in that order); checked like any path
  /// (limits, collisions, path and goal constraints). Goal sampling and the tree search take over
  /// when it fails. A free motion between two press goals shoves a light object sideways
  /// (docs/strategy_planning.md, "Pushes").
  bool press_rides_object = true;
  /// Where the closing motion stops the pushing links [m], measured into the object's contact
  /// geometry (the evaluator's: convex pieces unless PlanningWorld's full_mesh_contacts;
  /// negative: short of it). The default stops 1 mm short: the physics inflates the convex
  /// pieces and the links by a 0.5 mm collision margin each, so the pads meet about there
  /// (measured on the spoon: the handle rises 8-21 % more than demonstrated at -1 mm, 27-39 %
  /// more at +0.5 mm; docs/simulation.md).
  double press_depth = -0.001;
  /// Largest motion of a press target between two waypoints [m].
  double press_step = 0.001;
  /// Goals of an arc that touches an object without pushing or then holding it (the reach before
  /// a press) keep the touching hand links this far from it [m] (within the contact's
  /// threshold): the press's closing motion then makes the contact, straight, instead of the
  /// end of the reach's free motion brushing (and shoving) a light object. 0: off.
  double touch_clearance = 0.002;
  /// Those goals (the reach before a press) also slide each touching hand link over the point
  /// where the demonstrations touched the object (the contact frame on the object, e.g.
  /// `spoon<>right.index_distal`: the mean contact point in the object's frame) before keeping
  /// the clearance, when the graph has that frame: centring the fingertip *frame* misses the
  /// demonstrated point of application by the difference of the human and robot fingertips
  /// (3-17 mm, mean 10 mm, on the spoon, where a press beside the centre line rolls the spoon
  /// the other way).
  /// A goal whose slide does not get within 3 mm of the point is kept unslid.
  bool place_touch_contacts = true;
  /// Turns the seven push rules above off (pushes planned like any contact; for comparison,
  /// `--no-push-rules`).
  void disable_push_rules() {
    push_contact_threshold = 0.0;
    centre_push_targets = false;
    push_random_radius = goal_sampling.random_radius;
    touch_without_penetration = false;
    press_rides_object = false;
    touch_clearance = 0.0;
    place_touch_contacts = false;
  }
  /// The planner's components; their seeds are overwritten by draws from `seed`. Goal
  /// sampling draws near the arc's start by default (random_radius 0.5 rad).
  GoalSamplingOptions goal_sampling = [] {
    GoalSamplingOptions o;
    o.random_radius = 0.5;
    return o;
  }();
  CbirrtOptions cbirrt;
  /// Which motion planner connects an arc's start to its goals: CBiRRT, or the OMPL baseline
  /// (ProjectedStateSpace + RRTConnect, docs/ompl_baseline.md) on the same problem — what
  /// `dexpbd bench plan` compares. Goal sampling and everything else are shared.
  enum class MotionPlanner { kCbirrt, kOmplBaseline };
  MotionPlanner motion_planner = MotionPlanner::kCbirrt;
  OmplBaselineOptions ompl;
  std::uint64_t seed = 1;
};

/// An object held by the robot during a plan segment.
struct HeldObject {
  std::string object;  ///< instance name
  std::string hand;    ///< human hand name of the graph ("left"/"right")
  int link = -1;       ///< robot link index (the hand's palm link)
  std::string link_name;
  Eigen::Isometry3d X_LO = Eigen::Isometry3d::Identity();
};

/// One planned motion: the approach or one arc of the graph.
struct PlanSegment {
  std::string kind;  ///< "approach" or "arc"
  int arc = -1;      ///< arc index (kind "arc")
  int from = -1, to = -1;
  /// Joint-space waypoints (full robot configurations, first = the segment's start).
  std::vector<Eigen::VectorXd> waypoints;
  std::vector<HeldObject> held;
  /// Free objects' poses during the segment, and after it (the target node's prediction).
  std::map<std::string, Eigen::Isometry3d> X_WO;
  std::map<std::string, Eigen::Isometry3d> X_WO_after;
  /// Start frames of the segment's constraints (FrameRef::moving().id() -> pose).
  std::map<std::string, Eigen::Isometry3d> X_WF_start;
  /// (robot link name, object) pairs not checked for collision: links the arc's contact
  /// constraints put on a free object (pushing it).
  std::vector<std::pair<std::string, std::string>> allowed_contacts;
  /// Constraint ids planned along the path (arc) and at its last waypoint (target node; the
  /// arc's path constraints and the next arc's start-independent ones count there too).
  std::vector<int> path_constraints;
  std::vector<int> goal_constraints;
  /// Constraint ids of the arc and target node not planned: object and force constraints.
  std::vector<int> object_constraints;
  /// Largest planned-constraint distance at each waypoint (path constraints; the last waypoint
  /// also the goal constraints) as the planner's evaluator computed it [m or rad].
  std::vector<double> max_distance;
  double planning_time = 0.0;  ///< [s] goal sampling + tree search + shortcut, all attempts
  int attempts = 0;            ///< goal rounds used (including those before a backtrack)
  /// Planned as a press riding with the pushed object (StrategyPlanningOptions::
  /// press_rides_object), not by goal sampling and tree search.
  bool press = false;
  /// Why the arc's push was not planned as a press (per palm mode; empty when it was, or when
  /// the arc is no single-object push by free hands).
  std::string press_note;
};

/// Per task constraint: projection attempts and failures over the whole run (goal sampling,
/// contact projection excluded, tree extension), keyed by constraint id.
struct ConstraintPlanningStatistics {
  int id = 0;
  std::string name;
  int attempts = 0;
  int failures = 0;
  double failure_rate() const { return attempts > 0 ? double(failures) / attempts : 0.0; }
};

struct SubgoalResult {
  int node = 0;
  std::string name;
  bool reached = false;
};

struct StrategyPlan {
  bool success = false;  ///< every planned arc reached its target node
  std::string message;   ///< why planning stopped (arc, stage, most violated constraint)
  std::vector<std::string> dof_names;
  std::vector<PlanSegment> segments;    ///< approach (when needed), then one per arc, in order
  std::vector<SubgoalResult> subgoals;  ///< target nodes of the planned arcs, in order
  int subgoals_reached = 0;
  double planning_time = 0.0;  ///< [s] wall clock, whole run
  int backtracks = 0;
  /// Tree searches stopped by their wall-clock limit, plus 1 when the whole-run limit stopped
  /// planning. 0 means the result depends only on the seed and the iteration budgets (not on
  /// machine speed).
  int wall_clock_stops = 0;
  std::vector<ConstraintPlanningStatistics> statistics;  ///< constraints that took part, by id
  std::uint64_t seed = 1;
};

/// The robot links of one hand: its palm link and every link moved by one of its finger dofs
/// (mapped or not). A held object may touch them.
/// The support_pivot rule (StrategyPlanningOptions::support_pivot) for an object resting on
/// `table` at X_WO0 and predicted at X_WO1: X_WO1 itself when the object's lowest convex-piece
/// vertex is then within `tolerance` [m] of its height at X_WO0 (or it does not rest on the
/// table: lowest vertex higher than `tolerance`); otherwise the rotation X_WO1 X_WO0^-1 about
/// the vertex within `tolerance` of the lowest one that leaves every vertex highest.
Eigen::Isometry3d keep_on_support(const core::ObjectModel& object, const core::SceneTable& table,
                                  const Eigen::Isometry3d& X_WO0, const Eigen::Isometry3d& X_WO1,
                                  double tolerance);

std::vector<int> hand_links(const core::KinematicModel& robot,
                            const core::HandCorrespondence& hand);

/// Plans the graph's arcs in `world`. Throws InputError for an unrelaxed graph, invalid
/// options (arc range, non-positive budgets, unknown active ids) or a graph/scene mismatch;
/// everything else (no goal, no path, time limit) ends in the result.
StrategyPlan plan_strategy(const constraints::StrategyGraph& graph, const PlanningWorld& world,
                           const StrategyPlanningOptions& options = {});

/// Independent check of a plan: re-evaluates, with a fresh evaluator workspace, every planned
/// constraint at every waypoint (path constraints, and goal constraints at each segment's last
/// waypoint) and collision (robot self, robot-world, held objects posed), without the
/// planner's code paths. `tolerance` on the constraint distances.
struct PlanCheck {
  bool ok = true;
  int waypoints = 0;
  int constraint_evaluations = 0;
  double max_distance = 0.0;          ///< over all planned constraints and waypoints
  int collisions = 0;                 ///< waypoints in collision
  std::vector<std::string> problems;  ///< first problems found (segment, waypoint, what)
};
PlanCheck check_plan(const StrategyPlan& plan, const constraints::StrategyGraph& graph,
                     const PlanningWorld& world, double tolerance = 1e-3);

/// Plan file (docs/strategy_planning.md#plan-file): format "dexpbd.plan", schema version 1.
core::Json to_json(const StrategyPlan& plan);
StrategyPlan strategy_plan_from_json(const core::Json& j, const std::string& where);
void save_plan(const StrategyPlan& plan, const std::filesystem::path& path);  // atomic
StrategyPlan load_plan(const std::filesystem::path& path);

}  // namespace dexpbd::planning
