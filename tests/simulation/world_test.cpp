// The Bullet world: construction matches the kinematics, a dropped cube comes to rest on the
// table, a box held between closed Allegro fingers does not slip under gravity, mimic joints
// follow their source, bad input is reported.
#include "dexpbd/simulation/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../test_util.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/core/se3.hpp"
#include "sim_objects.hpp"

namespace dexpbd::simulation {
namespace {

const std::filesystem::path kDatasets = DEXPBD_DATASETS_DIR;

using testing::cube_object;

double rotation_error(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

TEST(World, ConstructionMatchesForwardKinematics) {
  const auto robot = core::load_robot(kDatasets / "robots" / "bimanual_lwr4_allegro.json");
  ASSERT_EQ(robot->num_dofs(), 46);
  std::mt19937_64 rng(7);
  Eigen::Isometry3d X_WRoot = Eigen::Isometry3d::Identity();
  X_WRoot.translation() = Eigen::Vector3d(0.1, -0.2, 0.05);
  X_WRoot.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int trial = 0; trial < 5; ++trial) {
    WorldDescription d;
    d.robot = robot;
    d.X_WRoot = X_WRoot;
    d.q = trial == 0 ? robot->neutral_configuration() : robot->random_configuration(rng);
    World world(d);
    core::KinematicData kd(*robot);
    kd.X_WRoot = X_WRoot;
    core::forward_kinematics(*robot, kd, d.q);
    const std::vector<Eigen::Isometry3d> X_WL = world.link_poses();
    ASSERT_EQ(static_cast<int>(X_WL.size()), robot->num_links());
    double worst_p = 0.0, worst_r = 0.0;
    for (int l = 0; l < robot->num_links(); ++l) {
      worst_p = std::max(worst_p, (X_WL[l].translation() - kd.X_WL[l].translation()).norm());
      worst_r = std::max(worst_r, rotation_error(X_WL[l].linear(), kd.X_WL[l].linear()));
    }
    if (trial == 1) std::printf("FK: worst link error %.2e m, %.2e rad\n", worst_p, worst_r);
    EXPECT_LT(worst_p, 1e-6) << "trial " << trial;
    EXPECT_LT(worst_r, 1e-6) << "trial " << trial;
    EXPECT_LT((world.q() - d.q).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// Revolute, prismatic, continuous and mimic joints (tests/data/urdf/gripper_mimic.urdf): the
// world matches FK at the start, tracks new targets, and the mimic finger follows its source.
TEST(World, JointTypesAndMimicJoints) {
  const auto robot =
      core::load_robot(std::filesystem::path(DEXPBD_TEST_DATA_DIR) / "urdf" / "gripper_mimic.urdf");
  WorldDescription d;
  d.robot = robot;
  d.q = robot->neutral_configuration();
  World world(d);
  core::KinematicData kd(*robot);
  const auto worst_error = [&](const Eigen::VectorXd& q) {
    core::forward_kinematics(*robot, kd, q);
    const std::vector<Eigen::Isometry3d> X_WL = world.link_poses();
    double worst = 0.0;
    for (int l = 0; l < robot->num_links(); ++l) {
      worst = std::max(worst, (X_WL[l].translation() - kd.X_WL[l].translation()).norm());
    }
    return worst;
  };
  EXPECT_LT(worst_error(d.q), 1e-9);
  Eigen::VectorXd q1 = d.q;
  q1[robot->dof_index("shoulder")] += 0.3;
  q1[robot->dof_index("extend")] = 0.15;
  q1[robot->dof_index("wrist_roll")] = 2.0;
  q1[robot->dof_index("finger_left_joint")] = 0.03;
  // Ramp over 1.5 s (within the velocity limits), then hold 0.5 s.
  for (int k = 0; k < 2000; ++k) {
    const double s = std::min(1.0, k / 1500.0);
    world.set_targets(d.q + s * (q1 - d.q), k < 1500 ? Eigen::VectorXd((q1 - d.q) / 1.5)
                                                     : Eigen::VectorXd::Zero(q1.size()));
    world.step();
  }
  EXPECT_LT((world.q() - q1).cwiseAbs().maxCoeff(), 1e-3);
  // The mimic finger (not a dof) sits where FK of the reached dofs puts it.
  EXPECT_LT(worst_error(world.q()), 1e-4);
}

TEST(World, RobotHoldsItsConfigurationUnderGravity) {
  const auto robot = core::load_robot(kDatasets / "robots" / "bimanual_lwr4_allegro.json");
  WorldDescription d;
  d.robot = robot;
  d.q = robot->neutral_configuration();
  d.q[robot->dof_index("right_arm_kuka_arm_1_joint")] = 1.0;
  d.q[robot->dof_index("left_arm_kuka_arm_1_joint")] = 1.0;
  World world(d);
  for (int k = 0; k < 500; ++k) world.step();
  EXPECT_LT((world.q() - d.q).cwiseAbs().maxCoeff(), 2e-3);
  EXPECT_NEAR(world.time(), 0.5, 1e-9);
}

TEST(World, DroppedCubeComesToRestOnTheTable) {
  WorldDescription d;
  core::SceneTable table;
  table.X_WT.translation() = Eigen::Vector3d(0.9, 0.0, 0.73);
  table.size = Eigen::Vector3d(0.8, 1.4, 0.04);
  d.table = table;
  const double s = 0.05;
  WorldObject cube{"cube", cube_object(s, 0.2), Eigen::Isometry3d::Identity(), true};
  cube.X_WO.translation() = Eigen::Vector3d(0.9, 0.1, 0.73 + 0.1);
  cube.X_WO.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  d.objects.push_back(cube);
  World world(d);
  for (int k = 0; k < 1500; ++k) world.step();
  const Eigen::Isometry3d X = world.object_pose(0);
  EXPECT_NEAR(X.translation().z(), 0.73 + 0.5 * s, 2e-3);  // resting on the top
  EXPECT_NEAR(X.translation().x(), 0.9, 2e-3);
  EXPECT_NEAR(X.translation().y(), 0.1, 2e-3);
  EXPECT_LT(world.object_velocity(0).norm(), 1e-3);
  EXPECT_LT(rotation_error(X.linear(), cube.X_WO.linear()), 1e-2);  // flat drop: no tumbling
  // It rests on the table: contact points between cube and table carry its weight.
  double force = 0.0;
  for (const Contact& c : world.contacts()) {
    EXPECT_EQ(c.a, "cube");
    EXPECT_EQ(c.b, "table");
    EXPECT_GT(c.n_W.z(), 0.99);
    force += c.normal_force;
  }
  EXPECT_NEAR(force, 0.2 * 9.81, 0.1);
}

// A box wrapped by the Allegro's index and middle fingers (hand fixed, palm vertical, gravity
// along the box's free direction between the fingers' sides): the squeeze of the distal pads
// against the proximal phalanges holds it by friction when gravity is switched on.
TEST(World, GraspedBoxDoesNotSlipUnderGravity) {
  const auto hand =
      core::load_robot(kDatasets / "robots" / "allegro_hand" / "allegro_hand_right.urdf");
  const int n = hand->num_dofs();
  // Fingers straight along the hand's z, flexing towards +x; the box lies in front of the index
  // and middle proximal phalanges, under their middle phalanges once closed.
  const Eigen::VectorXd q_open = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd q_closed = q_open;
  for (const int f : {0, 4}) {
    q_closed[f + 2] = 1.7;  // middle joints
    q_closed[f + 3] = 1.6;  // distal joints
  }
  const Eigen::Vector3d size(0.02, 0.06, 0.04);
  WorldObject box{"box", nullptr, Eigen::Isometry3d::Identity(), true};
  {
    auto m = std::make_shared<core::ObjectModel>(*cube_object(1.0, 1.0));
    auto scaled = std::make_shared<core::TriangleMesh>(*m->mesh);
    for (Eigen::Vector3d& v : scaled->vertices) v = v.cwiseProduct(size);
    m->mesh = scaled;
    m->convex_pieces = {scaled};
    m->mass = 0.05;
    m->inertia_Com = (m->mass / 12.0) * Eigen::Vector3d(size.y() * size.y() + size.z() * size.z(),
                                                        size.x() * size.x() + size.z() * size.z(),
                                                        size.x() * size.x() + size.y() * size.y())
                                            .asDiagonal();
    box.model = m;
  }
  // Hand frame H: the hand's y axis points up, so gravity pulls the box along -y_H.
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
  X_WH.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  Eigen::Isometry3d X_HO = Eigen::Isometry3d::Identity();
  X_HO.translation() = Eigen::Vector3d(0.0125 + 0.5 * size.x(), 0.022, 0.035);
  box.X_WO = X_WH * X_HO;
  WorldDescription d;
  d.robot = hand;
  d.X_WRoot = X_WH;
  d.q = q_open;
  d.objects.push_back(box);
  WorldOptions o;
  o.gravity.setZero();
  World world(d, o);
  // Close over 0.8 s (within the 3.14 rad/s velocity limit) to targets beyond the contact: the
  // motors squeeze (URDF effort bound).
  for (int k = 0; k < 1000; ++k) {
    const double s = std::min(1.0, k / 800.0);
    world.set_targets(
        q_open + s * (q_closed - q_open),
        k < 800 ? Eigen::VectorXd((q_closed - q_open) / 0.8) : Eigen::VectorXd::Zero(n));
    world.step();
  }
  const Eigen::Isometry3d X_grasped = world.object_pose(0);
  EXPECT_LT((X_grasped.translation() - box.X_WO.translation()).norm(), 0.02);
  world.set_gravity(Eigen::Vector3d(0, 0, -9.81));
  for (int k = 0; k < 1000; ++k) world.step();
  const Eigen::Isometry3d X_after = world.object_pose(0);
  const double slip = (X_after.translation() - X_grasped.translation()).norm();
  EXPECT_LT(slip, 3e-3);
  EXPECT_LT(world.object_velocity(0).norm(), 1e-2);
  double distal_force = 0.0;
  int fingers_touching = 0;
  for (const std::string tip : {"link_3.0", "link_7.0"}) {
    double f = 0.0;
    for (const Contact& c : world.contacts()) {
      if (c.b == "box" && c.a.rfind(tip, 0) == 0) f += c.normal_force;
    }
    distal_force += f;
    fingers_touching += f > 0.1;
  }
  EXPECT_EQ(fingers_touching, 2);
  std::printf("grasp: box slipped %.3f mm in 1 s of gravity; distal normal force %.1f N\n",
              1e3 * slip, distal_force);
}

TEST(World, BadInput) {
  WorldDescription d;
  d.robot = core::load_robot(kDatasets / "robots" / "bimanual_lwr4_allegro.json");
  d.q = Eigen::VectorXd::Zero(3);
  EXPECT_NE(test::error_of([&] { World w(d); }).find("robot bimanual_lwr4_allegro"),
            std::string::npos);
  WorldDescription e;
  auto bad = std::make_shared<core::ObjectModel>(*cube_object(0.05, 0.1));
  bad->convex_pieces.clear();
  e.objects.push_back({"box", bad, Eigen::Isometry3d::Identity(), true});
  EXPECT_NE(test::error_of([&] { World w(e); }).find("object box"), std::string::npos);
  WorldOptions o;
  o.time_step = 0.0;
  EXPECT_NE(test::error_of([&] { World w(WorldDescription{}, o); }).find("simulation options"),
            std::string::npos);
}

}  // namespace
}  // namespace dexpbd::simulation
