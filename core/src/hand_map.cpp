#include "dexpbd/core/hand_map.hpp"

#include <set>

#include "dexpbd/core/error.hpp"

namespace dexpbd::core {

const std::vector<std::string>& human_finger_names() {
  static const std::vector<std::string> names = {"thumb", "index", "middle", "ring", "little"};
  return names;
}

std::optional<std::string> human_finger_of(const std::string& frame_or_link) {
  for (const std::string& finger : human_finger_names()) {
    if (frame_or_link.size() > finger.size() &&
        frame_or_link.compare(0, finger.size(), finger) == 0 &&
        frame_or_link[finger.size()] == '_') {
      return finger;
    }
  }
  return std::nullopt;
}

bool HandCorrespondence::finger_mapped(const std::string& human_finger) const {
  const auto it = fingers.find(human_finger);
  return it != fingers.end() && it->second.has_value();
}

const HandCorrespondence* HandMap::find(const std::string& human_hand) const {
  for (const HandCorrespondence& hand : hands) {
    if (hand.human_hand == human_hand) return &hand;
  }
  return nullptr;
}

Json to_json(const HandMap& map) {
  Json hands = Json::array();
  for (const HandCorrespondence& h : map.hands) {
    Json fingers = Json::object();
    for (const auto& [human, robot] : h.fingers)
      fingers[human] = robot ? Json(*robot) : Json(nullptr);
    hands.push_back({{"human_hand", h.human_hand},
                     {"robot_hand", h.robot_hand},
                     {"robot_wrist", h.robot_wrist},
                     {"fingers", fingers},
                     {"frames", h.frames},
                     {"links", h.links},
                     {"finger_dofs", h.finger_dofs}});
  }
  return {{"schema_version", map.schema_version}, {"robot", map.robot}, {"hands", hands}};
}

namespace {

void check_keys(const Json& j, const std::set<std::string>& allowed, const std::string& where) {
  for (const auto& [key, value] : j.items()) {
    if (!allowed.count(key)) throw InputError(where, "unknown field '" + key + "'");
  }
}

std::map<std::string, std::string> string_map(const Json& j, const std::string& key,
                                              const std::string& where) {
  const Json& m = require_field(j, key, where);
  if (!m.is_object()) throw InputError(where + "." + key, "expected an object of names");
  std::map<std::string, std::string> out;
  for (const auto& [k, v] : m.items()) {
    if (!v.is_string() || v.get<std::string>().empty()) {
      throw InputError(where + "." + key + "." + k, "expected a non-empty name");
    }
    out[k] = v.get<std::string>();
  }
  return out;
}

}  // namespace

HandMap hand_map_from_json(const Json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected a hand map object");
  check_keys(j, {"schema_version", "robot", "hands", "description"}, where);
  HandMap map;
  map.schema_version = static_cast<int>(require_number(j, "schema_version", where));
  if (map.schema_version != 1) {
    throw InputError(where, "schema_version " + std::to_string(map.schema_version) +
                                " not supported (expected 1)");
  }
  map.robot = require_string(j, "robot", where);
  const Json& hands = require_field(j, "hands", where);
  if (!hands.is_array() || hands.empty())
    throw InputError(where + ": hands", "expected a non-empty array");
  for (std::size_t i = 0; i < hands.size(); ++i) {
    const std::string w = where + ": hands[" + std::to_string(i) + "]";
    const Json& h = hands[i];
    if (!h.is_object()) throw InputError(w, "expected an object");
    check_keys(
        h, {"human_hand", "robot_hand", "robot_wrist", "fingers", "frames", "links", "finger_dofs"},
        w);
    HandCorrespondence c;
    c.human_hand = require_string(h, "human_hand", w);
    c.robot_hand = require_string(h, "robot_hand", w);
    c.robot_wrist = require_string(h, "robot_wrist", w);
    const Json& fingers = require_field(h, "fingers", w);
    if (!fingers.is_object()) throw InputError(w + ".fingers", "expected an object");
    for (const std::string& finger : human_finger_names()) {
      if (!fingers.contains(finger)) {
        throw InputError(w + ".fingers",
                         "missing human finger '" + finger + "' (null when the robot has none)");
      }
    }
    for (const auto& [k, v] : fingers.items()) {
      if (!human_finger_of(k + "_")) {
        throw InputError(w + ".fingers." + k,
                         "not a human finger (thumb, index, middle, ring, little)");
      }
      if (v.is_null()) {
        c.fingers[k] = std::nullopt;
      } else if (v.is_string() && !v.get<std::string>().empty()) {
        c.fingers[k] = v.get<std::string>();
      } else {
        throw InputError(w + ".fingers." + k, "expected a robot finger name or null");
      }
    }
    c.frames = string_map(h, "frames", w);
    c.links = string_map(h, "links", w);
    if (!c.frames.count("wrist")) throw InputError(w + ".frames", "missing 'wrist'");
    for (const auto* table : {&c.frames, &c.links}) {
      for (const auto& [human, robot] : *table) {
        const auto finger = human_finger_of(human);
        if (finger && !c.finger_mapped(*finger)) {
          throw InputError(w, "'" + human + "' maps to the robot but its finger '" + *finger +
                                  "' has no counterpart in 'fingers'");
        }
      }
    }
    const Json& dofs = require_field(h, "finger_dofs", w);
    if (!dofs.is_array()) throw InputError(w + ".finger_dofs", "expected an array of joint names");
    for (const Json& d : dofs) {
      if (!d.is_string()) throw InputError(w + ".finger_dofs", "expected joint names");
      c.finger_dofs.push_back(d.get<std::string>());
    }
    if (map.find(c.human_hand))
      throw InputError(w, "human hand '" + c.human_hand + "' listed twice");
    map.hands.push_back(std::move(c));
  }
  return map;
}

HandMap load_hand_map(const std::filesystem::path& path) {
  return hand_map_from_json(read_json_file(path), path.string());
}

}  // namespace dexpbd::core
