// The planning tests' common world: the bundled table scene with its robot (bimanual LWR4 +
// Allegro), the robot's collision model, a constraint evaluator with the Allegro hand map, the
// scene's collision world and the scene's start configuration.
#pragma once

#include <filesystem>
#include <map>
#include <memory>

#include "dexpbd/constraints/evaluation.hpp"
#include "dexpbd/core/collision.hpp"
#include "dexpbd/core/hand_map.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/core/scene.hpp"

namespace dexpbd::planning::test {

/// Fills f.scene, f.robot, f.collision, f.evaluator, f.X_WB, f.q_start and `world` (a fixture
/// with those members; the collision world's member name differs between tests).
template <typename Fixture>
void load_table_world(Fixture& f, core::CollisionWorld& world) {
  const std::filesystem::path datasets = DEXPBD_DATASETS_DIR;
  f.scene = core::load_scene(datasets / "scenes/table_three_objects.json");
  f.robot = core::load_robot(f.scene.resolve(f.scene.robot->model));
  f.collision = std::make_shared<const core::CollisionModel>(f.robot);
  constraints::ConstraintEvaluatorOptions options;
  options.collision = f.collision;
  f.evaluator = std::make_unique<constraints::ConstraintEvaluator>(
      f.robot, core::load_hand_map(datasets / "robots/bimanual_lwr4_allegro_hand_map.json"),
      std::map<std::string, std::shared_ptr<const core::ObjectModel>>{}, options);
  world = core::build_collision_world(f.scene, datasets / "objects");
  f.X_WB = f.scene.robot->X_WB;
  f.q_start = f.robot->neutral_configuration();
  for (const auto& [joint, value] : f.scene.robot->configuration) {
    f.q_start[f.robot->dof_index(joint)] = value;
  }
}

}  // namespace dexpbd::planning::test
