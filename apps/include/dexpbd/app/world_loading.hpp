// Shared by the subcommands: load a robot or a scene (robot + objects), resolve labelled
// object frames, read and write configuration files (q.json, docs/formats.md#configuration).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/json_io.hpp"
#include "dexpbd/core/model.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/scene.hpp"

namespace dexpbd::app {

struct LoadedWorld {
  std::shared_ptr<const core::KinematicModel> robot;
  std::optional<core::Scene> scene;
  std::shared_ptr<core::ObjectLibrary> objects;            ///< set when a scene was loaded
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();  ///< robot base in world
  Eigen::VectorXd start_configuration;  ///< the scene's configuration, else neutral

  /// World pose of {"object": instance name, "frame": label} (label "origin" = X_WO).
  Eigen::Isometry3d frame_in_world(const core::Json& ref, const std::string& where) const;
};

/// A file is a scene when it is JSON with a "schema_version" and any of "robot", "objects",
/// "table"; otherwise a robot (.urdf or composition .json).
bool is_scene_file(const std::filesystem::path& path);

/// Loads a robot file or a scene (and its robot). `objects_root` overrides the object library
/// folder; by default the nearest `datasets/objects` folder above the scene file is used.
LoadedWorld load_world(const std::filesystem::path& path, const std::string& objects_root = {});

/// The nearest `datasets/objects` folder at or above `start`; InputError when there is none.
std::filesystem::path locate_objects_root(const std::filesystem::path& start);

/// The object library for a command's `--datasets` option: the option may name a datasets
/// folder or its objects folder; when empty, the nearest datasets/objects above `start`, else
/// above the working directory, else above the dexpbd executable. InputError when none exists.
std::filesystem::path resolve_objects_root(const std::string& datasets_option,
                                           const std::filesystem::path& start = {});

/// Reads q.json: {"q": {"joint": value, ...}} (missing joints keep `defaults`) or
/// {"q": [v0, v1, ...]} with exactly num_dofs values in dof order.
Eigen::VectorXd read_configuration(const core::KinematicModel& model,
                                   const std::filesystem::path& path,
                                   const Eigen::VectorXd& defaults);
core::Json configuration_to_json(const core::KinematicModel& model, const Eigen::VectorXd& q);
/// The constraint ids `dexpbd plan` / `bench plan` use: those of an --active file
/// ({"active": [ids]}) and/or those whose TaskConstraint::name() matches the --select regex
/// (ECMAScript, std::regex_search); both given: the intersection; neither: nullopt (all).
/// InputError naming the file/element or the bad regex; a selection matching nothing is an error.
std::optional<std::set<int>> select_constraints(const constraints::StrategyGraph& graph,
                                                const std::string& active_file,
                                                const std::string& select_regex);

}  // namespace dexpbd::app
