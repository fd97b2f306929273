// Contact projection (seed paper section 8.1): after a goal configuration was projected onto
// the goal constraints (projection.hpp), find a nearby configuration in which every contact
// constraint is established and nothing penetrates:
//   1. penetration removal: while anything collides, every colliding pair's penetration
//      (depth along the contact normal at the deepest point) is removed by one damped
//      least-squares (DLS) step of the moving dofs through the point Jacobians (the
//      minimum-norm motion that separates every pair by depth + margin, to first order);
//   2. approach: for each contact constraint not yet within its threshold, a force direction is
//      sampled from the constraint's normal region (the unit normal from b towards a in b's
//      frame: a pushes along -n) and the contact point is moved along it by DLS steps, each
//      certified collision-free by continuous collision detection (core::check_motion) and no
//      longer than the current distance minus a target gap, until the distance drops below the
//      threshold;
//   3. check: every check constraint within tolerance (ConstraintEvaluator) and the final
//      configuration collision-free (core::in_collision, padding 0: touching at a positive
//      distance below the contact threshold is not a collision).
// Algorithm, defaults and measured figures: docs/contact_projection.md.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "dexpbd/constraints/evaluation.hpp"
#include "dexpbd/constraints/segment_constraints.hpp"
#include "dexpbd/core/collision.hpp"
#include "dexpbd/planning/projection.hpp"

namespace dexpbd::planning {

/// What project_contacts works on. Nothing is owned: the pointers must outlive the call.
struct ContactProjectionProblem {
  /// Required: evaluates contact and check constraints (its robot is the planned robot; it needs
  /// a collision model for contact constraints).
  const constraints::ConstraintEvaluator* evaluator = nullptr;
  /// Contacts to establish, between a robot link (e.g. "right.index_distal") and an object
  /// instance, "table" or another robot link. Contacts with no side on the robot are ignored
  /// (listed in ContactProjectionResult::ignored).
  std::vector<const constraints::ContactConstraint*> contacts;
  /// Every constraint the result must satisfy at the end (e.g. all goal constraints, the
  /// contacts included).
  std::vector<ProjectionConstraint> check_constraints;
  /// Configuration to start from (+ base pose, object poses, table). World bodies named like an
  /// entry of start.X_WO (and the "table" body, when start.table is set) are moved to those
  /// poses for the collision queries.
  constraints::WorldState start;
  /// Dofs that may move (indices into q, unique); empty = all.
  std::vector<int> dofs;
  const core::CollisionModel* collision_model = nullptr;  ///< required, the evaluator's robot
  const core::CollisionWorld* collision_world = nullptr;  ///< required
  /// (robot link, world body name) pairs left out of every collision query: links meant to be
  /// inside a body (a pushing fingertip pressed into the object it pushes).
  std::vector<std::pair<int, std::string>> allowed_contacts;
  /// Self/world switches of every collision query (padding must be 0 here: the contacts are
  /// meant to touch).
  core::CollisionOptions collision_options;
};

struct ContactProjectionOptions {
  /// A check constraint counts as satisfied at distance <= tolerance [m or rad].
  double tolerance = 1e-4;
  /// Seed of the force-direction sampler (the only random choice: same seed, same result).
  std::uint64_t seed = 1;

  struct Penetration {
    int max_iterations = 50;  ///< DLS steps before penetration removal gives up
    /// Each colliding pair is pushed out by depth + margin [m]: linearisation error and FCL's
    /// depth estimate would otherwise leave the pair touching after the step.
    double margin = 5e-4;
    double damping = 1e-3;  ///< DLS lambda [m]: dq = J^T (J J^T + lambda^2 I)^-1 e
    double max_step = 0.2;  ///< largest change of one dof per step [rad or m]
  } penetration;

  struct Approach {
    /// The approach aims at a gap of target_fraction * threshold (0 < f < 1): halfway into the
    /// contact band, so the final distance is below the threshold yet positive.
    double target_fraction = 0.5;
    double max_step = 0.005;    ///< largest commanded contact-point motion per step [m]
    double max_distance = 0.1;  ///< path length of the contact point before giving up [m]
    int max_steps = 200;        ///< accepted + rejected steps per contact
    double damping = 1e-3;      ///< DLS lambda [m]
    double max_dof_step = 0.1;  ///< largest change of one dof per step [rad or m]
    int direction_samples = 4;  ///< force directions tried per contact (resampled on stall)
    int halvings = 6;           ///< a rejected step is retried with half the length
    /// core::check_motion clearance [m] (> 0): a step passing closer than this to anything
    /// is rejected (the contact pair included: the target gap is kept well above it).
    double clearance = 1e-4;
    /// Weight [m/rad] of the rows holding the contact link's orientation during the approach.
    double orientation_weight = 0.1;
    /// A pair that blocked a step (CCD) is held (no approach along its normal) while closer
    /// than this [m].
    double avoid_distance = 0.01;
  } approach;
};

/// The approach of one contact constraint (problem order, ignored contacts excluded).
struct ContactApproach {
  std::string id;                 ///< "contact(a, b)"
  double initial_distance = 0.0;  ///< geometric distance after penetration removal [m]
  double final_distance = 0.0;    ///< geometric distance at the end [m]
  double travelled = 0.0;         ///< contact-point path length (first order) [m]
  int steps = 0;                  ///< accepted steps
  int rejected = 0;               ///< steps rejected (collision, penetration, no progress)
  int directions = 0;             ///< force directions sampled
  int blockers = 0;               ///< other pairs that blocked a step (then avoided)
  Eigen::Vector3d direction_W = Eigen::Vector3d::Zero();  ///< last direction a moved along
  bool established = false;                               ///< 0 <= final_distance <= threshold
};

struct ContactProjectionResult {
  bool success = false;  ///< penetration removed, all contacts established, all checks hold
  Eigen::VectorXd q;     ///< final configuration (within the joint limits)

  // Stage 1: penetration removal.
  int initial_collisions = 0;        ///< colliding pairs at the start
  double initial_max_depth = 0.0;    ///< deepest penetration at the start [m]
  int penetration_iterations = 0;    ///< DLS steps taken
  bool penetration_removed = false;  ///< collision-free after stage 1
  // Stage 2: approach, per contact.
  std::vector<ContactApproach> approaches;
  std::vector<std::string> ignored;  ///< contacts with no side on the robot
  // Stage 3: check.
  std::vector<double> check_distances;  ///< per check constraint at q (problem order)
  bool collision_free = false;          ///< core::in_collision at q is false
  std::string message;                  ///< what failed (naming the contact / constraint)
};

/// Runs the three stages from problem.start. Throws InputError for a null evaluator, collision
/// model or world, a null contact or check constraint, a contact model the evaluator cannot
/// resolve, a start q of the wrong size, dofs out of range or repeated, an allowed contact
/// naming a link out of range or a body the world lacks, positive collision padding, or invalid
/// options. Failure of a stage (penetration that the dofs cannot remove, an unreachable contact, a
/// violated check) is reported in the result, never thrown.
ContactProjectionResult project_contacts(const ContactProjectionProblem& problem,
                                         const ContactProjectionOptions& options = {});

}  // namespace dexpbd::planning
