#include "dexpbd/constraints/hand_workspace.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <random>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/hand_map.hpp"
#include "dexpbd/core/robot_loader.hpp"

namespace dexpbd::constraints {
namespace {

const std::filesystem::path kDatasets = DEXPBD_DATASETS_DIR;

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

TEST(HandWorkspace, DistanceTransformMatchesBruteForce) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const std::array<int, 3> size = {1 + static_cast<int>(rng() % 9),
                                     1 + static_cast<int>(rng() % 7),
                                     1 + static_cast<int>(rng() % 8)};
    const int n = size[0] * size[1] * size[2];
    std::vector<char> occupied(n, 0);
    const double density = uniform(rng, 0.0, 0.3);
    for (auto& o : occupied) o = uniform(rng, 0.0, 1.0) < density ? 1 : 0;
    const std::vector<double> d2 = squared_distance_transform(occupied, size);
    ASSERT_EQ(static_cast<int>(d2.size()), n);
    for (int z = 0; z < size[2]; ++z) {
      for (int y = 0; y < size[1]; ++y) {
        for (int x = 0; x < size[0]; ++x) {
          double best = std::numeric_limits<double>::infinity();
          for (int k = 0; k < size[2]; ++k) {
            for (int j = 0; j < size[1]; ++j) {
              for (int i = 0; i < size[0]; ++i) {
                if (!occupied[i + size[0] * (j + size[1] * k)]) continue;
                best = std::min(best,
                                double((x - i) * (x - i) + (y - j) * (y - j) + (z - k) * (z - k)));
              }
            }
          }
          ASSERT_EQ(d2[x + size[0] * (y + size[1] * z)], best)
              << "trial " << trial << " voxel " << x << "," << y << "," << z;
        }
      }
    }
  }
}

TEST(HandWorkspace, GridDistanceIsContinuousAndApproximatesTheTrueDistance) {
  // A solid ball of radius 3 cm sampled densely.
  std::mt19937_64 rng(3);
  std::vector<Eigen::Vector3d> ball;
  while (ball.size() < 40000) {
    const Eigen::Vector3d p(uniform(rng, -0.03, 0.03), uniform(rng, -0.03, 0.03),
                            uniform(rng, -0.03, 0.03));
    if (p.norm() <= 0.03) ball.push_back(p);
  }
  const WorkspaceGrid grid(ball, 0.002, 0.02, 1);
  EXPECT_GT(grid.occupied_voxels(), 0);
  EXPECT_TRUE(grid.contains(Eigen::Vector3d::Zero()));
  EXPECT_TRUE(grid.contains(Eigen::Vector3d(0.02, 0.01, 0.0)));
  // Outside the ball: distance to the dilated sample set ~ |p| - r - 1 voxel.
  const Eigen::Vector3d dir = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  for (double r : {0.04, 0.045, 0.05}) {
    EXPECT_NEAR(grid.distance(r * dir), r - 0.03 - 0.002, 0.003) << "r = " << r;
  }
  // Outside the grid: distance to the grid box + the boundary value, an upper bound.
  for (double r : {0.1, 0.2, 1.0}) {
    const double d = grid.distance(r * dir);
    EXPECT_GE(d, r - 0.03 - 0.002 - 0.003) << "r = " << r;
    EXPECT_LE(d, std::sqrt(3.0) * (r - 0.03) + 0.003) << "r = " << r;
  }
  // Continuity along a line through the ball, across the grid boundary.
  double previous = grid.distance(Eigen::Vector3d(-0.3, 0.001, 0.002));
  for (double x = -0.3; x <= 0.3; x += 1e-4) {
    const double d = grid.distance(Eigen::Vector3d(x, 0.001, 0.002));
    EXPECT_LE(std::abs(d - previous), 2e-4) << "x = " << x;
    previous = d;
  }
}

// Four asymmetric solid "fingertip workspaces" (boxes, rotated) around a palm.
std::vector<FingerPointSets> synthetic_fingers(std::mt19937_64& rng, int count) {
  const char* names[] = {"thumb", "index", "middle", "ring"};
  const Eigen::Vector3d centres[] = {
      {0.05, 0.06, -0.03}, {0.12, 0.04, 0.0}, {0.13, 0.0, 0.0}, {0.12, -0.04, 0.0}};
  const Eigen::Vector3d halves[] = {
      {0.03, 0.015, 0.02}, {0.035, 0.01, 0.025}, {0.04, 0.01, 0.03}, {0.03, 0.012, 0.028}};
  std::vector<FingerPointSets> out;
  for (int f = 0; f < 4; ++f) {
    FingerPointSets s;
    s.finger = names[f];
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(0.3 * (f + 1), Eigen::Vector3d(0.2, 1.0, 0.4).normalized())
            .toRotationMatrix();
    for (int i = 0; i < count; ++i) {
      const Eigen::Vector3d u(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
      s.robot.push_back(centres[f] + R * halves[f].cwiseProduct(u));
    }
    out.push_back(std::move(s));
  }
  return out;
}

TEST(HandWorkspace, RealignsAShiftedAndRotatedCopy) {
  std::mt19937_64 rng(11);
  std::vector<FingerPointSets> fingers = synthetic_fingers(rng, 30000);
  const Eigen::Vector3d t_true(0.01, -0.02, 0.005);
  const double theta_true = 0.2;
  Eigen::Isometry3d X_true = Eigen::Isometry3d::Identity();
  X_true.linear() = Eigen::AngleAxisd(theta_true, Eigen::Vector3d::UnitY()).toRotationMatrix();
  X_true.translation() = t_true;
  // Human points: other samples of the same shapes, expressed so that X_true maps them back.
  std::vector<FingerPointSets> copy = synthetic_fingers(rng, 2000);
  for (std::size_t f = 0; f < fingers.size(); ++f) {
    for (const auto& p : copy[f].robot) fingers[f].human.push_back(X_true.inverse() * p);
  }
  const WorkspaceComparison c = align_point_workspaces(fingers);
  ASSERT_EQ(c.fingers.size(), 4u);
  EXPECT_GT(c.before_objective, 0.003);
  for (const auto& f : c.fingers) {
    EXPECT_LT(f.mean_distance_m, 1e-3) << f.finger;
    EXPECT_LT(f.fraction_outside, 0.05) << f.finger;
  }
  EXPECT_LT((c.translation - t_true).norm(), 3e-3) << c.translation.transpose();
  EXPECT_NEAR(c.rotation_y_rad, theta_true, 0.03);
  EXPECT_LE(c.objective, c.before_objective);
  EXPECT_TRUE(c.X_RobotWrist_HumanWrist.isApprox(
      Eigen::Translation3d(c.translation) *
      Eigen::AngleAxisd(c.rotation_y_rad, Eigen::Vector3d::UnitY())));
  std::cout << "synthetic re-alignment: t = " << 1e3 * c.translation.transpose()
            << " mm, theta = " << c.rotation_y_rad << " rad, objective " << 1e3 * c.before_objective
            << " -> " << 1e3 * c.objective << " mm, " << c.evaluations << " evaluations\n";
}

void print(const WorkspaceComparison& c, const std::string& label) {
  std::cout << std::fixed << std::setprecision(2) << label << ": t = ["
            << 1e3 * c.translation.transpose() << "] mm, theta = " << c.rotation_y_rad
            << " rad, objective " << 1e3 * c.before_objective << " -> " << 1e3 * c.objective
            << " mm (" << c.evaluations << " evaluations)\n";
  for (std::size_t i = 0; i < c.fingers.size(); ++i) {
    const auto& f = c.fingers[i];
    const auto& b = c.fingers_before[i];
    std::cout << "  " << std::setw(6) << f.finger << ": " << 1e3 * b.mean_distance_m << " -> "
              << 1e3 * f.mean_distance_m << " mm (outside " << 100 * b.fraction_outside << "% -> "
              << 100 * f.fraction_outside << "%, max " << 1e3 * f.max_distance_m << " mm)\n";
  }
  std::cout.unsetf(std::ios::fixed);
}

class RealHands : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    robot_ = core::load_robot(kDatasets / "robots/bimanual_lwr4_allegro.json");
    map_ = core::load_hand_map(kDatasets / "robots/bimanual_lwr4_allegro_hand_map.json");
  }
  static std::shared_ptr<const core::KinematicModel> robot_;
  static core::HandMap map_;
};
std::shared_ptr<const core::KinematicModel> RealHands::robot_;
core::HandMap RealHands::map_;

TEST_F(RealHands, DefaultHumanHandVersusRightAllegro) {
  const core::HumanHandParameters human;  // right, adult mean
  const HumanJointRange range = model_joint_range(core::build_human_hand(human));
  const core::HandCorrespondence* hand = map_.find("right");
  ASSERT_NE(hand, nullptr);
  WorkspaceOptions options;
  options.samples_per_finger = 5000;
  options.robot_samples_per_finger = 80000;
  const WorkspaceComparison c = compare_hand_workspaces(human, range, *robot_, *hand, options);
  print(c, "default human hand (full joint limits) vs right Allegro");

  ASSERT_EQ(c.fingers.size(), 4u);
  const char* expected[] = {"thumb", "index", "middle", "ring"};
  for (int i = 0; i < 4; ++i) {
    const auto& f = c.fingers[i];
    EXPECT_EQ(f.finger, expected[i]);
    EXPECT_TRUE(std::isfinite(f.mean_distance_m));
    EXPECT_GE(f.mean_distance_m, 0.0);
    EXPECT_LT(f.mean_distance_m, 0.1);  // a hand-sized mismatch, not a broken frame
    EXPECT_EQ(f.human_points, options.samples_per_finger);
    EXPECT_GT(f.robot_points, options.robot_samples_per_finger);
  }
  EXPECT_EQ(c.unmapped_fingers, std::vector<std::string>{"little"});
  EXPECT_TRUE(std::isfinite(c.objective));
  EXPECT_LT(c.objective, c.before_objective);  // the identity is not the optimum here
  EXPECT_LT(c.translation.norm(), 0.05);
  EXPECT_LT(std::abs(c.rotation_y_rad), 1.0);
  EXPECT_GT(c.evaluations, 1);
  EXPECT_EQ(c.human_hand, "right");

  const core::Json j = to_json(c);
  EXPECT_EQ(j.at("fingers").size(), 4u);
  EXPECT_EQ(j.at("unmapped_fingers").at(0), "little");
}

TEST_F(RealHands, DeterministicForASeedAndSeedDependent) {
  const core::HumanHandParameters human;
  HumanJointRange range = model_joint_range(core::build_human_hand(human));
  range.upper = range.lower + 0.5 * (range.upper - range.lower);  // a smaller, demo-like box
  const core::HandCorrespondence* hand = map_.find("right");
  ASSERT_NE(hand, nullptr);
  WorkspaceOptions options;
  options.samples_per_finger = 1500;
  options.robot_samples_per_finger = 20000;
  options.voxel_size = 0.004;
  options.optimiser.max_evaluations = 600;
  const WorkspaceComparison a = compare_hand_workspaces(human, range, *robot_, *hand, options);
  const WorkspaceComparison b = compare_hand_workspaces(human, range, *robot_, *hand, options);
  EXPECT_EQ(a.objective, b.objective);
  EXPECT_EQ(a.translation, b.translation);
  EXPECT_EQ(a.rotation_y_rad, b.rotation_y_rad);
  EXPECT_EQ(a.evaluations, b.evaluations);
  options.seed = 2;
  const WorkspaceComparison c = compare_hand_workspaces(human, range, *robot_, *hand, options);
  EXPECT_NE(a.before_objective, c.before_objective);
  print(a, "default human hand (lower half of the joint box) vs right Allegro");
}

TEST_F(RealHands, RejectsInconsistentInput) {
  core::HumanHandParameters human;
  const HumanJointRange range = model_joint_range(core::build_human_hand(human));
  const core::HandCorrespondence* right = map_.find("right");
  ASSERT_NE(right, nullptr);
  WorkspaceOptions options;
  options.samples_per_finger = 10;
  options.robot_samples_per_finger = 10;
  human.side = core::HandSide::kLeft;
  EXPECT_THROW(compare_hand_workspaces(human, range, *robot_, *right, options), InputError);
  human.side = core::HandSide::kRight;
  HumanJointRange bad = range;
  bad.lower[3] = bad.upper[3] + 0.1;
  EXPECT_THROW(compare_hand_workspaces(human, bad, *robot_, *right, options), InputError);
  WorkspaceOptions no_thumb = options;
  no_thumb.weights.erase("thumb");
  EXPECT_THROW(compare_hand_workspaces(human, range, *robot_, *right, no_thumb), InputError);
  WorkspaceOptions bad_voxel = options;
  bad_voxel.voxel_size = 0.0;
  EXPECT_THROW(compare_hand_workspaces(human, range, *robot_, *right, bad_voxel), InputError);
}

TEST(HandWorkspace, DemonstratedJointRange) {
  capture::HandTrack track;
  track.name = "right";
  Eigen::VectorXd q1 = Eigen::VectorXd::Constant(20, 0.1), q2 = Eigen::VectorXd::Constant(20, -0.2),
                  q3 = Eigen::VectorXd::Constant(20, 5.0);
  q2[7] = 0.4;
  track.q = {q1, q2, q3};
  track.q_valid = {1, 1, 0};  // q3 is a fill value, not a measurement
  const HumanJointRange r = demonstrated_joint_range({&track}, "demo.json: hands[0]");
  EXPECT_DOUBLE_EQ(r.lower[0], -0.2);
  EXPECT_DOUBLE_EQ(r.upper[0], 0.1);
  EXPECT_DOUBLE_EQ(r.lower[7], 0.1);
  EXPECT_DOUBLE_EQ(r.upper[7], 0.4);
  capture::HandTrack empty;
  empty.name = "left";
  EXPECT_THROW(demonstrated_joint_range({&empty}, "demo.json: hands[1]"), InputError);
  track.q_valid = {0, 0, 0};
  EXPECT_THROW(demonstrated_joint_range({&track, &empty}, "demos"), InputError);
}

}  // namespace
}  // namespace dexpbd::constraints
