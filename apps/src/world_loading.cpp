#include "dexpbd/app/world_loading.hpp"

#include <fstream>
#include <regex>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/robot_loader.hpp"

namespace dexpbd::app {

namespace fs = std::filesystem;

bool is_scene_file(const fs::path& path) {
  if (path.extension() != ".json") return false;
  const core::Json j = core::read_json_file(path);
  return j.is_object() && j.contains("schema_version") &&
         (j.contains("objects") || j.contains("table") ||
          (j.contains("robot") && j["robot"].is_object()));
}

fs::path locate_objects_root(const fs::path& start) {
  fs::path dir = fs::absolute(start);
  if (!fs::is_directory(dir)) dir = dir.parent_path();
  for (; !dir.empty(); dir = dir.parent_path()) {
    if (fs::is_directory(dir / "datasets" / "objects")) return dir / "datasets" / "objects";
    if (dir.filename() == "datasets" && fs::is_directory(dir / "objects")) return dir / "objects";
    if (dir == dir.root_path()) break;
  }
  throw InputError(start.string(),
                   "no datasets/objects folder found above this file; pass --datasets DIR");
}

fs::path resolve_objects_root(const std::string& datasets_option, const fs::path& start) {
  if (!datasets_option.empty()) {
    const fs::path dir(datasets_option);
    if (!fs::is_directory(dir)) throw InputError("--datasets " + datasets_option, "not a folder");
    if (fs::is_directory(dir / "objects")) return dir / "objects";
    return dir;
  }
  std::vector<fs::path> starts;
  if (!start.empty()) starts.push_back(start);
  starts.push_back(fs::current_path());
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) starts.push_back(exe.parent_path());  // the datasets the executable was built with
  for (const fs::path& s : starts) {
    try {
      return locate_objects_root(s);
    } catch (const InputError&) {
    }
  }
  throw InputError("--datasets",
                   "no datasets/objects folder above the input, the working directory or the "
                   "dexpbd executable; pass --datasets DIR");
}

LoadedWorld load_world(const fs::path& path, const std::string& objects_root) {
  LoadedWorld world;
  if (!is_scene_file(path)) {
    world.robot = core::load_robot(path);
    world.start_configuration = world.robot->neutral_configuration();
    return world;
  }
  world.scene = core::load_scene(path);
  const core::Scene& scene = *world.scene;
  if (!scene.robot) throw InputError(path.string(), "the scene has no robot");
  world.robot = core::load_robot(scene.resolve(scene.robot->model));
  world.X_WB = scene.robot->X_WB;
  world.start_configuration = world.robot->neutral_configuration();
  for (const auto& [joint, value] : scene.robot->configuration) {
    const auto dof = world.robot->find_dof(joint);
    if (!dof) {
      throw InputError(path.string() + ": robot.configuration",
                       "'" + joint + "' is not an actuated joint of '" + world.robot->name() + "'");
    }
    world.start_configuration[*dof] = value;
  }
  world.objects = std::make_shared<core::ObjectLibrary>(
      objects_root.empty() ? locate_objects_root(path) : fs::path(objects_root));
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    try {
      (void)world.objects->get(scene.objects[i].object);
    } catch (const InputError& e) {
      throw InputError(path.string() + ": objects[" + std::to_string(i) + "].object", e.what());
    }
  }
  return world;
}

Eigen::Isometry3d LoadedWorld::frame_in_world(const core::Json& ref,
                                              const std::string& where) const {
  if (!scene) throw InputError(where, "object-relative targets need a scene, not a robot file");
  const std::string name = core::require_string(ref, "object", where);
  const core::SceneObject* object = scene->find_object(name);
  if (!object) throw InputError(where, "the scene has no object named '" + name + "'");
  const std::string label = ref.contains("frame") ? ref["frame"].get<std::string>() : "origin";
  if (label == "origin") return object->X_WO;
  return object->X_WO * objects->get(object->object)->frame(label).X_OF;
}

Eigen::VectorXd read_configuration(const core::KinematicModel& model, const fs::path& path,
                                   const Eigen::VectorXd& defaults) {
  const core::Json j = core::read_json_file(path);
  const std::string file = path.string();
  const core::Json& q = core::require_field(j, "q", file);
  Eigen::VectorXd result = defaults;
  if (q.is_array()) {
    if (static_cast<int>(q.size()) != model.num_dofs()) {
      throw InputError(file + ": q", "expected " + std::to_string(model.num_dofs()) +
                                         " values (one per dof of '" + model.name() + "'), got " +
                                         std::to_string(q.size()));
    }
    for (int i = 0; i < model.num_dofs(); ++i) {
      if (!q[i].is_number()) {
        throw InputError(file + ": q[" + std::to_string(i) + "]", "expected a number");
      }
      result[i] = q[i].get<double>();
    }
  } else if (q.is_object()) {
    for (const auto& [name, value] : q.items()) {
      const auto dof = model.find_dof(name);
      if (!dof) {
        throw InputError(file + ": q." + name, "not an actuated joint of '" + model.name() + "'");
      }
      if (!value.is_number()) throw InputError(file + ": q." + name, "expected a number");
      result[*dof] = value.get<double>();
    }
  } else {
    throw InputError(file + ": q", "expected an object {joint: value} or a list of numbers");
  }
  for (int i = 0; i < model.num_dofs(); ++i) {
    if (!std::isfinite(result[i])) {
      throw InputError(file + ": q." + model.dof_name(i), "value is not finite");
    }
  }
  return result;
}

core::Json configuration_to_json(const core::KinematicModel& model, const Eigen::VectorXd& q) {
  core::Json j = core::Json::object();
  for (int i = 0; i < model.num_dofs(); ++i) j[model.dof_name(i)] = q[i];
  return j;
}

std::optional<std::set<int>> select_constraints(const constraints::StrategyGraph& graph,
                                                const std::string& active_file,
                                                const std::string& select_regex) {
  std::optional<std::set<int>> out;
  if (!active_file.empty()) {
    const core::Json j = core::read_json_file(active_file);
    const core::Json& ids = core::require_field(j, "active", active_file);
    if (!ids.is_array()) throw InputError(active_file + ": active", "expected an array of ids");
    std::set<int> set;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (!ids[i].is_number_integer()) {
        throw InputError(active_file + ": active[" + std::to_string(i) + "]",
                         "expected an integer constraint id");
      }
      set.insert(ids[i].get<int>());
    }
    out = set;
  }
  if (!select_regex.empty()) {
    std::regex re;
    try {
      re = std::regex(select_regex, std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
      throw InputError("--select " + select_regex,
                       std::string("not a regular expression: ") + e.what());
    }
    std::set<int> set;
    for (const constraints::TaskConstraint* c : graph.all_constraints()) {
      if (std::regex_search(c->name(), re) && (!out || out->count(c->id))) set.insert(c->id);
    }
    if (set.empty()) {
      throw InputError(
          "--select " + select_regex,
          "matches no constraint of the graph (names look like "
          "'position(right/wrist, spoon/com)/box', 'contact(right.index_distal, spoon)')");
    }
    out = set;
  }
  return out;
}

}  // namespace dexpbd::app
