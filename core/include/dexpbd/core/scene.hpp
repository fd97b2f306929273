// Scenes: a documented JSON world description (docs/formats.md#scene): robot model and base
// pose, a table, objects with poses, obstacles (boxes, meshes). Loaded and saved losslessly,
// with a schema_version field.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "dexpbd/core/json_io.hpp"

namespace dexpbd::core {

inline constexpr int kSceneSchemaVersion = 1;

struct SceneRobot {
  std::filesystem::path model;  ///< robot file (.json composition or .urdf), as written
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  std::vector<std::pair<std::string, double>> configuration;  ///< optional named joint values
};

struct SceneTable {
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();  ///< centre of the top surface
  Eigen::Vector3d size = Eigen::Vector3d(1.2, 1.6, 0.04);  ///< full extents [m]
};

struct SceneObject {
  std::string name;    ///< instance name, unique in the scene (e.g. "spoon")
  std::string object;  ///< object id in the object library (e.g. "031_spoon")
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
};

struct SceneObstacle {
  std::string name;
  enum class Kind { kBox, kMesh } kind = Kind::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  ///< box full extents [m]
  std::filesystem::path mesh;                      ///< mesh file, as written
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
};

struct Scene {
  int schema_version = kSceneSchemaVersion;
  std::string name;
  std::optional<SceneRobot> robot;
  std::optional<SceneTable> table;
  std::vector<SceneObject> objects;
  std::vector<SceneObstacle> obstacles;
  /// Folder the scene was loaded from; relative paths in it resolve against this.
  std::filesystem::path base_directory;

  std::filesystem::path resolve(const std::filesystem::path& p) const;
  const SceneObject* find_object(const std::string& name) const;
};

/// Throws InputError naming the file and the JSON element (e.g. "objects[2].X_WO") on
/// malformed input, an unsupported schema_version or duplicate names.
Scene load_scene(const std::filesystem::path& path);
/// Writes atomically. Relative paths are written as they are held.
void save_scene(const Scene& scene, const std::filesystem::path& path);

/// The scene's table and obstacle JSON forms, for other files that embed them (session files).
/// Errors name `file` and `element` (e.g. "session.json: obstacles[1].box").
SceneTable table_from_json(const Json& j, const std::string& file, const std::string& element);
SceneObstacle obstacle_from_json(const Json& j, const std::string& file,
                                 const std::string& element);
Json table_to_json(const SceneTable& table);
Json obstacle_to_json(const SceneObstacle& obstacle);

}  // namespace dexpbd::core
