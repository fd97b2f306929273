// Executing a plan in the Bullet world (issue 6, docs/simulation.md): every plan segment's
// joint-space waypoints are timed (planning::time_parameterize), tracked by the joint motors at
// the physics rate, and the world is recorded (joint positions, object poses, contact points and
// normal forces); the run is then validated against the strategy graph's constraints on the
// simulated robot configuration and object poses.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "dexpbd/constraints/evaluation.hpp"
#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/planning/strategy_planner.hpp"
#include "dexpbd/simulation/world.hpp"

namespace dexpbd::simulation {

/// A timed joint-space path: q(t) and qd(t) for t in [0, duration].
struct TimedPath {
  double duration = 0.0;
  std::function<void(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd)> sample;
  /// Optional guard, asked after every control step of the motion: once it returns true the
  /// motion stops there (the reference holds where it is, at zero velocity) and the hold
  /// follows.
  std::function<bool(const World& world)> stop;
  /// Optional: the same path re-timed to start at q, used when the previous segment stopped
  /// early (its guard fired) so that this one starts where the robot is.
  std::function<TimedPath(const Eigen::VectorXd& q)> retimed_from;
};

struct ExecutionOptions {
  WorldOptions world;
  /// Before the first segment the robot holds its start configuration while the objects
  /// settle onto the table [s] (scene poses are measured, not at rest).
  double settle_time = 0.3;
  /// After each segment the robot holds its last waypoint [s]; node constraints are evaluated
  /// at the end of the hold.
  double hold_time = 0.3;
  /// A sample is recorded every `record_every` physics steps (1: every control step).
  int record_every = 1;
  /// Trajectory timing (planning::robot_timing_limits).
  double default_velocity = 1.0;
  double acceleration_per_velocity = 4.0;
  double jerk_per_acceleration = 10.0;
  /// Scales every joint's velocity limit for execution (1: the URDF limits).
  double velocity_scale = 0.5;
  /// Step at wall-clock speed (for viewing); default as fast as possible.
  bool realtime = false;
  /// execute_plan: a press segment (PlanSegment::press) stops as soon as the pushed object has
  /// made the motion the plan predicted for it (object-pose feedback, as the teacher's eyes;
  /// docs/simulation.md, "Press guard"); off: every press runs to its last waypoint.
  bool press_guard = true;
  /// The guard also for pushes the tree search planned (segments not marked `press` whose plan
  /// predicts a free object's motion). Off by default: measured on the spoon it passes one more
  /// of 20 plan seeds, on the spatula's `dexpbd run --map` it stops the push 0.002 rad short of
  /// the taught rotation (docs/simulation.md, item 10).
  bool guard_searched_pushes = false;
};

/// One recorded instant.
struct Sample {
  double t = 0.0;                       ///< simulated time [s]
  int segment = -1;                     ///< plan segment being executed (-1: settling)
  Eigen::VectorXd q;                    ///< simulated joint positions per dof
  Eigen::VectorXd q_ref;                ///< commanded positions
  std::vector<Eigen::Isometry3d> X_WO;  ///< per object (SimulatedRun::object_names order)
  std::vector<Contact> contacts;        ///< contact points with their normal forces
};

/// Where a segment lies in the recording.
struct SegmentRun {
  int segment = 0;
  std::string kind;  ///< "approach" / "arc"
  int arc = -1, from = -1, to = -1;
  double t_begin = 0.0;             ///< motion starts [s]
  double t_motion_end = 0.0;        ///< trajectory ends [s]
  double t_end = 0.0;               ///< hold ends [s]
  int sample_begin = 0;             ///< first sample of the segment
  int sample_motion_end = 0;        ///< first sample of the hold
  int sample_end = 0;               ///< one past the last sample
  double max_tracking_error = 0.0;  ///< max |q - q_ref| over the segment [rad or m]
  bool stopped_early = false;       ///< the segment's guard stopped its motion (press guard)
};

/// A simulated run: the time series file (docs/simulation.md#time-series).
struct SimulatedRun {
  std::string robot;
  double time_step = 1e-3;
  int record_every = 1;
  std::vector<std::string> dof_names;
  std::vector<std::string> object_names;
  std::vector<std::string> link_names;
  std::vector<SegmentRun> segments;
  std::vector<Sample> samples;
  double wall_time = 0.0;  ///< [s] physics wall-clock time
  double simulated_time = 0.0;
};

/// Runs timed paths one after the other in `world` (robot required), recording as configured.
/// Segment metadata (kind, arc, from, to) are taken from `segments` when given (same length).
/// `progress` (optional) is called after each path with (done, total).
SimulatedRun execute_paths(World& world, const std::vector<TimedPath>& paths,
                           const ExecutionOptions& options,
                           const std::vector<planning::PlanSegment>* segments = nullptr,
                           const std::function<void(int, int)>& progress = {});

/// Times every segment of the plan and executes it in a world built from `description` (the
/// robot starts at the plan's first waypoint). InputError when the plan does not match the
/// robot (dof names) or has no segments.
SimulatedRun execute_plan(const planning::StrategyPlan& plan, const WorldDescription& description,
                          const ExecutionOptions& options,
                          const std::function<void(int, int)>& progress = {});

/// Time-series file: JSON, format "dexpbd.run", schema_version 1 (docs/simulation.md).
core::Json to_json(const SimulatedRun& run);
SimulatedRun simulated_run_from_json(const core::Json& j, const std::string& where);
void save_run(const SimulatedRun& run, const std::filesystem::path& path);  // atomic
SimulatedRun load_run(const std::filesystem::path& path);

// ---- Validation ---------------------------------------------------------------------------

enum class ConstraintClass {
  kObject,  ///< no frame moves with the robot: object poses and contacts (success criterion)
  kRobot,   ///< a robot frame is involved (planned, or related to a pushed object)
  kForce,   ///< a force channel: measured contact force on the mapped robot link
};
std::string to_string(ConstraintClass c);

struct ValidationOptions {
  /// Which constraints: false = every constraint of the executed arcs and their target nodes
  /// in the graph; true = only those the plan lists (path, goal and object constraints).
  bool plan_constraints_only = false;
  /// Arc constraints are evaluated along the arc every `arc_check_step` seconds of the
  /// recording (and at its last sample).
  double arc_check_step = 0.01;
  /// A constraint holds when its distance is <= tolerance [m or rad].
  double tolerance = 0.0;
  /// In a graph mapped to new objects (`dexpbd map`: provenance mapping.instances), object
  /// constraints on a substituted instance's frames are skipped (with a note) except contacts
  /// and the rotation of a labelled frame against its own start: the others (positions of its
  /// frames, against the world, the table or contact frames transferred from the old surface)
  /// describe the old object's geometry (docs/simulation.md, "Validation").
  bool skip_old_geometry = true;
};

/// One constraint on the simulated run.
struct ConstraintCheck {
  int id = 0;
  std::string name;
  int segment = 0;
  int arc = -1;
  bool node = false;  ///< a node constraint (end of the arc) vs an arc constraint (along it)
  int node_index = -1;
  ConstraintClass cls = ConstraintClass::kObject;
  bool evaluated = true;  ///< false: could not be evaluated (reason in `note`)
  bool held = true;
  double distance = 0.0;  ///< worst distance (> tolerance: violated by this much) [m, rad, N]
  double t_worst = 0.0;   ///< when the worst distance occurred [s]
  std::string note;
};

/// The displacement of a labelled object frame over an arc: simulated vs demonstrated (the box
/// centre of the target node's position(obj/label, start:obj/label) constraint, in world axes).
struct FrameMotion {
  int arc = -1;
  std::string object, label;
  Eigen::Vector3d simulated = Eigen::Vector3d::Zero();     ///< p_W(end) - p_W(start) [m]
  Eigen::Vector3d demonstrated = Eigen::Vector3d::Zero();  ///< learned, world axes [m]
  bool has_demonstrated = false;
};

struct Validation {
  bool success = false;  ///< every evaluated object constraint held
  int evaluated = 0, violated = 0;
  int object_constraints = 0, object_violated = 0;
  int skipped = 0;
  std::vector<ConstraintCheck> checks;  ///< in segment, then graph order
  std::vector<FrameMotion> motions;
  std::string worst_object_violation;  ///< name of the worst violated object constraint
};

/// Evaluates the graph's constraints on the simulated run with the evaluator (same robot,
/// objects by instance name): for every arc segment, the arc's constraints along it (every
/// arc_check_step, start frames posed at the segment's start) and the target node's at its
/// end. The simulated robot configuration and object poses are used (all objects free).
Validation validate_run(const SimulatedRun& run, const planning::StrategyPlan& plan,
                        const constraints::StrategyGraph& graph,
                        const constraints::ConstraintEvaluator& evaluator,
                        const std::optional<core::SceneTable>& table,
                        const Eigen::Isometry3d& X_WRoot, const ValidationOptions& options = {});

core::Json to_json(const Validation& v);

}  // namespace dexpbd::simulation
