#include "dexpbd/mapping/graph_mapping.hpp"

#include <array>
#include <map>
#include <set>

#include "dexpbd/core/error.hpp"

namespace dexpbd::mapping {
namespace {

using constraints::FrameRef;

struct Substitution {
  std::string old_id, new_id;
  std::shared_ptr<const core::ObjectModel> old_object, new_object;
  Surface old_surface, new_surface;
  SurfaceMap map;
  std::set<std::string> instances;
  std::map<std::array<double, 7>, FrameTransfer> transfers;  // by the old X_MF
  std::set<std::string> missing_labels;
  int object_frames = 0, contact_frames = 0;
};

std::array<double, 7> key_of(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  return {
      X.translation().x(), X.translation().y(), X.translation().z(), q.w(), q.x(), q.y(), q.z()};
}

std::string labels_of(const core::ObjectModel& o) {
  std::string s;
  for (const core::ObjectFrame& f : o.frames) s += (s.empty() ? "" : ", ") + f.label;
  return s;
}

}  // namespace

ObjectSubstitution parse_substitution(const std::string& text, const std::string& where) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size() ||
      text.find('=', eq + 1) != std::string::npos)
    throw InputError(
        where, "expected OLD=NEW (object ids, e.g. 031_spoon=033_spatula), got '" + text + "'");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

GraphMappingResult map_strategy_graph(const constraints::StrategyGraph& graph,
                                      const std::vector<ObjectSubstitution>& substitutions,
                                      core::ObjectLibrary& objects,
                                      const GraphMappingOptions& options,
                                      const std::string& where) {
  if (substitutions.empty()) throw InputError(where, "no object substitution given");
  std::vector<Substitution> subs;
  std::map<std::string, std::size_t> by_instance;
  std::set<std::string> seen_old;
  for (const ObjectSubstitution& s : substitutions) {
    if (!seen_old.insert(s.old_id).second)
      throw InputError(where, "object '" + s.old_id + "' substituted twice");
    Substitution sub;
    sub.old_id = s.old_id;
    sub.new_id = s.new_id;
    for (const constraints::GraphObject& o : graph.objects)
      if (o.object_id == s.old_id) sub.instances.insert(o.name);
    if (sub.instances.empty()) {
      std::string used;
      for (const constraints::GraphObject& o : graph.objects)
        used += (used.empty() ? "" : ", ") + o.object_id;
      throw InputError(where, "the graph has no instance of object '" + s.old_id +
                                  "' (its objects: " + used + ")");
    }
    sub.old_object = objects.get(s.old_id);
    sub.new_object = objects.get(s.new_id);
    for (const std::string& i : sub.instances) by_instance[i] = subs.size();
    subs.push_back(std::move(sub));
  }
  for (Substitution& s : subs) {
    s.old_surface = prepare_surface(
        *s.old_object->mesh, (s.old_object->directory / "mesh.ply").string(), options.surface);
    s.new_surface = prepare_surface(
        *s.new_object->mesh, (s.new_object->directory / "mesh.ply").string(), options.surface);
    s.map = compute_correspondence(s.old_surface, s.new_surface, options.correspondence);
  }

  GraphMappingResult result;
  result.graph = graph;
  int dropped = 0;
  // Returns false when the frame needs a label the new object lacks (constraint to be dropped).
  const auto map_frame = [&](FrameRef& f, const std::string& at) -> bool {
    if (f.kind == FrameRef::Kind::kObject) {
      const auto it = by_instance.find(f.model);
      if (it == by_instance.end()) return true;
      Substitution& s = subs[it->second];
      ++s.object_frames;
      if (f.frame == "origin" || s.new_object->find_frame(f.frame)) return true;
      if (!options.drop_missing_labels)
        throw InputError(where, at + " '" + f.id() + "': object '" + s.new_id +
                                    "' has no frame labelled '" + f.frame +
                                    "' (its labels: " + labels_of(*s.new_object) + ")");
      s.missing_labels.insert(f.frame);
      return false;
    }
    if (f.kind == FrameRef::Kind::kContact) {
      const auto it = by_instance.find(f.model);
      if (it == by_instance.end()) return true;  // the contact point lies on the other model
      Substitution& s = subs[it->second];
      ++s.contact_frames;
      const auto key = key_of(f.X_MF);
      auto t = s.transfers.find(key);
      if (t == s.transfers.end())
        t = s.transfers
                .emplace(key,
                         transfer_frame(f.X_MF, s.old_surface.mesh, s.new_surface.mesh, s.map, at))
                .first;
      f.X_MF = t->second.X_OF;
    }
    return true;
  };
  const auto map_list = [&](std::vector<constraints::TaskConstraint>& list, const std::string& at) {
    std::vector<constraints::TaskConstraint> kept;
    kept.reserve(list.size());
    for (std::size_t i = 0; i < list.size(); ++i) {
      constraints::TaskConstraint& c = list[i];
      bool keep = true;
      if (auto* pose = std::get_if<constraints::PoseConstraint>(&c.value)) {
        const std::string w = at + ".constraints[" + std::to_string(i) + "]";
        keep = map_frame(pose->a, w + ".a") && keep;
        keep = map_frame(pose->b, w + ".b") && keep;
      }
      if (keep)
        kept.push_back(std::move(c));
      else
        ++dropped;
    }
    list = std::move(kept);
  };
  for (std::size_t n = 0; n < result.graph.nodes.size(); ++n)
    map_list(result.graph.nodes[n].constraints, "nodes[" + std::to_string(n) + "]");
  for (std::size_t a = 0; a < result.graph.arcs.size(); ++a)
    map_list(result.graph.arcs[a].constraints, "arcs[" + std::to_string(a) + "]");

  // Instances: the new object id, start poses placing the new com frame where the old one was.
  for (constraints::GraphObject& o : result.graph.objects) {
    const auto it = by_instance.find(o.name);
    if (it == by_instance.end()) continue;
    const Substitution& s = subs[it->second];
    for (Eigen::Isometry3d& X : o.X_WO_start) X = substituted_pose(X, *s.old_object, *s.new_object);
    o.object_id = s.new_id;
  }

  core::Json report = core::Json::array();
  for (const Substitution& s : subs) {
    core::Json r;
    r["old"] = s.old_id;
    r["new"] = s.new_id;
    r["instances"] = s.instances;
    r["method"] = to_string(s.map.method);
    r["correspondence_seconds"] = s.map.seconds;
    r["topology_old"] = to_json(s.old_surface.topology);
    r["topology_new"] = to_json(s.new_surface.topology);
    r["repaired_old"] = s.old_surface.repaired;
    r["repaired_new"] = s.new_surface.repaired;
    r["object_frame_references"] = s.object_frames;
    r["contact_frame_references"] = s.contact_frames;
    r["missing_labels"] = s.missing_labels;
    core::Json t = core::Json::array();
    for (const auto& [key, transfer] : s.transfers) {
      core::Json e = to_json(transfer);
      Eigen::Isometry3d X_old = Eigen::Isometry3d::Identity();
      X_old.translation() = Eigen::Vector3d(key[0], key[1], key[2]);
      X_old.linear() = Eigen::Quaterniond(key[3], key[4], key[5], key[6]).toRotationMatrix();
      e["X_OF_old"] = core::pose_to_json(X_old);
      t.push_back(e);
    }
    r["contact_frames"] = t;
    report.push_back(r);
  }
  result.report["substitutions"] = report;
  result.report["dropped_constraints"] = dropped;
  result.report["constraints_before"] = graph.num_constraints();
  result.report["constraints_after"] = result.graph.num_constraints();
  if (!result.graph.provenance.is_object()) result.graph.provenance = core::Json::object();
  // Instances whose object was substituted, by this or an earlier mapping: their learned object
  // constraints describe the old geometry (simulation validation skips those, docs/mapping.md).
  core::Json instances = core::Json::object();
  if (graph.provenance.contains("mapping") && graph.provenance["mapping"].is_object() &&
      graph.provenance["mapping"].contains("instances") &&
      graph.provenance["mapping"]["instances"].is_object())
    instances = graph.provenance["mapping"]["instances"];
  for (const Substitution& s : subs)
    for (const std::string& i : s.instances)
      instances[i] = instances.contains(i) ? instances[i].get<std::string>() + "=" + s.new_id
                                           : s.old_id + "=" + s.new_id;
  result.graph.provenance["mapping"] = {{"substitutions", core::Json::array()},
                                        {"instances", instances},
                                        {"method", to_string(options.correspondence.method)},
                                        {"seed", options.correspondence.seed},
                                        {"dropped_constraints", dropped}};
  for (const Substitution& s : subs)
    result.graph.provenance["mapping"]["substitutions"].push_back(s.old_id + "=" + s.new_id);
  constraints::validate(result.graph, where);
  return result;
}

Eigen::Isometry3d substituted_pose(const Eigen::Isometry3d& X_WO,
                                   const core::ObjectModel& old_object,
                                   const core::ObjectModel& new_object) {
  return X_WO * old_object.frame("com").X_OF * new_object.frame("com").X_OF.inverse();
}

SceneMappingResult map_scene(const core::Scene& scene,
                             const std::vector<ObjectSubstitution>& substitutions,
                             core::ObjectLibrary& objects, const std::string& where) {
  SceneMappingResult result;
  result.scene = scene;
  for (const ObjectSubstitution& sub : substitutions) {
    std::shared_ptr<const core::ObjectModel> old_object, new_object;
    try {
      old_object = objects.get(sub.old_id);
      new_object = objects.get(sub.new_id);
    } catch (const InputError& e) {
      throw InputError(where + ": " + sub.old_id + "=" + sub.new_id, e.what());
    }
    bool found = false;
    for (core::SceneObject& o : result.scene.objects) {
      if (o.object != sub.old_id) continue;
      o.object = sub.new_id;
      o.X_WO = substituted_pose(o.X_WO, *old_object, *new_object);
      result.substituted.push_back(o.name);
      found = true;
    }
    if (!found)
      throw InputError(where + ": " + sub.old_id + "=" + sub.new_id,
                       "the scene has no instance of object '" + sub.old_id + "'");
  }
  return result;
}

}  // namespace dexpbd::mapping
