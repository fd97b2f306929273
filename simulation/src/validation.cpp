// Validation of a simulated run against the strategy graph's constraints.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <variant>

#include "dexpbd/core/error.hpp"
#include "dexpbd/simulation/execution.hpp"

namespace dexpbd::simulation {
namespace {

using constraints::ContactConstraint;
using constraints::ForceConstraint;
using constraints::FrameRef;
using constraints::PoseConstraint;
using constraints::ResolvedFrame;
using constraints::TaskConstraint;
using constraints::WorldState;

bool is_hand_link_model(const constraints::StrategyGraph& graph, const std::string& model) {
  const auto dot = model.find('.');
  if (dot == std::string::npos) return false;
  const std::string hand = model.substr(0, dot);
  for (const constraints::GraphHand& h : graph.hands) {
    if (h.name == hand) return true;
  }
  return false;
}

// One constraint being checked: its class and the running worst distance.
struct Pending {
  const TaskConstraint* c = nullptr;
  ConstraintCheck check;
  std::optional<int> force_link;
};

// Instances whose object `dexpbd map` substituted (graph provenance mapping.instances:
// instance -> "OLD=NEW").
std::map<std::string, std::string> mapped_instances(const constraints::StrategyGraph& graph) {
  std::map<std::string, std::string> out;
  const core::Json& p = graph.provenance;
  if (!p.is_object() || !p.contains("mapping") || !p["mapping"].is_object() ||
      !p["mapping"].contains("instances") || !p["mapping"]["instances"].is_object())
    return out;
  for (const auto& [instance, pair] : p["mapping"]["instances"].items())
    if (pair.is_string()) out[instance] = pair.get<std::string>();
  return out;
}

// The substituted instance a pose constraint between object frames describes the geometry of
// (nullptr: none): every such constraint but the rotation of a labelled frame against its own
// start, which a new object of other geometry can make alike (positions of its frames, relative
// to the world, to the table or to contact frames transferred from the old surface, are the old
// object's shape and place).
const std::string* old_geometry(const PoseConstraint& c,
                                const std::map<std::string, std::string>& mapped) {
  const std::string* instance = nullptr;
  for (const FrameRef* f : {&c.a, &c.b}) {
    const bool object = f->kind == FrameRef::Kind::kObject && mapped.count(f->model);
    const bool contact =
        f->kind == FrameRef::Kind::kContact && (mapped.count(f->model) || mapped.count(f->frame));
    if (object || contact)
      instance = &mapped.find(mapped.count(f->model) ? f->model : f->frame)->first;
  }
  if (instance == nullptr) return nullptr;
  const bool own_rotation = c.quantity == constraints::PoseQuantity::kOrientation &&
                            c.a.kind == FrameRef::Kind::kObject &&
                            c.b.kind == FrameRef::Kind::kObject && c.a.model == c.b.model &&
                            c.a.frame == c.b.frame && c.a.start != c.b.start;
  return own_rotation ? nullptr : instance;
}

}  // namespace

std::string to_string(ConstraintClass c) {
  switch (c) {
    case ConstraintClass::kObject:
      return "object";
    case ConstraintClass::kRobot:
      return "robot";
    case ConstraintClass::kForce:
      return "force";
  }
  return "?";
}

Validation validate_run(const SimulatedRun& run, const planning::StrategyPlan& plan,
                        const constraints::StrategyGraph& graph,
                        const constraints::ConstraintEvaluator& ev,
                        const std::optional<core::SceneTable>& table,
                        const Eigen::Isometry3d& X_WRoot, const ValidationOptions& options) {
  const core::KinematicModel& robot = ev.robot();
  if (run.dof_names.size() != static_cast<std::size_t>(robot.num_dofs())) {
    throw InputError("simulated run", "has " + std::to_string(run.dof_names.size()) +
                                          " dofs, the evaluator's robot " +
                                          std::to_string(robot.num_dofs()));
  }
  if (run.segments.size() != plan.segments.size()) {
    throw InputError("simulated run", "has " + std::to_string(run.segments.size()) +
                                          " segments, the plan " +
                                          std::to_string(plan.segments.size()));
  }
  Validation v;
  const std::map<std::string, std::string> mapped =
      options.skip_old_geometry ? mapped_instances(graph) : std::map<std::string, std::string>{};
  constraints::EvaluationData data(robot);
  const auto state_at = [&](int k) {
    WorldState s;
    s.q = run.samples[k].q;
    s.X_WRoot = X_WRoot;
    for (std::size_t i = 0; i < run.object_names.size(); ++i) {
      s.X_WO[run.object_names[i]] = run.samples[k].X_WO[i];
    }
    s.table = table;
    return s;
  };
  const auto link_force = [&](int k, int link) {
    Eigen::Vector3d f = Eigen::Vector3d::Zero();
    for (const Contact& c : run.samples[k].contacts) {
      if (c.link == link) f += c.normal_force * c.n_W;
    }
    return f;
  };

  for (std::size_t si = 0; si < run.segments.size(); ++si) {
    const SegmentRun& sr = run.segments[si];
    const planning::PlanSegment& ps = plan.segments[si];
    if (ps.kind != "arc" || ps.arc < 0) continue;
    if (ps.arc >= static_cast<int>(graph.arcs.size())) {
      throw InputError("plan: segments[" + std::to_string(si) + "].arc",
                       "arc " + std::to_string(ps.arc) + " is not in the graph");
    }
    if (sr.sample_end <= sr.sample_begin) continue;
    const constraints::StrategyArc& arc = graph.arcs[ps.arc];
    const constraints::StrategyNode& node = graph.nodes[arc.to];
    std::set<int> listed;
    for (const auto* ids : {&ps.path_constraints, &ps.goal_constraints, &ps.object_constraints}) {
      listed.insert(ids->begin(), ids->end());
    }
    // The state at the segment's start (the last sample before it) poses the start frames.
    const int k_start = std::max(0, sr.sample_begin - 1);
    WorldState start = state_at(k_start);
    std::vector<Pending> along, at_end;
    const auto prepare = [&](const TaskConstraint& c, bool is_node) {
      Pending p;
      p.c = &c;
      p.check.id = c.id;
      p.check.name = c.name();
      p.check.segment = static_cast<int>(si);
      p.check.arc = ps.arc;
      p.check.node = is_node;
      p.check.node_index = is_node ? arc.to : -1;
      p.check.distance = -std::numeric_limits<double>::infinity();
      try {
        if (const PoseConstraint* pc = std::get_if<PoseConstraint>(&c.value)) {
          bool on_robot = false;
          for (const FrameRef* f : {&pc->a, &pc->b}) {
            const ResolvedFrame r = ev.resolve(f->moving());
            on_robot = on_robot || r.kind == ResolvedFrame::Kind::kRobot;
            if (f->start) {
              const std::string key = f->moving().id();
              if (!start.X_WF_start.count(key)) {
                start.X_WF_start[key] = ev.frame_pose(r, start, data);
              }
            } else {
              (void)ev.resolve(*f);
            }
          }
          p.check.cls = on_robot ? ConstraintClass::kRobot : ConstraintClass::kObject;
          if (!on_robot) {
            if (const std::string* instance = old_geometry(*pc, mapped)) {
              p.check.evaluated = false;
              p.check.note = "describes the geometry of the object '" + *instance +
                             "' was mapped from (" + mapped.at(*instance) +
                             ", dexpbd map): not a constraint on the new object";
            }
          }
        } else if (const ContactConstraint* kc = std::get_if<ContactConstraint>(&c.value)) {
          p.check.cls = is_hand_link_model(graph, kc->a) || is_hand_link_model(graph, kc->b)
                            ? ConstraintClass::kRobot
                            : ConstraintClass::kObject;
        } else if (const ForceConstraint* fc = std::get_if<ForceConstraint>(&c.value)) {
          p.check.cls = ConstraintClass::kForce;
          p.force_link = ev.force_link(*fc);
        } else {
          p.check.cls = ConstraintClass::kRobot;
          p.check.evaluated = false;
          p.check.note = "configuration constraints bound the human hand's joints";
        }
      } catch (const InputError& e) {
        p.check.evaluated = false;
        p.check.note = e.what();
      }
      (is_node ? at_end : along).push_back(std::move(p));
    };
    for (const TaskConstraint& c : arc.constraints) {
      if (!options.plan_constraints_only || listed.count(c.id)) prepare(c, false);
    }
    for (const TaskConstraint& c : node.constraints) {
      if (!options.plan_constraints_only || listed.count(c.id)) prepare(c, true);
    }
    const auto evaluate = [&](std::vector<Pending>& list, int k) {
      WorldState s = state_at(k);
      s.X_WF_start = start.X_WF_start;
      for (Pending& p : list) {
        if (!p.check.evaluated) continue;
        double d = 0.0;
        try {
          if (const PoseConstraint* pc = std::get_if<PoseConstraint>(&p.c->value)) {
            d = ev.evaluate(*pc, s, data, false).distance;
          } else if (const ContactConstraint* kc = std::get_if<ContactConstraint>(&p.c->value)) {
            d = ev.evaluate(*kc, s, data, false).distance;
          } else if (const ForceConstraint* fc = std::get_if<ForceConstraint>(&p.c->value)) {
            d = ev.evaluate(*fc, link_force(k, *p.force_link), false).distance;
          }
        } catch (const InputError& e) {
          p.check.evaluated = false;
          p.check.note = e.what();
          continue;
        }
        if (d > p.check.distance) {
          p.check.distance = d;
          p.check.t_worst = run.samples[k].t;
        }
      }
    };
    // Along the arc: the motion's samples every arc_check_step, and its last sample.
    const int motion_end = std::max(sr.sample_begin + 1, sr.sample_motion_end);
    double next_t = -std::numeric_limits<double>::infinity();
    for (int k = sr.sample_begin; k < motion_end && k < sr.sample_end; ++k) {
      const bool last = k + 1 == motion_end;
      if (run.samples[k].t + 1e-12 < next_t && !last) continue;
      next_t = run.samples[k].t + options.arc_check_step;
      evaluate(along, k);
    }
    evaluate(at_end, sr.sample_end - 1);
    for (auto* list : {&along, &at_end}) {
      for (Pending& p : *list) {
        ConstraintCheck& c = p.check;
        if (!c.evaluated) {
          c.distance = 0.0;
          ++v.skipped;
        } else {
          c.held = c.distance <= options.tolerance;
          ++v.evaluated;
          if (!c.held) ++v.violated;
          if (c.cls == ConstraintClass::kObject) {
            ++v.object_constraints;
            if (!c.held) ++v.object_violated;
          }
        }
        v.checks.push_back(std::move(c));
      }
    }
    // Object frame displacements over the arc: simulated vs the node's learned box centre.
    const WorldState end = state_at(sr.sample_end - 1);
    std::set<std::pair<std::string, std::string>> seen;
    for (const TaskConstraint& c : node.constraints) {
      const PoseConstraint* pc = std::get_if<PoseConstraint>(&c.value);
      if (pc == nullptr || pc->quantity != constraints::PoseQuantity::kPosition) continue;
      if (pc->a.kind != FrameRef::Kind::kObject || pc->a.start || !pc->b.start ||
          pc->b.kind != FrameRef::Kind::kObject || pc->b.model != pc->a.model ||
          pc->b.frame != pc->a.frame)
        continue;
      const constraints::BoxRegion* box = pc->region.get_if<constraints::BoxRegion>();
      if (box == nullptr || !seen.insert({pc->a.model, pc->a.frame}).second) continue;
      try {
        const ResolvedFrame r = ev.resolve(pc->a);
        const Eigen::Isometry3d X_W0 = ev.frame_pose(r, start, data);
        const Eigen::Isometry3d X_W1 = ev.frame_pose(r, end, data);
        FrameMotion m;
        m.arc = ps.arc;
        m.object = pc->a.model;
        m.label = pc->a.frame;
        m.simulated = X_W1.translation() - X_W0.translation();
        m.demonstrated = X_W0.linear() * box->center();
        m.has_demonstrated = true;
        v.motions.push_back(m);
      } catch (const InputError&) {
      }
    }
  }
  double worst = 0.0;
  for (const ConstraintCheck& c : v.checks) {
    if (c.cls == ConstraintClass::kObject && c.evaluated && !c.held && c.distance > worst) {
      worst = c.distance;
      v.worst_object_violation = c.name;
    }
  }
  v.success = v.object_violated == 0;
  return v;
}

core::Json to_json(const Validation& v) {
  core::Json j;
  j["success"] = v.success;
  j["evaluated"] = v.evaluated;
  j["violated"] = v.violated;
  j["object_constraints"] = v.object_constraints;
  j["object_violated"] = v.object_violated;
  j["skipped"] = v.skipped;
  j["worst_object_violation"] = v.worst_object_violation;
  core::Json checks = core::Json::array();
  for (const ConstraintCheck& c : v.checks) {
    core::Json cj = {{"id", c.id},
                     {"name", c.name},
                     {"segment", c.segment},
                     {"arc", c.arc},
                     {"where", c.node ? "node" : "arc"},
                     {"class", to_string(c.cls)},
                     {"evaluated", c.evaluated},
                     {"held", c.held},
                     {"distance", c.distance},
                     {"violated_by", c.evaluated ? std::max(0.0, c.distance) : 0.0},
                     {"t_worst", c.t_worst}};
    if (c.node) cj["node"] = c.node_index;
    if (!c.note.empty()) cj["note"] = c.note;
    checks.push_back(std::move(cj));
  }
  j["checks"] = std::move(checks);
  core::Json motions = core::Json::array();
  for (const FrameMotion& m : v.motions) {
    motions.push_back(
        {{"arc", m.arc},
         {"object", m.object},
         {"label", m.label},
         {"simulated_m", {m.simulated.x(), m.simulated.y(), m.simulated.z()}},
         {"demonstrated_m", {m.demonstrated.x(), m.demonstrated.y(), m.demonstrated.z()}}});
  }
  j["frame_motions"] = std::move(motions);
  return j;
}

}  // namespace dexpbd::simulation
