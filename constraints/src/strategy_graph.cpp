#include "dexpbd/constraints/strategy_graph.hpp"

#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "dexpbd/constraints/region_json.hpp"
#include "dexpbd/core/error.hpp"

namespace dexpbd::constraints {

using core::Json;

std::string to_string(ConstraintType type) {
  switch (type) {
    case ConstraintType::kPosition:
      return "position";
    case ConstraintType::kOrientation:
      return "orientation";
    case ConstraintType::kContact:
      return "contact";
    case ConstraintType::kConfiguration:
      return "configuration";
    case ConstraintType::kForce:
      return "force";
  }
  return "?";
}

ConstraintType TaskConstraint::type() const {
  if (const auto* p = std::get_if<PoseConstraint>(&value)) {
    return p->quantity == PoseQuantity::kPosition ? ConstraintType::kPosition
                                                  : ConstraintType::kOrientation;
  }
  if (std::holds_alternative<ContactConstraint>(value)) return ConstraintType::kContact;
  if (std::holds_alternative<ConfigurationConstraint>(value)) {
    return ConstraintType::kConfiguration;
  }
  return ConstraintType::kForce;
}

std::string TaskConstraint::name() const {
  return std::visit([](const auto& c) { return c.id(); }, value);
}

const Region* TaskConstraint::region() const {
  if (const auto* p = std::get_if<PoseConstraint>(&value)) return &p->region;
  if (const auto* c = std::get_if<ContactConstraint>(&value)) return &c->normal_region;
  return nullptr;
}

std::vector<const TaskConstraint*> StrategyGraph::all_constraints() const {
  std::vector<const TaskConstraint*> out;
  for (const StrategyNode& n : nodes) {
    for (const TaskConstraint& c : n.constraints) out.push_back(&c);
  }
  for (const StrategyArc& a : arcs) {
    for (const TaskConstraint& c : a.constraints) out.push_back(&c);
  }
  return out;
}

std::size_t StrategyGraph::num_constraints() const {
  std::size_t n = 0;
  for (const StrategyNode& node : nodes) n += node.constraints.size();
  for (const StrategyArc& arc : arcs) n += arc.constraints.size();
  return n;
}

int StrategyGraph::next_constraint_id() const {
  int next = 0;
  for (const TaskConstraint* c : all_constraints()) next = std::max(next, c->id + 1);
  return next;
}

namespace {

std::string at(const std::string& where, const std::string& element) {
  // "file" + "nodes[0]" -> "file: nodes[0]"; "file: nodes[0]" + "name" -> "file: nodes[0].name"
  return where.find(": ") == std::string::npos ? where + ": " + element : where + "." + element;
}

std::string indexed(const std::string& where, const std::string& array, std::size_t i) {
  return at(where, array + "[" + std::to_string(i) + "]");
}

void check_keys(const Json& j, const std::set<std::string>& allowed, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected an object");
  for (const auto& [key, value] : j.items()) {
    if (!allowed.count(key)) throw InputError(at(where, key), "unknown field");
  }
}

const Json& field(const Json& j, const std::string& key, const std::string& where) {
  if (!j.contains(key)) throw InputError(at(where, key), "missing");
  return j[key];
}

double number(const Json& j, const std::string& key, const std::string& where) {
  const Json& v = field(j, key, where);
  if (!v.is_number()) throw InputError(at(where, key), "expected a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw InputError(at(where, key), "expected a finite number");
  return x;
}

int integer(const Json& j, const std::string& key, const std::string& where) {
  const Json& v = field(j, key, where);
  if (!v.is_number_integer()) throw InputError(at(where, key), "expected an integer");
  return v.get<int>();
}

std::string string(const Json& j, const std::string& key, const std::string& where) {
  const Json& v = field(j, key, where);
  if (!v.is_string()) throw InputError(at(where, key), "expected a string");
  return v.get<std::string>();
}

const Json& array(const Json& j, const std::string& key, const std::string& where) {
  const Json& v = field(j, key, where);
  if (!v.is_array()) throw InputError(at(where, key), "expected an array");
  return v;
}

Json interval_json(const DurationInterval& d) { return Json::array({d.min_s, d.max_s}); }

DurationInterval interval_from_json(const Json& j, const std::string& key,
                                    const std::string& where) {
  const Json& v = field(j, key, where);
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number()) {
    throw InputError(at(where, key), "expected [min_s, max_s]");
  }
  return {v[0].get<double>(), v[1].get<double>()};
}

Eigen::VectorXd vector(const Json& j, const std::string& key, const std::string& where) {
  return core::vector_from_json(field(j, key, where), at(where, key));
}

}  // namespace

namespace {

// Frames of one node or arc, by id: the graph file lists them once per node/arc (a contact
// frame's X_MF differs between segments, so the table is per node/arc, not global).
using FrameTable = std::map<std::string, FrameRef>;

Json frame_reference(const FrameRef& f, FrameTable* table) {
  if (table == nullptr) return to_json(f);
  (*table)[f.id()] = f;
  return f.id();
}

FrameRef frame_from_reference(const Json& j, const std::string& where, const FrameTable* table) {
  if (j.is_string()) {
    if (table == nullptr) throw InputError(where, "a frame id needs the node's/arc's frames table");
    const auto it = table->find(j.get<std::string>());
    if (it == table->end()) {
      throw InputError(where, "frame '" + j.get<std::string>() + "' is not in the frames table");
    }
    return it->second;
  }
  return frame_from_json(j, where);
}

Json constraint_json(const TaskConstraint& c, FrameTable* table) {
  Json j = {{"id", c.id}, {"type", to_string(c.type())}};
  if (table == nullptr) j["name"] = c.name();
  if (const auto* p = std::get_if<PoseConstraint>(&c.value)) {
    j["a"] = frame_reference(p->a, table);
    j["b"] = frame_reference(p->b, table);
    j["region"] = region_to_json(p->region);
    j["samples"] = p->samples;
  } else if (const auto* k = std::get_if<ContactConstraint>(&c.value)) {
    j["a"] = k->a;
    j["b"] = k->b;
    j["threshold"] = k->threshold;
    j["normal_region"] = region_to_json(k->normal_region);
    j["samples"] = k->samples;
  } else if (const auto* q = std::get_if<ConfigurationConstraint>(&c.value)) {
    j["hand"] = q->hand;
    j["lower"] = core::vector_to_json(q->lower);
    j["upper"] = core::vector_to_json(q->upper);
    j["samples"] = q->samples;
  } else if (const auto* f = std::get_if<ForceConstraint>(&c.value)) {
    j["hand"] = f->hand;
    j["channel"] = f->channel;
    j["min_newtons"] = f->min_newtons;
    j["max_newtons"] = f->max_newtons;
    j["samples"] = f->samples;
  }
  j["relaxed_by"] = c.relaxed_by;
  return j;
}

TaskConstraint constraint_from_json(const Json& j, const std::string& where,
                                    const FrameTable* table) {
  if (!j.is_object()) throw InputError(where, "expected a constraint object");
  TaskConstraint c;
  c.id = integer(j, "id", where);
  if (c.id < 0) throw InputError(at(where, "id"), "expected a non-negative integer");
  const std::string type = string(j, "type", where);
  if (j.contains("relaxed_by")) c.relaxed_by = number(j, "relaxed_by", where);
  if (type == "position" || type == "orientation") {
    check_keys(j, {"id", "type", "name", "a", "b", "region", "samples", "relaxed_by"}, where);
    PoseConstraint p;
    p.quantity = type == "position" ? PoseQuantity::kPosition : PoseQuantity::kOrientation;
    p.a = frame_from_reference(field(j, "a", where), at(where, "a"), table);
    p.b = frame_from_reference(field(j, "b", where), at(where, "b"), table);
    p.region = region_from_json(field(j, "region", where), at(where, "region"));
    p.samples = integer(j, "samples", where);
    c.value = p;
  } else if (type == "contact") {
    check_keys(
        j, {"id", "type", "name", "a", "b", "threshold", "normal_region", "samples", "relaxed_by"},
        where);
    ContactConstraint k;
    k.a = string(j, "a", where);
    k.b = string(j, "b", where);
    k.threshold = number(j, "threshold", where);
    if (k.threshold <= 0.0) throw InputError(at(where, "threshold"), "expected > 0 [m]");
    k.normal_region =
        region_from_json(field(j, "normal_region", where), at(where, "normal_region"));
    k.samples = integer(j, "samples", where);
    c.value = k;
  } else if (type == "configuration") {
    check_keys(j, {"id", "type", "name", "hand", "lower", "upper", "samples", "relaxed_by"}, where);
    ConfigurationConstraint q;
    q.hand = string(j, "hand", where);
    q.lower = vector(j, "lower", where);
    q.upper = vector(j, "upper", where);
    q.samples = integer(j, "samples", where);
    c.value = q;
  } else if (type == "force") {
    check_keys(j,
               {"id", "type", "name", "hand", "channel", "min_newtons", "max_newtons", "samples",
                "relaxed_by"},
               where);
    ForceConstraint f;
    f.hand = string(j, "hand", where);
    f.channel = string(j, "channel", where);
    f.min_newtons = number(j, "min_newtons", where);
    f.max_newtons = number(j, "max_newtons", where);
    f.samples = integer(j, "samples", where);
    c.value = f;
  } else {
    throw InputError(at(where, "type"),
                     "expected position, orientation, contact, configuration "
                     "or force, got \"" +
                         type + "\"");
  }
  if (j.contains("name") && (!j["name"].is_string() || j["name"].get<std::string>() != c.name())) {
    throw InputError(at(where, "name"),
                     "does not match the constraint (expected \"" + c.name() + "\")");
  }
  return c;
}

}  // namespace

Json to_json(const TaskConstraint& c) { return constraint_json(c, nullptr); }

TaskConstraint task_constraint_from_json(const Json& j, const std::string& where) {
  return constraint_from_json(j, where, nullptr);
}

namespace {

Json hand_json(const GraphHand& h) {
  return {{"name", h.name},
          {"side", core::to_string(h.parameters.side)},
          {"hand_length", h.parameters.hand_length},
          {"hand_breadth", h.parameters.hand_breadth}};
}

GraphHand hand_from_json(const Json& j, const std::string& where) {
  check_keys(j, {"name", "side", "hand_length", "hand_breadth"}, where);
  GraphHand h;
  h.name = string(j, "name", where);
  const std::string side = string(j, "side", where);
  if (side == "left") {
    h.parameters.side = core::HandSide::kLeft;
  } else if (side == "right") {
    h.parameters.side = core::HandSide::kRight;
  } else {
    throw InputError(at(where, "side"), "expected \"left\" or \"right\", got \"" + side + "\"");
  }
  h.parameters.hand_length = number(j, "hand_length", where);
  h.parameters.hand_breadth = number(j, "hand_breadth", where);
  return h;
}

// Writes "frames" (the table) and "constraints" (referring to it by id) into `into`.
void put_constraints(Json& into, const std::vector<TaskConstraint>& constraints) {
  FrameTable table;
  Json list = Json::array();
  for (const TaskConstraint& c : constraints) list.push_back(constraint_json(c, &table));
  Json frames = Json::object();
  for (const auto& [id, f] : table) frames[id] = to_json(f);
  into["frames"] = frames;
  into["constraints"] = list;
}

std::vector<TaskConstraint> constraints_from_json(const Json& j, const std::string& where) {
  FrameTable table;
  const Json& frames = field(j, "frames", where);
  if (!frames.is_object()) throw InputError(at(where, "frames"), "expected an object id -> frame");
  for (const auto& [id, f] : frames.items()) {
    const std::string w = at(at(where, "frames"), id);
    FrameRef frame = frame_from_json(f, w);
    if (frame.id() != id)
      throw InputError(w, "key does not match the frame's id '" + frame.id() + "'");
    table[id] = std::move(frame);
  }
  const Json& list = array(j, "constraints", where);
  std::vector<TaskConstraint> out;
  out.reserve(list.size());
  for (std::size_t i = 0; i < list.size(); ++i) {
    out.push_back(constraint_from_json(list[i], indexed(where, "constraints", i), &table));
  }
  return out;
}

}  // namespace

Json to_json(const StrategyGraph& g) {
  Json hands = Json::array();
  for (const GraphHand& h : g.hands) hands.push_back(hand_json(h));
  Json objects = Json::array();
  for (const GraphObject& o : g.objects) {
    Json poses = Json::array();
    for (const Eigen::Isometry3d& X : o.X_WO_start) poses.push_back(core::pose_to_json(X));
    objects.push_back({{"name", o.name}, {"object_id", o.object_id}, {"X_WO_start", poses}});
  }
  Json obstacles = Json::array();
  for (const core::SceneObstacle& o : g.obstacles) obstacles.push_back(core::obstacle_to_json(o));
  Json demos = Json::array();
  for (const GraphDemonstration& d : g.demonstrations) {
    Json segments = Json::array();
    for (std::size_t i = 0; i < d.segment_begin.size(); ++i) {
      segments.push_back({d.segment_begin[i], d.segment_end[i]});
    }
    demos.push_back({{"name", d.name}, {"rate_hz", d.rate_hz}, {"segments", segments}});
  }
  Json nodes = Json::array();
  for (const StrategyNode& n : g.nodes) {
    Json node = {{"name", n.name}, {"reached_after", interval_json(n.reached_after)}};
    put_constraints(node, n.constraints);
    nodes.push_back(std::move(node));
  }
  Json arcs = Json::array();
  for (const StrategyArc& a : g.arcs) {
    Json arc = {{"from", a.from},
                {"to", a.to},
                {"duration", interval_json(a.duration)},
                {"held_contacts", a.held_contacts}};
    put_constraints(arc, a.constraints);
    arcs.push_back(std::move(arc));
  }
  Json embodiment = {{"kind", g.embodiment.kind}};
  if (g.embodiment.kind == "robot") {
    embodiment["robot"] = g.embodiment.robot;
    embodiment["robot_file"] = g.embodiment.robot_file;
    if (g.embodiment.hand_map) embodiment["hand_map"] = core::to_json(*g.embodiment.hand_map);
    embodiment["relaxation"] = g.embodiment.relaxation;
  }
  Json j = {{"format", "dexpbd.strategy_graph"},
            {"schema_version", g.schema_version},
            {"task", g.task},
            {"embodiment", embodiment},
            {"hands", hands},
            {"objects", objects},
            {"obstacles", obstacles},
            {"demonstrations", demos},
            {"nodes", nodes},
            {"arcs", arcs},
            {"provenance", g.provenance}};
  if (g.table) j["table"] = core::table_to_json(*g.table);
  return j;
}

StrategyGraph strategy_graph_from_json(const Json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected a strategy graph object");
  check_keys(j,
             {"format", "schema_version", "task", "embodiment", "hands", "objects", "table",
              "obstacles", "demonstrations", "nodes", "arcs", "provenance"},
             where);
  if (string(j, "format", where) != "dexpbd.strategy_graph") {
    throw InputError(at(where, "format"), "expected \"dexpbd.strategy_graph\"");
  }
  StrategyGraph g;
  g.schema_version = integer(j, "schema_version", where);
  if (g.schema_version != kStrategyGraphSchemaVersion) {
    throw InputError(at(where, "schema_version"),
                     std::to_string(g.schema_version) + " not supported (this build reads " +
                         std::to_string(kStrategyGraphSchemaVersion) + ")");
  }
  g.task = string(j, "task", where);
  {
    const std::string w = at(where, "embodiment");
    const Json& e = field(j, "embodiment", where);
    check_keys(e, {"kind", "robot", "robot_file", "hand_map", "relaxation"}, w);
    g.embodiment.kind = string(e, "kind", w);
    if (g.embodiment.kind == "robot") {
      g.embodiment.robot = string(e, "robot", w);
      g.embodiment.robot_file = string(e, "robot_file", w);
      g.embodiment.hand_map = core::hand_map_from_json(field(e, "hand_map", w), at(w, "hand_map"));
      g.embodiment.relaxation = e.value("relaxation", Json::object());
    } else if (g.embodiment.kind != "human") {
      throw InputError(at(w, "kind"), "expected \"human\" or \"robot\"");
    }
  }
  const Json& hands = array(j, "hands", where);
  for (std::size_t i = 0; i < hands.size(); ++i) {
    g.hands.push_back(hand_from_json(hands[i], indexed(where, "hands", i)));
  }
  const Json& objects = array(j, "objects", where);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string w = indexed(where, "objects", i);
    check_keys(objects[i], {"name", "object_id", "X_WO_start"}, w);
    GraphObject o;
    o.name = string(objects[i], "name", w);
    o.object_id = string(objects[i], "object_id", w);
    const Json& poses = array(objects[i], "X_WO_start", w);
    for (std::size_t k = 0; k < poses.size(); ++k) {
      o.X_WO_start.push_back(core::pose_from_json(poses[k], indexed(w, "X_WO_start", k)));
    }
    g.objects.push_back(std::move(o));
  }
  const std::string file = where.substr(0, where.find(": "));
  if (j.contains("table")) g.table = core::table_from_json(j["table"], file, "table");
  const Json& obstacles = array(j, "obstacles", where);
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    g.obstacles.push_back(
        core::obstacle_from_json(obstacles[i], file, "obstacles[" + std::to_string(i) + "]"));
  }
  const Json& demos = array(j, "demonstrations", where);
  for (std::size_t i = 0; i < demos.size(); ++i) {
    const std::string w = indexed(where, "demonstrations", i);
    check_keys(demos[i], {"name", "rate_hz", "segments"}, w);
    GraphDemonstration d;
    d.name = string(demos[i], "name", w);
    d.rate_hz = number(demos[i], "rate_hz", w);
    const Json& segments = array(demos[i], "segments", w);
    for (std::size_t k = 0; k < segments.size(); ++k) {
      const Json& s = segments[k];
      if (!s.is_array() || s.size() != 2 || !s[0].is_number_integer() ||
          !s[1].is_number_integer()) {
        throw InputError(indexed(w, "segments", k), "expected [begin, end] sample indices");
      }
      d.segment_begin.push_back(s[0].get<int>());
      d.segment_end.push_back(s[1].get<int>());
    }
    g.demonstrations.push_back(std::move(d));
  }
  const Json& nodes = array(j, "nodes", where);
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const std::string w = indexed(where, "nodes", i);
    check_keys(nodes[i], {"name", "reached_after", "frames", "constraints"}, w);
    StrategyNode n;
    n.name = string(nodes[i], "name", w);
    n.reached_after = interval_from_json(nodes[i], "reached_after", w);
    n.constraints = constraints_from_json(nodes[i], w);
    g.nodes.push_back(std::move(n));
  }
  const Json& arcs = array(j, "arcs", where);
  for (std::size_t i = 0; i < arcs.size(); ++i) {
    const std::string w = indexed(where, "arcs", i);
    check_keys(arcs[i], {"from", "to", "duration", "held_contacts", "frames", "constraints"}, w);
    StrategyArc a;
    a.from = integer(arcs[i], "from", w);
    a.to = integer(arcs[i], "to", w);
    a.duration = interval_from_json(arcs[i], "duration", w);
    const Json& held = array(arcs[i], "held_contacts", w);
    for (const Json& h : held) {
      if (!h.is_string()) throw InputError(at(w, "held_contacts"), "expected contact names");
      a.held_contacts.push_back(h.get<std::string>());
    }
    a.constraints = constraints_from_json(arcs[i], w);
    g.arcs.push_back(std::move(a));
  }
  g.provenance = j.value("provenance", Json::object());
  validate(g, where);
  return g;
}

namespace {

struct Names {
  std::set<std::string> hands, objects;
};

void check_interval(const DurationInterval& d, const std::string& where) {
  if (!std::isfinite(d.min_s) || !std::isfinite(d.max_s) || d.min_s < 0.0 || d.min_s > d.max_s) {
    throw InputError(where, "expected a closed interval 0 <= min <= max [s], got [" +
                                std::to_string(d.min_s) + ", " + std::to_string(d.max_s) + "]");
  }
}

void check_frame(const FrameRef& f, const Names& names, const std::string& where) {
  switch (f.kind) {
    case FrameRef::Kind::kWorld:
      return;
    case FrameRef::Kind::kHand:
      if (!names.hands.count(f.model)) {
        throw InputError(where, "unknown hand '" + f.model + "' (the graph lists its hands)");
      }
      return;
    case FrameRef::Kind::kObject:
      if (!names.objects.count(f.model)) {
        throw InputError(where, "unknown object '" + f.model + "' (the graph lists its objects)");
      }
      return;
    case FrameRef::Kind::kContact:
      return;
  }
}

void check_model(const std::string& model, const Names& names, const std::string& where) {
  if (model == "table" || names.objects.count(model)) return;
  const auto dot = model.find('.');
  if (dot != std::string::npos && names.hands.count(model.substr(0, dot))) return;
  throw InputError(where, "unknown model '" + model +
                              "' (expected a listed object, \"table\" or <hand>.<link>)");
}

void check_constraint(const TaskConstraint& c, const Names& names, const std::string& where) {
  if (!std::isfinite(c.relaxed_by) || c.relaxed_by < 0.0) {
    throw InputError(at(where, "relaxed_by"), "expected a finite margin >= 0");
  }
  if (const auto* p = std::get_if<PoseConstraint>(&c.value)) {
    check_frame(p->a, names, at(where, "a"));
    check_frame(p->b, names, at(where, "b"));
    if (p->a.start) throw InputError(at(where, "a"), "a start frame can only be b");
    if (p->a.id() == p->b.id()) throw InputError(where, "a and b are the same frame");
    if (p->a.kind == FrameRef::Kind::kContact) check_model(p->a.model, names, at(where, "a.model"));
    if (p->b.kind == FrameRef::Kind::kContact) check_model(p->b.model, names, at(where, "b.model"));
  } else if (const auto* k = std::get_if<ContactConstraint>(&c.value)) {
    check_model(k->a, names, at(where, "a"));
    check_model(k->b, names, at(where, "b"));
  } else if (const auto* q = std::get_if<ConfigurationConstraint>(&c.value)) {
    if (!names.hands.count(q->hand))
      throw InputError(at(where, "hand"), "unknown hand '" + q->hand + "'");
    if (q->lower.size() != 20 || q->upper.size() != 20) {
      throw InputError(where, "expected 20 joint bounds in lower and upper");
    }
    for (int i = 0; i < 20; ++i) {
      if (q->lower[i] > q->upper[i]) {
        throw InputError(at(where, "lower[" + std::to_string(i) + "]"), "above upper");
      }
    }
  } else if (const auto* f = std::get_if<ForceConstraint>(&c.value)) {
    if (!names.hands.count(f->hand))
      throw InputError(at(where, "hand"), "unknown hand '" + f->hand + "'");
    if (f->min_newtons < 0.0 || f->min_newtons > f->max_newtons) {
      throw InputError(where, "expected 0 <= min_newtons <= max_newtons");
    }
  }
}

}  // namespace

void validate(const StrategyGraph& g, const std::string& where) {
  if (g.schema_version != kStrategyGraphSchemaVersion) {
    throw InputError(at(where, "schema_version"), "unsupported");
  }
  if (g.task.empty()) throw InputError(at(where, "task"), "empty");
  if (g.embodiment.kind == "robot" && !g.embodiment.hand_map) {
    throw InputError(at(where, "embodiment"), "a robot embodiment needs its hand_map");
  }
  Names names;
  for (std::size_t i = 0; i < g.hands.size(); ++i) {
    if (!names.hands.insert(g.hands[i].name).second) {
      throw InputError(indexed(where, "hands", i), "hand '" + g.hands[i].name + "' listed twice");
    }
  }
  for (std::size_t i = 0; i < g.objects.size(); ++i) {
    if (!names.objects.insert(g.objects[i].name).second) {
      throw InputError(indexed(where, "objects", i),
                       "object '" + g.objects[i].name + "' listed twice");
    }
  }
  if (g.nodes.empty()) throw InputError(at(where, "nodes"), "a graph needs at least a start node");
  const int num_nodes = static_cast<int>(g.nodes.size());
  for (std::size_t i = 0; i < g.arcs.size(); ++i) {
    const StrategyArc& a = g.arcs[i];
    const std::string w = indexed(where, "arcs", i);
    if (a.from < 0 || a.from >= num_nodes || a.to < 0 || a.to >= num_nodes || a.from == a.to) {
      throw InputError(w, "from/to must name two different nodes in [0, " +
                              std::to_string(num_nodes - 1) + "], got " + std::to_string(a.from) +
                              " -> " + std::to_string(a.to));
    }
    check_interval(a.duration, at(w, "duration"));
  }
  for (std::size_t i = 0; i < g.demonstrations.size(); ++i) {
    const GraphDemonstration& d = g.demonstrations[i];
    const std::string w = indexed(where, "demonstrations", i);
    if (d.segment_begin.size() != g.arcs.size()) {
      throw InputError(at(w, "segments"), std::to_string(d.segment_begin.size()) +
                                              " segments, the graph has " +
                                              std::to_string(g.arcs.size()) + " arcs");
    }
    for (std::size_t k = 0; k < d.segment_begin.size(); ++k) {
      if (d.segment_begin[k] < 0 || d.segment_end[k] <= d.segment_begin[k]) {
        throw InputError(indexed(w, "segments", k), "expected 0 <= begin < end");
      }
    }
  }
  std::set<int> ids;
  auto check_all = [&](const std::vector<TaskConstraint>& constraints, const std::string& w) {
    for (std::size_t k = 0; k < constraints.size(); ++k) {
      const std::string wc = indexed(w, "constraints", k);
      if (constraints[k].id < 0 || !ids.insert(constraints[k].id).second) {
        throw InputError(at(wc, "id"), "constraint id " + std::to_string(constraints[k].id) +
                                           " is negative or used twice");
      }
      check_constraint(constraints[k], names, wc);
    }
  };
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    const std::string w = indexed(where, "nodes", i);
    check_interval(g.nodes[i].reached_after, at(w, "reached_after"));
    check_all(g.nodes[i].constraints, w);
  }
  for (std::size_t i = 0; i < g.arcs.size(); ++i) {
    check_all(g.arcs[i].constraints, indexed(where, "arcs", i));
  }
}

void save_strategy_graph(const StrategyGraph& graph, const std::filesystem::path& path) {
  validate(graph, path.string());
  core::write_json_file_atomic(to_json(graph), path);
}

StrategyGraph load_strategy_graph(const std::filesystem::path& path) {
  return strategy_graph_from_json(core::read_json_file(path), path.string());
}

namespace {

Json counts_of(const std::vector<TaskConstraint>& constraints) {
  std::map<std::string, int> by_type;
  std::map<std::string, int> by_region;
  for (const TaskConstraint& c : constraints) {
    ++by_type[to_string(c.type())];
    if (const auto* p = std::get_if<PoseConstraint>(&c.value)) {
      ++by_region[std::string(to_string(p->region.type()))];
    }
  }
  return {{"total", constraints.size()}, {"by_type", by_type}, {"by_region", by_region}};
}

}  // namespace

Json constraint_counts(const StrategyGraph& g) {
  Json nodes = Json::array();
  std::map<std::string, int> node_types, arc_types, all_types, all_regions;
  std::size_t node_total = 0, arc_total = 0;
  auto add = [](std::map<std::string, int>& into, const Json& from) {
    for (const auto& [k, v] : from.items()) into[k] += v.get<int>();
  };
  for (const StrategyNode& n : g.nodes) {
    Json c = counts_of(n.constraints);
    c["name"] = n.name;
    add(node_types, c["by_type"]);
    add(all_types, c["by_type"]);
    add(all_regions, c["by_region"]);
    node_total += n.constraints.size();
    nodes.push_back(c);
  }
  Json arcs = Json::array();
  for (const StrategyArc& a : g.arcs) {
    Json c = counts_of(a.constraints);
    c["from"] = a.from;
    c["to"] = a.to;
    add(arc_types, c["by_type"]);
    add(all_types, c["by_type"]);
    add(all_regions, c["by_region"]);
    arc_total += a.constraints.size();
    arcs.push_back(c);
  }
  return {{"total", node_total + arc_total},
          {"nodes_total", node_total},
          {"arcs_total", arc_total},
          {"by_type", all_types},
          {"by_region", all_regions},
          {"nodes_by_type", node_types},
          {"arcs_by_type", arc_types},
          {"nodes", nodes},
          {"arcs", arcs}};
}

namespace {

std::string dot_escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out;
}

std::string type_summary(const std::vector<TaskConstraint>& constraints) {
  std::map<std::string, int> by_type;
  for (const TaskConstraint& c : constraints) ++by_type[to_string(c.type())];
  std::ostringstream s;
  s << constraints.size() << " constraints";
  for (const auto& [type, n] : by_type) s << "\\n" << n << " " << type;
  return s.str();
}

std::string seconds(const DurationInterval& d) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(2);
  s << "[" << d.min_s << ", " << d.max_s << "] s";
  return s.str();
}

}  // namespace

std::string to_dot(const StrategyGraph& g) {
  std::ostringstream s;
  s << "digraph strategy {\n"
    << "  label=\"" << dot_escape(g.task) << " (" << g.embodiment.kind
    << (g.embodiment.kind == "robot" ? " " + dot_escape(g.embodiment.robot) : std::string()) << ", "
    << g.num_constraints() << " constraints)\";\n"
    << "  rankdir=LR;\n  node [shape=box, style=rounded, fontname=\"Helvetica\"];\n"
    << "  edge [fontname=\"Helvetica\", fontsize=10];\n";
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    const StrategyNode& n = g.nodes[i];
    s << "  n" << i << " [label=\"" << i << ": " << dot_escape(n.name) << "\\nreached after "
      << seconds(n.reached_after) << "\\n"
      << type_summary(n.constraints) << "\"];\n";
  }
  for (const StrategyArc& a : g.arcs) {
    s << "  n" << a.from << " -> n" << a.to << " [label=\"" << seconds(a.duration) << "\\n"
      << type_summary(a.constraints);
    for (const std::string& contact : a.held_contacts) s << "\\n" << dot_escape(contact);
    s << "\"];\n";
  }
  s << "}\n";
  return s.str();
}

}  // namespace dexpbd::constraints
