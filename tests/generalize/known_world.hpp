// A hand-written strategy graph with a known generalisation, in the bundled table scene (used by
// tests/generalize/generalize_planning_test.cpp and bench/generalize_bench.cpp): the right wrist
// is to reach a pose next to the mustard bottle (three consistent constraints: two position
// regions relative to the bottle, the orientation in the world) and also holds an incidental
// position constraint relative to the spoon (id kSpoonConstraint), as if learned from
// demonstrations where the spoon never moved. In the problems the bottle moves by up to 3 cm and
// the spoon 15-20 cm, so the spoon constraint is inconsistent with the others.
#pragma once

#include <filesystem>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

#include "../planning/graph_builders.hpp"
#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/core/se3.hpp"
#include "dexpbd/generalize/problems.hpp"
#include "dexpbd/planning/strategy_planner.hpp"

namespace dexpbd::generalize::known {

namespace fs = std::filesystem;
using dexpbd::constraints::BoxRegion;
using dexpbd::constraints::FrameRef;
using dexpbd::constraints::PoseConstraint;
using dexpbd::constraints::PoseQuantity;
using dexpbd::constraints::SphereRegion;
using dexpbd::constraints::StrategyGraph;
using dexpbd::constraints::TaskConstraint;

using dexpbd::testing::cube;
using dexpbd::testing::pose_tc;
inline const fs::path kDatasets = DEXPBD_DATASETS_DIR;
inline const fs::path kScene = kDatasets / "scenes/table_three_objects.json";
constexpr int kSpoonConstraint = 4;

inline FrameRef wrist() {
  return FrameRef{FrameRef::Kind::kHand, "right", "wrist", Eigen::Isometry3d::Identity(), false};
}
inline FrameRef object_frame(const std::string& object) {
  return FrameRef{FrameRef::Kind::kObject, object, "com", Eigen::Isometry3d::Identity(), false};
}

struct World {
  core::Scene scene;
  std::unique_ptr<core::ObjectLibrary> objects;
  StrategyGraph graph;
  ProblemSet train, held;
};

// Problems: bottle shifted by up to 3 cm, spoon 15-20 cm towards the robot (+-5 cm sideways).
inline ProblemSet make_problems(const core::Scene& scene, const std::string& prefix,
                                std::uint64_t seed, int count) {
  ProblemSet set;
  set.task = "generalize_planning_test";
  set.base_scene = kScene;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < count; ++i) {
    TestProblem p;
    p.name = prefix + std::to_string(i);
    Eigen::Isometry3d Xb = scene.find_object("mustard_bottle")->X_WO;
    Xb.translation() += Eigen::Vector3d(0.03 * u(rng), 0.03 * u(rng), 0.0);
    Eigen::Isometry3d Xs = scene.find_object("spoon")->X_WO;
    Xs.translation() += Eigen::Vector3d(-0.175 + 0.025 * u(rng), 0.05 * u(rng), 0.0);
    p.X_WO["mustard_bottle"] = Xb;
    p.X_WO["spoon"] = Xs;
    set.problems.push_back(p);
  }
  return set;
}

inline const World& world() {
  static const std::unique_ptr<World> w = [] {
    auto w = std::make_unique<World>();
    w->scene = core::load_scene(kScene);
    w->objects = std::make_unique<core::ObjectLibrary>(kDatasets / "objects");
    const core::HandMap map =
        core::load_hand_map(kDatasets / "robots/bimanual_lwr4_allegro_hand_map.json");
    const auto robot = core::load_robot(w->scene.resolve(w->scene.robot->model));
    StrategyGraph& g = w->graph;
    g.task = "generalize_planning_test";
    g.hands = {constraints::GraphHand{"left", {}}, constraints::GraphHand{"right", {}}};
    for (const core::SceneObject& o : w->scene.objects)
      g.objects.push_back(constraints::GraphObject{o.name, o.object, {o.X_WO}});
    g.table = w->scene.table;
    g.nodes.push_back(constraints::StrategyNode{"start", {0.0, 0.0}, {}});
    g.embodiment.kind = "robot";
    g.embodiment.robot = robot->name();
    g.embodiment.hand_map = map;

    // A collision-free wrist pose 10+ cm above the table near the bottle, found by moving the
    // right arm from the scene's start configuration.
    const planning::PlanningWorld pw(g, w->scene, *w->objects);
    core::CollisionData cd(pw.collision_model(), pw.collision_world());
    cd.kinematics.X_WRoot = w->scene.robot->X_WB;
    core::KinematicData k(*robot);
    k.X_WRoot = w->scene.robot->X_WB;
    const auto wrist_pose = [&](const Eigen::VectorXd& q) {
      core::forward_kinematics(*robot, k, q);
      return core::frame_pose(*robot, k, robot->frame_index("right_wrist"));
    };
    const double table_top = w->scene.table->X_WT.translation().z();
    std::mt19937_64 rng(21);
    std::uniform_real_distribution<double> u(-0.35, 0.35);
    Eigen::Isometry3d X_target = Eigen::Isometry3d::Identity();
    bool found = false;
    for (int tries = 0; tries < 4000 && !found; ++tries) {
      Eigen::VectorXd q = pw.q_start();
      for (const int d : robot->dof_groups().at("right_arm")) q[d] += u(rng);
      if (!robot->within_limits(q)) continue;
      const Eigen::Isometry3d X = wrist_pose(q);
      if (X.translation().z() < table_top + 0.12) continue;
      if (core::rotation_vector(X.linear()).norm() > 2.5) continue;
      if ((X.translation() - wrist_pose(pw.q_start()).translation()).norm() < 0.08) continue;
      if (core::in_collision(pw.collision_model(), pw.collision_world(), cd, q)) continue;
      X_target = X;
      found = true;
    }
    if (!found) throw std::runtime_error("no collision-free target configuration");
    const auto frame_of = [&](const std::string& name) {
      const core::SceneObject& o = *w->scene.find_object(name);
      return o.X_WO * w->objects->get(o.object)->frame("com").X_OF;
    };
    const Eigen::Vector3d p_B = frame_of("mustard_bottle").inverse() * X_target.translation();
    const Eigen::Vector3d p_S = frame_of("spoon").inverse() * X_target.translation();
    constraints::StrategyArc arc;
    arc.from = 0;
    arc.to = 1;
    arc.duration = {0.0, 100.0};
    const double z0 = table_top + 0.05;
    arc.constraints.push_back(
        pose_tc(10, PoseQuantity::kPosition, wrist(), FrameRef{},
                BoxRegion(Eigen::Vector3d(0, 0, 0.5 * (z0 + 3.0)), Eigen::Matrix3d::Identity(),
                          Eigen::Vector3d(3.0, 3.0, 0.5 * (3.0 - z0)))));
    g.arcs.push_back(arc);
    g.nodes.push_back(
        constraints::StrategyNode{"subgoal_1",
                                  {0.0, 100.0},
                                  {pose_tc(1, PoseQuantity::kPosition, wrist(),
                                           object_frame("mustard_bottle"), cube(p_B, 0.03)),
                                   pose_tc(2, PoseQuantity::kPosition, wrist(),
                                           object_frame("mustard_bottle"), SphereRegion(p_B, 0.04)),
                                   pose_tc(3, PoseQuantity::kOrientation, wrist(), FrameRef{},
                                           cube(core::rotation_vector(X_target.linear()), 0.15)),
                                   pose_tc(kSpoonConstraint, PoseQuantity::kPosition, wrist(),
                                           object_frame("spoon"), cube(p_S, 0.03))}});
    constraints::validate(g, "generalize test graph");
    w->train = make_problems(w->scene, "train_", 1, 3);
    w->held = make_problems(w->scene, "held_", 2, 3);
    return w;
  }();
  return *w;
}

}  // namespace dexpbd::generalize::known
