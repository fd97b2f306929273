// The plan file (docs/strategy_planning.md#plan-file) and the independent plan check.
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/planning/strategy_planner.hpp"

namespace dexpbd::planning {
namespace {

using core::Json;

Json poses_to_json(const std::map<std::string, Eigen::Isometry3d>& poses) {
  Json j = Json::object();
  for (const auto& [name, X] : poses) j[name] = core::pose_to_json(X);
  return j;
}

std::map<std::string, Eigen::Isometry3d> poses_from_json(const Json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected an object of poses");
  std::map<std::string, Eigen::Isometry3d> out;
  for (const auto& [name, pose] : j.items())
    out[name] = core::pose_from_json(pose, where + "." + name);
  return out;
}

std::vector<int> ids_from_json(const Json& j, const std::string& where) {
  if (!j.is_array()) throw InputError(where, "expected an array of constraint ids");
  std::vector<int> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_number_integer())
      throw InputError(where + "[" + std::to_string(i) + "]", "expected an integer id");
    out.push_back(j[i].get<int>());
  }
  return out;
}

const Json& field(const Json& j, const char* key, const std::string& where) {
  return core::require_field(j, key, where);
}

}  // namespace

Json to_json(const StrategyPlan& plan) {
  Json j;
  j["format"] = "dexpbd.plan";
  j["schema_version"] = 1;
  j["success"] = plan.success;
  j["message"] = plan.message;
  j["seed"] = plan.seed;
  j["planning_time_s"] = plan.planning_time;
  j["backtracks"] = plan.backtracks;
  j["wall_clock_stops"] = plan.wall_clock_stops;
  j["dof_names"] = plan.dof_names;
  j["subgoals_reached"] = plan.subgoals_reached;
  Json subgoals = Json::array();
  for (const SubgoalResult& s : plan.subgoals)
    subgoals.push_back({{"node", s.node}, {"name", s.name}, {"reached", s.reached}});
  j["subgoals"] = subgoals;
  Json segments = Json::array();
  for (const PlanSegment& s : plan.segments) {
    Json js;
    js["kind"] = s.kind;
    js["arc"] = s.arc;
    js["from"] = s.from;
    js["to"] = s.to;
    Json wps = Json::array();
    for (const Eigen::VectorXd& q : s.waypoints) wps.push_back(core::vector_to_json(q));
    js["waypoints"] = wps;
    Json held = Json::array();
    for (const HeldObject& h : s.held) {
      held.push_back({{"object", h.object},
                      {"hand", h.hand},
                      {"link", h.link_name},
                      {"X_LO", core::pose_to_json(h.X_LO)}});
    }
    js["held"] = held;
    js["X_WO"] = poses_to_json(s.X_WO);
    js["X_WO_after"] = poses_to_json(s.X_WO_after);
    js["X_WF_start"] = poses_to_json(s.X_WF_start);
    Json allowed = Json::array();
    for (const auto& [link, object] : s.allowed_contacts)
      allowed.push_back({{"link", link}, {"object", object}});
    js["allowed_contacts"] = allowed;
    js["path_constraints"] = s.path_constraints;
    js["goal_constraints"] = s.goal_constraints;
    js["object_constraints"] = s.object_constraints;
    js["max_distance"] = s.max_distance;
    js["planning_time_s"] = s.planning_time;
    js["attempts"] = s.attempts;
    js["press"] = s.press;
    if (!s.press_note.empty()) js["press_note"] = s.press_note;
    segments.push_back(js);
  }
  j["segments"] = segments;
  Json stats = Json::array();
  for (const ConstraintPlanningStatistics& s : plan.statistics) {
    stats.push_back({{"id", s.id},
                     {"name", s.name},
                     {"attempts", s.attempts},
                     {"failures", s.failures},
                     {"failure_rate", s.failure_rate()}});
  }
  j["statistics"] = stats;
  return j;
}

StrategyPlan strategy_plan_from_json(const Json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected a plan object");
  if (core::require_string(j, "format", where) != "dexpbd.plan")
    throw InputError(where + ": format", "expected \"dexpbd.plan\"");
  if (field(j, "schema_version", where) != 1)
    throw InputError(where + ": schema_version", "unsupported (this build reads version 1)");
  StrategyPlan p;
  try {
    p.success = field(j, "success", where).get<bool>();
    p.message = core::require_string(j, "message", where);
    p.seed = field(j, "seed", where).get<std::uint64_t>();
    p.planning_time = core::require_number(j, "planning_time_s", where);
    p.backtracks = field(j, "backtracks", where).get<int>();
    if (j.contains("wall_clock_stops")) p.wall_clock_stops = j["wall_clock_stops"].get<int>();
    p.dof_names = field(j, "dof_names", where).get<std::vector<std::string>>();
    p.subgoals_reached = field(j, "subgoals_reached", where).get<int>();
    for (const Json& s : field(j, "subgoals", where)) {
      p.subgoals.push_back(
          {s.at("node").get<int>(), s.at("name").get<std::string>(), s.at("reached").get<bool>()});
    }
    const Json& segments = field(j, "segments", where);
    for (std::size_t i = 0; i < segments.size(); ++i) {
      const std::string w = where + ": segments[" + std::to_string(i) + "]";
      const Json& js = segments[i];
      PlanSegment s;
      s.kind = core::require_string(js, "kind", w);
      if (s.kind != "approach" && s.kind != "arc")
        throw InputError(w + ".kind", "expected \"approach\" or \"arc\", got \"" + s.kind + "\"");
      s.arc = field(js, "arc", w).get<int>();
      s.from = field(js, "from", w).get<int>();
      s.to = field(js, "to", w).get<int>();
      const Json& wps = field(js, "waypoints", w);
      for (std::size_t k = 0; k < wps.size(); ++k) {
        s.waypoints.push_back(
            core::vector_from_json(wps[k], w + ".waypoints[" + std::to_string(k) + "]"));
        if (static_cast<std::size_t>(s.waypoints.back().size()) != p.dof_names.size()) {
          throw InputError(w + ".waypoints[" + std::to_string(k) + "]",
                           "expected " + std::to_string(p.dof_names.size()) +
                               " values (one per dof_names entry)");
        }
      }
      for (const Json& h : field(js, "held", w)) {
        HeldObject held;
        held.object = core::require_string(h, "object", w + ".held");
        held.hand = core::require_string(h, "hand", w + ".held");
        held.link_name = core::require_string(h, "link", w + ".held");
        held.X_LO = core::pose_from_json(field(h, "X_LO", w + ".held"), w + ".held.X_LO");
        s.held.push_back(held);
      }
      s.X_WO = poses_from_json(field(js, "X_WO", w), w + ".X_WO");
      s.X_WO_after = poses_from_json(field(js, "X_WO_after", w), w + ".X_WO_after");
      s.X_WF_start = poses_from_json(field(js, "X_WF_start", w), w + ".X_WF_start");
      for (const Json& a : field(js, "allowed_contacts", w)) {
        s.allowed_contacts.emplace_back(core::require_string(a, "link", w + ".allowed_contacts"),
                                        core::require_string(a, "object", w + ".allowed_contacts"));
      }
      s.path_constraints = ids_from_json(field(js, "path_constraints", w), w + ".path_constraints");
      s.goal_constraints = ids_from_json(field(js, "goal_constraints", w), w + ".goal_constraints");
      s.object_constraints =
          ids_from_json(field(js, "object_constraints", w), w + ".object_constraints");
      s.max_distance = field(js, "max_distance", w).get<std::vector<double>>();
      s.planning_time = core::require_number(js, "planning_time_s", w);
      s.attempts = field(js, "attempts", w).get<int>();
      if (js.contains("press")) {  // optional (plans written before it are not presses)
        if (!js["press"].is_boolean()) throw InputError(w + ".press", "expected true or false");
        s.press = js["press"].get<bool>();
      }
      if (js.contains("press_note")) {  // optional
        if (!js["press_note"].is_string()) {
          throw InputError(w + ".press_note", "expected a string");
        }
        s.press_note = js["press_note"].get<std::string>();
      }
      p.segments.push_back(std::move(s));
    }
    for (const Json& s : field(j, "statistics", where)) {
      ConstraintPlanningStatistics st;
      st.id = s.at("id").get<int>();
      st.name = s.at("name").get<std::string>();
      st.attempts = s.at("attempts").get<int>();
      st.failures = s.at("failures").get<int>();
      p.statistics.push_back(st);
    }
  } catch (const core::Json::exception& e) {
    throw InputError(where, std::string("malformed plan: ") + e.what());
  }
  return p;
}

void save_plan(const StrategyPlan& plan, const std::filesystem::path& path) {
  core::write_json_file_atomic(to_json(plan), path);
}

StrategyPlan load_plan(const std::filesystem::path& path) {
  return strategy_plan_from_json(core::read_json_file(path), path.string());
}

PlanCheck check_plan(const StrategyPlan& plan, const constraints::StrategyGraph& graph,
                     const PlanningWorld& world, double tolerance) {
  PlanCheck out;
  const core::KinematicModel& robot = world.robot();
  const constraints::ConstraintEvaluator& ev = world.evaluator();
  if (plan.dof_names.size() != static_cast<std::size_t>(robot.num_dofs()))
    throw InputError("check_plan", "the plan's dofs are not the world robot's");
  std::map<int, const constraints::TaskConstraint*> by_id;
  for (const constraints::TaskConstraint* c : graph.all_constraints()) by_id[c->id] = c;
  const auto problem = [&](const std::string& m) {
    out.ok = false;
    if (out.problems.size() < 20) out.problems.push_back(m);
  };
  constraints::EvaluationData data(robot);
  core::KinematicData kd(robot);
  kd.X_WRoot = world.scene().robot->X_WB;
  for (std::size_t si = 0; si < plan.segments.size(); ++si) {
    const PlanSegment& s = plan.segments[si];
    const std::string seg = "segment " + std::to_string(si) + " (" + s.kind +
                            (s.kind == "arc" ? " " + std::to_string(s.arc) : "") + ")";
    // World state during the segment and at its end, from the file.
    constraints::WorldState during;
    during.X_WRoot = world.scene().robot->X_WB;
    during.table = world.scene().table;
    during.X_WO = s.X_WO;
    during.X_WF_start = s.X_WF_start;
    for (const HeldObject& h : s.held)
      during.attached[h.object] = constraints::Attachment{robot.link_index(h.link_name), h.X_LO};
    constraints::WorldState end = during;
    for (const auto& [name, X] : s.X_WO_after)
      if (!during.attached.count(name)) end.X_WO[name] = X;
    // Collision: fresh data, objects posed, held objects at their link, contacts allowed.
    core::CollisionData cd(world.collision_model(), world.collision_world());
    cd.kinematics.X_WRoot = during.X_WRoot;
    std::vector<int> touch;
    for (const HeldObject& h : s.held) {
      const int body = *world.collision_world().find_body(h.object);
      const core::HandCorrespondence* hc = graph.embodiment.hand_map->find(h.hand);
      core::set_link_body_allowed(world.collision_model(), cd, robot.link_index(h.link_name), body,
                                  true);
      if (hc != nullptr) {
        for (const int link : hand_links(robot, *hc))
          core::set_link_body_allowed(world.collision_model(), cd, link, body, true);
      }
    }
    for (const auto& [link, object] : s.allowed_contacts) {
      core::set_link_body_allowed(world.collision_model(), cd, robot.link_index(link),
                                  *world.collision_world().find_body(object), true);
    }
    const auto evaluate = [&](const std::vector<int>& ids, const constraints::WorldState& st,
                              std::size_t k) {
      for (const int id : ids) {
        const auto it = by_id.find(id);
        if (it == by_id.end()) {
          problem(seg + ": constraint id " + std::to_string(id) + " is not in the graph");
          continue;
        }
        double d = 0.0;
        if (const auto* p = std::get_if<constraints::PoseConstraint>(&it->second->value)) {
          d = ev.evaluate(*p, st, data, false).distance;
        } else if (const auto* c =
                       std::get_if<constraints::ContactConstraint>(&it->second->value)) {
          d = ev.evaluate(*c, st, data, false).distance;
        } else {
          problem(seg + ": constraint " + std::to_string(id) + " is not a pose/contact constraint");
          continue;
        }
        ++out.constraint_evaluations;
        out.max_distance = std::max(out.max_distance, d);
        if (d > tolerance) {
          std::ostringstream m;
          m << seg << " waypoint " << k << ": " << it->second->name() << " [" << id
            << "] violated by " << d;
          problem(m.str());
        }
      }
    };
    for (std::size_t k = 0; k < s.waypoints.size(); ++k) {
      ++out.waypoints;
      const Eigen::VectorXd& q = s.waypoints[k];
      if (!robot.within_limits(q, 1e-9))
        problem(seg + " waypoint " + std::to_string(k) + ": outside the joint limits");
      constraints::WorldState st = during;
      st.q = q;
      data.fk_valid = false;
      evaluate(s.path_constraints, st, k);
      if (k + 1 == s.waypoints.size()) {
        constraints::WorldState e = end;
        e.q = q;
        data.fk_valid = false;
        evaluate(s.goal_constraints, e, k);
      }
      core::update_poses(world.collision_model(), cd, q);
      for (const auto& [name, X] : during.X_WO) {
        if (const auto body = world.collision_world().find_body(name))
          core::set_body_pose(world.collision_world(), cd, *body, X);
      }
      for (const HeldObject& h : s.held) {
        core::set_body_pose(world.collision_world(), cd,
                            *world.collision_world().find_body(h.object),
                            cd.kinematics.X_WL[robot.link_index(h.link_name)] * h.X_LO);
      }
      if (core::in_collision(world.collision_model(), world.collision_world(), cd)) {
        ++out.collisions;
        problem(seg + " waypoint " + std::to_string(k) + ": in collision");
      }
    }
    if (si > 0 && !plan.segments[si - 1].waypoints.empty() && !s.waypoints.empty() &&
        (plan.segments[si - 1].waypoints.back() - s.waypoints.front()).norm() > 1e-9) {
      problem(seg + ": does not start where the previous segment ends");
    }
  }
  return out;
}

}  // namespace dexpbd::planning
