// The Bullet physics world of a scene (issue 6, docs/simulation.md): the robot as a Featherstone
// btMultiBody built from our kinematic model (links joined by fixed joints merged into one body,
// URDF inertials with documented minimums, revolute/prismatic joints with joint-limit
// constraints and btMultiBodyJointMotor position/velocity control bounded by the URDF effort
// limits, gravity compensation, mimic joints driven to their coupled targets), the objects as
// dynamic rigid bodies of their convex pieces, the table and obstacles static.
//
// Bullet is double precision here (Debian's *-float64 libraries, BT_USE_DOUBLE_PRECISION); the
// Bullet types stay inside simulation/src (this header does not include Bullet).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dexpbd/core/model.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/scene.hpp"

namespace dexpbd::simulation {

/// Physics and control parameters; defaults and their reasons: docs/simulation.md.
struct WorldOptions {
  double time_step = 1e-3;  ///< [s] one physics (and control) step
  Eigen::Vector3d gravity = Eigen::Vector3d(0.0, 0.0, -9.81);
  int solver_iterations = 20;  ///< sequential-impulse iterations per step (docs/simulation.md)
  /// Coulomb friction coefficients; Bullet combines a pair by multiplying them.
  double robot_friction = 1.0;     ///< robot links (rubber finger pads)
  double table_friction = 0.8;     ///< table and obstacles
  double restitution = 0.0;        ///< every body (slow manipulation: no bouncing)
  double contact_erp = 0.2;        ///< contact error reduction per step (split impulse)
  double collision_margin = 5e-4;  ///< [m] convex margin (hulls: surfaces inflated by it)
  /// Hull vertices above which a link or object mesh piece is simplified (btShapeHull, ~42
  /// vertices) to bound the narrow phase cost.
  int max_hull_vertices = 100;
  /// Minimums for placeholder inertials (massless or tiny links): mass [kg] and each principal
  /// moment of inertia [kg m^2] (also lifted to satisfy the triangle inequality).
  double min_link_mass = 0.01;
  double min_link_inertia = 1e-6;
  /// Joint motors (btMultiBodyJointMotor, a velocity-level constraint per joint): per step the
  /// motor asks for the joint velocity qd_ref + (q_ref - q) / position_time_constant, with an
  /// impulse bounded by effort x time_step, the velocity by the URDF velocity limit. Arm joints
  /// (effort >= 20 N m) and finger joints.
  double arm_position_time_constant = 0.02;     ///< [s]
  double finger_position_time_constant = 0.01;  ///< [s]
  double default_effort = 10.0;                 ///< [N m or N] dofs without a URDF effort limit
  /// Feed-forward gravity compensation of the robot's own weight (joint torques from the link
  /// masses); the motors then only correct tracking errors and contact loads.
  bool gravity_compensation = true;
  bool self_collision = false;  ///< robot links against each other (off: see docs)
  /// Joint position limits as btMultiBodyJointLimitConstraint (two solver rows per joint).
  /// Off by default: the timed plans respect the limits and the motors hold them; contact
  /// loads beyond the effort limits could push a joint past them (docs/simulation.md).
  bool joint_limits = false;
};

/// An object instance placed in the world.
struct WorldObject {
  std::string name;  ///< instance name (e.g. "spoon")
  std::shared_ptr<const core::ObjectModel> model;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  bool dynamic = true;  ///< false: static (fixed in place)
};

/// What the world contains.
struct WorldDescription {
  std::shared_ptr<const core::KinematicModel> robot;  ///< nullptr: no robot
  Eigen::Isometry3d X_WRoot = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q;  ///< initial configuration (empty: neutral)
  std::optional<core::SceneTable> table;
  std::vector<WorldObject> objects;
  std::vector<core::SceneObstacle> obstacles;
  std::filesystem::path base_directory;  ///< resolves obstacle mesh paths
};

/// The scene's robot (loaded from scene.robot), base pose, configuration (neutral + the scene's
/// named joint values), table, objects (from `library`) and obstacles. InputError naming the
/// scene and element otherwise.
WorldDescription describe_scene(const core::Scene& scene, core::ObjectLibrary& library);

/// One contact point between two bodies after a step.
struct Contact {
  /// Body names: a robot link of the model ("right_hand_link_3.0_tip"), an object instance,
  /// "table" or an obstacle's name. A robot link is always `a` when the robot is involved;
  /// otherwise an object comes before the table/obstacles.
  std::string a, b;
  int link = -1;      ///< robot link index of a, or -1
  int object = -1;    ///< index of the object among a or b (a's when both are objects), or -1
  int object_b = -1;  ///< index of b when b is an object, or -1
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();   ///< contact point on b [m]
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();  ///< unit normal from b towards a
  double distance = 0.0;                           ///< signed separation [m] (< 0 penetrating)
  double normal_force = 0.0;  ///< [N] normal impulse of the last step / time step (>= 0)
};

/// The Bullet world. Not copyable; one per thread.
class World {
 public:
  World(const WorldDescription& description, const WorldOptions& options = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const WorldOptions& options() const;
  double time() const;  ///< simulated time [s] since construction
  /// Advances one time step: motor targets, gravity compensation, Bullet step.
  void step();
  /// Changes gravity from the next step on [m/s^2].
  void set_gravity(const Eigen::Vector3d& g);

  // Robot.
  bool has_robot() const;
  const core::KinematicModel& robot() const;  ///< precondition: has_robot()
  int num_dofs() const;
  /// Places the robot at q with zero velocity (and the motors' targets at q).
  void reset_robot(const Eigen::VectorXd& q);
  /// Motor targets for the next steps: positions and feed-forward velocities per dof.
  void set_targets(const Eigen::VectorXd& q_ref, const Eigen::VectorXd& qd_ref);
  Eigen::VectorXd q() const;   ///< simulated joint positions per dof
  Eigen::VectorXd qd() const;  ///< simulated joint velocities per dof
  /// World pose of every model link (index as KinematicModel::links()).
  std::vector<Eigen::Isometry3d> link_poses() const;
  /// Robot bodies: the fixed root plus one per movable joint (links joined by fixed joints are
  /// merged into one body); 0 without a robot.
  int num_bodies() const;

  // Objects.
  int num_objects() const;
  const std::string& object_name(int i) const;
  std::optional<int> find_object(const std::string& name) const;
  Eigen::Isometry3d object_pose(int i) const;            ///< X_WO
  Eigen::Vector3d object_velocity(int i) const;          ///< linear velocity of the centre of mass
  Eigen::Vector3d object_angular_velocity(int i) const;  ///< [rad/s], world axes
  void set_object_pose(int i, const Eigen::Isometry3d& X_WO);  ///< also zeroes its velocity

  /// Contact points of the last step (every manifold point with distance <= 0 or a normal
  /// impulse), deterministic order.
  std::vector<Contact> contacts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dexpbd::simulation
