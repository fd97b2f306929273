#include "dexpbd/planning/strategy_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <variant>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/ik.hpp"
#include "dexpbd/core/robot_loader.hpp"
#include "dexpbd/core/se3.hpp"
#include "dexpbd/planning/contact_projection.hpp"
#include "point_jacobian.hpp"
#include "state_collision.hpp"

namespace dexpbd::planning {
namespace {

using constraints::ContactConstraint;
using constraints::FrameRef;
using constraints::PoseConstraint;
using constraints::ResolvedFrame;
using constraints::StrategyGraph;
using constraints::TaskConstraint;
using constraints::WorldState;
using Clock = std::chrono::steady_clock;

constexpr char kWhere[] = "plan_strategy";
constexpr int kRepairRounds = 3;  // contact projection / re-projection rounds of a goal repair

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The links rigidly attached to `link` (joined to it by fixed joints only; itself included):
// one body in physics, so a contact the link may make, they may make too (the Allegro's
// fingertip link_3.0_tip and its distal phalanx link_3.0).
std::vector<int> rigidly_attached_links(const core::KinematicModel& robot, int link) {
  const auto body_root = [&](int l) {
    while (true) {
      const int j = robot.links()[static_cast<std::size_t>(l)].parent_joint;
      if (j < 0 || robot.joints()[static_cast<std::size_t>(j)].is_movable()) return l;
      l = robot.joints()[static_cast<std::size_t>(j)].parent_link;
    }
  };
  const int root = body_root(link);
  std::vector<int> out;
  for (int l = 0; l < robot.num_links(); ++l)
    if (body_root(l) == root) out.push_back(l);
  return out;
}

// "right.index_distal" -> ("right", "index_distal") when the prefix is one of the graph's hands.
std::optional<std::pair<std::string, std::string>> hand_link_model(const StrategyGraph& graph,
                                                                   const std::string& model) {
  const auto dot = model.find('.');
  if (dot == std::string::npos) return std::nullopt;
  const std::string hand = model.substr(0, dot);
  for (const constraints::GraphHand& h : graph.hands) {
    if (h.name == hand) return std::make_pair(hand, model.substr(dot + 1));
  }
  return std::nullopt;
}

const ContactConstraint* as_contact(const TaskConstraint& c) {
  return std::get_if<ContactConstraint>(&c.value);
}
const PoseConstraint* as_pose(const TaskConstraint& c) {
  return std::get_if<PoseConstraint>(&c.value);
}

bool uses_start_frame(const TaskConstraint& c) {
  const PoseConstraint* p = as_pose(c);
  return p != nullptr && (p->a.start || p->b.start);
}

// The world state of one arc: objects, held objects, pushed objects, start frames.
struct ArcWorld {
  WorldState before;  // at the arc's start (objects as they are during the arc)
  WorldState after;   // at its end (pushed objects at their predicted poses)
  std::vector<HeldObject> held;
  std::set<std::string> pushed;   // free objects the robot touches and moves in this arc
  std::set<std::string> touched;  // free objects the robot touches (pushed included)
  std::vector<std::pair<int, std::string>> allowed;  // (link, object) contact pairs
  std::vector<std::pair<std::string, std::string>> allowed_names;
  std::vector<int> touch_links;  // links of the hands holding objects
};

// The constraints of one arc, split for planning.
struct ArcConstraintSets {
  std::vector<const TaskConstraint*> path;    // arc constraints planned along the path
  std::vector<const TaskConstraint*> goal;    // node constraints planned at the goal
  std::vector<const TaskConstraint*> next;    // next arc's, planned at the goal (no start frames)
  std::vector<const TaskConstraint*> object;  // not planned (object, force, pushed-object)
};

std::vector<ProjectionConstraint> projection_constraints(
    const std::vector<const TaskConstraint*>& cs) {
  std::vector<ProjectionConstraint> out;
  out.reserve(cs.size());
  for (const TaskConstraint* c : cs) {
    if (const PoseConstraint* p = as_pose(*c)) {
      out.emplace_back(p);
    } else if (const ContactConstraint* k = as_contact(*c)) {
      out.emplace_back(k);
    }
  }
  return out;
}

class Planner {
 public:
  Planner(const StrategyGraph& graph, const PlanningWorld& world,
          const StrategyPlanningOptions& options)
      : graph_(graph),
        world_(world),
        ev_(world.evaluator()),
        robot_(world.robot()),
        options_(options),
        data_(world.robot()),
        rng_(options.seed) {
    last_arc_ = options.last_arc < 0 ? static_cast<int>(graph.arcs.size()) - 1 : options.last_arc;
    const auto hand_map = graph.embodiment.hand_map;
    hands_ = *hand_map;
  }

  StrategyPlan run() {
    t0_ = Clock::now();
    plan_.seed = options_.seed;
    for (int d = 0; d < robot_.num_dofs(); ++d) plan_.dof_names.push_back(robot_.dof_name(d));

    WorldState scene;
    scene.q = world_.q_start();
    scene.X_WRoot = world_.scene().robot->X_WB;
    for (const core::SceneObject& o : world_.scene().objects) scene.X_WO[o.name] = o.X_WO;
    scene.table = world_.scene().table;

    // Approach: move to a configuration satisfying the first arc's start-independent path
    // constraints when the scene's configuration does not.
    std::optional<PlanSegment> approach = plan_approach(scene);
    if (!plan_.message.empty()) return finish();
    if (approach) {
      scene.q = approach->waypoints.back();
      plan_.segments.push_back(std::move(*approach));
    }

    const int first = options_.first_arc;
    const int n = last_arc_ - first + 1;
    std::vector<ArcAttempt> arcs(n);
    arcs[0].start = scene;
    int k = 0;
    while (k < n) {
      ArcAttempt& a = arcs[k];
      const int arc = first + k;
      if (seconds_since(t0_) > options_.time_limit) {
        ++plan_.wall_clock_stops;
        fail_message("time limit " + std::to_string(options_.time_limit) + " s reached in arc " +
                     std::to_string(arc) +
                     (a.message.empty() ? "" : " (last failure: " + a.message + ")"));
        break;
      }
      if (!a.prepared) prepare(arc, a);
      if (plan_arc(arc, a)) {
        if (k + 1 < n) {
          arcs[k + 1] = ArcAttempt{};
          arcs[k + 1].start = a.end_state;
        }
        ++k;
        continue;
      }
      // Arc failed after all its goal rounds: backtrack to the previous arc's next goal.
      if (k > 0 && plan_.backtracks < options_.max_backtracks) {
        ++plan_.backtracks;
        arcs[k] = ArcAttempt{};
        --k;
        continue;
      }
      if (plan_.message.empty()) plan_.message = a.message;
      break;
    }
    // Segments and subgoals of the arcs that were planned, in order.
    for (int i = 0; i < n; ++i) {
      const int arc = first + i;
      SubgoalResult s;
      s.node = graph_.arcs[arc].to;
      s.name = graph_.nodes[s.node].name;
      s.reached = i < k;
      plan_.subgoals.push_back(s);
      if (s.reached) {
        arcs[i].segment.attempts = arcs[i].rounds_total;
        plan_.segments.push_back(arcs[i].segment);
        ++plan_.subgoals_reached;
      }
    }
    plan_.success = k == n;
    if (plan_.success) plan_.message = "all " + std::to_string(n) + " arcs planned";
    return finish();
  }

 private:
  struct ArcAttempt {
    bool prepared = false;
    WorldState start;
    ArcWorld world;
    ArcConstraintSets sets;
    std::vector<ProjectionConstraint> path, goal;   // projection forms
    std::vector<const TaskConstraint*> goal_tasks;  // goal's TaskConstraints (goal order)
    std::vector<Eigen::VectorXd> goals;             // sampled, not yet tried
    std::vector<int> dofs;                          // planned dofs
    // Goal contacts with pushed objects, tightened (pressing()); shared: attempts are copied.
    std::vector<std::shared_ptr<const TaskConstraint>> pressed;
    bool press_tried = false;  // press_path tried (once per entry from the previous arc)
    int rounds = 0;            // goal rounds since the last (re)entry
    int rounds_total = 0;      // including earlier entries
    PlanSegment segment;
    WorldState end_state;
    std::string message;
  };

  bool active(const TaskConstraint& c) const {
    return !options_.active_constraints || options_.active_constraints->count(c.id) > 0;
  }

  // Whether a frame moves with the robot in a state with these held objects.
  bool frame_moves(const FrameRef& f, const std::map<std::string, constraints::Attachment>& att,
                   const std::string& where) const {
    if (f.start) return false;
    const ResolvedFrame r = ev_.resolve(f);
    (void)where;
    if (r.kind == ResolvedFrame::Kind::kRobot) return true;
    return r.kind == ResolvedFrame::Kind::kObject && att.count(r.object) > 0;
  }
  bool contact_model_moves(const std::string& model,
                           const std::map<std::string, constraints::Attachment>& att) const {
    return hand_link_model(graph_, model).has_value() || att.count(model) > 0;
  }
  // Objects a constraint involves (by instance name), for the pushed-object rule.
  std::set<std::string> objects_of(const TaskConstraint& c) const {
    std::set<std::string> out;
    const auto add_frame = [&](const FrameRef& f) {
      if (f.kind == FrameRef::Kind::kObject) out.insert(f.model);
      if (f.kind == FrameRef::Kind::kContact) {
        if (!hand_link_model(graph_, f.model) && f.model != "table") out.insert(f.model);
        if (!hand_link_model(graph_, f.frame) && f.frame != "table") out.insert(f.frame);
      }
    };
    if (const PoseConstraint* p = as_pose(c)) {
      add_frame(p->a);
      add_frame(p->b);
    } else if (const ContactConstraint* k = as_contact(c)) {
      for (const std::string* m : {&k->a, &k->b}) {
        if (!hand_link_model(graph_, *m) && *m != "table") out.insert(*m);
      }
    }
    return out;
  }
  // Planned in a state with `att` held: a frame (or contact model) moves with the robot.
  bool planned(const TaskConstraint& c,
               const std::map<std::string, constraints::Attachment>& att) const {
    if (const PoseConstraint* p = as_pose(c)) {
      return frame_moves(p->a, att, "") || frame_moves(p->b, att, "");
    }
    if (const ContactConstraint* k = as_contact(c)) {
      return contact_model_moves(k->a, att) || contact_model_moves(k->b, att);
    }
    if (std::holds_alternative<constraints::ConfigurationConstraint>(c.value)) {
      throw InputError(kWhere, "constraint " + std::to_string(c.id) + " " + c.name() +
                                   ": configuration constraints bound the human hand; relax the "
                                   "graph for the robot first (dexpbd relax)");
    }
    return false;  // force constraints: physics
  }

  // Which objects arc `arc` holds, by hand: >= 2 contacts of one hand with the object, one of
  // them a thumb link, and no contact of the object with the table or another object.
  std::map<std::string, std::string> held_by(int arc) const {
    std::map<std::string, std::string> out;
    const constraints::StrategyArc& a = graph_.arcs[arc];
    std::map<std::pair<std::string, std::string>, std::pair<int, bool>> counts;
    std::set<std::string> resting;
    for (const TaskConstraint& c : a.constraints) {
      const ContactConstraint* k = as_contact(c);
      if (k == nullptr) continue;
      const auto ha = hand_link_model(graph_, k->a), hb = hand_link_model(graph_, k->b);
      if (ha && !hb) {
        auto& e = counts[{k->b, ha->first}];
        ++e.first;
        e.second = e.second || ha->second.rfind("thumb", 0) == 0;
      } else if (hb && !ha) {
        auto& e = counts[{k->a, hb->first}];
        ++e.first;
        e.second = e.second || hb->second.rfind("thumb", 0) == 0;
      } else if (!ha && !hb) {
        resting.insert(k->a);
        resting.insert(k->b);
      }
    }
    for (const auto& [key, e] : counts) {
      const auto& [object, hand] = key;
      if (object == "table" || resting.count(object)) continue;
      if (e.first >= 2 && e.second && !out.count(object)) out[object] = hand;
    }
    return out;
  }

  // The predicted pose of a pushed object at `node`: the node's position and orientation
  // constraints of an object frame relative to its own start frame, at their box centres.
  std::optional<Eigen::Isometry3d> predict(const std::string& object, int node,
                                           const WorldState& before) {
    const PoseConstraint* pos = nullptr;
    const PoseConstraint* rot = nullptr;
    for (const TaskConstraint& c : graph_.nodes[node].constraints) {
      const PoseConstraint* p = as_pose(c);
      if (p == nullptr || p->a.kind != FrameRef::Kind::kObject || p->a.model != object ||
          p->a.start || !p->b.start || p->b.kind != FrameRef::Kind::kObject ||
          p->b.model != object || p->b.frame != p->a.frame)
        continue;
      if (p->region.get_if<constraints::BoxRegion>() == nullptr) continue;
      if (p->quantity == constraints::PoseQuantity::kPosition && pos == nullptr) pos = p;
      if (p->quantity == constraints::PoseQuantity::kOrientation && rot == nullptr &&
          (pos == nullptr || pos->a.frame == p->a.frame))
        rot = p;
    }
    if (pos == nullptr || rot == nullptr || pos->a.frame != rot->a.frame) return std::nullopt;
    const ResolvedFrame f = ev_.resolve(pos->a);  // X_LF = X_OF
    const Eigen::Isometry3d X_WB = before.X_WO.at(object) * f.X_LF;
    Eigen::Isometry3d X_BA = Eigen::Isometry3d::Identity();
    X_BA.translation() = pos->region.get_if<constraints::BoxRegion>()->center();
    const Eigen::Vector3d r = rot->region.get_if<constraints::BoxRegion>()->center();
    if (r.norm() > 0.0) X_BA.linear() = Eigen::AngleAxisd(r.norm(), r.normalized()).matrix();
    const Eigen::Isometry3d X = X_WB * X_BA * f.X_LF.inverse();
    return options_.support_pivot ? on_support(object, before.X_WO.at(object), X) : X;
  }

  Eigen::Isometry3d on_support(const std::string& object, const Eigen::Isometry3d& X0,
                               const Eigen::Isometry3d& X1) const {
    const auto& table = world_.scene().table;
    const auto model = world_.object_model(object);
    if (!table || !model) return X1;
    return keep_on_support(*model, *table, X0, X1, options_.support_tolerance);
  }

  // A goal contact of a hand link with an object the arc pushes, with the contact threshold
  // tightened to push_contact_threshold (a copy owned by the attempt, same id); other
  // constraints as they are.
  const TaskConstraint* pressing(const TaskConstraint& c, const ArcWorld& w, ArcAttempt& a) {
    const ContactConstraint* k = as_contact(c);
    if (k == nullptr || options_.push_contact_threshold <= 0.0 ||
        k->threshold <= options_.push_contact_threshold)
      return &c;
    const bool pushes = (hand_link_model(graph_, k->a) && w.pushed.count(k->b)) ||
                        (hand_link_model(graph_, k->b) && w.pushed.count(k->a));
    if (!pushes) return &c;
    auto copy = std::make_shared<TaskConstraint>(c);
    std::get<ContactConstraint>(copy->value).threshold = options_.push_contact_threshold;
    a.pressed.push_back(copy);
    return copy.get();
  }

  void prepare(int arc, ArcAttempt& a) {
    a.prepared = true;
    const constraints::StrategyArc& sa = graph_.arcs[arc];
    ArcWorld& w = a.world;
    w.before = a.start;
    w.before.attached.clear();
    w.before.X_WF_start.clear();
    // Objects held in this arc: attached to the hand's palm at their pose at the arc's start.
    data_.fk_valid = false;
    for (const auto& [object, hand] : held_by(arc)) {
      const core::HandCorrespondence* h = hands_.find(hand);
      const auto palm = h != nullptr ? h->links.find("palm")
                                     : std::map<std::string, std::string>::const_iterator{};
      if (h == nullptr || palm == h->links.end()) {
        throw InputError(
            kWhere, "hand map: hand '" + hand + "' has no palm link to hold '" + object + "' with");
      }
      HeldObject held;
      held.object = object;
      held.hand = hand;
      held.link_name = palm->second;
      held.link = robot_.link_index(palm->second);
      core::KinematicData kd(robot_);
      kd.X_WRoot = w.before.X_WRoot;
      core::forward_kinematics(robot_, kd, w.before.q);
      const Eigen::Isometry3d X_WO =
          w.before.X_WO.count(object) ? w.before.X_WO.at(object) : Eigen::Isometry3d::Identity();
      held.X_LO = kd.X_WL[held.link].inverse() * X_WO;
      w.before.attached[object] = constraints::Attachment{held.link, held.X_LO};
      for (const int link : hand_links(robot_, *h)) w.touch_links.push_back(link);
      w.held.push_back(held);
    }
    for (const HeldObject& h : w.held) w.before.X_WO.erase(h.object);
    // Objects the robot touches in this arc or at its target node (contacts of hand links with
    // free objects): those links may touch them.
    std::vector<const TaskConstraint*> contact_sources;
    for (const TaskConstraint& c : sa.constraints) contact_sources.push_back(&c);
    for (const TaskConstraint& c : graph_.nodes[sa.to].constraints) contact_sources.push_back(&c);
    for (const TaskConstraint* cp : contact_sources) {
      const ContactConstraint* k = as_contact(*cp);
      if (k == nullptr) continue;
      for (int side = 0; side < 2; ++side) {
        const std::string& m = side == 0 ? k->a : k->b;
        const std::string& o = side == 0 ? k->b : k->a;
        const auto hl = hand_link_model(graph_, m);
        if (!hl || o == "table" || hand_link_model(graph_, o) || w.before.attached.count(o))
          continue;
        w.touched.insert(o);
        const core::HandCorrespondence* h = hands_.find(hl->first);
        if (h == nullptr) continue;
        const auto link = h->links.find(hl->second);
        if (link == h->links.end()) continue;
        for (const int l : rigidly_attached_links(robot_, robot_.link_index(link->second))) {
          const std::pair<int, std::string> pair(l, o);
          if (std::find(w.allowed.begin(), w.allowed.end(), pair) != w.allowed.end()) continue;
          w.allowed.push_back(pair);
          w.allowed_names.emplace_back(robot_.links()[static_cast<std::size_t>(l)].name, o);
        }
      }
    }
    // Start frames of the arc's and its target node's constraints, posed at the arc's start.
    const auto add_start = [&](const FrameRef& f) {
      if (!f.start) return;
      const FrameRef m = f.moving();
      const std::string key = m.id();
      if (w.before.X_WF_start.count(key)) return;
      w.before.X_WF_start[key] = ev_.frame_pose(ev_.resolve(m), w.before, data_);
    };
    for (const auto* list : {&sa.constraints, &graph_.nodes[sa.to].constraints}) {
      for (const TaskConstraint& c : *list) {
        if (!active(c)) continue;
        if (const PoseConstraint* p = as_pose(c)) {
          add_start(p->a);
          add_start(p->b);
        }
      }
    }
    // The state at the goal: pushed objects at their predicted poses.
    w.after = w.before;
    if (options_.predict_object_motion) {
      for (const std::string& o : w.touched) {
        if (!w.before.X_WO.count(o)) continue;
        const auto X = predict(o, sa.to, w.before);
        if (!X) continue;
        const Eigen::Isometry3d delta = w.before.X_WO.at(o).inverse() * *X;
        const double moved = delta.translation().norm();
        const double turned = Eigen::AngleAxisd(delta.linear()).angle();
        if (moved > 1e-3 || turned > 1e-2) {
          w.pushed.insert(o);
          w.after.X_WO[o] = *X;
        }
      }
    }
    // Links that only touch an object (it is not pushed) stop at its surface: their pairs are
    // collision-checked again, so a reach does not shove the object it reaches for.
    if (options_.touch_without_penetration) {
      std::vector<std::pair<int, std::string>> allowed;
      std::vector<std::pair<std::string, std::string>> names;
      for (std::size_t i = 0; i < w.allowed.size(); ++i) {
        if (!w.pushed.count(w.allowed[i].second)) continue;
        allowed.push_back(w.allowed[i]);
        names.push_back(w.allowed_names[i]);
      }
      w.allowed = std::move(allowed);
      w.allowed_names = std::move(names);
    }
    // Constraint sets.
    const auto relates_pushed = [&](const TaskConstraint& c) {
      for (const std::string& o : objects_of(c))
        if (w.pushed.count(o)) return true;
      return false;
    };
    for (const TaskConstraint& c : sa.constraints) {
      if (!active(c)) continue;
      if (planned(c, w.before.attached) && !relates_pushed(c)) {
        a.sets.path.push_back(&c);
      } else {
        a.sets.object.push_back(&c);
      }
    }
    for (const TaskConstraint& c : graph_.nodes[sa.to].constraints) {
      if (!active(c)) continue;
      if (planned(c, w.before.attached)) {
        a.sets.goal.push_back(pressing(c, w, a));
      } else {
        a.sets.object.push_back(&c);
      }
    }
    // The goal starts the next arc: its start-frame-free planned constraints, unless they
    // concern an object that arc holds but this one does not (q-independent here).
    if (arc + 1 < static_cast<int>(graph_.arcs.size()) && arc + 1 <= last_arc_) {
      const auto next_held = held_by(arc + 1);
      for (const TaskConstraint& c : graph_.arcs[arc + 1].constraints) {
        if (!active(c) || uses_start_frame(c)) continue;
        bool newly_held = false;
        for (const std::string& o : objects_of(c))
          newly_held = newly_held || (next_held.count(o) && !w.before.attached.count(o));
        if (newly_held) continue;
        if (planned(c, w.before.attached)) a.sets.next.push_back(&c);
      }
    }
    a.path = projection_constraints(a.sets.path);
    {
      std::vector<const TaskConstraint*> all = a.sets.path;
      all.insert(all.end(), a.sets.goal.begin(), a.sets.goal.end());
      all.insert(all.end(), a.sets.next.begin(), a.sets.next.end());
      a.dofs = dofs_of(all, w.before.attached);
    }
    a.goal_tasks = a.sets.goal;
    for (const TaskConstraint* c : a.sets.path) a.goal_tasks.push_back(c);
    for (const TaskConstraint* c : a.sets.next) a.goal_tasks.push_back(c);
    // Pushed-object constraints of the path were left out of the path; the goal includes them.
    a.goal = projection_constraints(a.goal_tasks);

    PlanSegment& s = a.segment;
    s.kind = "arc";
    s.arc = arc;
    s.from = sa.from;
    s.to = sa.to;
    s.held = w.held;
    s.X_WO = w.before.X_WO;
    s.X_WO_after = w.after.X_WO;
    s.X_WF_start = w.before.X_WF_start;
    s.allowed_contacts = w.allowed_names;
    for (const TaskConstraint* c : a.sets.path) s.path_constraints.push_back(c->id);
    for (const TaskConstraint* c : a.sets.goal) s.goal_constraints.push_back(c->id);
    for (const TaskConstraint* c : a.sets.next) s.goal_constraints.push_back(c->id);
    for (const TaskConstraint* c : a.sets.object) s.object_constraints.push_back(c->id);
  }

  // Robot links a constraint moves with (frames on the robot, held objects' links, hand links
  // of contacts), given the held objects.
  void links_of(const TaskConstraint& c, const std::map<std::string, constraints::Attachment>& att,
                std::set<int>& links) const {
    const auto add = [&](const ResolvedFrame& r) {
      if (r.kind == ResolvedFrame::Kind::kRobot) links.insert(r.link);
      if (r.kind == ResolvedFrame::Kind::kObject && att.count(r.object))
        links.insert(att.at(r.object).link);
    };
    if (const PoseConstraint* p = as_pose(c)) {
      if (!p->a.start) add(ev_.resolve(p->a));
      if (!p->b.start) add(ev_.resolve(p->b));
    } else if (const ContactConstraint* k = as_contact(c)) {
      for (const std::string* m : {&k->a, &k->b}) {
        if (const auto hl = hand_link_model(graph_, *m)) {
          const core::HandCorrespondence* h = hands_.find(hl->first);
          if (h != nullptr) {
            const auto l = h->links.find(hl->second);
            if (l != h->links.end()) links.insert(robot_.link_index(l->second));
          }
        } else if (att.count(*m)) {
          links.insert(att.at(*m).link);
        }
      }
    }
  }
  // The dofs on the support paths of those links: what the arc plans (the rest stays put).
  std::vector<int> dofs_of(const std::vector<const TaskConstraint*>& cs,
                           const std::map<std::string, constraints::Attachment>& att) const {
    std::set<int> links;
    for (const TaskConstraint* c : cs) links_of(*c, att, links);
    for (const auto& [object, a] : att) links.insert(a.link);
    std::set<int> dofs;
    for (const int l : links) {
      for (const int j : robot_.support_joints(l)) {
        const int d = robot_.joints()[static_cast<std::size_t>(j)].dof;
        if (d >= 0) dofs.insert(d);
      }
    }
    return {dofs.begin(), dofs.end()};
  }

  void add_statistics(const std::vector<const TaskConstraint*>& cs,
                      const std::vector<ConstraintStatistics>& stats) {
    for (std::size_t i = 0; i < cs.size() && i < stats.size(); ++i) {
      ConstraintPlanningStatistics& s = statistics_[cs[i]->id];
      s.id = cs[i]->id;
      if (s.name.empty()) s.name = cs[i]->name();
      s.attempts += stats[i].attempts;
      s.failures += stats[i].failures;
    }
  }
  std::vector<const TaskConstraint*> pose_contact_only(
      const std::vector<const TaskConstraint*>& cs) const {
    std::vector<const TaskConstraint*> out;
    for (const TaskConstraint* c : cs)
      if (as_pose(*c) || as_contact(*c)) out.push_back(c);
    return out;
  }

  double remaining() const { return options_.time_limit - seconds_since(t0_); }

  // The configured motion planner on an arc's (or the approach's) problem.
  CbirrtResult connect(const CbirrtProblem& p) {
    const double limit = std::max(1e-3, std::min(options_.arc_time_limit, remaining()));
    if (options_.motion_planner == StrategyPlanningOptions::MotionPlanner::kOmplBaseline) {
      OmplBaselineOptions o = options_.ompl;
      o.seed = rng_();
      o.time_limit = limit;
      CbirrtResult r = plan_ompl_baseline(p, o);
      if (r.status == CbirrtStatus::kTimeout) ++plan_.wall_clock_stops;
      return r;
    }
    CbirrtOptions o = options_.cbirrt;
    o.seed = rng_();
    o.time_limit = limit;
    CbirrtResult r = plan_cbirrt(p, o);
    if (r.status == CbirrtStatus::kTimeout) ++plan_.wall_clock_stops;
    return r;
  }

  // Goal rounds and tree searches until the arc is planned or its rounds are used up.
  bool plan_arc(int arc, ArcAttempt& a) {
    const auto t_arc = Clock::now();
    const std::vector<const TaskConstraint*> goal_tasks = pose_contact_only(a.goal_tasks);
    const std::vector<const TaskConstraint*> path_tasks = pose_contact_only(a.sets.path);
    // A push is first tried as a press that rides with the object (press_path); goal sampling
    // and the tree search take over when that fails or when a later arc backtracks here.
    if (!a.press_tried) {
      a.press_tried = true;
      std::string why;
      std::optional<std::vector<Eigen::VectorXd>> path = press_path(a, why);
      a.segment.press_note = why;
      if (path) {
        a.segment.press = true;
        // The pressing hand rides with the pushed object, which the plan file holds at its
        // start pose along the segment: the hand's links are exempt from collision checks with
        // it there (press_path checked them against its interpolated poses).
        const std::string& object = *a.world.pushed.begin();
        for (const auto& pc : a.pressed) {
          const ContactConstraint& k = std::get<ContactConstraint>(pc->value);
          for (const int link : hand_links(robot_, *pressing_hand(k).hand)) {
            const std::pair<std::string, std::string> pair{robot_.links()[std::size_t(link)].name,
                                                           object};
            auto& allowed = a.segment.allowed_contacts;
            if (std::find(allowed.begin(), allowed.end(), pair) == allowed.end())
              allowed.push_back(pair);
          }
        }
        finish_arc(a, std::move(*path), t_arc);
        return true;
      }
      if (!why.empty()) a.message = "arc " + std::to_string(arc) + " press: " + why;
    }
    a.segment.press = false;
    a.segment.allowed_contacts = a.world.allowed_names;
    while (true) {
      if (remaining() <= 0.0) {
        ++plan_.wall_clock_stops;
        a.message = "time limit reached in arc " + std::to_string(arc) +
                    (a.message.empty() ? "" : " (last failure: " + a.message + ")");
        break;
      }
      if (a.goals.empty()) {
        if (a.rounds >= options_.goal_rounds) break;
        ++a.rounds;
        ++a.rounds_total;
        if (a.goal.empty()) {
          // No goal constraints: the arc's start is its goal (nothing to do).
          a.goals.push_back(a.world.before.q);
        } else {
          sample(a, goal_tasks);
          if (a.goals.empty()) continue;
        }
      }
      CbirrtProblem p;
      p.evaluator = &ev_;
      p.path_constraints = a.path;
      p.start = a.world.before;
      p.goals = a.goals;
      p.collision_model = &world_.collision_model();
      p.collision_world = &world_.collision_world();
      p.attached_touch_links = a.world.touch_links;
      p.allowed_contacts = a.world.allowed;
      p.dofs = a.dofs;
      const CbirrtResult r = connect(p);
      add_statistics(path_tasks, r.projection_statistics);
      if (r.status != CbirrtStatus::kSolved) {
        a.message = "arc " + std::to_string(arc) + ": " + r.message;
        a.goals.clear();
        continue;
      }
      // Solved: keep the other goals for a later backtrack.
      a.goals.erase(a.goals.begin() + r.goal_index);
      finish_arc(a, r.path, t_arc);
      return true;
    }
    a.segment.planning_time += seconds_since(t_arc);
    if (a.message.empty()) a.message = "arc " + std::to_string(arc) + ": no goal found";
    return false;
  }

  // The hand side of a contact between a hand link and an object: the hand's correspondence
  // (nullptr when the hand map lacks it), the hand link's name in it, and whether it is side a.
  struct PressingHand {
    const core::HandCorrespondence* hand = nullptr;
    std::string link;
    bool a_side = true;
  };
  PressingHand pressing_hand(const ContactConstraint& k) const {
    PressingHand p;
    p.a_side = hand_link_model(graph_, k.a).has_value();
    const auto hl = hand_link_model(graph_, p.a_side ? k.a : k.b);
    p.hand = hands_.find(hl->first);
    p.link = hl->second;
    return p;
  }
  // The robot frame of a hand link ("index_distal", "palm"; -1 when the hand map has none).
  int link_frame(const core::HandCorrespondence* hand, const std::string& link) const {
    if (hand == nullptr) return -1;
    const auto l = hand->links.find(link);
    return l == hand->links.end() ? -1 : robot_.frame_index(l->second);
  }

  // The rigid motion M(s) = X_WO(s) X_WO(0)^-1 of a pushed object from its pose at the arc's
  // start (s = 0) to its predicted pose (s = 1), along the screw (SE(3) geodesic): rotation by
  // s * angle about the screw axis, translation s * (the part along the axis). For a see-saw
  // pivot the axis passes through the pivot, which stays put along the whole motion.
  struct ScrewMotion {
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    double angle = 0.0;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // the axis point nearest the object
    Eigen::Vector3d along = Eigen::Vector3d::Zero();   // translation along the axis
    explicit ScrewMotion(const Eigen::Isometry3d& X_WO0, const Eigen::Isometry3d& X_WO1) {
      const Eigen::Isometry3d M = X_WO1 * X_WO0.inverse();
      const Eigen::AngleAxisd aa(M.linear());
      angle = aa.angle();
      if (angle < 1e-9) {
        along = M.translation();
        return;
      }
      axis = aa.axis();
      // Points c with M c - c = along (parallel to the axis): (R - I) c = -(t_perp), solved
      // relative to the object's origin p for the axis point nearest it.
      const Eigen::Vector3d p = X_WO0.translation();
      const Eigen::Matrix3d A = M.linear() - Eigen::Matrix3d::Identity();
      const Eigen::Vector3d t = M.translation() + A * p;  // M p - p
      along = axis.dot(t) * axis;
      centre = p + A.completeOrthogonalDecomposition().solve(-(t - along));
    }
    Eigen::Isometry3d at(double s) const {
      Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
      M.linear() = Eigen::AngleAxisd(s * angle, axis).matrix();
      M.translation() = centre - M.linear() * centre + s * along;
      return M;
    }
  };

  // A press that rides with the pushed object (seed paper 003, "the right hand riding with
  // it"): from the arc's start the pushing links first close their gap to the object along the
  // closest-point direction (to press_depth inside its surface), then the hand's palm and the
  // pushing links follow the object's predicted motion rigidly (ScrewMotion), one IK step per
  // press_step of contact-point travel. Every waypoint must be within the joint limits and
  // collision-free against the object at its interpolated pose (pushing links excepted), the
  // path constraints must hold along it and the goal constraints at its end. Returns nullopt
  // (and why) otherwise, or when the arc is no single-object push by free hands.
  std::optional<std::vector<Eigen::VectorXd>> press_path(const ArcAttempt& a, std::string& why) {
    if (!options_.press_rides_object || a.world.pushed.size() != 1 || !a.world.held.empty() ||
        a.pressed.empty())
      return std::nullopt;
    why.clear();
    for (const PalmMotion palm : {PalmMotion::kHeld, PalmMotion::kRides, PalmMotion::kFree}) {
      std::string failure;
      auto p = press_path(a, palm, failure);
      if (p) {
        why.clear();
        return p;
      }
      static constexpr const char* kPalm[] = {"palm held", "palm riding", "palm free"};
      why += std::string(why.empty() ? "" : "; ") + kPalm[static_cast<int>(palm)] + ": " + failure;
    }
    return std::nullopt;
  }
  // The palm during a press: held where it is (the finger alone presses), riding rigidly with
  // the object, or free (IK moves it as the pushing links need).
  enum class PalmMotion { kHeld, kRides, kFree };
  std::optional<std::vector<Eigen::VectorXd>> press_path(const ArcAttempt& a, PalmMotion palm,
                                                         std::string& why) {
    const std::string& object = *a.world.pushed.begin();
    const Eigen::Isometry3d X_WO0 = a.world.before.X_WO.at(object);
    const Eigen::Isometry3d X_WO1 = a.world.after.X_WO.at(object);
    const Eigen::VectorXd& q0 = a.world.before.q;
    core::KinematicData kd(robot_);
    kd.X_WRoot = a.world.before.X_WRoot;
    core::forward_kinematics(robot_, kd, q0);
    // Targets: each pushing link (position) and its hand's palm (pose), with the closing shift.
    struct Target {
      int frame = -1;
      bool pose = false;
      Eigen::Isometry3d X_WF0;
      Eigen::Vector3d shift = Eigen::Vector3d::Zero();
    };
    std::vector<Target> targets;
    double closing = 0.0;
    for (const auto& pc : a.pressed) {
      const ContactConstraint& k = std::get<ContactConstraint>(pc->value);
      const PressingHand ph = pressing_hand(k);
      const bool a_side = ph.a_side;
      const int lf = link_frame(ph.hand, ph.link), pf = link_frame(ph.hand, "palm");
      if (lf < 0 || pf < 0) {
        why = "no robot link or palm for " + (a_side ? k.a : k.b);
        return std::nullopt;
      }
      const auto e = ev_.evaluate(k, a.world.before, data_, false);
      Eigen::Vector3d u = a_side ? e.p_WB - e.p_WA : e.p_WA - e.p_WB;  // link -> object
      if (u.norm() < 1e-6) {
        why = "no closest-point direction for " + k.a + " / " + k.b;
        return std::nullopt;
      }
      u.normalize();
      const double depth = e.contact_distance + options_.press_depth;
      const Eigen::Vector3d shift =
          depth > 0.0 ? Eigen::Vector3d(depth * u) : Eigen::Vector3d::Zero();
      closing = std::max(closing, shift.norm());
      targets.push_back({lf, false, core::frame_pose(robot_, kd, lf), shift});
      const auto same_palm = [&](const Target& t) { return t.pose && t.frame == pf; };
      if (std::none_of(targets.begin(), targets.end(), same_palm))
        targets.push_back({pf, true, core::frame_pose(robot_, kd, pf), shift});
    }
    // The pressing hands' other fingers (dofs supporting no pushing link): they may move out
    // of the way when the press brings them into collision.
    std::vector<int> free_fingers;
    for (const auto& pc : a.pressed) {
      const ContactConstraint& k = std::get<ContactConstraint>(pc->value);
      for (const std::string& joint : pressing_hand(k).hand->finger_dofs) {
        const auto dof = robot_.find_dof(joint);
        if (!dof || std::count(free_fingers.begin(), free_fingers.end(), *dof)) continue;
        bool pushes = false;
        for (const Target& t : targets) {
          for (const int j : robot_.support_joints(robot_.frames()[t.frame].link))
            pushes = pushes || (!t.pose && robot_.joints()[std::size_t(j)].dof == *dof);
        }
        if (!pushes) free_fingers.push_back(*dof);
      }
    }
    const ScrewMotion screw(X_WO0, X_WO1);
    double travel = 0.0;  // largest target travel of the ride
    for (const Target& t : targets)
      travel =
          std::max(travel, (screw.at(1.0) * t.X_WF0.translation() - t.X_WF0.translation()).norm());
    const int n_close =
        closing > 0.0 ? std::max(1, int(std::ceil(closing / options_.press_step))) : 0;
    const int n_ride = std::max(2, int(std::ceil(travel / options_.press_step)));

    core::IkSolver ik(robot_);
    core::IkOptions io;
    io.dofs = a.dofs;
    io.max_restarts = 0;
    io.max_iterations = 100;
    Projector path_check(ev_, a.path), goal_check(ev_, a.goal);
    const double tolerance = options_.goal_sampling.projection.tolerance;
    std::vector<Eigen::VectorXd> path{q0};
    Eigen::VectorXd q = q0;
    std::vector<core::IkTarget> ik_targets;
    // Collision of the press's waypoints, the pushed object moved to its interpolated pose.
    internal::StateCollision collision(world_.collision_model(), world_.collision_world(),
                                       a.world.before, a.world.touch_links, a.world.allowed,
                                       core::CollisionOptions{});
    const auto object_body = world_.collision_world().find_body(object);
    if (!object_body) {
      why = "no collision body for " + object;
      return std::nullopt;
    }
    for (int i = 1; i <= n_close + n_ride; ++i) {
      const double close = n_close > 0 ? std::min(1.0, double(i) / n_close) : 1.0;
      const double s = i <= n_close ? 0.0 : double(i - n_close) / n_ride;
      const Eigen::Isometry3d M = screw.at(s);
      ik_targets.clear();
      for (const Target& target : targets) {
        if (target.pose && palm == PalmMotion::kFree) continue;
        core::IkTarget t;
        t.frame = target.frame;
        Eigen::Isometry3d X = target.X_WF0;
        X.translation() += close * target.shift;
        t.X_WT = target.pose && palm == PalmMotion::kHeld ? target.X_WF0 : M * X;
        t.position_only = !target.pose;
        ik_targets.push_back(t);
      }
      const core::IkResult r = ik.solve(kd, ik_targets, q, io);
      if (r.max_position_error > options_.press_step * 0.5) {
        why = "the hand cannot follow the object (IK " +
              std::to_string(r.max_position_error * 1e3) + " mm off at step " + std::to_string(i) +
              ")";
        return std::nullopt;
      }
      q = r.q;
      WorldState st = a.world.before;
      st.X_WO[object] = M * X_WO0;
      core::set_body_pose(world_.collision_world(), collision.data(), *object_body,
                          st.X_WO[object]);
      if (!robot_.within_limits(q)) {
        why =
            "joint limits at step " + std::to_string(i) + " of " + std::to_string(n_close + n_ride);
        return std::nullopt;
      }
      if (!collision.free(q) && !free_fingers.empty()) {
        // Other fingers in the way: penetration removal with their dofs only (the pushing
        // links and the palm keep their targets).
        ContactProjectionProblem cp;
        cp.evaluator = &ev_;
        cp.start = st;
        cp.start.q = q;
        cp.dofs = free_fingers;
        cp.collision_model = &world_.collision_model();
        cp.collision_world = &world_.collision_world();
        for (const auto& [link, body] : a.world.allowed)
          cp.allowed_contacts.emplace_back(link, body);
        const ContactProjectionResult r2 = project_contacts(cp);
        if (r2.success) q = r2.q;
      }
      if (!collision.free(q)) {
        const core::CollisionReport report = core::collide_all(
            world_.collision_model(), world_.collision_world(), collision.data(), {});
        why = "collision at step " + std::to_string(i) + " of " + std::to_string(n_close + n_ride);
        if (!report.pairs.empty()) {
          why += ": " + report.pairs[0].name_a + " <-> " + report.pairs[0].name_b + " (" +
                 std::to_string(report.pairs[0].penetration_depth * 1e3) + " mm)";
        }
        return std::nullopt;
      }
      WorldState ps = a.world.before;
      ps.q = q;
      const std::vector<double> d = path_check.distances(ps, data_);
      for (std::size_t c = 0; c < d.size(); ++c) {
        if (d[c] > tolerance) {
          why = "path constraint " + pose_contact_only(a.sets.path)[c]->name() + " off by " +
                std::to_string(d[c]) + " at step " + std::to_string(i);
          return std::nullopt;
        }
      }
      path.push_back(q);
    }
    WorldState gs = a.world.after;
    gs.q = q;
    const std::vector<double> d = goal_check.distances(gs, data_);
    for (std::size_t c = 0; c < d.size(); ++c) {
      if (d[c] > tolerance) {
        why = "goal constraint " + pose_contact_only(a.goal_tasks)[c]->name() + " off by " +
              std::to_string(d[c]);
        return std::nullopt;
      }
    }
    return path;
  }

  // The arc's segment and end state from its path.
  void finish_arc(ArcAttempt& a, std::vector<Eigen::VectorXd> path, Clock::time_point t_arc) {
    a.segment.waypoints = std::move(path);
    a.segment.planning_time += seconds_since(t_arc);
    a.end_state = a.world.after;
    a.end_state.q = a.segment.waypoints.back();
    // Held objects stay where the hand took them; released ones are free there.
    core::KinematicData kd(robot_);
    kd.X_WRoot = a.end_state.X_WRoot;
    core::forward_kinematics(robot_, kd, a.end_state.q);
    for (const HeldObject& h : a.world.held) {
      a.end_state.X_WO[h.object] = kd.X_WL[h.link] * h.X_LO;
    }
    a.segment.X_WO_after = a.end_state.X_WO;
    a.end_state.attached.clear();
    a.end_state.X_WF_start.clear();
    record_distances(a);
  }

  void sample(ArcAttempt& a, const std::vector<const TaskConstraint*>& goal_tasks) {
    GoalSamplingProblem g;
    g.evaluator = &ev_;
    g.goal_constraints = a.goal;
    g.start = a.world.after;
    g.start.q = a.world.before.q;
    g.collision_model = &world_.collision_model();
    g.collision_world = &world_.collision_world();
    g.attached_touch_links = a.world.touch_links;
    g.allowed_contacts = a.world.allowed;
    g.dofs = a.dofs;
    GoalSamplingOptions o = options_.goal_sampling;
    o.num_goals = options_.goals_per_round;
    o.seed = rng_();
    o.first_attempt_from_start = a.rounds == 1;
    o.time_limit = std::max(1e-3, remaining());
    // A push is a short motion from where the hand touched the object: its goals stay near
    // the arc's start.
    if (!a.world.pushed.empty())
      o.random_radius = std::min(o.random_radius, options_.push_random_radius);
    // Hand frames relative to a touched object (pushed or not) aim at the middle of their
    // regions: the reach puts the fingertip where the press starts from.
    if (options_.centre_push_targets && !a.world.touched.empty()) {
      for (const ProjectionConstraint& pc : a.goal) {
        const auto* pp = std::get_if<const PoseConstraint*>(&pc);
        if (pp == nullptr || (*pp)->quantity != constraints::PoseQuantity::kPosition ||
            (*pp)->b.start)
          continue;
        const ResolvedFrame fa = ev_.resolve((*pp)->a), fb = ev_.resolve((*pp)->b);
        if (fa.kind == ResolvedFrame::Kind::kRobot && fb.kind == ResolvedFrame::Kind::kObject &&
            a.world.touched.count(fb.object))
          o.centred_targets.push_back(*pp);
      }
    }
    // Colliding goals of arcs with contacts go through contact projection (which removes the
    // penetrations the contact regions allow) instead of being dropped.
    ContactProjectionProblem cp = contact_problem(a);
    if (options_.contact_projection && options_.repair_colliding_goals && !cp.contacts.empty() &&
        a.world.held.empty()) {
      // Contact projection moves the hand without regard for its pose constraints; when that
      // breaks one, the result is projected back onto the goal constraints and, if still in
      // collision, handed to contact projection again (a few rounds).
      ProjectionOptions po = o.projection;
      po.dofs = a.dofs;
      // Built on the first repair only: most goal rounds repair nothing.
      auto projector = std::make_shared<std::optional<Projector>>();
      o.repair = [&, po, projector](const Eigen::VectorXd& q) -> std::optional<Eigen::VectorXd> {
        if (!*projector) projector->emplace(ev_, a.goal, po);
        Eigen::VectorXd current = q;
        for (int round = 0; round < kRepairRounds && remaining() > 0.0; ++round) {
          cp.start = a.world.after;
          cp.start.q = current;
          ContactProjectionOptions co;
          co.seed = rng_();
          const ContactProjectionResult r = project_contacts(cp, co);
          if (r.success && collision_free(a, r.q)) return r.q;
          WorldState s = a.world.after;
          s.q = r.q;
          const ProjectionResult p = (*projector)->project(s, data_, rng_);
          if (!p.success || !robot_.within_limits(p.q)) return std::nullopt;
          if (collision_free(a, p.q)) return p.q;
          current = p.q;
        }
        return std::nullopt;
      };
    }
    const GoalSamplingResult r = sample_goals(g, o);
    add_statistics(goal_tasks, r.projection_statistics);
    a.goals = r.goals;
    if (!r.success())
      a.message = "arc " + std::to_string(a.segment.arc) + " goal sampling: " + r.message;
    // Contact projection of the (collision-free) goals' contacts; not for arcs that hold an
    // object (their contacts hold by the attachment).
    if (options_.contact_projection && !a.goals.empty() && a.world.held.empty()) contact_project(a);
    if (!a.goals.empty()) keep_touch_clearance(a);
  }

  // Goals of an arc that touches an object without pushing it, and whose next arc does not hold
  // it (a reach before a press), stop touch_clearance short of the object: hand links within
  // that distance of it are moved straight away from it (Newton steps on the contact distance,
  // the smallest motion along its gradient), then every goal constraint and collision is checked
  // again (goals that fail are dropped). The press then starts with a straight closing motion
  // instead of the reach brushing the object at the end of a free motion.
  void keep_touch_clearance(ArcAttempt& a) {
    const double clearance = options_.touch_clearance;
    const int arc = a.segment.arc;
    if (clearance <= 0.0 || !a.world.pushed.empty() || a.world.touched.empty() ||
        !a.world.held.empty())
      return;
    const auto next_held = arc + 1 < static_cast<int>(graph_.arcs.size())
                               ? held_by(arc + 1)
                               : std::map<std::string, std::string>{};
    std::vector<const ContactConstraint*> touching;
    for (const ProjectionConstraint& pc : a.goal) {
      const auto* k = std::get_if<const ContactConstraint*>(&pc);
      if (k == nullptr) continue;
      const bool a_hand = hand_link_model(graph_, (*k)->a).has_value();
      const bool b_hand = hand_link_model(graph_, (*k)->b).has_value();
      if (a_hand == b_hand) continue;
      const std::string& object = a_hand ? (*k)->b : (*k)->a;
      if (a.world.touched.count(object) && !next_held.count(object) && (*k)->threshold > clearance)
        touching.push_back(*k);
    }
    if (touching.empty()) return;
    Projector goal_check(ev_, a.goal);
    const double tolerance = options_.goal_sampling.projection.tolerance;
    const std::vector<TouchPoint> points = touch_points(a, touching);
    std::vector<Eigen::VectorXd> kept;
    for (const Eigen::VectorXd& q0 : a.goals) {
      WorldState st = a.world.after;
      st.q = q0;
      if (options_.place_touch_contacts && !points.empty()) {
        WorldState slid = st;
        if (slide_to_touch_points(a, points, clearance, slid)) st = slid;
      }
      for (int it = 0; it < 5; ++it) {
        bool moved = false;
        for (const ContactConstraint* k : touching) {
          const auto e = ev_.evaluate(*k, st, data_, true);
          const double target = 0.5 * (clearance + k->threshold);
          Eigen::VectorXd g = Eigen::VectorXd::Zero(e.gradient.size());  // on the planned dofs
          for (const int d : a.dofs) g[d] = e.gradient[d];
          if (e.contact_distance >= clearance || g.squaredNorm() < 1e-12) continue;
          st.q += g * ((target - e.contact_distance) / g.squaredNorm());
          robot_.clamp_to_limits(st.q);
          moved = true;
        }
        if (!moved) break;
      }
      bool ok = true;
      for (const ContactConstraint* k : touching)
        ok = ok && ev_.evaluate(*k, st, data_, false).contact_distance >= 0.9 * clearance;
      for (const double d : goal_check.distances(st, data_)) ok = ok && d <= tolerance;
      if (ok && collision_free(a, st.q)) kept.push_back(st.q);
    }
    if (kept.empty()) {
      a.message = "arc " + std::to_string(arc) + ": no goal keeps " +
                  std::to_string(clearance * 1e3) + " mm clear of the object it touches";
    }
    a.goals = std::move(kept);
  }

  // Where the demonstrations touched the object: for a touching contact of a hand link with an
  // object, the contact frame on the object (model = the object, frame = the hand link) of a
  // constraint of the arc or its target node; its offset is the mean contact point.
  struct TouchPoint {
    const ContactConstraint* contact = nullptr;
    bool a_hand = true;
    std::string object;
    Eigen::Vector3d p_O = Eigen::Vector3d::Zero();
    int frame = -1;  // the robot link's frame
  };
  std::vector<TouchPoint> touch_points(const ArcAttempt& a,
                                       const std::vector<const ContactConstraint*>& touching) {
    std::vector<TouchPoint> out;
    const int arc = a.segment.arc;
    for (const ContactConstraint* k : touching) {
      TouchPoint t;
      t.contact = k;
      t.a_hand = hand_link_model(graph_, k->a).has_value();
      t.object = t.a_hand ? k->b : k->a;
      const std::string& link = t.a_hand ? k->a : k->b;
      const PressingHand ph = pressing_hand(*k);
      t.frame = link_frame(ph.hand, ph.link);
      if (t.frame < 0) continue;
      // The arc, its target node, then the next arc and its node (a reach's touch becomes a
      // held contact of the press that follows: its contact frame is learned there).
      std::vector<const std::vector<TaskConstraint>*> lists;
      for (int b = arc; b <= arc + 1 && b < static_cast<int>(graph_.arcs.size()); ++b) {
        lists.push_back(&graph_.arcs[std::size_t(b)].constraints);
        lists.push_back(&graph_.nodes[std::size_t(graph_.arcs[std::size_t(b)].to)].constraints);
      }
      const auto learned = [&]() -> const FrameRef* {
        for (const auto* list : lists) {
          for (const TaskConstraint& c : *list) {
            const auto* p = std::get_if<PoseConstraint>(&c.value);
            if (p == nullptr) continue;
            for (const FrameRef* f : {&p->a, &p->b}) {
              if (f->kind == FrameRef::Kind::kContact && f->model == t.object && f->frame == link)
                return f;
            }
          }
        }
        return nullptr;
      }();
      if (learned == nullptr) continue;
      t.p_O = learned->X_MF.translation();
      out.push_back(t);
    }
    return out;
  }

  // Damped least-squares steps (on the planned dofs, at most 2 mm each) moving each link's point
  // closest to its object along the object's surface over its touch point, at the gap the
  // clearance step aims at. True when every link ends within 3 mm of its point (along the surface).
  bool slide_to_touch_points(const ArcAttempt& a, const std::vector<TouchPoint>& points,
                             double clearance, WorldState& st) {
    core::KinematicData kd(robot_);
    kd.X_WRoot = st.X_WRoot;
    core::Matrix6X J(6, robot_.num_dofs());
    for (int it = 0; it < 60; ++it) {
      double worst = 0.0;
      for (const TouchPoint& t : points) {
        const auto e = ev_.evaluate(*t.contact, st, data_, false);
        const Eigen::Vector3d& p_link = t.a_hand ? e.p_WA : e.p_WB;
        const Eigen::Vector3d& p_object = t.a_hand ? e.p_WB : e.p_WA;
        // Along the surface towards the point, and along the normal back to the gap the
        // clearance step aims at.
        const double gap = 0.5 * (clearance + t.contact->threshold);
        if (std::abs(e.contact_distance) < 1e-6) return false;
        const Eigen::Vector3d n = (p_link - p_object) / e.contact_distance;  // outwards
        const Eigen::Vector3d to_point = st.X_WO.at(t.object) * t.p_O - p_object;
        const Eigen::Vector3d tangential = to_point - n * n.dot(to_point);
        Eigen::Vector3d delta = tangential + n * (gap - e.contact_distance);
        worst = std::max(worst, tangential.norm());
        if (delta.norm() < 2e-4) continue;
        if (delta.norm() > 0.002) delta *= 0.002 / delta.norm();
        core::forward_kinematics(robot_, kd, st.q);
        const Eigen::Matrix3Xd J_all = internal::point_jacobian(robot_, kd, t.frame, p_link, J);
        Eigen::Matrix3Xd Jp = Eigen::Matrix3Xd::Zero(3, robot_.num_dofs());
        for (const int d : a.dofs) Jp.col(d) = J_all.col(d);
        const Eigen::Matrix3d A = Jp * Jp.transpose() + 1e-6 * Eigen::Matrix3d::Identity();
        st.q += Jp.transpose() * A.ldlt().solve(delta);
        robot_.clamp_to_limits(st.q);
      }
      if (worst < 3e-3) return true;
    }
    return false;
  }

  // The planner's own collision rules at the goal (allowed contacts, held objects).
  bool collision_free(const ArcAttempt& a, const Eigen::VectorXd& q) const {
    internal::StateCollision c(world_.collision_model(), world_.collision_world(), a.world.after,
                               a.world.touch_links, a.world.allowed, core::CollisionOptions{});
    return c.free(q);
  }

  // Contacts of the goal with objects and the table: remove penetrations, approach along the
  // sampled force direction, re-check every goal constraint (planning/contact_projection.hpp).
  // The contact projection problem of an arc's goal (contacts empty when it has none).
  ContactProjectionProblem contact_problem(const ArcAttempt& a) const {
    ContactProjectionProblem cp;
    cp.evaluator = &ev_;
    for (const ProjectionConstraint& pc : a.goal) {
      if (const auto* k = std::get_if<const ContactConstraint*>(&pc)) {
        if (hand_link_model(graph_, (*k)->a) || hand_link_model(graph_, (*k)->b))
          cp.contacts.push_back(*k);
      }
    }
    cp.check_constraints = a.goal;
    cp.dofs = a.dofs;
    cp.collision_model = &world_.collision_model();
    cp.collision_world = &world_.collision_world();
    return cp;
  }

  void contact_project(ArcAttempt& a) {
    ContactProjectionProblem cp = contact_problem(a);
    if (cp.contacts.empty()) return;
    std::vector<Eigen::VectorXd> kept;
    std::string last;
    for (const Eigen::VectorXd& q : a.goals) {
      if (remaining() <= 0.0) break;
      cp.start = a.world.after;
      cp.start.q = q;
      ContactProjectionOptions o;
      o.seed = rng_();
      const ContactProjectionResult r = project_contacts(cp, o);
      if (r.success && collision_free(a, r.q)) {
        kept.push_back(r.q);
        if (static_cast<int>(kept.size()) >= options_.goals_per_round) break;
      } else {
        last = r.message;
      }
    }
    if (kept.empty()) {
      a.message = "arc " + std::to_string(a.segment.arc) +
                  ": contact projection failed for every sampled goal (last: " + last + ")";
    }
    a.goals = kept;
  }

  void record_distances(ArcAttempt& a) {
    Projector path(ev_, a.path);
    Projector goal(ev_, a.goal);
    PlanSegment& s = a.segment;
    s.max_distance.clear();
    WorldState st = a.world.before;
    for (std::size_t i = 0; i < s.waypoints.size(); ++i) {
      st.q = s.waypoints[i];
      double m = 0.0;
      for (const double d : path.distances(st, data_)) m = std::max(m, d);
      if (i + 1 == s.waypoints.size()) {
        WorldState gs = a.world.after;
        gs.q = st.q;
        for (const double d : goal.distances(gs, data_)) m = std::max(m, d);
      }
      s.max_distance.push_back(m);
    }
  }

  std::optional<PlanSegment> plan_approach(const WorldState& scene) {
    const int arc = options_.first_arc;
    const constraints::StrategyArc& sa = graph_.arcs[arc];
    // Start-independent constraints of the first arc, with its held objects at their scene pose.
    ArcAttempt probe;
    probe.start = scene;
    prepare(arc, probe);
    std::vector<const TaskConstraint*> cs;
    for (const TaskConstraint* c : pose_contact_only(probe.sets.path))
      if (!uses_start_frame(*c)) cs.push_back(c);
    (void)sa;
    if (cs.empty()) return std::nullopt;
    const std::vector<ProjectionConstraint> pcs = projection_constraints(cs);
    Projector check(ev_, pcs);
    double worst = 0.0;
    for (const double d : check.distances(probe.world.before, data_)) worst = std::max(worst, d);
    if (worst <= options_.goal_sampling.projection.tolerance) return std::nullopt;
    const auto t_start = Clock::now();
    // Configurations satisfying them: goal sampling (region targets, IK, projection,
    // collision-free), with a larger attempt budget than an arc's goal round.
    GoalSamplingProblem g;
    g.evaluator = &ev_;
    g.goal_constraints = pcs;
    g.start = probe.world.before;
    g.dofs = dofs_of(cs, probe.world.before.attached);
    g.collision_model = &world_.collision_model();
    g.collision_world = &world_.collision_world();
    g.attached_touch_links = probe.world.touch_links;
    g.allowed_contacts = probe.world.allowed;
    GoalSamplingOptions go = options_.goal_sampling;
    go.num_goals = options_.goals_per_round;
    go.max_attempts =
        std::max(go.max_attempts, 20 * options_.goals_per_round * options_.goal_rounds);
    go.random_radius = 0.0;  // the scene's configuration is arbitrary: search the whole range
    // Goal rounds: new goals and a new search when the motion planner fails.
    CbirrtResult r;
    int round = 0;
    for (; round < options_.goal_rounds; ++round) {
      if (remaining() <= 0.0) {
        ++plan_.wall_clock_stops;
        fail_message("approach: time limit reached");
        return std::nullopt;
      }
      go.seed = rng_();
      go.time_limit = std::max(1e-3, remaining());
      const GoalSamplingResult gr = sample_goals(g, go);
      add_statistics(cs, gr.projection_statistics);
      if (gr.goals.empty()) {
        fail_message("approach: no collision-free configuration satisfies arc " +
                     std::to_string(arc) + "'s " + std::to_string(cs.size()) +
                     " start-independent path constraints: " + gr.message);
        return std::nullopt;
      }
      CbirrtProblem p;
      p.evaluator = &ev_;
      p.start = probe.world.before;
      p.goals = gr.goals;
      p.collision_model = &world_.collision_model();
      p.collision_world = &world_.collision_world();
      p.attached_touch_links = probe.world.touch_links;
      p.allowed_contacts = probe.world.allowed;
      p.dofs = g.dofs;
      r = connect(p);
      if (r.status == CbirrtStatus::kSolved) break;
    }
    if (r.status != CbirrtStatus::kSolved) {
      fail_message("approach: " + r.message + " (" + std::to_string(round) + " goal rounds)");
      return std::nullopt;
    }
    PlanSegment s;
    s.kind = "approach";
    s.to = sa.from;
    s.waypoints = r.path;
    s.X_WO = probe.world.before.X_WO;
    s.X_WO_after = s.X_WO;
    s.held = probe.world.held;
    s.max_distance.assign(s.waypoints.size(), 0.0);
    s.planning_time = seconds_since(t_start);
    s.attempts = round + 1;
    return s;
  }

  void fail_message(const std::string& m) {
    if (plan_.message.empty()) plan_.message = m;
  }

  StrategyPlan finish() {
    for (const auto& [id, s] : statistics_) plan_.statistics.push_back(s);
    plan_.planning_time = seconds_since(t0_);
    return std::move(plan_);
  }

  const StrategyGraph& graph_;
  const PlanningWorld& world_;
  const constraints::ConstraintEvaluator& ev_;
  const core::KinematicModel& robot_;
  StrategyPlanningOptions options_;
  constraints::EvaluationData data_;
  std::mt19937_64 rng_;
  core::HandMap hands_;
  int last_arc_ = -1;
  Clock::time_point t0_;
  StrategyPlan plan_;
  std::map<int, ConstraintPlanningStatistics> statistics_;
};

}  // namespace

// ---------------------------------------------------------------------------------------------

PlanningWorld::PlanningWorld(const StrategyGraph& graph, const core::Scene& scene,
                             core::ObjectLibrary& objects, bool full_mesh_contacts)
    : scene_(scene) {
  if (graph.embodiment.kind != "robot" || !graph.embodiment.hand_map) {
    throw InputError("strategy graph",
                     "the graph is written for the human demonstrator (embodiment '" +
                         graph.embodiment.kind +
                         "'): relax it for a robot first (dexpbd relax GRAPH --robot ...)");
  }
  if (!scene.robot) throw InputError("scene " + scene.name, "the scene has no robot");
  robot_ = core::load_robot(scene.resolve(scene.robot->model));
  if (!graph.embodiment.robot.empty() && graph.embodiment.robot != robot_->name()) {
    throw InputError("scene " + scene.name, "the scene's robot is '" + robot_->name() +
                                                "' but the graph was relaxed for '" +
                                                graph.embodiment.robot + "'");
  }
  for (const constraints::GraphObject& o : graph.objects) {
    const core::SceneObject* so = scene.find_object(o.name);
    if (so == nullptr) {
      throw InputError("scene " + scene.name, "the graph's object '" + o.name +
                                                  "' is not in the scene (objects are matched "
                                                  "by instance name)");
    }
    if (so->object != o.object_id) {
      throw InputError("scene " + scene.name, "object '" + o.name + "' is '" + so->object +
                                                  "' in the scene but '" + o.object_id +
                                                  "' in the graph (map it first: dexpbd map)");
    }
  }
  collision_ = std::make_shared<const core::CollisionModel>(robot_);
  constraints::ConstraintEvaluatorOptions eo;
  eo.collision = collision_;
  eo.object_full_mesh = full_mesh_contacts;
  evaluator_ = std::make_unique<constraints::ConstraintEvaluator>(
      constraints::ConstraintEvaluator::from_scene(robot_, *graph.embodiment.hand_map, scene,
                                                   objects, eo));
  world_ = core::build_collision_world(scene, objects);
  for (const core::SceneObject& o : scene.objects) object_models_[o.name] = objects.get(o.object);
  q_start_ = robot_->neutral_configuration();
  for (const auto& [joint, value] : scene.robot->configuration) {
    const auto dof = robot_->find_dof(joint);
    if (!dof) {
      throw InputError("scene " + scene.name,
                       "robot.configuration: '" + joint + "' is not a joint of " + robot_->name());
    }
    q_start_[*dof] = value;
  }
}

Eigen::Isometry3d keep_on_support(const core::ObjectModel& object, const core::SceneTable& table,
                                  const Eigen::Isometry3d& X_WO0, const Eigen::Isometry3d& X_WO1,
                                  double tolerance) {
  const Eigen::Vector3d n = table.X_WT.linear().col(2);
  const double top = n.dot(table.X_WT.translation());
  std::vector<Eigen::Vector3d> v0;  // convex-piece vertices at X_WO0, in world
  for (const auto& piece : object.convex_pieces)
    for (const Eigen::Vector3d& p : piece->vertices) v0.push_back(X_WO0 * p);
  if (v0.empty()) return X_WO1;
  const auto lowest = [&](const Eigen::Isometry3d& M) {  // M: a world motion from X_WO0
    double h = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& p : v0) h = std::min(h, n.dot(M * p) - top);
    return h;
  };
  const double h0 = lowest(Eigen::Isometry3d::Identity());
  const Eigen::Isometry3d M1 = X_WO1 * X_WO0.inverse();
  if (h0 > tolerance || std::abs(lowest(M1) - h0) <= tolerance) return X_WO1;
  Eigen::Isometry3d best = X_WO1;
  double best_h = -std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& pivot : v0) {
    if (n.dot(pivot) - top > h0 + tolerance) continue;
    Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
    M.linear() = M1.linear();
    M.translation() = pivot - M1.linear() * pivot;
    const double h = lowest(M);
    if (h > best_h + 1e-9) {
      best_h = h;
      best = M * X_WO0;
    }
  }
  return best;
}

std::shared_ptr<const core::ObjectModel> PlanningWorld::object_model(
    const std::string& instance) const {
  const auto it = object_models_.find(instance);
  return it == object_models_.end() ? nullptr : it->second;
}

std::vector<int> hand_links(const core::KinematicModel& robot,
                            const core::HandCorrespondence& hand) {
  std::set<int> dofs;
  for (const std::string& joint : hand.finger_dofs) {
    if (const auto d = robot.find_dof(joint)) dofs.insert(*d);
  }
  std::set<int> links;
  if (const auto palm = hand.links.find("palm"); palm != hand.links.end()) {
    if (const auto l = robot.find_link(palm->second)) links.insert(*l);
  }
  for (int l = 0; l < robot.num_links(); ++l) {
    for (const int j : robot.support_joints(l)) {
      if (dofs.count(robot.joints()[static_cast<std::size_t>(j)].dof)) {
        links.insert(l);
        break;
      }
    }
  }
  return {links.begin(), links.end()};
}

StrategyPlan plan_strategy(const StrategyGraph& graph, const PlanningWorld& world,
                           const StrategyPlanningOptions& options) {
  const int arcs = static_cast<int>(graph.arcs.size());
  if (arcs == 0) throw InputError(kWhere, "the graph has no arcs");
  const int last = options.last_arc < 0 ? arcs - 1 : options.last_arc;
  if (options.first_arc < 0 || options.first_arc >= arcs || last < options.first_arc ||
      last >= arcs) {
    throw InputError(kWhere, "arc range " + std::to_string(options.first_arc) + ".." +
                                 std::to_string(last) + " outside the graph's 0.." +
                                 std::to_string(arcs - 1));
  }
  if (options.goals_per_round <= 0 || options.goal_rounds <= 0 || options.max_backtracks < 0)
    throw InputError(kWhere, "goals_per_round and goal_rounds must be > 0, max_backtracks >= 0");
  if (!(options.time_limit > 0.0) || !(options.arc_time_limit > 0.0))
    throw InputError(kWhere, "time_limit and arc_time_limit must be > 0 [s]");
  if (options.active_constraints) {
    std::set<int> ids;
    for (const TaskConstraint* c : graph.all_constraints()) ids.insert(c->id);
    for (const int id : *options.active_constraints) {
      if (!ids.count(id))
        throw InputError(kWhere, "active constraint id " + std::to_string(id) +
                                     " is not a constraint of the graph");
    }
  }
  if (graph.embodiment.kind != "robot" || !graph.embodiment.hand_map)
    throw InputError(kWhere, "the graph is not relaxed for a robot (dexpbd relax)");
  Planner planner(graph, world, options);
  return planner.run();
}

}  // namespace dexpbd::planning
