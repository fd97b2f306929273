// Correspondence relaxation (constraints/relaxation.hpp).
#include "dexpbd/constraints/relaxation.hpp"

#include <cmath>

#include "dexpbd/core/error.hpp"

namespace dexpbd::constraints {

namespace {

// (hand, hand frame or link) of a hand frame or a hand-link contact frame.
std::optional<std::pair<std::string, std::string>> hand_part(const FrameRef& f) {
  if (f.kind == FrameRef::Kind::kHand) return std::make_pair(f.model, f.frame);
  if (f.kind == FrameRef::Kind::kContact) {
    const auto dot = f.model.find('.');
    if (dot != std::string::npos) {
      return std::make_pair(f.model.substr(0, dot), f.model.substr(dot + 1));
    }
  }
  return std::nullopt;
}

std::optional<std::pair<std::string, std::string>> model_part(const std::string& model) {
  const auto dot = model.find('.');
  if (dot == std::string::npos) return std::nullopt;
  return std::make_pair(model.substr(0, dot), model.substr(dot + 1));
}

}  // namespace

std::optional<double> RelaxationOptions::finger_margin(const std::string& hand,
                                                       const std::string& finger) const {
  if (const auto h = hand_finger_position_margins.find(hand);
      h != hand_finger_position_margins.end()) {
    if (const auto f = h->second.find(finger); f != h->second.end()) return f->second;
  }
  if (const auto f = finger_position_margins.find(finger); f != finger_position_margins.end()) {
    return f->second;
  }
  return std::nullopt;
}

std::optional<std::string> finger_of(const FrameRef& frame) {
  const auto part = hand_part(frame);
  if (!part) return std::nullopt;
  return core::human_finger_of(part->second);
}

double frame_margin(const FrameRef& frame, PoseQuantity quantity,
                    const RelaxationOptions& options) {
  const auto part = hand_part(frame);
  if (!part) {
    const bool on_object =
        frame.kind == FrameRef::Kind::kObject ||
        (frame.kind == FrameRef::Kind::kContact && frame.model != "table");  // no hand link
    if (!on_object) return 0.0;
    return quantity == PoseQuantity::kPosition ? options.object_position_margin
                                               : options.object_orientation_margin;
  }
  if (const auto finger = core::human_finger_of(part->second)) {
    if (quantity == PoseQuantity::kOrientation) return options.finger_orientation_margin;
    const auto m = options.finger_margin(part->first, *finger);
    if (!m) {
      throw InputError("relaxation options", "no position margin for finger '" + *finger +
                                                 "' (frame " + frame.id() + ")");
    }
    return *m;
  }
  return quantity == PoseQuantity::kPosition ? options.wrist_position_margin
                                             : options.wrist_orientation_margin;
}

bool graph_joint_range(const StrategyGraph& graph, const std::string& hand, Eigen::VectorXd& lower,
                       Eigen::VectorXd& upper) {
  bool any = false;
  for (const StrategyArc& arc : graph.arcs) {
    for (const TaskConstraint& c : arc.constraints) {
      const auto* q = std::get_if<ConfigurationConstraint>(&c.value);
      if (q == nullptr || q->hand != hand) continue;
      if (!any) {
        lower = q->lower;
        upper = q->upper;
        any = true;
      } else {
        lower = lower.cwiseMin(q->lower);
        upper = upper.cwiseMax(q->upper);
      }
    }
  }
  return any;
}

RelaxationResult relax_strategy(const StrategyGraph& human, const core::HandMap& hand_map,
                                const std::string& robot_file, const RelaxationOptions& options,
                                const core::Json& relaxation_report) {
  if (human.embodiment.kind != "human") {
    throw InputError("strategy graph", "already relaxed for robot '" + human.embodiment.robot +
                                           "'; relax the human graph");
  }
  for (double m : {options.wrist_position_margin, options.wrist_orientation_margin,
                   options.finger_orientation_margin, options.object_position_margin,
                   options.object_orientation_margin}) {
    if (!std::isfinite(m) || m < 0.0)
      throw InputError("relaxation options", "margins must be >= 0");
  }
  for (const GraphHand& h : human.hands) {
    const core::HandCorrespondence* c = hand_map.find(h.name);
    if (c == nullptr) {
      throw InputError("hand map", "no robot hand for the demonstrator's hand '" + h.name + "'");
    }
    for (const std::string& finger : core::human_finger_names()) {
      if (!c->finger_mapped(finger)) continue;
      const auto m = options.finger_margin(h.name, finger);
      if (!m || !std::isfinite(*m) || *m < 0.0) {
        throw InputError("relaxation options", "finger '" + finger + "' of hand '" + h.name +
                                                   "' needs a position margin >= 0 [m]");
      }
    }
  }
  const auto mapped = [&](const std::string& hand, const std::string& part) {
    const auto finger = core::human_finger_of(part);
    return !finger || hand_map.find(hand)->finger_mapped(*finger);
  };

  RelaxationResult result;
  result.graph = human;
  const auto relax_list = [&](std::vector<TaskConstraint>& list, const std::string& where) {
    std::vector<TaskConstraint> kept;
    kept.reserve(list.size());
    for (TaskConstraint& c : list) {
      std::string reason;
      if (const auto* p = std::get_if<PoseConstraint>(&c.value)) {
        for (const FrameRef* f : {&p->a, &p->b}) {
          const auto part = hand_part(*f);
          if (part && !mapped(part->first, part->second)) {
            reason = "frame " + f->id() + ": the robot hand has no " +
                     *core::human_finger_of(part->second) + " finger";
          }
        }
      } else if (const auto* k = std::get_if<ContactConstraint>(&c.value)) {
        for (const std::string* m : {&k->a, &k->b}) {
          const auto part = model_part(*m);
          if (part && !mapped(part->first, part->second)) {
            reason =
                *m + ": the robot hand has no " + *core::human_finger_of(part->second) + " finger";
          }
        }
      } else if (const auto* f = std::get_if<ForceConstraint>(&c.value)) {
        if (!mapped(f->hand, f->channel)) {
          reason = "sensor " + f->hand + "." + f->channel + ": the robot hand has no " +
                   *core::human_finger_of(f->channel) + " finger";
        }
      } else if (std::holds_alternative<ConfigurationConstraint>(c.value)) {
        reason = "joint space: human joint angles have no counterpart in the robot's joints";
      }
      if (!reason.empty()) {
        result.dropped.push_back({c.id, where, c.name(), reason});
        continue;
      }
      if (auto* p = std::get_if<PoseConstraint>(&c.value)) {
        const double margin =
            frame_margin(p->a, p->quantity, options) + frame_margin(p->b, p->quantity, options);
        if (margin > 0.0) {
          p->region = enlarged(p->region, margin);
          c.relaxed_by = margin;
          ++result.enlarged;
          ++result.enlarged_by_type[to_string(c.type())];
        }
      }
      kept.push_back(std::move(c));
    }
    list = std::move(kept);
  };
  for (std::size_t i = 0; i < result.graph.nodes.size(); ++i) {
    relax_list(result.graph.nodes[i].constraints, "node " + std::to_string(i));
  }
  for (std::size_t i = 0; i < result.graph.arcs.size(); ++i) {
    relax_list(result.graph.arcs[i].constraints, "arc " + std::to_string(i));
  }
  result.graph.embodiment.kind = "robot";
  result.graph.embodiment.robot = hand_map.robot;
  result.graph.embodiment.robot_file = robot_file;
  result.graph.embodiment.hand_map = hand_map;
  core::Json report = relaxation_report;
  core::Json summary = to_json(result, options);
  // The graph keeps the dropped ids by reason; the names are in the command's report.
  core::Json ids = core::Json::object();
  for (const DroppedConstraint& d : result.dropped) {
    const auto colon = d.reason.find(": ");
    ids[colon == std::string::npos ? d.reason : d.reason.substr(colon + 2)].push_back(d.id);
  }
  summary.erase("dropped");
  summary["dropped_ids_by_reason"] = ids;
  report["summary"] = summary;
  result.graph.embodiment.relaxation = report;
  validate(result.graph, "relaxed strategy graph");
  return result;
}

core::Json to_json(const RelaxationResult& r, const RelaxationOptions& o) {
  core::Json dropped = core::Json::array();
  std::map<std::string, int> dropped_by_reason;
  for (const DroppedConstraint& d : r.dropped) {
    dropped.push_back({{"id", d.id}, {"where", d.where}, {"name", d.name}, {"reason", d.reason}});
    const auto colon = d.reason.find(": ");
    ++dropped_by_reason[colon == std::string::npos ? d.reason : d.reason.substr(colon + 2)];
  }
  return {{"margins",
           {{"wrist_position_m", o.wrist_position_margin},
            {"wrist_orientation_rad", o.wrist_orientation_margin},
            {"finger_orientation_rad", o.finger_orientation_margin},
            {"object_position_m", o.object_position_margin},
            {"object_orientation_rad", o.object_orientation_margin},
            {"finger_position_m", o.finger_position_margins},
            {"hand_finger_position_m", o.hand_finger_position_margins}}},
          {"enlarged", r.enlarged},
          {"enlarged_by_type", r.enlarged_by_type},
          {"dropped_count", r.dropped.size()},
          {"dropped_by_reason", dropped_by_reason},
          {"dropped", dropped},
          {"constraints_after", r.graph.num_constraints()}};
}

}  // namespace dexpbd::constraints
