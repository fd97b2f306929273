// Evaluation of learned task constraints on a robot world state (seed 003, section 6): the
// constraints refer to the demonstrator's frames (hand frames, hand links, objects, contact
// frames, start copies); the evaluator maps each to its robot or world counterpart through the
// hand map (core::HandMap) and evaluates the constraint there: a signed distance (<= 0
// satisfied), its gradient with respect to the robot configuration q (through the forward
// kinematics Jacobians) and the constrained value. It also samples targets inside a region.
// Frame resolution rules and gradient formulas: docs/evaluation.md.
//
// Model/data split: a ConstraintEvaluator is immutable after construction and may be shared by
// threads; every thread passes its own EvaluationData (FK workspace, Jacobian buffers).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "dexpbd/constraints/frames.hpp"
#include "dexpbd/constraints/pose_constraints.hpp"
#include "dexpbd/constraints/segment_constraints.hpp"
#include "dexpbd/core/collision.hpp"
#include "dexpbd/core/hand_map.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/core/model.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/scene.hpp"

namespace dexpbd::constraints {

/// An object held by the robot: its pose follows a robot link, X_WO = X_WL * X_LO.
struct Attachment {
  int link = -1;                                           ///< robot link index
  Eigen::Isometry3d X_LO = Eigen::Isometry3d::Identity();  ///< object frame O in the link frame
};

/// The robot and the objects at one instant.
struct WorldState {
  /// The robot the configuration belongs to; nullptr = the evaluator's robot. When set it must
  /// be the evaluator's (DEXPBD_DEMAND).
  const core::KinematicModel* robot = nullptr;
  Eigen::VectorXd q;                                          ///< size robot num_dofs()
  Eigen::Isometry3d X_WRoot = Eigen::Isometry3d::Identity();  ///< robot base pose
  std::map<std::string, Eigen::Isometry3d> X_WO;              ///< free objects: instance -> pose
  std::map<std::string, Attachment> attached;                 ///< held objects (take precedence)
  /// Start-frame poses, keyed by FrameRef::moving().id(), recorded at the arc's start.
  std::map<std::string, Eigen::Isometry3d> X_WF_start;
  /// The table (top frame X_WT and size), for "table" contact frames and contact geometry.
  std::optional<core::SceneTable> table;
};

/// A constraint frame resolved to where it lives on the robot or in the world.
struct ResolvedFrame {
  enum class Kind {
    kWorld,   ///< the world frame (identity)
    kRobot,   ///< rigidly on robot link `link` at offset X_LF
    kObject,  ///< on object instance `object` at X_LF = X_OF (O = the object frame)
    kTable,   ///< on the table top frame T at X_LF = X_TF
    kStart,   ///< a start frame: WorldState::X_WF_start[key]
  };
  Kind kind = Kind::kWorld;
  int link = -1;
  std::string object;
  std::string key;
  Eigen::Isometry3d X_LF = Eigen::Isometry3d::Identity();
  std::string description;  ///< e.g. "robot frame right_index_tip", for reports
};

/// Per-thread workspace of a ConstraintEvaluator (one per thread; not shared).
struct EvaluationData {
  explicit EvaluationData(const core::KinematicModel& robot);

  core::KinematicData kinematics;
  bool fk_valid = false;    ///< kinematics holds FK at (kinematics.q, kinematics.X_WRoot)
  core::Matrix6X J_a, J_b;  ///< frame Jacobians of a and b (6 x num_dofs)
  core::Matrix6X J_link;    ///< link Jacobian buffer
};

struct ConstraintEvaluatorOptions {
  /// Robot collision geometry, needed for contact constraints only (nullptr: contact
  /// constraints throw InputError). Must describe the same robot.
  std::shared_ptr<const core::CollisionModel> collision;
  /// Contact distances to objects: their full mesh as a BVH (exact, as
  /// core::DistanceOptions::world_full_mesh; ~10 ms per call against a fingertip) or, when
  /// false, their convex pieces (the collision representation; ~100x faster, conservative).
  bool object_full_mesh = true;
};

class ConstraintEvaluator {
 public:
  struct Evaluation {
    /// Signed distance of the constrained value to its region [m or rad]; <= 0 satisfied.
    /// Contact: geometric distance minus the threshold [m].
    double distance = 0.0;
    bool satisfied = false;  ///< distance <= 0
    /// d distance / d q (size num_dofs), when asked for; empty otherwise.
    Eigen::VectorXd gradient;
    /// The constrained 3-vector: p_BA, the rotation vector of R_BA, or (contact) the unit
    /// normal from b towards a in b's frame, or (force) (|f|, 0, 0).
    Eigen::Vector3d value = Eigen::Vector3d::Zero();
    /// Contact only: signed distance of the normal to the constraint's normal region (not part
    /// of `distance`/`satisfied`), the geometric distance and the closest points in world.
    double normal_distance = 0.0;
    double contact_distance = 0.0;
    Eigen::Vector3d p_WA = Eigen::Vector3d::Zero(), p_WB = Eigen::Vector3d::Zero();
  };

  /// `objects`: instance name (as in FrameRef::model, e.g. "spoon") -> object model (labelled
  /// frames and geometry). Throws InputError when the hand map names robot frames or links the
  /// robot does not have.
  ConstraintEvaluator(std::shared_ptr<const core::KinematicModel> robot, core::HandMap hands,
                      std::map<std::string, std::shared_ptr<const core::ObjectModel>> objects,
                      const ConstraintEvaluatorOptions& options = {});
  /// Objects from a scene's instances (SceneObject::name -> library model).
  static ConstraintEvaluator from_scene(std::shared_ptr<const core::KinematicModel> robot,
                                        core::HandMap hands, const core::Scene& scene,
                                        core::ObjectLibrary& library,
                                        const ConstraintEvaluatorOptions& options = {});

  const core::KinematicModel& robot() const { return *robot_; }
  const core::HandMap& hand_map() const { return hands_; }

  /// Resolves a frame (rules in docs/evaluation.md). InputError naming the frame id when it has
  /// no robot counterpart (an unmapped finger, an unknown hand, frame, link, object or label).
  ResolvedFrame resolve(const FrameRef& frame) const;
  /// World pose of a resolved frame in `state`; when J is given, its 6 x num_dofs Jacobian
  /// (linear velocity of the frame origin, angular velocity; zero for frames not on the robot).
  /// InputError when the state lacks the object pose, start pose or table it needs.
  Eigen::Isometry3d frame_pose(const ResolvedFrame& frame, const WorldState& state,
                               EvaluationData& data, core::Matrix6X* J = nullptr) const;

  Evaluation evaluate(const PoseConstraint& c, const WorldState& state, EvaluationData& data,
                      bool with_gradient = true) const;
  /// Distance between a's and b's geometry (robot link collision shapes, object full mesh,
  /// table box) minus the threshold; gradient n_BA . (J_pA - J_pB) through the closest points.
  Evaluation evaluate(const ContactConstraint& c, const WorldState& state, EvaluationData& data,
                      bool with_gradient = true) const;
  /// Configuration constraints bound the human hand's joint angles: no robot meaning. Always
  /// throws InputError (the relaxation drops them).
  Evaluation evaluate(const ConfigurationConstraint& c, const WorldState& state,
                      EvaluationData& data, bool with_gradient = true) const;
  /// |f| against [min, max]: distance max(min - |f|, |f| - max); gradient zero (the force does
  /// not depend on q here). f: measured contact force on force_link(c) [N].
  Evaluation evaluate(const ForceConstraint& c, const Eigen::Vector3d& f,
                      bool with_gradient = true) const;
  /// The robot link a force channel maps to (HandMap links); InputError when unmapped.
  int force_link(const ForceConstraint& c) const;

  /// A target pose of frame a that puts the constrained value at a uniform sample of the region,
  /// given b's current pose: position constraints keep a's orientation and set p_BA = sample;
  /// orientation constraints keep a's position and set R_BA = exp(sample) (samples with angle
  /// > pi are redrawn, up to 1000 times, then projected onto the pi-ball). Returns X_WA.
  Eigen::Isometry3d sample_target(const PoseConstraint& c, const WorldState& state,
                                  EvaluationData& data, std::mt19937_64& rng) const;

 private:
  // Geometry of a contact model ("right.index_distal", an object instance, "table").
  struct ContactGeometry {
    ResolvedFrame frame;  // the model's own frame (link, object O, table top T)
    const core::CollisionShape* begin = nullptr;
    const core::CollisionShape* end = nullptr;
    std::vector<core::CollisionShape> owned;  // the table's box (built per call)
  };
  void update_kinematics(const WorldState& state, EvaluationData& data) const;
  // kFrame: hand frames (frames, then links); kContactFrame: "<finger>_distal" -> the
  // "<finger>_tip" frame, other links, then frames; kLink: links only.
  enum class HandLookup { kFrame, kContactFrame, kLink };
  ResolvedFrame resolve_hand(const std::string& hand, const std::string& name,
                             const std::string& where, HandLookup lookup) const;
  ResolvedFrame resolve_model(const std::string& model, const std::string& where,
                              HandLookup lookup) const;
  void contact_geometry(const std::string& model, const WorldState& state, const std::string& where,
                        ContactGeometry& g) const;
  // Jacobian of a point p_W fixed on the body carrying `frame` (zero off the robot).
  void point_jacobian(const ResolvedFrame& frame, const WorldState& state, EvaluationData& data,
                      const Eigen::Vector3d& p_W, core::Matrix6X& J) const;
  int carrier_link(const ResolvedFrame& frame, const WorldState& state) const;

  std::shared_ptr<const core::KinematicModel> robot_;
  core::HandMap hands_;
  std::map<std::string, std::shared_ptr<const core::ObjectModel>> objects_;
  std::map<std::string, std::vector<core::CollisionShape>> object_shapes_;  // in O
  ConstraintEvaluatorOptions options_;
  std::vector<int> link_frame_;  // link index -> frame index of the link's own frame
};

/// Inverse of the left Jacobian of SO(3) at rotation vector r (d r = J_l^-1(r) w for
/// d R R^T = [w]x), stable near angle 0 and at angle pi.
Eigen::Matrix3d so3_left_jacobian_inverse(const Eigen::Vector3d& r);

}  // namespace dexpbd::constraints
