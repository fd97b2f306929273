#include "dexpbd/generalize/problems.hpp"

#include <cmath>
#include <set>

#include "dexpbd/core/error.hpp"

namespace dexpbd::generalize {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "dexpbd.problems";
constexpr int kVersion = 1;

double uniform(std::mt19937_64& rng, double a, double b) {
  return std::uniform_real_distribution<double>(a, b)(rng);
}

}  // namespace

PlacementRanges task_ranges(const std::string& task) {
  PlacementRanges r;
  if (task == "spoon-lift") {
    r.x0 = 0.6, r.x1 = 1.2, r.y0 = -0.3, r.y1 = 0.3, r.yaw = 0.4;
    return r;
  }
  if (task == "bottle-open") {
    r.x0 = 0.75, r.x1 = 1.25, r.y0 = -0.5, r.y1 = 0.0, r.z0 = 0.7, r.z1 = 0.9;
    r.roll = 0.4, r.pitch = 0.4, r.place_z = true;
    return r;
  }
  throw InputError("task '" + task + "'",
                   "no placement ranges; expected spoon-lift or bottle-open");
}

Eigen::Isometry3d draw_placement(const Eigen::Isometry3d& X_WO_reference, const PlacementRanges& r,
                                 std::mt19937_64& rng) {
  Eigen::Isometry3d X = X_WO_reference;
  X.translation().x() = uniform(rng, r.x0, r.x1);
  X.translation().y() = uniform(rng, r.y0, r.y1);
  if (r.place_z) X.translation().z() = uniform(rng, r.z0, r.z1);
  const double roll = r.roll > 0 ? uniform(rng, -r.roll, r.roll) : 0.0;
  const double pitch = r.pitch > 0 ? uniform(rng, -r.pitch, r.pitch) : 0.0;
  const double yaw = r.yaw > 0 ? uniform(rng, -r.yaw, r.yaw) : 0.0;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  X.linear() = R * X_WO_reference.linear();
  return X;
}

fs::path ProblemSet::base_scene_path() const {
  return base_scene.is_absolute() ? base_scene : base_directory / base_scene;
}

ProblemSet generate_problems(const core::Scene& base, const fs::path& base_scene,
                             const fs::path& output_directory,
                             const ProblemGenerationOptions& options) {
  const std::string where = "problems for " + base_scene.string();
  if (options.count <= 0) throw InputError(where, "count must be > 0");
  if (options.max_obstacles < 1) throw InputError(where, "max_obstacles must be >= 1");
  const PlacementRanges ranges = task_ranges(options.task);
  if (base.objects.empty()) throw InputError(base_scene.string(), "the scene has no object");
  const std::string object = options.object.empty() ? base.objects.front().name : options.object;
  const core::SceneObject* placed = base.find_object(object);
  if (placed == nullptr)
    throw InputError(base_scene.string(), "no object instance '" + object + "' to place");
  for (const std::string& c : options.carried) {
    if (base.find_object(c) == nullptr || c == object)
      throw InputError(base_scene.string(),
                       "carried object '" + c + "' is not another object instance of the scene");
  }
  if (options.obstacles && !base.table)
    throw InputError(base_scene.string(), "obstacles need a table in the scene");

  ProblemSet set;
  set.task = options.task;
  set.seed = options.seed;
  set.base_directory = output_directory;
  std::error_code ec;
  const fs::path absolute_scene = fs::absolute(base_scene);
  const fs::path relative = fs::relative(absolute_scene, fs::absolute(output_directory), ec);
  set.base_scene = ec || relative.empty() ? absolute_scene : relative;

  for (int i = 0; i < options.count; ++i) {
    // One generator per problem: problem i is the same whatever the count.
    std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(i));
    TestProblem p;
    char name[64];
    std::snprintf(name, sizeof name, "%s_%03d", options.name_prefix.c_str(), i);
    p.name = name;
    p.X_WO[object] = draw_placement(placed->X_WO, ranges, rng);
    const Eigen::Isometry3d motion = p.X_WO[object] * placed->X_WO.inverse();
    for (const std::string& c : options.carried) p.X_WO[c] = motion * base.find_object(c)->X_WO;
    if (options.obstacles) {
      const core::SceneTable& table = *base.table;
      const int n = std::uniform_int_distribution<int>(1, options.max_obstacles)(rng);
      for (int k = 0; k < n; ++k) {
        // Boxes standing on the table top, drawn until clear of the placed objects (bounded
        // number of draws: a crowded table gets fewer obstacles, never an overlapping one).
        for (int attempt = 0; attempt < 100; ++attempt) {
          core::SceneObstacle o;
          o.kind = core::SceneObstacle::Kind::kBox;
          o.size = Eigen::Vector3d(uniform(rng, 0.04, 0.10), uniform(rng, 0.04, 0.10),
                                   uniform(rng, 0.10, 0.30));
          const double hx = 0.5 * table.size.x() - 0.5 * o.size.x();
          const double hy = 0.5 * table.size.y() - 0.5 * o.size.y();
          const Eigen::Vector3d p_T(uniform(rng, -hx, hx), uniform(rng, -hy, hy), 0.5 * o.size.z());
          const double yaw = uniform(rng, -M_PI, M_PI);
          o.X_WO = table.X_WT * Eigen::Translation3d(p_T) *
                   Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
          bool clear = true;
          for (const core::SceneObject& so : base.objects) {
            const auto it = p.X_WO.find(so.name);
            const Eigen::Vector3d c = it != p.X_WO.end() ? Eigen::Vector3d(it->second.translation())
                                                         : Eigen::Vector3d(so.X_WO.translation());
            const double r_box = 0.5 * o.size.head<2>().norm();
            if ((c - o.X_WO.translation()).head<2>().norm() < options.obstacle_clearance + r_box)
              clear = false;
          }
          if (!clear) continue;
          o.name = "obstacle_" + std::to_string(k);
          p.obstacles.push_back(o);
          break;
        }
      }
    }
    set.problems.push_back(std::move(p));
  }
  return set;
}

core::Scene problem_scene(const core::Scene& base, const TestProblem& problem) {
  core::Scene scene = base;
  for (const auto& [name, X] : problem.X_WO) {
    bool found = false;
    for (core::SceneObject& o : scene.objects) {
      if (o.name == name) {
        o.X_WO = X;
        found = true;
      }
    }
    if (!found)
      throw InputError("problem " + problem.name,
                       "object '" + name + "' is not in the base scene '" + base.name + "'");
  }
  std::set<std::string> names;
  for (const core::SceneObstacle& o : scene.obstacles) names.insert(o.name);
  for (const core::SceneObstacle& o : problem.obstacles) {
    if (!names.insert(o.name).second)
      throw InputError("problem " + problem.name,
                       "obstacle '" + o.name + "' is already in the scene");
    scene.obstacles.push_back(o);
  }
  return scene;
}

core::Json to_json(const ProblemSet& set) {
  core::Json problems = core::Json::array();
  for (const TestProblem& p : set.problems) {
    core::Json X = core::Json::object();
    for (const auto& [name, pose] : p.X_WO) X[name] = core::pose_to_json(pose);
    core::Json obstacles = core::Json::array();
    for (const core::SceneObstacle& o : p.obstacles) obstacles.push_back(core::obstacle_to_json(o));
    problems.push_back({{"name", p.name}, {"X_WO", X}, {"obstacles", obstacles}});
  }
  return {{"format", kFormat}, {"version", kVersion},
          {"task", set.task},  {"base_scene", set.base_scene.generic_string()},
          {"seed", set.seed},  {"problems", problems}};
}

ProblemSet problem_set_from_json(const core::Json& j, const std::string& file,
                                 const fs::path& base_directory) {
  if (!j.is_object()) throw InputError(file, "expected a JSON object");
  if (core::require_string(j, "format", file) != kFormat)
    throw InputError(file + ": format", std::string("expected \"") + kFormat + "\"");
  const core::Json& v = core::require_field(j, "version", file);
  if (!v.is_number_integer() || v.get<int>() != kVersion)
    throw InputError(file + ": version", "expected " + std::to_string(kVersion));
  ProblemSet set;
  set.task = j.contains("task") ? core::require_string(j, "task", file) : std::string();
  set.base_scene = core::require_string(j, "base_scene", file);
  set.base_directory = base_directory;
  if (j.contains("seed")) {
    if (!j["seed"].is_number_unsigned())
      throw InputError(file + ": seed", "expected a non-negative integer");
    set.seed = j["seed"].get<std::uint64_t>();
  }
  const core::Json& ps = core::require_field(j, "problems", file);
  if (!ps.is_array() || ps.empty())
    throw InputError(file + ": problems", "expected a non-empty array");
  std::set<std::string> names;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const std::string e = file + ": problems[" + std::to_string(i) + "]";
    const core::Json& pj = ps[i];
    if (!pj.is_object()) throw InputError(e, "expected an object");
    TestProblem p;
    p.name = core::require_string(pj, "name", e);
    if (!names.insert(p.name).second) throw InputError(e + ".name", "duplicate '" + p.name + "'");
    if (pj.contains("X_WO")) {
      if (!pj["X_WO"].is_object()) throw InputError(e + ".X_WO", "expected an object");
      for (const auto& [name, pose] : pj["X_WO"].items())
        p.X_WO[name] = core::pose_from_json(pose, e + ".X_WO." + name);
    }
    if (pj.contains("obstacles")) {
      const core::Json& os = pj["obstacles"];
      if (!os.is_array()) throw InputError(e + ".obstacles", "expected an array");
      for (std::size_t k = 0; k < os.size(); ++k)
        p.obstacles.push_back(core::obstacle_from_json(
            os[k], file,
            "problems[" + std::to_string(i) + "].obstacles[" + std::to_string(k) + "]"));
    }
    set.problems.push_back(std::move(p));
  }
  return set;
}

void save_problems(const ProblemSet& set, const fs::path& path) {
  core::write_json_file_atomic(to_json(set), path);
}

ProblemSet load_problems(const fs::path& path) {
  return problem_set_from_json(core::read_json_file(path), path.string(),
                               path.has_parent_path() ? path.parent_path() : fs::path("."));
}

}  // namespace dexpbd::generalize
