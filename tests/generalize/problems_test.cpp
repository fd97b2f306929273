// Test problems (generalize/problems.hpp): placements inside the task's ranges, determinism per
// seed, obstacles clear of the object and on the table, the file round trip, hand-written
// problems, errors naming the file and element.
#include "dexpbd/generalize/problems.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "dexpbd/core/error.hpp"

namespace dexpbd::generalize {
namespace {

namespace fs = std::filesystem;
const fs::path kDatasets = DEXPBD_DATASETS_DIR;

TEST(Problems, PlacementsInsideTheRangesAndDeterministic) {
  const fs::path scene_path = kDatasets / "scenes/spoon_lift_synth.json";
  const core::Scene base = core::load_scene(scene_path);
  ProblemGenerationOptions o;
  o.task = "spoon-lift";
  o.count = 200;
  o.seed = 4;
  const ProblemSet set = generate_problems(base, scene_path, fs::temp_directory_path(), o);
  ASSERT_EQ(set.problems.size(), 200u);
  const Eigen::Isometry3d X0 = base.find_object("spoon")->X_WO;
  double min_x = 9, max_x = -9, max_yaw = 0;
  for (const TestProblem& p : set.problems) {
    const Eigen::Isometry3d& X = p.X_WO.at("spoon");
    EXPECT_GE(X.translation().x(), 0.6);
    EXPECT_LE(X.translation().x(), 1.2);
    EXPECT_GE(X.translation().y(), -0.3);
    EXPECT_LE(X.translation().y(), 0.3);
    EXPECT_DOUBLE_EQ(X.translation().z(), X0.translation().z());  // stays on the table
    // Turned about the vertical only, by at most 0.4 rad.
    const Eigen::Matrix3d R = X.linear() * X0.linear().transpose();
    EXPECT_NEAR(R(2, 2), 1.0, 1e-12);
    const double yaw = std::atan2(R(1, 0), R(0, 0));
    EXPECT_LE(std::abs(yaw), 0.4 + 1e-12);
    min_x = std::min(min_x, X.translation().x());
    max_x = std::max(max_x, X.translation().x());
    max_yaw = std::max(max_yaw, std::abs(yaw));
  }
  EXPECT_LT(min_x, 0.65);  // the whole range is used
  EXPECT_GT(max_x, 1.15);
  EXPECT_GT(max_yaw, 0.35);
  // Problem i does not depend on the count; another seed gives other problems.
  o.count = 3;
  const ProblemSet few = generate_problems(base, scene_path, fs::temp_directory_path(), o);
  EXPECT_TRUE(few.problems[2].X_WO.at("spoon").isApprox(set.problems[2].X_WO.at("spoon")));
  o.seed = 5;
  const ProblemSet other = generate_problems(base, scene_path, fs::temp_directory_path(), o);
  EXPECT_FALSE(other.problems[0].X_WO.at("spoon").isApprox(set.problems[0].X_WO.at("spoon")));
}

TEST(Problems, BottleRangesTiltAndLift) {
  const PlacementRanges r = task_ranges("bottle-open");
  std::mt19937_64 rng(3);
  double max_tilt = 0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Isometry3d X = draw_placement(Eigen::Isometry3d::Identity(), r, rng);
    EXPECT_GE(X.translation().z(), 0.7);
    EXPECT_LE(X.translation().z(), 0.9);
    max_tilt = std::max(max_tilt, std::acos(std::clamp(X.linear()(2, 2), -1.0, 1.0)));
  }
  EXPECT_GT(max_tilt, 0.3);
  EXPECT_LT(max_tilt, 0.4 * std::sqrt(2.0) + 1e-9);
  EXPECT_THROW(task_ranges("juggling"), InputError);
}

TEST(Problems, CarriedObjectsMoveRigidlyWithThePlacedOne) {
  const fs::path scene_path = kDatasets / "scenes/bottle_open_synth.json";
  const core::Scene base = core::load_scene(scene_path);
  ProblemGenerationOptions o;
  o.task = "bottle-open";
  o.object = "bottle";
  o.carried = {"cap"};
  o.count = 20;
  const ProblemSet set = generate_problems(base, scene_path, fs::temp_directory_path(), o);
  const Eigen::Isometry3d X_BC =
      base.find_object("bottle")->X_WO.inverse() * base.find_object("cap")->X_WO;
  for (const TestProblem& p : set.problems) {
    const Eigen::Isometry3d X = p.X_WO.at("bottle").inverse() * p.X_WO.at("cap");
    EXPECT_TRUE(X.isApprox(X_BC, 1e-9)) << p.name;
    EXPECT_GE(p.X_WO.at("bottle").translation().z(), 0.7);
  }
  o.carried = {"lid"};
  EXPECT_THROW(generate_problems(base, scene_path, fs::temp_directory_path(), o), InputError);
}

TEST(Problems, ObstaclesOnTheTableAndClearOfTheObject) {
  const fs::path scene_path = kDatasets / "scenes/spoon_lift_synth.json";
  const core::Scene base = core::load_scene(scene_path);
  ProblemGenerationOptions o;
  o.task = "spoon-lift";
  o.count = 50;
  o.obstacles = true;
  o.max_obstacles = 3;
  const ProblemSet set = generate_problems(base, scene_path, fs::temp_directory_path(), o);
  int total = 0;
  const core::SceneTable& t = *base.table;
  for (const TestProblem& p : set.problems) {
    EXPECT_GE(p.obstacles.size(), 1u);
    EXPECT_LE(p.obstacles.size(), 3u);
    for (const core::SceneObstacle& ob : p.obstacles) {
      ++total;
      const Eigen::Vector3d c_T = t.X_WT.inverse() * ob.X_WO.translation();
      EXPECT_NEAR(c_T.z(), 0.5 * ob.size.z(), 1e-9);  // standing on the top
      EXPECT_LE(std::abs(c_T.x()), 0.5 * t.size.x());
      EXPECT_LE(std::abs(c_T.y()), 0.5 * t.size.y());
      const double d = (ob.X_WO.translation() - p.X_WO.at("spoon").translation()).head<2>().norm();
      EXPECT_GE(d, o.obstacle_clearance + 0.5 * ob.size.head<2>().norm() - 1e-12);
    }
    const core::Scene s = problem_scene(base, p);
    EXPECT_EQ(s.obstacles.size(), base.obstacles.size() + p.obstacles.size());
    EXPECT_TRUE(s.find_object("spoon")->X_WO.isApprox(p.X_WO.at("spoon")));
  }
  EXPECT_GT(total, 50);
}

TEST(Problems, FileRoundTripAndHandWrittenSets) {
  const fs::path dir = fs::temp_directory_path() / "dexpbd_problems_test";
  fs::create_directories(dir);
  const fs::path scene_path = kDatasets / "scenes/spoon_lift_synth.json";
  const core::Scene base = core::load_scene(scene_path);
  ProblemGenerationOptions o;
  o.task = "spoon-lift";
  o.count = 4;
  o.obstacles = true;
  const ProblemSet set = generate_problems(base, scene_path, dir, o);
  save_problems(set, dir / "train.json");
  const ProblemSet back = load_problems(dir / "train.json");
  EXPECT_EQ(back.task, "spoon-lift");
  EXPECT_TRUE(fs::equivalent(back.base_scene_path(), scene_path));
  ASSERT_EQ(back.problems.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(back.problems[i].name, set.problems[i].name);
    EXPECT_TRUE(
        back.problems[i].X_WO.at("spoon").isApprox(set.problems[i].X_WO.at("spoon"), 1e-12));
    EXPECT_EQ(back.problems[i].obstacles.size(), set.problems[i].obstacles.size());
  }
  // A hand-written set: one problem, no obstacles; an unknown object is named.
  const auto write = [&](const std::string& text) {
    std::ofstream(dir / "hand.json") << text;
    return dir / "hand.json";
  };
  const std::string head = R"({"format": "dexpbd.problems", "version": 1, "base_scene": ")" +
                           scene_path.string() + R"(", "problems": )";
  const ProblemSet hand = load_problems(
      write(head + R"([{"name": "near", "X_WO": {"spoon": {"position": [0.8, 0.1, 0.73],
             "quaternion_wxyz": [1, 0, 0, 0]}}}]})"));
  EXPECT_EQ(hand.problems.size(), 1u);
  const core::Scene s = problem_scene(base, hand.problems[0]);
  EXPECT_NEAR(s.find_object("spoon")->X_WO.translation().x(), 0.8, 1e-12);
  TestProblem bad;
  bad.name = "typo";
  bad.X_WO["spon"] = Eigen::Isometry3d::Identity();
  try {
    problem_scene(base, bad);
    ADD_FAILURE() << "no error for an unknown object";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("spon"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("typo"), std::string::npos) << e.what();
  }
  // Malformed files name the element.
  const auto error_of = [&](const std::string& text) {
    try {
      load_problems(write(text));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of(R"({"format": "x", "version": 1})").find("format"), std::string::npos);
  EXPECT_NE(error_of(head + "[]}").find("problems"), std::string::npos);
  EXPECT_NE(error_of(head + R"([{"name": "a"}, {"name": "a"}]})").find("problems[1].name"),
            std::string::npos);
  EXPECT_NE(error_of(head + R"([{"name": "a", "X_WO": {"spoon": {"position": [1, 2]}}}]})")
                .find("problems[0].X_WO.spoon"),
            std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dexpbd::generalize
