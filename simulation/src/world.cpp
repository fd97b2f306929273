#include "dexpbd/simulation/world.hpp"

#include <BulletCollision/CollisionShapes/btShapeHull.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletCollisionCommon.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/mesh.hpp"
#include "dexpbd/core/robot_loader.hpp"

#ifndef BT_USE_DOUBLE_PRECISION
#error "simulation/ is built against Bullet's double-precision libraries (BT_USE_DOUBLE_PRECISION)"
#endif

namespace dexpbd::simulation {
namespace {

btVector3 bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
Eigen::Vector3d eig(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
btQuaternion bt_quat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}
btTransform bt(const Eigen::Isometry3d& X) {
  return btTransform(bt_quat(X.linear()), bt(Eigen::Vector3d(X.translation())));
}
Eigen::Isometry3d eig(const btTransform& T) {
  const btQuaternion q = T.getRotation();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  X.translation() = eig(T.getOrigin());
  return X;
}

// Mass properties in a principal frame C: X_BC (C in the body frame B), diagonal inertia.
struct PrincipalInertia {
  double mass = 0.0;
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  Eigen::Vector3d moments = Eigen::Vector3d::Zero();
};

PrincipalInertia principal(double mass, const Eigen::Vector3d& p_BCom, const Eigen::Matrix3d& I_B,
                           double min_mass, double min_inertia) {
  PrincipalInertia out;
  out.mass = std::max(mass, min_mass);
  const Eigen::Matrix3d I = 0.5 * (I_B + I_B.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I);
  Eigen::Matrix3d R = es.eigenvectors();
  Eigen::Vector3d m = es.eigenvalues();
  if (!I.allFinite() || I.norm() == 0.0) {
    R.setIdentity();
    m.setZero();
  }
  if (R.determinant() < 0) R.col(2) = -R.col(2);
  for (int k = 0; k < 3; ++k) m[k] = std::max(m[k], min_inertia);
  // Triangle inequality (a physical rigid body): each moment <= the sum of the other two.
  for (int k = 0; k < 3; ++k) {
    const double others = m[(k + 1) % 3] + m[(k + 2) % 3];
    if (m[k] > others) {
      const double lift = 0.5 * (m[k] - others);
      m[(k + 1) % 3] += lift;
      m[(k + 2) % 3] += lift;
    }
  }
  out.X_BC.linear() = R;
  out.X_BC.translation() = p_BCom;
  out.moments = m;
  return out;
}

// Convex hull shape of mesh vertices (in the shape frame), simplified when large.
btCollisionShape* hull_shape(const std::vector<Eigen::Vector3d>& vertices, double margin,
                             int max_vertices,
                             std::vector<std::unique_ptr<btCollisionShape>>& own) {
  auto hull = std::make_unique<btConvexHullShape>();
  for (const Eigen::Vector3d& v : vertices) hull->addPoint(bt(v), false);
  hull->recalcLocalAabb();
  hull->setMargin(0.0);
  if (static_cast<int>(vertices.size()) > max_vertices) {
    btShapeHull simplifier(hull.get());
    simplifier.buildHull(0.0);
    auto reduced = std::make_unique<btConvexHullShape>();
    for (int i = 0; i < simplifier.numVertices(); ++i) {
      reduced->addPoint(simplifier.getVertexPointer()[i], false);
    }
    reduced->recalcLocalAabb();
    hull = std::move(reduced);
  }
  hull->setMargin(margin);
  btCollisionShape* raw = hull.get();
  own.push_back(std::move(hull));
  return raw;
}

btCollisionShape* make_shape(const core::Shape& s, double margin, int max_vertices,
                             std::vector<std::unique_ptr<btCollisionShape>>& own,
                             const std::string& where) {
  std::unique_ptr<btCollisionShape> shape;
  switch (s.kind) {
    case core::ShapeKind::kBox:
      shape = std::make_unique<btBoxShape>(bt(Eigen::Vector3d(0.5 * s.box_size)));
      break;
    case core::ShapeKind::kSphere:
      shape = std::make_unique<btSphereShape>(s.radius);
      break;
    case core::ShapeKind::kCylinder:
      shape = std::make_unique<btCylinderShapeZ>(btVector3(s.radius, s.radius, 0.5 * s.length));
      break;
    case core::ShapeKind::kCapsule:
      shape = std::make_unique<btCapsuleShapeZ>(s.radius, s.length);
      break;
    case core::ShapeKind::kMesh:
      if (!s.mesh || s.mesh->vertices.empty()) throw InputError(where, "empty collision mesh");
      return hull_shape(s.mesh->vertices, margin, max_vertices, own);
  }
  shape->setMargin(margin);
  btCollisionShape* raw = shape.get();
  own.push_back(std::move(shape));
  return raw;
}

// Collision filter groups.
constexpr int kGroupRobot = 1 << 6;
constexpr int kGroupObject = 1 << 7;
constexpr int kGroupStatic = 1 << 8;

enum class BodyKind { kRobot, kObject, kTable, kObstacle };
// btCollisionObject user index encodes the kind and index: kind * 1'000'000 + index.
int encode(BodyKind kind, int index) { return static_cast<int>(kind) * 1000000 + index; }
std::pair<BodyKind, int> decode(int code) {
  return {static_cast<BodyKind>(code / 1000000), code % 1000000};
}

}  // namespace

struct World::Impl {
  WorldOptions options;
  double time = 0.0;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;

  // Robot.
  std::shared_ptr<const core::KinematicModel> robot;
  // One fixed-base multibody per subtree below the root body (the root does not move): the
  // two arms of the bimanual robot are two 23-dof chains, which makes every constraint row of
  // the solver half as long as for one 46-dof multibody (same physics: the fixed root does not
  // couple them).
  std::vector<std::unique_ptr<btMultiBody>> trees;
  std::unique_ptr<btCollisionObject> root_collider;
  Eigen::Isometry3d X_WC_root = Eigen::Isometry3d::Identity();
  std::vector<int> tree_of, local_of;  // per Bullet link (body - 1): multibody, index in it
  btMultiBody* mb(int i) const { return trees[tree_of[i]].get(); }
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;  // [0] base, then links
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
  std::vector<btMultiBodyJointMotor*> motors;  // per Bullet link (nullptr: none)
  std::vector<int> body_of_link;               // model link -> body (0 base, 1 + Bullet link)
  std::vector<Eigen::Isometry3d> X_CL;         // model link frame in its body's principal frame
  std::vector<std::vector<int>> child_link;    // per body: compound child -> model link
  std::vector<int> bt_link_of_joint;           // model joint -> Bullet link (-1: fixed)
  std::vector<int> joint_of_bt_link;           // Bullet link -> model joint
  std::vector<double> bt_mass;                 // per Bullet link
  std::vector<int> bt_parent;                  // per Bullet link
  std::vector<double> time_constant;           // per Bullet link
  Eigen::VectorXd q_ref, qd_ref;               // per dof

  // Objects.
  struct Object {
    std::string name;
    std::unique_ptr<btRigidBody> body;
    std::unique_ptr<btDefaultMotionState> motion;
    Eigen::Isometry3d X_OC = Eigen::Isometry3d::Identity();  // principal frame in O
    std::vector<int> piece;                                  // compound child -> piece
  };
  std::vector<Object> objects;
  std::vector<std::unique_ptr<btCollisionObject>> statics;
  std::vector<std::string> static_names;

  void build_world();
  void build_robot(const WorldDescription& d);
  void add_object(const WorldObject& o, int index);
  void add_static(const btTransform& X, btCollisionShape* shape, const std::string& name,
                  BodyKind kind, int index);
  void apply_controls();
  /// World transforms of the Bullet links' principal frames (per Bullet link), in one pass from
  /// the roots (btMultiBody::localPosToWorld walks up to the base on every call).
  void link_transforms(std::vector<btTransform>& X_WC) const;
  std::vector<btTransform> X_WC_scratch;  // apply_controls' link transforms
  std::string body_name(const btCollisionObject* o, int child, int* link, int* object) const;
};

void World::Impl::build_world() {
  collision_config = std::make_unique<btDefaultCollisionConfiguration>();
  dispatcher = std::make_unique<btCollisionDispatcher>(collision_config.get());
  broadphase = std::make_unique<btDbvtBroadphase>();
  solver = std::make_unique<btMultiBodyConstraintSolver>();
  world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(),
                                                     solver.get(), collision_config.get());
  world->setGravity(bt(options.gravity));
  btContactSolverInfo& info = world->getSolverInfo();
  info.m_numIterations = options.solver_iterations;
  info.m_erp2 = options.contact_erp;
  info.m_restitution = options.restitution;
  info.m_splitImpulse = true;
  info.m_timeStep = options.time_step;
}

void World::Impl::build_robot(const WorldDescription& d) {
  const core::KinematicModel& m = *robot;
  const std::string where = "robot " + m.name();
  const int nl = m.num_links();
  // Bodies: rigid groups of links joined by fixed joints (rigid_body_root), one per movable
  // joint plus the base.
  std::vector<int> body_root;       // body -> its root model link
  std::map<int, int> body_by_root;  // root link -> body
  body_root.push_back(0);
  body_by_root[0] = 0;
  bt_link_of_joint.assign(m.joints().size(), -1);
  for (std::size_t j = 0; j < m.joints().size(); ++j) {
    const core::Joint& joint = m.joints()[j];
    if (!joint.is_movable()) continue;
    DEXPBD_DEMAND(m.rigid_body_root(joint.child_link) == joint.child_link,
                  "child of a movable joint roots its rigid body");
    bt_link_of_joint[j] = static_cast<int>(body_root.size()) - 1;
    joint_of_bt_link.push_back(static_cast<int>(j));
    body_by_root[joint.child_link] = static_cast<int>(body_root.size());
    body_root.push_back(joint.child_link);
  }
  const int nb = static_cast<int>(body_root.size());
  // Link frames in their body root's frame R (fixed joints composed).
  std::vector<Eigen::Isometry3d> X_RL(nl, Eigen::Isometry3d::Identity());
  body_of_link.assign(nl, 0);
  for (int l = 0; l < nl; ++l) {
    const int root = m.rigid_body_root(l);
    body_of_link[l] = body_by_root.at(root);
    if (l == root) continue;
    const core::Joint& joint = m.joints()[m.links()[l].parent_joint];
    X_RL[l] = X_RL[joint.parent_link] * joint.X_PJ;
  }
  // Merged inertials in R, then principal frames C.
  std::vector<double> mass(nb, 0.0);
  std::vector<Eigen::Vector3d> first(nb, Eigen::Vector3d::Zero());
  for (int l = 0; l < nl; ++l) {
    const core::Inertial& in = m.links()[l].inertial;
    const int b = body_of_link[l];
    mass[b] += in.mass;
    first[b] += in.mass * (X_RL[l] * in.X_LC).translation();
  }
  std::vector<PrincipalInertia> inertia(nb);
  for (int b = 0; b < nb; ++b) {
    const Eigen::Vector3d com =
        mass[b] > 0 ? Eigen::Vector3d(first[b] / mass[b]) : Eigen::Vector3d::Zero();
    Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
    for (int l = 0; l < nl; ++l) {
      if (body_of_link[l] != b) continue;
      const core::Inertial& in = m.links()[l].inertial;
      const Eigen::Isometry3d X_RC = X_RL[l] * in.X_LC;
      const Eigen::Matrix3d R = X_RC.linear();
      const Eigen::Vector3d r = X_RC.translation() - com;
      I += R * in.inertia_C * R.transpose() +
           in.mass * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
    }
    inertia[b] = principal(mass[b], com, I, options.min_link_mass, options.min_link_inertia);
  }
  X_CL.assign(nl, Eigen::Isometry3d::Identity());
  for (int l = 0; l < nl; ++l) X_CL[l] = inertia[body_of_link[l]].X_BC.inverse() * X_RL[l];

  X_WC_root = d.X_WRoot * inertia[0].X_BC;
  bt_mass.assign(nb - 1, 0.0);
  bt_parent.assign(nb - 1, -1);
  time_constant.assign(nb - 1, options.arm_position_time_constant);
  tree_of.assign(nb - 1, -1);
  local_of.assign(nb - 1, -1);
  std::vector<int> tree_size;
  for (int i = 0; i < nb - 1; ++i) {
    const int pb = body_of_link[m.joints()[joint_of_bt_link[i]].parent_link];
    bt_parent[i] = pb - 1;
    if (pb == 0) {
      tree_of[i] = static_cast<int>(tree_size.size());
      tree_size.push_back(0);
    } else {
      tree_of[i] = tree_of[pb - 1];
    }
    local_of[i] = tree_size[tree_of[i]]++;
  }
  for (const int size : tree_size) {
    auto t = std::make_unique<btMultiBody>(size, inertia[0].mass, bt(inertia[0].moments),
                                           /*fixedBase=*/true, /*canSleep=*/false);
    t->setBaseWorldTransform(bt(X_WC_root));
    trees.push_back(std::move(t));
  }
  for (int i = 0; i < nb - 1; ++i) {
    const core::Joint& joint = m.joints()[joint_of_bt_link[i]];
    const int b = i + 1;
    const int pb = body_of_link[joint.parent_link];
    const int parent = pb == 0 ? -1 : local_of[pb - 1];
    const Eigen::Isometry3d X_CpJ =
        inertia[pb].X_BC.inverse() * X_RL[joint.parent_link] * joint.X_PJ;  // J in parent C
    const Eigen::Isometry3d& X_LC = inertia[b].X_BC;  // child C in child link L (= J at q 0)
    const Eigen::Matrix3d R_CL = X_LC.linear().transpose();
    const btQuaternion rot_parent_to_this = bt_quat(R_CL * X_CpJ.linear().transpose());
    const Eigen::Vector3d axis_C = R_CL * joint.axis_J;
    const Eigen::Vector3d pivot_to_com_C = R_CL * X_LC.translation();
    bt_mass[i] = inertia[b].mass;
    if (joint.type == core::JointType::kPrismatic) {
      mb(i)->setupPrismatic(local_of[i], inertia[b].mass, bt(inertia[b].moments), parent,
                            rot_parent_to_this, bt(axis_C),
                            bt(Eigen::Vector3d(X_CpJ.translation())), bt(pivot_to_com_C),
                            /*disableParentCollision=*/true);
    } else {
      mb(i)->setupRevolute(local_of[i], inertia[b].mass, bt(inertia[b].moments), parent,
                           rot_parent_to_this, bt(axis_C), bt(Eigen::Vector3d(X_CpJ.translation())),
                           bt(pivot_to_com_C),
                           /*disableParentCollision=*/true);
    }
    const double effort = joint.limits.effort > 0 ? joint.limits.effort : options.default_effort;
    // Arms carry tens of N m; finger joints a few (Allegro URDF: 10).
    if (effort < 20.0) time_constant[i] = options.finger_position_time_constant;
  }
  for (auto& t : trees) {
    t->finalizeMultiDof();
    t->setHasSelfCollision(options.self_collision);
    t->setLinearDamping(0.0);
    t->setAngularDamping(0.0);
    t->setUseGyroTerm(true);
    t->setMaxCoordinateVelocity(100.0);
    world->addMultiBody(t.get());
  }

  // Colliders: the collision shapes of every link of a body, in its principal frame C.
  child_link.assign(nb, {});
  colliders.resize(nb);
  for (int b = 0; b < nb; ++b) {
    auto compound = std::make_unique<btCompoundShape>();
    for (int l = 0; l < nl; ++l) {
      if (body_of_link[l] != b) continue;
      for (std::size_t s = 0; s < m.links()[l].collision.size(); ++s) {
        const core::PlacedShape& ps = m.links()[l].collision[s];
        btCollisionShape* shape = make_shape(
            ps.shape, options.collision_margin, options.max_hull_vertices, shapes,
            where + ": link " + m.links()[l].name + " collision[" + std::to_string(s) + "]");
        compound->addChildShape(bt(Eigen::Isometry3d(X_CL[l] * ps.X_BG)), shape);
        child_link[b].push_back(l);
      }
    }
    if (child_link[b].empty()) {
      shapes.push_back(std::move(compound));
      continue;  // no geometry: no collider
    }
    const int mask = kGroupObject | kGroupStatic | (options.self_collision ? kGroupRobot : 0);
    if (b == 0) {  // the fixed root: a static body
      root_collider = std::make_unique<btCollisionObject>();
      root_collider->setCollisionShape(compound.get());
      shapes.push_back(std::move(compound));
      root_collider->setWorldTransform(bt(X_WC_root));
      root_collider->setFriction(options.robot_friction);
      root_collider->setRestitution(options.restitution);
      root_collider->setUserIndex(encode(BodyKind::kRobot, 0));
      world->addCollisionObject(root_collider.get(), kGroupRobot, kGroupObject);
      continue;
    }
    auto collider = std::make_unique<btMultiBodyLinkCollider>(mb(b - 1), local_of[b - 1]);
    collider->setCollisionShape(compound.get());
    shapes.push_back(std::move(compound));
    collider->setFriction(options.robot_friction);
    collider->setRestitution(options.restitution);
    collider->setUserIndex(encode(BodyKind::kRobot, b));
    world->addCollisionObject(collider.get(), kGroupRobot, mask);
    mb(b - 1)->getLink(local_of[b - 1]).m_collider = collider.get();
    colliders[b] = std::move(collider);
  }

  // Joint limits and motors.
  motors.assign(nb - 1, nullptr);
  for (int i = 0; i < nb - 1; ++i) {
    const core::Joint& joint = m.joints()[joint_of_bt_link[i]];
    if (options.joint_limits && joint.type != core::JointType::kContinuous &&
        joint.limits.upper > joint.limits.lower) {
      auto limit = std::make_unique<btMultiBodyJointLimitConstraint>(
          mb(i), local_of[i], joint.limits.lower, joint.limits.upper);
      world->addMultiBodyConstraint(limit.get());
      constraints.push_back(std::move(limit));
    }
    const double effort = joint.limits.effort > 0 ? joint.limits.effort : options.default_effort;
    auto motor = std::make_unique<btMultiBodyJointMotor>(mb(i), local_of[i], 0.0,
                                                         effort * options.time_step);
    motor->setErp(1.0);
    // The requested velocity is bounded by the joint's velocity limit (URDF).
    if (joint.limits.velocity > 0) motor->setRhsClamp(joint.limits.velocity);
    motors[i] = motor.get();
    world->addMultiBodyConstraint(motor.get());
    constraints.push_back(std::move(motor));
  }
  q_ref = d.q.size() == m.num_dofs() ? d.q : m.neutral_configuration();
  qd_ref = Eigen::VectorXd::Zero(m.num_dofs());
}

void World::Impl::add_static(const btTransform& X, btCollisionShape* shape, const std::string& name,
                             BodyKind kind, int index) {
  auto o = std::make_unique<btCollisionObject>();
  o->setCollisionShape(shape);
  o->setWorldTransform(X);
  o->setFriction(options.table_friction);
  o->setRestitution(options.restitution);
  o->setUserIndex(encode(kind, index));
  world->addCollisionObject(o.get(), kGroupStatic, kGroupRobot | kGroupObject);
  statics.push_back(std::move(o));
  static_names.push_back(name);
}

void World::Impl::add_object(const WorldObject& wo, int index) {
  const core::ObjectModel& om = *wo.model;
  const std::string where = "object " + wo.name + " (" + om.id + ")";
  if (om.convex_pieces.empty()) throw InputError(where, "no convex pieces for physics");
  Object o;
  o.name = wo.name;
  const PrincipalInertia pi =
      principal(om.mass, om.p_OCom, om.inertia_Com, options.min_link_mass, 1e-8);
  if (!(om.mass > 0)) throw InputError(where, "mass must be positive");
  o.X_OC = pi.X_BC;
  auto compound = std::make_unique<btCompoundShape>();
  const Eigen::Isometry3d X_CO = o.X_OC.inverse();
  for (std::size_t p = 0; p < om.convex_pieces.size(); ++p) {
    std::vector<Eigen::Vector3d> v;
    v.reserve(om.convex_pieces[p]->vertices.size());
    for (const Eigen::Vector3d& x : om.convex_pieces[p]->vertices) v.push_back(X_CO * x);
    if (v.empty()) continue;
    btCollisionShape* shape =
        hull_shape(v, options.collision_margin, options.max_hull_vertices, shapes);
    compound->addChildShape(btTransform::getIdentity(), shape);
    o.piece.push_back(static_cast<int>(p));
  }
  const double mass = wo.dynamic ? pi.mass : 0.0;
  o.motion = std::make_unique<btDefaultMotionState>(bt(Eigen::Isometry3d(wo.X_WO * o.X_OC)));
  btRigidBody::btRigidBodyConstructionInfo ci(mass, o.motion.get(), compound.get(),
                                              wo.dynamic ? bt(pi.moments) : btVector3(0, 0, 0));
  ci.m_friction = om.friction;
  ci.m_restitution = options.restitution;
  ci.m_linearDamping = 0.0;
  ci.m_angularDamping = 0.0;
  shapes.push_back(std::move(compound));
  o.body = std::make_unique<btRigidBody>(ci);
  o.body->setActivationState(DISABLE_DEACTIVATION);
  o.body->setUserIndex(encode(BodyKind::kObject, index));
  world->addRigidBody(o.body.get(), kGroupObject, kGroupRobot | kGroupObject | kGroupStatic);
  objects.push_back(std::move(o));
}

void World::Impl::apply_controls() {
  if (!robot) return;
  const core::KinematicModel& m = *robot;
  const int n = static_cast<int>(tree_of.size());
  const double dt = options.time_step;
  // Motor targets: dofs directly, mimic joints from their source's target.
  for (int i = 0; i < n; ++i) {
    const core::Joint& joint = m.joints()[joint_of_bt_link[i]];
    double q = 0.0, qd = 0.0;
    if (joint.dof >= 0) {
      q = q_ref[joint.dof];
      qd = qd_ref[joint.dof];
    } else if (joint.mimic) {
      const core::Joint& src = m.joints()[joint.mimic->source_joint];
      q = joint.mimic->multiplier * q_ref[src.dof] + joint.mimic->offset;
      qd = joint.mimic->multiplier * qd_ref[src.dof];
    }
    // rhs = v + kp (erp (q* - q) / dt) + kd (v* - v) with erp = 1, kd = 1:
    // the desired velocity qd* + (q* - q) / T with kp = dt / T.
    motors[i]->setPositionTarget(q, std::min(1.0, dt / time_constant[i]));
    motors[i]->setVelocityTarget(qd, 1.0);
  }
  if (!options.gravity_compensation) return;
  // Gravity torques: tau_i = axis_i . sum_{k in subtree(i)} (c_k - p_i) x m_k g.
  std::vector<btTransform>& X = X_WC_scratch;
  link_transforms(X);
  std::vector<double> M(n, 0.0);
  std::vector<btVector3> S(n, btVector3(0, 0, 0));
  for (int i = n - 1; i >= 0; --i) {
    const btVector3& c = X[i].getOrigin();
    M[i] += bt_mass[i];
    S[i] += bt_mass[i] * c;
    const int p = bt_parent[i];
    if (p >= 0) {
      M[p] += M[i];
      S[p] += S[i];
    }
  }
  const btVector3 g = bt(options.gravity);
  for (int i = 0; i < n; ++i) {
    btMultiBody* t = mb(i);
    const int li = local_of[i];
    const btMultibodyLink& link = t->getLink(li);
    const btVector3 pivot = X[i] * (-link.m_eVector);
    double tau = 0.0;
    if (link.m_jointType == btMultibodyLink::ePrismatic) {
      const btVector3 axis = X[i].getBasis() * link.getAxisBottom(0);
      tau = -axis.dot(M[i] * g);
    } else {
      const btVector3 axis = X[i].getBasis() * link.getAxisTop(0);
      tau = -axis.dot((S[i] - M[i] * pivot).cross(g));
    }
    t->addJointTorque(li, tau);
  }
}

void World::Impl::link_transforms(std::vector<btTransform>& X_WC) const {
  const int n = static_cast<int>(tree_of.size());
  X_WC.resize(n);
  for (int i = 0; i < n; ++i) {
    // Bullet: x_parent = parentToLocalRot^-1 (x_i + rVector_i), both cached by the multibody;
    // parents come before their children (bt_parent[i] < i), as in apply_controls.
    const btMultiBody* t = mb(i);
    const int li = local_of[i];
    const btTransform X_PC(t->getParentToLocalRot(li).inverse(),
                           quatRotate(t->getParentToLocalRot(li).inverse(), t->getRVector(li)));
    const int p = bt_parent[i];
    X_WC[i] = (p < 0 ? t->getBaseWorldTransform() : X_WC[p]) * X_PC;
  }
}

std::string World::Impl::body_name(const btCollisionObject* o, int child, int* link,
                                   int* object) const {
  const auto [kind, index] = decode(o->getUserIndex());
  *link = -1;
  *object = -1;
  switch (kind) {
    case BodyKind::kRobot: {
      const std::vector<int>& children = child_link[index];
      const int c = child >= 0 && child < static_cast<int>(children.size()) ? child : 0;
      *link = children[c];
      return robot->links()[*link].name;
    }
    case BodyKind::kObject:
      *object = index;
      return objects[index].name;
    case BodyKind::kTable:
    case BodyKind::kObstacle:
      return static_names[index];
  }
  return {};
}

WorldDescription describe_scene(const core::Scene& scene, core::ObjectLibrary& library) {
  WorldDescription d;
  const std::string where = "scene " + scene.name;
  if (scene.robot) {
    d.robot = core::load_robot(scene.resolve(scene.robot->model));
    d.X_WRoot = scene.robot->X_WB;
    d.q = d.robot->neutral_configuration();
    for (const auto& [joint, value] : scene.robot->configuration) {
      const auto dof = d.robot->find_dof(joint);
      if (!dof) {
        throw InputError(where + ": robot.configuration",
                         "'" + joint + "' is not an actuated joint of " + d.robot->name());
      }
      d.q[*dof] = value;
    }
  }
  d.table = scene.table;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    WorldObject o;
    o.name = scene.objects[i].name;
    try {
      o.model = library.get(scene.objects[i].object);
    } catch (const InputError& e) {
      throw InputError(where + ": objects[" + std::to_string(i) + "].object", e.what());
    }
    o.X_WO = scene.objects[i].X_WO;
    d.objects.push_back(std::move(o));
  }
  d.obstacles = scene.obstacles;
  d.base_directory = scene.base_directory;
  return d;
}

World::World(const WorldDescription& d, const WorldOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  if (!(options.time_step > 0) || options.solver_iterations < 1) {
    throw InputError("simulation options", "time_step and solver_iterations must be positive");
  }
  w.options = options;
  w.build_world();
  if (d.robot) {
    w.robot = d.robot;
    if (d.q.size() != 0 && d.q.size() != d.robot->num_dofs()) {
      throw InputError("robot " + d.robot->name(),
                       "initial configuration has " + std::to_string(d.q.size()) +
                           " values, the robot " + std::to_string(d.robot->num_dofs()) + " dofs");
    }
    w.build_robot(d);
  }
  if (d.table) {
    const Eigen::Vector3d half = 0.5 * d.table->size;
    auto box = std::make_unique<btBoxShape>(bt(half));
    box->setMargin(options.collision_margin);
    Eigen::Isometry3d X_WBox = d.table->X_WT;
    X_WBox.translate(Eigen::Vector3d(0, 0, -half.z()));  // X_WT is the top surface's centre
    w.add_static(bt(X_WBox), box.get(), "table", BodyKind::kTable, 0);
    w.shapes.push_back(std::move(box));
  }
  for (std::size_t i = 0; i < d.obstacles.size(); ++i) {
    const core::SceneObstacle& ob = d.obstacles[i];
    const int index = static_cast<int>(w.static_names.size());
    if (ob.kind == core::SceneObstacle::Kind::kBox) {
      auto box = std::make_unique<btBoxShape>(bt(Eigen::Vector3d(0.5 * ob.size)));
      box->setMargin(options.collision_margin);
      w.add_static(bt(ob.X_WO), box.get(), ob.name, BodyKind::kObstacle, index);
      w.shapes.push_back(std::move(box));
    } else {
      const std::filesystem::path path =
          ob.mesh.is_absolute() ? ob.mesh : d.base_directory / ob.mesh;
      core::MeshLoadOptions mo;
      const core::TriangleMesh mesh = core::load_mesh(path, mo);
      std::vector<Eigen::Vector3d> v;
      for (const Eigen::Vector3d& x : mesh.vertices) v.push_back(x.cwiseProduct(ob.mesh_scale));
      if (v.empty()) {
        throw InputError("obstacles[" + std::to_string(i) + "].mesh",
                         "empty mesh " + path.string());
      }
      // Static meshes: their convex hull (documented; obstacles are boxes in the bundled scenes).
      btCollisionShape* shape =
          hull_shape(v, options.collision_margin, options.max_hull_vertices, w.shapes);
      w.add_static(bt(ob.X_WO), shape, ob.name, BodyKind::kObstacle, index);
    }
  }
  for (std::size_t i = 0; i < d.objects.size(); ++i) {
    if (!d.objects[i].model) {
      throw InputError("objects[" + std::to_string(i) + "]", "no object model");
    }
    w.add_object(d.objects[i], static_cast<int>(i));
  }
  if (d.robot) reset_robot(w.q_ref);
}

World::~World() {
  Impl& w = *impl_;
  if (!w.world) return;
  for (auto& c : w.constraints) w.world->removeMultiBodyConstraint(c.get());
  for (auto& o : w.objects) w.world->removeRigidBody(o.body.get());
  for (auto& s : w.statics) w.world->removeCollisionObject(s.get());
  for (auto& c : w.colliders) {
    if (c) w.world->removeCollisionObject(c.get());
  }
  if (w.root_collider) w.world->removeCollisionObject(w.root_collider.get());
  for (auto& t : w.trees) w.world->removeMultiBody(t.get());
}

const WorldOptions& World::options() const { return impl_->options; }
double World::time() const { return impl_->time; }

void World::step() {
  Impl& w = *impl_;
  w.apply_controls();
  w.world->stepSimulation(w.options.time_step, 0, w.options.time_step);
  for (auto& t : w.trees) t->clearForcesAndTorques();
  w.time += w.options.time_step;
}

void World::set_gravity(const Eigen::Vector3d& g) {
  impl_->options.gravity = g;
  impl_->world->setGravity(bt(g));
}

bool World::has_robot() const { return impl_->robot != nullptr; }
const core::KinematicModel& World::robot() const {
  DEXPBD_DEMAND(impl_->robot, "the world has no robot");
  return *impl_->robot;
}
int World::num_dofs() const { return impl_->robot ? impl_->robot->num_dofs() : 0; }
int World::num_bodies() const {
  return impl_->robot ? static_cast<int>(impl_->tree_of.size()) + 1 : 0;
}

void World::reset_robot(const Eigen::VectorXd& q) {
  Impl& w = *impl_;
  DEXPBD_DEMAND(w.robot && q.size() == w.robot->num_dofs(), "reset_robot: configuration size");
  const core::KinematicModel& m = *w.robot;
  for (int i = 0; i < static_cast<int>(w.tree_of.size()); ++i) {
    const core::Joint& joint = m.joints()[w.joint_of_bt_link[i]];
    double value = 0.0;
    if (joint.dof >= 0) {
      value = q[joint.dof];
    } else if (joint.mimic) {
      value = joint.mimic->multiplier * q[m.joints()[joint.mimic->source_joint].dof] +
              joint.mimic->offset;
    }
    w.mb(i)->setJointPos(w.local_of[i], value);
    w.mb(i)->setJointVel(w.local_of[i], 0.0);
  }
  w.q_ref = q;
  w.qd_ref.setZero(q.size());
  btAlignedObjectArray<btQuaternion> world_to_local;
  btAlignedObjectArray<btVector3> local_origin;
  for (auto& t : w.trees) {
    t->forwardKinematics(world_to_local, local_origin);
    t->updateCollisionObjectWorldTransforms(world_to_local, local_origin);
  }
}

void World::set_targets(const Eigen::VectorXd& q_ref, const Eigen::VectorXd& qd_ref) {
  Impl& w = *impl_;
  DEXPBD_DEMAND(w.robot && q_ref.size() == w.robot->num_dofs() && qd_ref.size() == q_ref.size(),
                "set_targets: sizes");
  w.q_ref = q_ref;
  w.qd_ref = qd_ref;
}

Eigen::VectorXd World::q() const {
  const Impl& w = *impl_;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(num_dofs());
  for (std::size_t j = 0; j < w.bt_link_of_joint.size(); ++j) {
    const int dof = w.robot->joints()[j].dof;
    if (dof < 0) continue;
    const int i = w.bt_link_of_joint[j];
    q[dof] = w.mb(i)->getJointPos(w.local_of[i]);
  }
  return q;
}

Eigen::VectorXd World::qd() const {
  const Impl& w = *impl_;
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(num_dofs());
  for (std::size_t j = 0; j < w.bt_link_of_joint.size(); ++j) {
    const int dof = w.robot->joints()[j].dof;
    if (dof < 0) continue;
    const int i = w.bt_link_of_joint[j];
    qd[dof] = w.mb(i)->getJointVel(w.local_of[i]);
  }
  return qd;
}

std::vector<Eigen::Isometry3d> World::link_poses() const {
  const Impl& w = *impl_;
  DEXPBD_DEMAND(w.robot, "the world has no robot");
  const int nl = w.robot->num_links();
  const int nb = static_cast<int>(w.tree_of.size()) + 1;
  std::vector<Eigen::Isometry3d> X_WC(nb);
  X_WC[0] = w.X_WC_root;
  // World transforms of the Bullet links (principal frames) from the cached kinematics.
  std::vector<btTransform> T;
  w.link_transforms(T);
  for (int b = 1; b < nb; ++b) X_WC[b] = eig(T[b - 1]);
  std::vector<Eigen::Isometry3d> X_WL(nl);
  for (int l = 0; l < nl; ++l) X_WL[l] = X_WC[w.body_of_link[l]] * w.X_CL[l];
  return X_WL;
}

int World::num_objects() const { return static_cast<int>(impl_->objects.size()); }
const std::string& World::object_name(int i) const { return impl_->objects.at(i).name; }
std::optional<int> World::find_object(const std::string& name) const {
  for (int i = 0; i < num_objects(); ++i) {
    if (impl_->objects[i].name == name) return i;
  }
  return std::nullopt;
}
Eigen::Isometry3d World::object_pose(int i) const {
  const Impl::Object& o = impl_->objects.at(i);
  return eig(o.body->getWorldTransform()) * o.X_OC.inverse();
}
Eigen::Vector3d World::object_velocity(int i) const {
  return eig(impl_->objects.at(i).body->getLinearVelocity());
}
Eigen::Vector3d World::object_angular_velocity(int i) const {
  return eig(impl_->objects.at(i).body->getAngularVelocity());
}
void World::set_object_pose(int i, const Eigen::Isometry3d& X_WO) {
  Impl::Object& o = impl_->objects.at(i);
  const btTransform T = bt(Eigen::Isometry3d(X_WO * o.X_OC));
  o.body->setWorldTransform(T);
  o.motion->setWorldTransform(T);
  o.body->setInterpolationWorldTransform(T);
  o.body->setLinearVelocity(btVector3(0, 0, 0));
  o.body->setAngularVelocity(btVector3(0, 0, 0));
  o.body->clearForces();
}

std::vector<Contact> World::contacts() const {
  const Impl& w = *impl_;
  std::vector<Contact> out;
  const int nm = w.dispatcher->getNumManifolds();
  const double dt = w.options.time_step;
  for (int k = 0; k < nm; ++k) {
    const btPersistentManifold* pm = w.dispatcher->getManifoldByIndexInternal(k);
    const btCollisionObject* o0 = pm->getBody0();
    const btCollisionObject* o1 = pm->getBody1();
    for (int p = 0; p < pm->getNumContacts(); ++p) {
      const btManifoldPoint& pt = pm->getContactPoint(p);
      if (pt.getDistance() > 0 && pt.m_appliedImpulse <= 0) continue;
      Contact c;
      int link0, object0, link1, object1;
      std::string n0 = w.body_name(o0, pt.m_index0, &link0, &object0);
      std::string n1 = w.body_name(o1, pt.m_index1, &link1, &object1);
      // Bullet: normal on B (body 1) pointing towards A (body 0); point on B.
      Eigen::Vector3d n = eig(pt.m_normalWorldOnB);
      Eigen::Vector3d p_on_b = eig(pt.m_positionWorldOnB);
      Eigen::Vector3d p_on_a = eig(pt.m_positionWorldOnA);
      // Order: robot link first, else object first.
      const bool swap =
          (link0 < 0 && link1 >= 0) || (link0 < 0 && link1 < 0 && object0 < 0 && object1 >= 0);
      if (swap) {
        std::swap(n0, n1);
        std::swap(link0, link1);
        std::swap(object0, object1);
        n = -n;
        std::swap(p_on_a, p_on_b);
      }
      c.a = n0;
      c.b = n1;
      c.link = link0;
      c.object = object0 >= 0 ? object0 : object1;
      c.object_b = object1;
      c.p_W = p_on_b;
      c.n_W = n;
      c.distance = pt.getDistance();
      c.normal_force = std::max(0.0, static_cast<double>(pt.m_appliedImpulse)) / dt;
      out.push_back(std::move(c));
    }
  }
  std::sort(out.begin(), out.end(), [](const Contact& x, const Contact& y) {
    return std::tie(x.a, x.b, x.p_W.x(), x.p_W.y(), x.p_W.z()) <
           std::tie(y.a, y.b, y.p_W.x(), y.p_W.y(), y.p_W.z());
  });
  return out;
}

}  // namespace dexpbd::simulation
