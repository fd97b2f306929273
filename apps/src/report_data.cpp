// `dexpbd report`: the work folder's data for the HTML front end (report_data.hpp).
#include "report_data.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <unordered_map>

#include "dexpbd/app/world_loading.hpp"
#include "dexpbd/capture/demonstration.hpp"
#include "dexpbd/capture/hand_frames.hpp"
#include "dexpbd/constraints/frames.hpp"
#include "dexpbd/constraints/region_json.hpp"
#include "dexpbd/constraints/strategy_graph.hpp"
#include "dexpbd/core/error.hpp"
#include "dexpbd/core/human_hand.hpp"
#include "dexpbd/core/kinematics.hpp"
#include "dexpbd/core/object.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/core/scene.hpp"

namespace dexpbd::app {
namespace {

namespace fs = std::filesystem;
using core::Json;

// ---------------------------------------------------------------- small helpers

double round_to(double v, double quantum) {
  if (!std::isfinite(v)) return 0.0;
  return std::round(v / quantum) * quantum;
}

Json rounded(const Eigen::Vector3d& p, double quantum = 1e-5) {
  return Json::array(
      {round_to(p.x(), quantum), round_to(p.y(), quantum), round_to(p.z(), quantum)});
}

/// [x, y, z, qw, qx, qy, qz]: position to 10 um, quaternion to 1e-5 (w >= 0).
Json pose7(const Eigen::Isometry3d& X) {
  Eigen::Quaterniond q(X.rotation());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  const Eigen::Vector3d p = X.translation();
  return Json::array({round_to(p.x(), 1e-5), round_to(p.y(), 1e-5), round_to(p.z(), 1e-5),
                      round_to(q.w(), 1e-5), round_to(q.x(), 1e-5), round_to(q.y(), 1e-5),
                      round_to(q.z(), 1e-5)});
}

/// Rounds every number of a JSON value (regions, reports) to `quantum` relative precision
/// where that shortens it: 6 significant digits.
Json compact_numbers(const Json& j) {
  if (j.is_number_float()) {
    const double v = j.get<double>();
    if (!std::isfinite(v) || v == 0.0) return v;
    const double mag = std::pow(10.0, std::floor(std::log10(std::abs(v))) - 5);
    return std::round(v / mag) * mag;
  }
  if (j.is_array()) {
    Json out = Json::array();
    for (const Json& x : j) out.push_back(compact_numbers(x));
    return out;
  }
  if (j.is_object()) {
    Json out = Json::object();
    for (const auto& [k, v] : j.items()) out[k] = compact_numbers(v);
    return out;
  }
  return j;
}

/// Parsed JSON of an optional file: nullopt when absent; InputError (naming the file) when it
/// is there but not JSON.
std::optional<Json> read_optional(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  return core::read_json_file(path);
}

/// A path written in a report (absolute, or relative to where the command ran): used when it
/// exists, else the same file name in `fallback_dir`.
fs::path locate(const std::string& written, const fs::path& fallback_dir) {
  if (written.empty()) return {};
  std::error_code ec;
  const fs::path p(written);
  if (fs::is_regular_file(p, ec)) return p;
  const fs::path q = fallback_dir / p.filename();
  if (fs::is_regular_file(q, ec)) return q;
  return {};
}

/// Scalars of a report (and of its objects one level down) as "key figures".
Json key_figures(const Json& report) {
  static const std::set<std::string> skip = {"command", "version", "status"};
  Json figs = Json::object();
  int n = 0;
  const auto add = [&](const std::string& k, const Json& v) {
    if (n >= 14) return;
    if (v.is_string()) {
      const std::string s = v.get<std::string>();
      if (s.size() > 90 || s.find('/') != std::string::npos) return;  // paths: not figures
    }
    figs[k] = v;
    ++n;
  };
  for (const auto& [k, v] : report.items()) {
    if (skip.count(k) || k == "options" || k == "provenance") continue;
    if (v.is_primitive() && !v.is_null()) add(k, v);
  }
  for (const auto& [k, v] : report.items()) {
    if (skip.count(k) || k == "options" || k == "provenance" || !v.is_object()) continue;
    for (const auto& [k2, v2] : v.items())
      if (v2.is_number() || v2.is_boolean()) add(k + "." + k2, v2);
  }
  for (const auto& [k, v] : report.items())
    if (v.is_array() && !skip.count(k) && n < 14) add(k + " (count)", v.size());
  return figs;
}

std::vector<fs::path> json_files(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".json") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// ---------------------------------------------------------------- stages (section 1)

struct StageDef {
  const char* key;
  const char* title;
  const char* report;
  std::vector<const char*> outputs;
};

const std::vector<StageDef>& stage_defs() {
  static const std::vector<StageDef> defs = {
      {"synth", "Synthesised recordings", "synth_report.json", {"raw"}},
      {"import", "Import (demonstrations)", "import_report.json", {"demos"}},
      {"learn", "Learning (strategy graph)", "learn_report.json", {"strategy.json"}},
      {"relax", "Correspondence relaxation", "relax_report.json", {"relaxed.json"}},
      {"problems", "Test problems", "problems_report.json", {"train.json", "held.json"}},
      {"generalize", "Generalisation", "generalize_report.json", {"general.json"}},
      {"map", "Mapping", "map_report.json", {"mapped.json"}},
      {"plan", "Planning", "plan_report.json", {"plan.json"}},
      {"execute", "Execution in physics", "execute_report.json", {"run"}},
  };
  return defs;
}

Json collect_stages(const fs::path& W, const std::optional<Json>& run_summary,
                    std::map<std::string, Json>& reports) {
  std::map<std::string, double> seconds;
  if (run_summary && run_summary->contains("stages") && (*run_summary)["stages"].is_array())
    for (const Json& s : (*run_summary)["stages"])
      if (s.is_object() && s.contains("name") && s.contains("seconds") && s["seconds"].is_number())
        seconds[s["name"].get<std::string>()] = s["seconds"].get<double>();
  Json stages = Json::array();
  for (const StageDef& d : stage_defs()) {
    const std::optional<Json> report = read_optional(W / d.report);
    Json s = {{"key", d.key}, {"title", d.title}, {"report_file", d.report}};
    Json outputs = Json::array();
    bool any_output = false;
    for (const char* o : d.outputs) {
      std::error_code ec;
      const bool present = fs::exists(W / o, ec);
      any_output = any_output || present;
      outputs.push_back({{"file", o}, {"present", present}});
    }
    s["outputs"] = outputs;
    s["present"] = report.has_value();
    if (report) {
      if (!report->is_object())
        throw InputError((W / d.report).string(), "expected a JSON object (a dexpbd report)");
      s["status"] = report->value("status", "unknown");
      s["command"] = report->value("command", "");
      s["figures"] = key_figures(*report);
      reports[d.key] = *report;
    } else {
      s["status"] = any_output ? "outputs only" : "not run";
      s["figures"] = Json::object();
    }
    if (const auto it = seconds.find(d.key); it != seconds.end()) s["seconds"] = it->second;
    stages.push_back(s);
  }
  return stages;
}

// ---------------------------------------------------------------- graph (section 2)

Json constraint_row(const constraints::TaskConstraint& c) {
  const constraints::Region* r = c.region();
  std::string region;
  if (r != nullptr) region = std::string(constraints::to_string(r->type()));
  return Json::array(
      {c.id, c.name(), constraints::to_string(c.type()), region, round_to(c.relaxed_by, 1e-6)});
}

Json type_counts(const std::vector<constraints::TaskConstraint>& list) {
  std::map<std::string, int> n;
  for (const auto& c : list) ++n[constraints::to_string(c.type())];
  return Json(n);
}

Json graph_json(const constraints::StrategyGraph& g, const fs::path& file) {
  Json nodes = Json::array();
  for (const auto& n : g.nodes) {
    Json rows = Json::array();
    for (const auto& c : n.constraints) rows.push_back(constraint_row(c));
    nodes.push_back({{"name", n.name},
                     {"reached_after", {n.reached_after.min_s, n.reached_after.max_s}},
                     {"counts", type_counts(n.constraints)},
                     {"constraints", rows}});
  }
  Json arcs = Json::array();
  for (const auto& a : g.arcs) {
    Json rows = Json::array();
    for (const auto& c : a.constraints) rows.push_back(constraint_row(c));
    arcs.push_back({{"from", a.from},
                    {"to", a.to},
                    {"duration", {a.duration.min_s, a.duration.max_s}},
                    {"held_contacts", a.held_contacts},
                    {"counts", type_counts(a.constraints)},
                    {"constraints", rows}});
  }
  std::string embodiment = g.embodiment.kind;
  if (g.embodiment.kind == "robot") embodiment += " (" + g.embodiment.robot + ")";
  return {{"file", file.filename().string()},       {"task", g.task}, {"embodiment", embodiment},
          {"num_constraints", g.num_constraints()}, {"nodes", nodes}, {"arcs", arcs}};
}

// ---------------------------------------------------------------- demonstrations (section 3)

Json demo_json(const capture::Demonstration& d, const fs::path& file,
               const constraints::StrategyGraph* graph, int max_samples) {
  const int n = static_cast<int>(d.num_samples());
  const int stride = std::max(1, (n + max_samples - 1) / std::max(1, max_samples));
  std::vector<int> idx;
  for (int k = 0; k < n; k += stride) idx.push_back(k);
  if (n > 0 && idx.back() != n - 1) idx.push_back(n - 1);
  Json t = Json::array();
  for (int k : idx) t.push_back(round_to(d.t[static_cast<std::size_t>(k)], 1e-4));

  // Segments: the graph's for this demonstration (sample ranges -> times).
  Json segments = Json::array();
  if (graph != nullptr)
    for (const auto& gd : graph->demonstrations) {
      if (gd.name != d.name) continue;
      for (std::size_t s = 0; s < gd.segment_begin.size(); ++s) {
        const int b = std::clamp(gd.segment_begin[s], 0, std::max(0, n - 1));
        const int e = std::clamp(gd.segment_end[s] - 1, 0, std::max(0, n - 1));
        if (n > 0)
          segments.push_back({d.t[static_cast<std::size_t>(b)], d.t[static_cast<std::size_t>(e)]});
      }
    }

  const auto series = [&](const std::string& label, auto value_at) {
    Json values = Json::array();
    for (int k : idx) {
      const std::optional<double> v = value_at(static_cast<std::size_t>(k));
      values.push_back(v ? Json(*v) : Json(nullptr));
    }
    return Json{{"label", label}, {"values", values}};
  };
  Json wrist = Json::array(), joints = Json::array(), forces = Json::array();
  static const std::array<int, 4> kJoints = {2, 4, 6, 8};  // thumb_mcp, index mcp/pip, middle mcp
  const auto& jn = core::human_hand_joint_names();
  for (const capture::HandTrack& h : d.hands) {
    if (!h.wrist_valid.empty())
      for (int axis = 0; axis < 3; ++axis)
        wrist.push_back(series(h.name + " wrist " + "xyz"[axis], [&](std::size_t k) {
          return h.wrist_valid[k]
                     ? std::optional<double>(round_to(h.X_WWrist[k].translation()[axis], 1e-5))
                     : std::nullopt;
        }));
    if (!h.q_valid.empty())
      for (int j : kJoints)
        joints.push_back(series(h.name + " " + jn[static_cast<std::size_t>(j)], [&](std::size_t k) {
          return h.q_valid[k] ? std::optional<double>(round_to(h.q[k][j], 1e-4)) : std::nullopt;
        }));
    if (!h.forces_valid.empty())
      for (std::size_t c = 0; c < h.force_channels.size(); ++c)
        forces.push_back(series(h.name + " " + h.force_channels[c], [&](std::size_t k) {
          return h.forces_valid[k] ? std::optional<double>(
                                         round_to(h.forces[k][static_cast<Eigen::Index>(c)], 1e-4))
                                   : std::nullopt;
        }));
  }
  Json objects = Json::array();
  for (const capture::ObjectTrack& o : d.objects)
    objects.push_back(series(o.name + " z", [&](std::size_t k) {
      return o.valid[k] ? std::optional<double>(round_to(o.X_WO[k].translation().z(), 1e-5))
                        : std::nullopt;
    }));
  Json groups = Json::array({
      {{"title", "Wrist positions (world)"}, {"unit", "m"}, {"series", wrist}},
      {{"title", "Glove joint angles (a few)"}, {"unit", "rad"}, {"series", joints}},
      {{"title", "Tactile forces"}, {"unit", "N"}, {"series", forces}},
      {{"title", "Object heights (world z)"}, {"unit", "m"}, {"series", objects}},
  });

  // Contacts: per pair, whether it is in contact in each plotted sample's stride window.
  std::map<std::string, std::vector<char>> pairs;
  std::map<std::string, int> total;
  for (const capture::ContactSample& c : d.contacts) {
    const std::string name = c.a + "<>" + c.b;
    auto& v = pairs[name];
    if (v.empty()) v.assign(idx.size(), 0);
    const auto pos =
        static_cast<std::size_t>(std::upper_bound(idx.begin(), idx.end(), c.sample) - idx.begin());
    v[pos == 0 ? 0 : pos - 1] = 1;
    ++total[name];
  }
  std::vector<std::string> order;
  for (const auto& [name, v] : pairs) order.push_back(name);
  std::sort(order.begin(), order.end(),
            [&](const std::string& a, const std::string& b) { return total[a] > total[b]; });
  if (order.size() > 40) order.resize(40);
  std::sort(order.begin(), order.end());
  Json contact_pairs = Json::array();
  for (const std::string& name : order) {
    Json values = Json::array();
    for (char c : pairs[name]) values.push_back(c ? 1 : 0);
    contact_pairs.push_back({{"name", name}, {"samples", total[name]}, {"values", values}});
  }
  return {{"name", d.name},
          {"file", file.filename().string()},
          {"rate_hz", d.rate_hz},
          {"samples", n},
          {"stride", stride},
          {"t", t},
          {"segments", segments},
          {"groups", groups},
          {"contacts", {{"pairs", contact_pairs}, {"total_pairs", pairs.size()}}}};
}

// ---------------------------------------------------------------- 3D view (section 4)

Json region_items(const std::vector<constraints::TaskConstraint>& list,
                  const constraints::FrameEvaluator& frames, int segment_begin, int k,
                  int max_items, Json& frame_poses, int& dropped) {
  Json items = Json::array();
  for (const constraints::TaskConstraint& c : list) {
    const auto* pc = std::get_if<constraints::PoseConstraint>(&c.value);
    if (pc == nullptr || pc->quantity != constraints::PoseQuantity::kPosition) continue;
    if (static_cast<int>(items.size()) >= max_items) {
      ++dropped;
      continue;
    }
    const std::string bid = pc->b.id();
    if (!frame_poses.contains(bid)) {
      Eigen::Isometry3d X_WB;
      bool ok = false;
      try {
        ok = frames.pose_in_segment(pc->b, segment_begin, k, X_WB);
      } catch (const InputError&) {
        ok = false;  // a frame the demonstration cannot evaluate: the region is not drawn
      }
      frame_poses[bid] = ok ? pose7(X_WB) : Json(nullptr);
    }
    if (frame_poses[bid].is_null()) continue;
    // [id, frame b, region]: the name is in the graph section's lists (same id).
    items.push_back(
        Json::array({c.id, bid, compact_numbers(constraints::region_to_json(pc->region))}));
  }
  return items;
}

FlatMesh mesh_for_view(const core::TriangleMesh& mesh, int max_faces) {
  std::vector<std::array<double, 3>> v;
  v.reserve(mesh.vertices.size());
  for (const auto& p : mesh.vertices) v.push_back({p.x(), p.y(), p.z()});
  std::vector<std::array<int, 3>> f;
  f.reserve(mesh.faces.size());
  for (const auto& t : mesh.faces) f.push_back({t.x(), t.y(), t.z()});
  return decimate_mesh(v, f, max_faces);
}

/// The simulated run's replay: object poses, robot link origins (forward kinematics of the
/// recorded q on the scene's robot) and the robot's fingertip frames, downsampled.
Json run_replay(const Json& run, const fs::path& run_file, const std::optional<core::Scene>& scene,
                int max_samples, std::vector<std::string>& notes) {
  const std::string where = run_file.string();
  const Json& samples = core::require_field(run, "samples", where);
  if (!samples.is_array()) throw InputError(where + ": samples", "expected an array");
  const std::size_t n = samples.size();
  const std::size_t stride =
      std::max<std::size_t>(1, (n + static_cast<std::size_t>(max_samples) - 1) /
                                   static_cast<std::size_t>(std::max(1, max_samples)));
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < n; k += stride) idx.push_back(k);
  if (n > 0 && idx.back() != n - 1) idx.push_back(n - 1);
  std::vector<std::string> object_names;
  if (run.contains("object_names"))
    object_names = run["object_names"].get<std::vector<std::string>>();
  Json t = Json::array();
  Json objects = Json::object();
  for (const std::string& o : object_names) objects[o] = Json::array();
  for (std::size_t k : idx) {
    const Json& s = samples[k];
    t.push_back(round_to(core::require_number(s, "t", where + ": samples"), 1e-4));
    const Json& X = core::require_field(s, "X_WO", where + ": samples");
    for (std::size_t i = 0; i < object_names.size() && i < X.size(); ++i)
      objects[object_names[i]].push_back(pose7(core::pose_from_json(
          X[i], where + ": samples[" + std::to_string(k) + "].X_WO[" + std::to_string(i) + "]")));
  }
  Json out = {
      {"file", run_file.parent_path().filename().string() + "/" + run_file.filename().string()},
      {"samples", n},
      {"stride", stride},
      {"t", t},
      {"objects", objects}};

  // Robot links: the scene's robot at the recorded joint positions.
  if (!scene || !scene->robot) {
    notes.push_back("The simulated run's robot is not drawn: no scene with a robot (--scene).");
    return out;
  }
  const auto robot = core::load_robot(scene->resolve(scene->robot->model));
  const auto dof_names = run.value("dof_names", std::vector<std::string>{});
  std::vector<int> dof_map;
  for (const std::string& name : dof_names) {
    const auto d = robot->find_dof(name);
    dof_map.push_back(d ? *d : -1);
  }
  core::KinematicData data(*robot);
  data.X_WRoot = scene->robot->X_WB;
  Eigen::VectorXd q = robot->neutral_configuration();
  for (const auto& [joint, value] : scene->robot->configuration)
    if (const auto d = robot->find_dof(joint)) q[*d] = value;
  Json parents = Json::array();
  for (const core::Link& l : robot->links())
    parents.push_back(l.parent_joint < 0
                          ? -1
                          : robot->joints()[static_cast<std::size_t>(l.parent_joint)].parent_link);
  std::vector<int> tip_frames;
  for (int f = 0; f < robot->num_frames(); ++f) {
    const std::string& name = robot->frames()[static_cast<std::size_t>(f)].name;
    if (name.size() > 4 && name.compare(name.size() - 4, 4, "_tip") == 0 &&
        name.find("link") == std::string::npos)
      tip_frames.push_back(f);
  }
  Json links = Json::array();
  std::vector<Json> tips(tip_frames.size(), Json::array());
  for (std::size_t k : idx) {
    const Json& qs = core::require_field(samples[k], "q", where + ": samples");
    for (std::size_t i = 0; i < dof_map.size() && i < qs.size(); ++i)
      if (dof_map[i] >= 0) q[dof_map[i]] = qs[i].get<double>();
    core::forward_kinematics(*robot, data, q);
    Json flat = Json::array();
    for (const Eigen::Isometry3d& X : data.X_WL)
      for (int a = 0; a < 3; ++a) flat.push_back(round_to(X.translation()[a], 1e-4));
    links.push_back(flat);
    for (std::size_t i = 0; i < tip_frames.size(); ++i)
      tips[i].push_back(rounded(core::frame_pose(*robot, data, tip_frames[i]).translation(), 1e-4));
  }
  Json tip_json = Json::array();
  for (std::size_t i = 0; i < tip_frames.size(); ++i)
    tip_json.push_back({{"name", robot->frames()[static_cast<std::size_t>(tip_frames[i])].name},
                        {"points", tips[i]}});
  out["robot"] = robot->name();
  out["link_parent"] = parents;
  out["links"] = links;
  out["tips"] = tip_json;
  return out;
}

// ---------------------------------------------------------------- plan, execution (section 6)

Json plan_json(const std::optional<Json>& report, const std::optional<Json>& plan) {
  if (!report && !plan) return nullptr;
  const Json& src = report ? *report : *plan;
  Json out = Json::object();
  for (const char* k : {"success", "message", "planning_time_s", "backtracks", "subgoals_reached",
                        "seed", "status"})
    if (src.contains(k)) out[k] = src[k];
  if (src.contains("subgoals")) out["subgoals"] = src["subgoals"];
  if (report && report->contains("check") && (*report)["check"].is_object())
    out["check_ok"] = (*report)["check"].value("ok", false);
  Json segs = Json::array();
  if (src.contains("segments") && src["segments"].is_array())
    for (const Json& s : src["segments"]) {
      const auto count = [&](const char* k) -> Json {
        if (!s.contains(k)) return nullptr;
        return s[k].is_array() ? Json(s[k].size()) : s[k];
      };
      segs.push_back({{"kind", s.value("kind", "")},
                      {"arc", s.contains("arc") ? s["arc"] : Json(nullptr)},
                      {"from", s.contains("from") ? s["from"] : Json(nullptr)},
                      {"to", s.contains("to") ? s["to"] : Json(nullptr)},
                      {"waypoints", count("waypoints")},
                      {"planning_time_s", count("planning_time_s")},
                      {"attempts", count("attempts")},
                      {"path_constraints", count("path_constraints")},
                      {"goal_constraints", count("goal_constraints")},
                      {"object_constraints", count("object_constraints")}});
    }
  // The plan report's segments may lack from/to: take them from the plan file.
  if (plan && (*plan).contains("segments") && (*plan)["segments"].size() == segs.size())
    for (std::size_t i = 0; i < segs.size(); ++i) {
      const Json& s = (*plan)["segments"][i];
      for (const char* k : {"from", "to"})
        if (segs[i][k].is_null() && s.contains(k)) segs[i][k] = s[k];
    }
  out["segments"] = segs;
  return out;
}

}  // namespace

// ---------------------------------------------------------------- mesh decimation

FlatMesh decimate_mesh(const std::vector<std::array<double, 3>>& vertices,
                       const std::vector<std::array<int, 3>>& faces, int max_faces) {
  FlatMesh out;
  const auto emit_original = [&]() {
    for (const auto& v : vertices)
      for (double x : v) out.positions.push_back(round_to(x, 1e-5));
    for (const auto& f : faces)
      for (int i : f) out.indices.push_back(i);
  };
  if (vertices.empty() || static_cast<int>(faces.size()) <= max_faces) {
    emit_original();
    return out;
  }
  std::array<double, 3> lo = vertices[0], hi = vertices[0];
  for (const auto& v : vertices)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], v[a]);
      hi[a] = std::max(hi[a], v[a]);
    }
  const double diag =
      std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                (hi[2] - lo[2]) * (hi[2] - lo[2]));
  if (diag <= 0.0) {
    emit_original();
    return out;
  }
  const auto cluster = [&](double cell, FlatMesh& m) {
    std::unordered_map<long long, int> cell_index;
    std::vector<std::array<double, 4>> sums;  // x, y, z, count
    std::vector<int> remap(vertices.size());
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      long long key = 0;
      for (int a = 0; a < 3; ++a)
        key = key * 2097152LL + static_cast<long long>(std::floor((vertices[i][a] - lo[a]) / cell));
      const auto [it, inserted] = cell_index.emplace(key, static_cast<int>(sums.size()));
      if (inserted) sums.push_back({0, 0, 0, 0});
      auto& s = sums[static_cast<std::size_t>(it->second)];
      for (int a = 0; a < 3; ++a) s[static_cast<std::size_t>(a)] += vertices[i][a];
      s[3] += 1;
      remap[i] = it->second;
    }
    m.positions.clear();
    m.indices.clear();
    for (const auto& s : sums)
      for (int a = 0; a < 3; ++a)
        m.positions.push_back(round_to(s[static_cast<std::size_t>(a)] / s[3], 1e-5));
    std::set<std::array<int, 3>> seen;
    for (const auto& f : faces) {
      const int a = remap[static_cast<std::size_t>(f[0])],
                b = remap[static_cast<std::size_t>(f[1])],
                c = remap[static_cast<std::size_t>(f[2])];
      if (a == b || b == c || a == c) continue;
      std::array<int, 3> key = {a, b, c};
      std::rotate(key.begin(), std::min_element(key.begin(), key.end()), key.end());
      if (!seen.insert(key).second) continue;
      m.indices.insert(m.indices.end(), {a, b, c});
    }
  };
  // Bisection on the (log) cell size: the smallest cell that keeps at most max_faces.
  double small = diag / 4000.0, large = diag / 4.0;
  FlatMesh best;
  cluster(large, best);
  for (int it = 0; it < 14; ++it) {
    const double mid = std::sqrt(small * large);
    FlatMesh m;
    cluster(mid, m);
    if (static_cast<int>(m.indices.size() / 3) <= max_faces) {
      large = mid;
      best = std::move(m);
    } else {
      small = mid;
    }
  }
  return best;
}

// ---------------------------------------------------------------- everything

Json collect_report_data(const ReportDataOptions& o, Json& summary) {
  const fs::path W = o.workdir;
  std::error_code ec;
  if (!fs::is_directory(W, ec)) throw InputError(W.string(), "not a folder (the work folder)");
  std::vector<std::string> warnings;
  Json data = Json::object();

  // Run summary and scene.
  const std::optional<Json> run_summary = read_optional(W / "run_summary.json");
  fs::path scene_path = o.scene;
  if (scene_path.empty() && run_summary && run_summary->contains("scene") &&
      (*run_summary)["scene"].is_string()) {
    scene_path = (*run_summary)["scene"].get<std::string>();
    if (scene_path.is_relative() && !fs::exists(scene_path, ec) && fs::exists(W / scene_path, ec))
      scene_path = W / scene_path;
  }
  std::optional<core::Scene> scene;
  if (!scene_path.empty()) {
    if (!fs::is_regular_file(scene_path, ec))
      throw InputError(scene_path.string(), "scene file not found (or not a regular file)");
    scene = core::load_scene(scene_path);
  }
  // Datasets: as the other commands find them (above the scene, the work folder, cwd, the exe).
  std::optional<fs::path> objects_root;
  try {
    objects_root =
        resolve_objects_root(o.datasets, scene_path.empty() ? W : scene_path.parent_path());
  } catch (const InputError& e) {
    if (!o.datasets.empty()) throw;
    warnings.push_back(std::string("object meshes not shown: ") + e.what());
  }
  std::optional<core::ObjectLibrary> library;
  if (objects_root) library.emplace(*objects_root);

  std::map<std::string, Json> reports;
  data["stages"] = collect_stages(W, run_summary, reports);
  data["run_summary"] = run_summary ? *run_summary : Json(nullptr);

  // Strategy graph.
  fs::path graph_path = o.graph;
  if (graph_path.empty()) {
    for (const char* f : {"relaxed.json", "strategy.json"})
      if (fs::is_regular_file(W / f, ec)) {
        graph_path = W / f;
        break;
      }
  } else if (!fs::is_regular_file(graph_path, ec)) {
    throw InputError(graph_path.string(), "graph file not found (--graph)");
  }
  std::optional<constraints::StrategyGraph> graph;
  if (!graph_path.empty()) graph = constraints::load_strategy_graph(graph_path);
  data["graph"] = graph ? graph_json(*graph, graph_path) : Json(nullptr);

  // Demonstrations.
  std::vector<capture::Demonstration> demos;
  std::vector<fs::path> demo_files;
  Json demos_json = Json::array();
  for (const fs::path& f : json_files(W / "demos")) {
    demos.push_back(capture::load_demonstration(f));
    demo_files.push_back(f);
    demos_json.push_back(demo_json(demos.back(), f, graph ? &*graph : nullptr, o.max_demo_samples));
  }
  data["demos"] = demos_json;

  // 3D view: objects, table, the first graph demonstration (or first demo), regions, the run.
  Json view = {{"objects", Json::array()}, {"notes", Json::array()}};
  std::vector<std::string> notes;
  std::map<std::string, std::string> object_ids;  // instance -> library id
  if (graph)
    for (const auto& ob : graph->objects) object_ids[ob.name] = ob.object_id;
  for (const auto& d : demos)
    for (const auto& ob : d.objects) object_ids.emplace(ob.name, ob.object_id);
  if (scene)
    for (const auto& ob : scene->objects) object_ids.emplace(ob.name, ob.object);
  const capture::Demonstration* demo = nullptr;
  if (graph && !graph->demonstrations.empty())
    for (const auto& d : demos)
      if (d.name == graph->demonstrations[0].name) demo = &d;
  if (demo == nullptr && !demos.empty()) demo = &demos[0];

  if (scene && scene->table) {
    view["table"] = {{"pose", pose7(scene->table->X_WT)}, {"size", rounded(scene->table->size)}};
  } else if (demo != nullptr && demo->table) {
    view["table"] = {{"pose", pose7(demo->table->X_WT)}, {"size", rounded(demo->table->size)}};
  } else if (graph && graph->table) {
    view["table"] = {{"pose", pose7(graph->table->X_WT)}, {"size", rounded(graph->table->size)}};
  }
  Json obstacles = Json::array();
  if (scene)
    for (const auto& ob : scene->obstacles)
      if (ob.kind == core::SceneObstacle::Kind::kBox)
        obstacles.push_back(
            {{"name", ob.name}, {"box", rounded(ob.size)}, {"pose", pose7(ob.X_WO)}});
  view["obstacles"] = obstacles;

  int mesh_faces = 0;
  if (library) {
    for (const auto& [name, id] : object_ids) {
      std::shared_ptr<const core::ObjectModel> model;
      try {
        model = library->get(id);
      } catch (const InputError& e) {
        notes.push_back("object '" + name + "' not drawn: " + e.what());
        continue;
      }
      if (!model || !model->mesh) continue;
      const FlatMesh m = mesh_for_view(*model->mesh, o.max_mesh_faces);
      mesh_faces += static_cast<int>(m.indices.size() / 3);
      Json ob = {{"name", name},
                 {"object_id", id},
                 {"faces_original", model->mesh->faces.size()},
                 {"positions", m.positions},
                 {"indices", m.indices}};
      if (scene)
        for (const auto& so : scene->objects)
          if (so.name == name) ob["start_pose"] = pose7(so.X_WO);
      if (!ob.contains("start_pose") && demo != nullptr)
        if (const capture::ObjectTrack* tr = demo->find_object(name))
          for (std::size_t k = 0; k < tr->valid.size(); ++k)
            if (tr->valid[k]) {
              ob["start_pose"] = pose7(tr->X_WO[k]);
              break;
            }
      view["objects"].push_back(ob);
    }
  }

  if (demo != nullptr) {
    const int n = static_cast<int>(demo->num_samples());
    const int stride = std::max(1, (n + o.max_demo_samples - 1) / std::max(1, o.max_demo_samples));
    std::vector<int> idx;
    for (int k = 0; k < n; k += stride) idx.push_back(k);
    if (n > 0 && idx.back() != n - 1) idx.push_back(n - 1);
    Json t = Json::array();
    for (int k : idx) t.push_back(round_to(demo->t[static_cast<std::size_t>(k)], 1e-4));
    Json objs = Json::object();
    for (const auto& tr : demo->objects) {
      Json poses = Json::array();
      for (int k : idx)
        poses.push_back(tr.valid[static_cast<std::size_t>(k)]
                            ? pose7(tr.X_WO[static_cast<std::size_t>(k)])
                            : Json(nullptr));
      objs[tr.name] = poses;
    }
    Json tips = Json::array();
    for (const capture::HandTrack& h : demo->hands) {
      const auto frames = capture::hand_frames(h);
      for (const char* tip : {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "little_tip"}) {
        const auto it = frames.find(tip);
        if (it == frames.end()) continue;
        Json pts = Json::array();
        for (int k : idx)
          pts.push_back(it->second.valid[static_cast<std::size_t>(k)]
                            ? rounded(it->second.X_WF[static_cast<std::size_t>(k)].translation())
                            : Json(nullptr));
        tips.push_back({{"name", h.name + "/" + tip}, {"points", pts}});
      }
    }
    view["demo"] = {{"name", demo->name}, {"t", t}, {"objects", objs}, {"tips", tips}};
  } else {
    view["demo"] = nullptr;
  }

  // Regions of each node and arc, posed in the graph's first demonstration.
  Json regions = Json::array();
  int regions_dropped = 0;
  if (graph && demo != nullptr && library && !graph->demonstrations.empty() &&
      graph->demonstrations[0].name == demo->name) {
    const constraints::FrameEvaluator frames(*demo, *library);
    const auto& gd = graph->demonstrations[0];
    const int n = static_cast<int>(demo->num_samples());
    for (std::size_t i = 1; i < graph->nodes.size() && i - 1 < gd.segment_begin.size(); ++i) {
      const int begin = gd.segment_begin[i - 1];
      const int k = std::clamp(gd.segment_end[i - 1] - 1, 0, std::max(0, n - 1));
      Json poses = Json::object();
      Json items = region_items(graph->nodes[i].constraints, frames, begin, k,
                                o.max_regions_per_item, poses, regions_dropped);
      regions.push_back({{"key", "node:" + std::to_string(i)},
                         {"label", "node " + std::to_string(i) + " " + graph->nodes[i].name},
                         {"frames", poses},
                         {"items", items}});
    }
    for (std::size_t i = 0; i < graph->arcs.size() && i < gd.segment_begin.size(); ++i) {
      const int begin = gd.segment_begin[i];
      Json poses = Json::object();
      Json items = region_items(graph->arcs[i].constraints, frames, begin, begin,
                                o.max_regions_per_item, poses, regions_dropped);
      regions.push_back({{"key", "arc:" + std::to_string(i)},
                         {"label", "arc " + std::to_string(i)},
                         {"frames", poses},
                         {"items", items}});
    }
    if (regions_dropped > 0)
      notes.push_back(std::to_string(regions_dropped) +
                      " position constraints beyond the per-node/arc limit are not in the 3D view "
                      "(they are listed in the strategy graph section).");
  } else if (graph) {
    notes.push_back(
        "Constraint regions are not drawn: the graph's first demonstration is not in demos/ or "
        "no datasets folder was found.");
  }
  view["regions"] = regions;
  // Default: the first node, its boxes relative to an object frame.
  view["default_region"] = 0;
  // The hand's wrist relative to the first object (what `make demo` plans with).
  if (graph && !graph->objects.empty()) {
    std::string hand = graph->hands.empty() ? "right" : graph->hands.front().name;
    for (const auto& h : graph->hands)
      if (h.name == "right") hand = h.name;
    view["default_region_filter"] = "(" + hand + "/wrist, " + graph->objects[0].name + "/";
  }

  // The simulated run: the last attempt's time series.
  fs::path run_file;
  fs::path validation_file;
  std::optional<Json> execute_report;
  if (reports.count("execute")) execute_report = reports["execute"];
  if (execute_report && execute_report->contains("attempts") &&
      (*execute_report)["attempts"].is_array() && !(*execute_report)["attempts"].empty()) {
    const Json& last = (*execute_report)["attempts"].back();
    run_file = locate(last.value("run", ""), W / "run");
    validation_file = locate(last.value("validation_file", ""), W / "run");
  }
  for (const fs::path& f : json_files(W / "run")) {  // fallbacks: the highest attempt
    const std::string name = f.filename().string();
    if (name.size() > 9 && name.compare(name.size() - 9, 9, "_run.json") == 0 && !execute_report)
      run_file = f;
    if (name.find("_validation.json") != std::string::npos && !execute_report) validation_file = f;
  }
  if (!run_file.empty()) {
    const Json run = core::read_json_file(run_file);
    view["run"] = run_replay(run, run_file, scene, o.max_replay_samples, notes);
  } else {
    view["run"] = nullptr;
  }
  for (const std::string& n : notes) view["notes"].push_back(n);
  data["scene3d"] = view;

  // Generalisation.
  if (reports.count("generalize")) {
    Json g = reports["generalize"];
    for (const char* part : {"training", "holdout"})
      if (g.contains(part))
        for (const char* w : {"before", "after"})
          if (g[part].contains(w) && g[part][w].is_object()) g[part][w].erase("per_problem");
    g.erase("kept");
    data["generalize"] = g;
  } else {
    data["generalize"] = nullptr;
  }

  // Planning and execution.
  data["plan"] =
      plan_json(reports.count("plan") ? std::optional<Json>(reports["plan"]) : std::nullopt,
                read_optional(W / "plan.json"));
  if (execute_report || !validation_file.empty()) {
    Json e = Json::object();
    if (execute_report) {
      e["status"] = execute_report->value("status", "");
      e["success"] = execute_report->value("success", false);
      const Json& attempts = execute_report->value("attempts", Json::array());
      e["attempts"] = attempts.size();
      if (!attempts.empty()) {
        const Json& last = attempts.back();
        for (const char* k : {"simulated_time_s", "wall_time_s", "evaluated", "violated", "skipped",
                              "object_constraints", "object_violated", "worst_object_violation",
                              "segments", "seed"})
          if (last.contains(k)) e[k] = last[k];
        if (last.contains("evaluated") && last.contains("violated"))
          e["held"] = last["evaluated"].get<long long>() - last["violated"].get<long long>();
      }
    }
    if (!validation_file.empty()) {
      const Json v = core::read_json_file(validation_file);
      e["validation_file"] = validation_file.parent_path().filename().string() + "/" +
                             validation_file.filename().string();
      Json rows = Json::array();
      std::size_t total_rows = 0;
      if (v.contains("checks") && v["checks"].is_array()) {
        total_rows = v["checks"].size();
        // Object and force rows first (what decides success), then the robot rows.
        for (int pass = 0; pass < 2; ++pass)
          for (const Json& c : v["checks"]) {
            const bool object_or_force = c.value("class", "") != "robot";
            if ((pass == 0) != object_or_force) continue;
            if (static_cast<int>(rows.size()) >= o.max_validation_rows) break;
            const auto num = [&](const char* k) -> Json {
              return c.contains(k) && c[k].is_number() ? Json(round_to(c[k].get<double>(), 1e-7))
                                                       : Json(nullptr);
            };
            rows.push_back(
                Json::array({c.value("id", -1), c.value("name", ""),
                             c.contains("arc") ? c["arc"] : Json(nullptr), c.value("where", ""),
                             c.value("class", ""), c.value("held", false), num("distance"),
                             num("violated_by"), num("t_worst")}));
          }
      }
      e["validation_columns"] = {"id",   "name",     "arc",         "where",  "class",
                                 "held", "distance", "violated_by", "t_worst"};
      e["validation"] = rows;
      e["validation_total"] = total_rows;
      if (total_rows > rows.size())
        warnings.push_back("validation table: " + std::to_string(rows.size()) + " of " +
                           std::to_string(total_rows) + " rows kept (object and force rows first)");
    }
    data["execute"] = e;
  } else {
    data["execute"] = nullptr;
  }

  data["warnings"] = warnings;
  data["meta"] = {{"workdir", fs::absolute(W).lexically_normal().string()},
                  {"scene", scene_path.empty() ? Json(nullptr) : Json(scene_path.string())},
                  {"datasets", objects_root ? Json(objects_root->string()) : Json(nullptr)},
                  {"graph", graph_path.empty() ? Json(nullptr) : Json(graph_path.string())}};

  Json found = Json::array();
  for (const Json& s : data["stages"])
    if (s["present"].get<bool>()) found.push_back(s["key"]);
  summary["stages_found"] = found;
  summary["demonstrations"] = demos.size();
  summary["graph"] = data["meta"]["graph"];
  summary["graph_nodes"] = graph ? graph->nodes.size() : 0;
  summary["graph_arcs"] = graph ? graph->arcs.size() : 0;
  summary["mesh_faces"] = mesh_faces;
  summary["region_sets"] = regions.size();
  summary["replay"] = !run_file.empty();
  summary["warnings"] = warnings;
  return data;
}

}  // namespace dexpbd::app
