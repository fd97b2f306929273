// Test problems for the generalisation (seed 003, section 7): the task's objects placed at
// random poses in the task's ranges (the planning issue's, from the seed paper's section 9),
// optionally with random box obstacles on the table. A problem set is a base scene plus, per
// problem, the placements that override it and the obstacles added to it; hand-written sets use
// the same file format (docs/generalization.md#problem-files).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/scene.hpp"

namespace dexpbd::generalize {

/// Placement ranges of one task: positions absolute in the world (robot base) frame [m],
/// angles [rad] symmetric about the reference orientation (the demonstrations' placement).
struct PlacementRanges {
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0, z0 = 0, z1 = 0;
  double roll = 0, pitch = 0, yaw = 0;
  bool place_z = false;  ///< z drawn from [z0, z1]; otherwise the reference height is kept
};

/// "spoon-lift": x in [0.6, 1.2], y in [-0.3, 0.3] m, yaw in [-0.4, 0.4] rad; "bottle-open":
/// x in [0.75, 1.25], y in [-0.5, 0], z in [0.7, 0.9] m, roll and pitch in [-0.4, 0.4] rad.
/// InputError for another name.
PlacementRanges task_ranges(const std::string& task);

/// A pose drawn from the ranges: position as drawn, orientation = R_z(yaw) R_y(pitch) R_x(roll)
/// (world axes) applied to the reference orientation.
Eigen::Isometry3d draw_placement(const Eigen::Isometry3d& X_WO_reference,
                                 const PlacementRanges& ranges, std::mt19937_64& rng);

struct TestProblem {
  std::string name;
  std::map<std::string, Eigen::Isometry3d> X_WO;  ///< object instance -> placement
  std::vector<core::SceneObstacle> obstacles;     ///< added to the base scene's
};

struct ProblemSet {
  std::string task;
  /// The base scene as written in the file (relative paths resolve against base_directory).
  std::filesystem::path base_scene;
  std::filesystem::path base_directory;
  std::uint64_t seed = 0;  ///< of the generator (0 for hand-written sets)
  std::vector<TestProblem> problems;

  std::filesystem::path base_scene_path() const;
};

struct ProblemGenerationOptions {
  std::string task;    ///< ranges (task_ranges)
  std::string object;  ///< instance to place; empty = the base scene's first object
  /// Instances moved rigidly with the placed one (e.g. the cap on the bottle).
  std::vector<std::string> carried;
  int count = 10;
  std::uint64_t seed = 1;
  std::string name_prefix = "problem";
  /// Random box obstacles on the table top (1..max_obstacles per problem), at least
  /// obstacle_clearance [m] (horizontally) from every placed object and inside the table.
  bool obstacles = false;
  int max_obstacles = 2;
  double obstacle_clearance = 0.15;
};

/// Draws `count` problems from `base` (the scene at `base_scene`, written into the set relative
/// to `output_directory` when possible). Deterministic in the seed. InputError for a base scene
/// without the object or without a table (obstacles), count <= 0.
ProblemSet generate_problems(const core::Scene& base, const std::filesystem::path& base_scene,
                             const std::filesystem::path& output_directory,
                             const ProblemGenerationOptions& options);

/// The base scene with the problem's placements and obstacles. InputError naming the problem
/// for an object not in the base scene or a duplicate obstacle name.
core::Scene problem_scene(const core::Scene& base, const TestProblem& problem);

/// File format "dexpbd.problems" version 1 (docs/generalization.md#problem-files).
core::Json to_json(const ProblemSet& set);
ProblemSet problem_set_from_json(const core::Json& j, const std::string& file,
                                 const std::filesystem::path& base_directory);
void save_problems(const ProblemSet& set, const std::filesystem::path& path);
/// InputError naming the file and element (e.g. "train.json: problems[3].X_WO.spoon").
ProblemSet load_problems(const std::filesystem::path& path);

}  // namespace dexpbd::generalize
