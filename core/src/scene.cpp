// Scene files (docs/formats.md#scene).
#include "dexpbd/core/scene.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/json_io.hpp"

namespace dexpbd::core {

namespace fs = std::filesystem;

fs::path Scene::resolve(const fs::path& p) const {
  if (p.empty() || p.is_absolute() || base_directory.empty()) return p;
  return (base_directory / p).lexically_normal();
}

const SceneObject* Scene::find_object(const std::string& name) const {
  for (const SceneObject& o : objects) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

namespace {

// Builds "file: element" locations and checks the fields of one JSON object.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  std::string at(const std::string& element) const {
    return element.empty() ? file_ : file_ + ": " + element;
  }

  void expect_object(const Json& j, const std::string& element, const std::string& shape) const {
    if (!j.is_object()) {
      throw InputError(at(element),
                       std::string("expected an object ") + shape + ", got " + j.type_name());
    }
  }

  // Every key must be known; the message lists the known ones.
  void known_keys(const Json& j, const std::string& element,
                  const std::vector<std::string>& known) const {
    for (const auto& [key, value] : j.items()) {
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(at(element), "unknown key '" + key + "' (expected: " + list + ")");
    }
  }

  const Json& field(const Json& j, const std::string& element, const std::string& key) const {
    const auto it = j.find(key);
    if (it == j.end()) throw InputError(at(element), "missing field '" + key + "'");
    return *it;
  }

  std::string string(const Json& j, const std::string& element, const std::string& key) const {
    const Json& v = field(j, element, key);
    if (!v.is_string()) {
      throw InputError(at(join(element, key)),
                       std::string("expected a string, got ") + v.type_name());
    }
    std::string s = v.get<std::string>();
    if (s.empty()) throw InputError(at(join(element, key)), "must not be empty");
    return s;
  }

  Eigen::Isometry3d pose(const Json& j, const std::string& element, const std::string& key) const {
    return pose_from_json(field(j, element, key), at(join(element, key)));
  }

  Eigen::Vector3d positive3(const Json& j, const std::string& element, const std::string& key,
                            const std::string& what) const {
    const std::string e = join(element, key);
    const Eigen::Vector3d v = vector3_from_json(field(j, element, key), at(e));
    if (!(v.array() > 0.0).all()) {
      throw InputError(at(e), "expected 3 positive numbers (" + what + ")");
    }
    return v;
  }

  static std::string join(const std::string& element, const std::string& key) {
    return element.empty() ? key : element + "." + key;
  }

 private:
  std::string file_;
};

std::string indexed(const std::string& array, std::size_t i) {
  return array + "[" + std::to_string(i) + "]";
}

SceneRobot read_robot(const Reader& r, const Json& j) {
  r.expect_object(j, "robot", "{model, X_WB, configuration}");
  r.known_keys(j, "robot", {"model", "X_WB", "configuration"});
  SceneRobot robot;
  robot.model = r.string(j, "robot", "model");
  robot.X_WB = r.pose(j, "robot", "X_WB");
  if (const auto it = j.find("configuration"); it != j.end()) {
    r.expect_object(*it, "robot.configuration", "{joint name: value}");
    for (const auto& [joint, value] : it->items()) {
      const std::string e = "robot.configuration." + joint;
      if (!value.is_number() || !std::isfinite(value.get<double>())) {
        throw InputError(r.at(e),
                         std::string("expected a finite number (rad or m), got ") + value.dump());
      }
      robot.configuration.emplace_back(joint, value.get<double>());
    }
  }
  return robot;
}

SceneTable read_table(const Reader& r, const Json& j, const std::string& e = "table") {
  r.expect_object(j, e, "{X_WT, size}");
  r.known_keys(j, e, {"X_WT", "size"});
  SceneTable table;
  table.X_WT = r.pose(j, e, "X_WT");
  table.size = r.positive3(j, e, "size", "full extents in metres");
  return table;
}

SceneObject read_object(const Reader& r, const Json& j, const std::string& e) {
  r.expect_object(j, e, "{name, object, X_WO}");
  r.known_keys(j, e, {"name", "object", "X_WO"});
  SceneObject o;
  o.name = r.string(j, e, "name");
  o.object = r.string(j, e, "object");
  o.X_WO = r.pose(j, e, "X_WO");
  return o;
}

SceneObstacle read_obstacle(const Reader& r, const Json& j, const std::string& e) {
  r.expect_object(j, e, "{name, box | mesh (+ scale), X_WO}");
  r.known_keys(j, e, {"name", "box", "mesh", "scale", "X_WO"});
  SceneObstacle o;
  o.name = r.string(j, e, "name");
  const bool box = j.contains("box");
  const bool mesh = j.contains("mesh");
  if (box == mesh) {
    throw InputError(r.at(e), box ? "give either 'box' or 'mesh', not both"
                                  : "missing field 'box' ([sx, sy, sz] in metres) or 'mesh' "
                                    "(file name)");
  }
  if (box) {
    o.kind = SceneObstacle::Kind::kBox;
    o.size = r.positive3(j, e, "box", "full extents in metres");
    if (j.contains("scale")) throw InputError(r.at(e + ".scale"), "only a mesh takes a scale");
  } else {
    o.kind = SceneObstacle::Kind::kMesh;
    o.mesh = r.string(j, e, "mesh");
    if (j.contains("scale")) o.mesh_scale = r.positive3(j, e, "scale", "per-axis factors");
  }
  o.X_WO = r.pose(j, e, "X_WO");
  return o;
}

}  // namespace

SceneTable table_from_json(const Json& j, const std::string& file, const std::string& element) {
  return read_table(Reader(file), j, element);
}

SceneObstacle obstacle_from_json(const Json& j, const std::string& file,
                                 const std::string& element) {
  return read_obstacle(Reader(file), j, element);
}

Json table_to_json(const SceneTable& table) {
  const Eigen::Vector3d& s = table.size;
  return {{"X_WT", pose_to_json(table.X_WT)}, {"size", {s.x(), s.y(), s.z()}}};
}

Json obstacle_to_json(const SceneObstacle& o) {
  Json entry = {{"name", o.name}, {"X_WO", pose_to_json(o.X_WO)}};
  if (o.kind == SceneObstacle::Kind::kBox) {
    entry["box"] = {o.size.x(), o.size.y(), o.size.z()};
  } else {
    entry["mesh"] = o.mesh.generic_string();
    entry["scale"] = {o.mesh_scale.x(), o.mesh_scale.y(), o.mesh_scale.z()};
  }
  return entry;
}

Scene load_scene(const fs::path& path) {
  const Reader r(path.string());
  const Json j = read_json_file(path);
  r.expect_object(j, "", "(a scene)");
  r.known_keys(j, "", {"schema_version", "name", "robot", "table", "objects", "obstacles"});

  Scene scene;
  const Json& version = r.field(j, "", "schema_version");
  if (!version.is_number_integer() || version.get<long long>() != kSceneSchemaVersion) {
    throw InputError(r.at("schema_version"), "unsupported schema_version " + version.dump() +
                                                 " (this build reads version " +
                                                 std::to_string(kSceneSchemaVersion) + ")");
  }
  scene.schema_version = kSceneSchemaVersion;
  scene.name = r.string(j, "", "name");
  if (const auto it = j.find("robot"); it != j.end()) scene.robot = read_robot(r, *it);
  if (const auto it = j.find("table"); it != j.end()) scene.table = read_table(r, *it);

  std::set<std::string> names;
  const auto unique = [&](const std::string& name, const std::string& element) {
    if (!names.insert(name).second) {
      throw InputError(r.at(element + ".name"),
                       "duplicate name '" + name + "' (object and obstacle names must be unique)");
    }
  };
  for (const char* array : {"objects", "obstacles"}) {
    const auto it = j.find(array);
    if (it == j.end()) continue;
    if (!it->is_array()) {
      throw InputError(r.at(array), std::string("expected an array, got ") + it->type_name());
    }
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string e = indexed(array, i);
      if (std::string(array) == "objects") {
        scene.objects.push_back(read_object(r, (*it)[i], e));
        unique(scene.objects.back().name, e);
      } else {
        scene.obstacles.push_back(read_obstacle(r, (*it)[i], e));
        unique(scene.obstacles.back().name, e);
      }
    }
  }
  scene.base_directory = path.parent_path();
  return scene;
}

void save_scene(const Scene& scene, const fs::path& path) {
  Json j = Json::object();
  j["schema_version"] = kSceneSchemaVersion;
  j["name"] = scene.name;
  if (scene.robot) {
    Json configuration = Json::object();
    for (const auto& [joint, value] : scene.robot->configuration) {
      // A JSON object cannot hold a key twice: refuse rather than drop a value.
      if (configuration.contains(joint)) {
        throw InputError(path.string() + ": robot.configuration",
                         "joint '" + joint + "' is given twice");
      }
      configuration[joint] = value;
    }
    j["robot"] = {{"model", scene.robot->model.generic_string()},
                  {"X_WB", pose_to_json(scene.robot->X_WB)},
                  {"configuration", configuration}};
  }
  if (scene.table) j["table"] = table_to_json(*scene.table);
  Json objects = Json::array();
  for (const SceneObject& o : scene.objects) {
    objects.push_back({{"name", o.name}, {"object", o.object}, {"X_WO", pose_to_json(o.X_WO)}});
  }
  j["objects"] = objects;
  Json obstacles = Json::array();
  for (const SceneObstacle& o : scene.obstacles) obstacles.push_back(obstacle_to_json(o));
  j["obstacles"] = obstacles;
  write_json_file_atomic(j, path);
}

}  // namespace dexpbd::core
