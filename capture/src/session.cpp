// Session files (docs/session.md).
#include "dexpbd/capture/session.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/json_io.hpp"

namespace dexpbd::capture {

namespace fs = std::filesystem;
using core::Json;

fs::path Session::resolve(const fs::path& p) const {
  if (p.empty() || p.is_absolute() || base_directory.empty()) return p;
  return (base_directory / p).lexically_normal();
}

const TrackerSource* Session::find_tracker(const std::string& tracker_name) const {
  for (const TrackerSource& t : trackers) {
    if (t.name == tracker_name) return &t;
  }
  return nullptr;
}

namespace {

std::string indexed(const std::string& e, std::size_t i) {
  return e + "[" + std::to_string(i) + "]";
}
std::string member(const std::string& e, const std::string& key) {
  return e.empty() ? key : e + "." + key;
}

// Locations "file: element" and typed field access with messages naming both.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  const std::string& file() const { return file_; }
  std::string at(const std::string& e) const { return e.empty() ? file_ : file_ + ": " + e; }
  [[noreturn]] void fail(const std::string& e, const std::string& what) const {
    throw InputError(at(e), what);
  }

  void object(const Json& j, const std::string& e, const std::vector<std::string>& known,
              const std::vector<std::string>& required) const {
    if (!j.is_object()) fail(e, std::string("expected an object, got ") + j.type_name());
    for (const auto& [key, value] : j.items()) {
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      fail(e, "unknown key '" + key + "' (expected: " + list + ")");
    }
    for (const std::string& key : required) {
      if (!j.contains(key)) fail(e, "missing field '" + key + "'");
    }
  }

  std::string string(const Json& j, const std::string& e, bool allow_empty = false) const {
    if (!j.is_string()) fail(e, std::string("expected a string, got ") + j.type_name());
    std::string s = j.get<std::string>();
    if (!allow_empty && s.empty()) fail(e, "must not be empty");
    return s;
  }

  double number(const Json& j, const std::string& e) const {
    if (!j.is_number()) fail(e, std::string("expected a number, got ") + j.type_name());
    const double x = j.get<double>();
    if (!std::isfinite(x)) fail(e, "expected a finite number");
    return x;
  }

  double positive(const Json& j, const std::string& e, const std::string& unit) const {
    const double x = number(j, e);
    if (!(x > 0.0)) fail(e, "expected a positive number [" + unit + "], got " + j.dump());
    return x;
  }

  int integer(const Json& j, const std::string& e) const {
    if (!j.is_number_integer()) fail(e, "expected an integer, got " + j.dump());
    const long long v = j.get<long long>();
    if (v < -1000000 || v > 1000000) fail(e, "integer out of range");
    return static_cast<int>(v);
  }

  Eigen::Isometry3d pose(const Json& j, const std::string& e) const {
    return core::pose_from_json(j, at(e));
  }

  const Json& array(const Json& j, const std::string& e) const {
    if (!j.is_array()) fail(e, std::string("expected an array, got ") + j.type_name());
    return j;
  }

 private:
  std::string file_;
};

double optional_offset(const Reader& r, const Json& j, const std::string& e) {
  return j.contains("clock_offset_s") ? r.number(j["clock_offset_s"], member(e, "clock_offset_s"))
                                      : 0.0;
}

GloveSource read_glove(const Reader& r, const Json& j, const std::string& e) {
  r.object(j, e, {"format", "file", "calibration", "clock_offset_s"}, {"format", "file"});
  GloveSource g;
  const std::string format = r.string(j["format"], member(e, "format"));
  if (format == "cyberglove-raw") {
    g.format = GloveSource::Format::kRaw;
    if (!j.contains("calibration")) {
      r.fail(e, "missing field 'calibration' (a raw glove log needs its calibration file)");
    }
    g.calibration = r.string(j["calibration"], member(e, "calibration"));
  } else if (format == "cyberglove-export") {
    g.format = GloveSource::Format::kExport;
    if (j.contains("calibration")) {
      r.fail(member(e, "calibration"),
             "a calibrated export takes no calibration file (its columns are radians)");
    }
  } else {
    r.fail(member(e, "format"),
           "expected \"cyberglove-raw\" or \"cyberglove-export\", got \"" + format + "\"");
  }
  g.file = r.string(j["file"], member(e, "file"));
  g.clock_offset_s = optional_offset(r, j, e);
  return g;
}

TactileSource read_tactile_source(const Reader& r, const Json& j, const std::string& e) {
  r.object(j, e, {"file", "calibration", "clock_offset_s"}, {"file", "calibration"});
  TactileSource t;
  t.file = r.string(j["file"], member(e, "file"));
  t.calibration = r.string(j["calibration"], member(e, "calibration"));
  t.clock_offset_s = optional_offset(r, j, e);
  return t;
}

LengthUnit read_unit(const Reader& r, const Json& j, const std::string& e) {
  const std::string unit = r.string(j, e);
  if (unit == "inch") return LengthUnit::kInch;
  if (unit == "cm") return LengthUnit::kCentimetre;
  if (unit == "m") return LengthUnit::kMetre;
  r.fail(e, "expected \"inch\", \"cm\" or \"m\", got \"" + unit + "\"");
}

std::string unit_name(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kInch:
      return "inch";
    case LengthUnit::kCentimetre:
      return "cm";
    case LengthUnit::kMetre:
      return "m";
  }
  return "m";
}

TrackerSource read_tracker(const Reader& r, const Json& j, const std::string& e) {
  r.object(j, e, {"name", "format", "file", "unit", "X_WTracker", "clock_offset_s"},
           {"name", "format", "file", "unit", "X_WTracker"});
  TrackerSource t;
  t.name = r.string(j["name"], member(e, "name"));
  const std::string format = r.string(j["format"], member(e, "format"));
  if (format == "fastrak-ascii") {
    t.format = TrackerSource::Format::kFastrakAscii;
  } else if (format == "liberty-csv") {
    t.format = TrackerSource::Format::kLibertyCsv;
  } else {
    r.fail(member(e, "format"),
           "expected \"fastrak-ascii\" or \"liberty-csv\", got \"" + format + "\"");
  }
  t.file = r.string(j["file"], member(e, "file"));
  t.unit = read_unit(r, j["unit"], member(e, "unit"));
  t.X_WTracker = r.pose(j["X_WTracker"], member(e, "X_WTracker"));
  t.clock_offset_s = optional_offset(r, j, e);
  return t;
}

HandSource read_hand(const Reader& r, const Json& j, const std::string& e) {
  r.object(j, e, {"side", "hand_length_m", "hand_breadth_m", "glove", "tracker", "tactile"},
           {"side"});
  HandSource h;
  const std::string side = r.string(j["side"], member(e, "side"));
  if (side == "left") {
    h.hand.side = core::HandSide::kLeft;
  } else if (side == "right") {
    h.hand.side = core::HandSide::kRight;
  } else {
    r.fail(member(e, "side"), "expected \"left\" or \"right\", got \"" + side + "\"");
  }
  if (j.contains("hand_length_m")) {
    h.hand.hand_length = r.positive(j["hand_length_m"], member(e, "hand_length_m"), "m");
  }
  if (j.contains("hand_breadth_m")) {
    h.hand.hand_breadth = r.positive(j["hand_breadth_m"], member(e, "hand_breadth_m"), "m");
  }
  if (j.contains("glove")) h.glove = read_glove(r, j["glove"], member(e, "glove"));
  if (j.contains("tactile")) {
    h.tactile = read_tactile_source(r, j["tactile"], member(e, "tactile"));
  }
  if (j.contains("tracker")) {
    const std::string et = member(e, "tracker");
    const Json& t = j["tracker"];
    r.object(t, et, {"name", "station", "X_SensorWrist"}, {"name", "station", "X_SensorWrist"});
    h.tracker = r.string(t["name"], member(et, "name"));
    h.station = r.integer(t["station"], member(et, "station"));
    if (h.station < 1) r.fail(member(et, "station"), "expected a station number >= 1");
    h.X_SensorWrist = r.pose(t["X_SensorWrist"], member(et, "X_SensorWrist"));
  }
  return h;
}

VisionSource read_vision(const Reader& r, const Json& j, const std::string& e) {
  r.object(j, e, {"file", "X_WCamera", "clock_offset_s", "objects"},
           {"file", "X_WCamera", "objects"});
  VisionSource v;
  v.file = r.string(j["file"], member(e, "file"));
  v.X_WCamera = r.pose(j["X_WCamera"], member(e, "X_WCamera"));
  v.clock_offset_s = optional_offset(r, j, e);
  const std::string eo = member(e, "objects");
  const Json& objects = r.array(j["objects"], eo);
  std::set<std::string> names, labels;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string ei = indexed(eo, i);
    r.object(objects[i], ei, {"name", "object_id", "label"}, {"name", "object_id"});
    TrackedObject o;
    o.name = r.string(objects[i]["name"], member(ei, "name"));
    o.object_id = r.string(objects[i]["object_id"], member(ei, "object_id"));
    o.label =
        objects[i].contains("label") ? r.string(objects[i]["label"], member(ei, "label")) : o.name;
    if (o.name == "table") r.fail(member(ei, "name"), "'table' is reserved for the table");
    if (!names.insert(o.name).second) {
      r.fail(member(ei, "name"), "duplicate object name '" + o.name + "'");
    }
    if (!labels.insert(o.label).second) {
      r.fail(member(ei, "label"), "duplicate vision label '" + o.label + "'");
    }
    v.objects.push_back(std::move(o));
  }
  return v;
}

Session read_session(const Reader& r, const Json& j) {
  const std::vector<std::string> keys = {
      "schema_version", "name",  "task",  "rate_hz",  "max_gap_s", "contact_threshold_m",
      "start_s",        "end_s", "hands", "trackers", "vision",    "table",
      "obstacles"};
  r.object(j, "", keys, {"schema_version", "name", "hands"});
  const Json& version = j["schema_version"];
  if (!version.is_number_integer() || version.get<long long>() != kSessionSchemaVersion) {
    r.fail("schema_version", "unsupported schema_version " + version.dump() +
                                 " (this build reads " + std::to_string(kSessionSchemaVersion) +
                                 ")");
  }
  Session s;
  s.name = r.string(j["name"], "name");
  if (j.contains("task")) s.task = r.string(j["task"], "task", true);
  if (j.contains("rate_hz")) s.rate_hz = r.positive(j["rate_hz"], "rate_hz", "Hz");
  if (j.contains("max_gap_s")) s.max_gap_s = r.positive(j["max_gap_s"], "max_gap_s", "s");
  if (j.contains("contact_threshold_m")) {
    s.contact_threshold = r.positive(j["contact_threshold_m"], "contact_threshold_m", "m");
  }
  if (j.contains("start_s")) s.start_s = r.number(j["start_s"], "start_s");
  if (j.contains("end_s")) s.end_s = r.number(j["end_s"], "end_s");
  if (s.start_s.has_value() != s.end_s.has_value()) {
    r.fail(s.start_s ? "start_s" : "end_s", "give both start_s and end_s, or neither");
  }
  if (s.start_s && !(*s.end_s > *s.start_s)) r.fail("end_s", "must be later than start_s");

  if (j.contains("trackers")) {
    const Json& trackers = r.array(j["trackers"], "trackers");
    for (std::size_t i = 0; i < trackers.size(); ++i) {
      s.trackers.push_back(read_tracker(r, trackers[i], indexed("trackers", i)));
      if (s.find_tracker(s.trackers.back().name) != &s.trackers.back()) {
        r.fail(indexed("trackers", i) + ".name",
               "duplicate tracker name '" + s.trackers.back().name + "'");
      }
    }
  }
  const Json& hands = r.array(j["hands"], "hands");
  std::set<std::pair<std::string, int>> stations;
  for (std::size_t i = 0; i < hands.size(); ++i) {
    const std::string e = indexed("hands", i);
    s.hands.push_back(read_hand(r, hands[i], e));
    const HandSource& h = s.hands.back();
    for (std::size_t k = 0; k + 1 < s.hands.size(); ++k) {
      if (s.hands[k].hand.side == h.hand.side) {
        r.fail(e + ".side", "two hands with side '" + core::to_string(h.hand.side) + "'");
      }
    }
    if (!h.tracker.empty()) {
      if (s.find_tracker(h.tracker) == nullptr) {
        std::string known;
        for (const TrackerSource& t : s.trackers) known += (known.empty() ? "" : ", ") + t.name;
        r.fail(e + ".tracker.name", "unknown tracker '" + h.tracker +
                                        "' (declared: " + (known.empty() ? "none" : known) + ")");
      }
      if (!stations.insert({h.tracker, h.station}).second) {
        r.fail(e + ".tracker.station", "station " + std::to_string(h.station) + " of '" +
                                           h.tracker + "' is already used by another hand");
      }
    }
  }
  if (j.contains("vision")) s.vision = read_vision(r, j["vision"], "vision");
  if (j.contains("table") && !j["table"].is_null()) {
    s.table = core::table_from_json(j["table"], r.file(), "table");
  }
  if (j.contains("obstacles")) {
    const Json& obstacles = r.array(j["obstacles"], "obstacles");
    std::set<std::string> names;
    if (s.vision) {
      for (const TrackedObject& o : s.vision->objects) names.insert(o.name);
    }
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      s.obstacles.push_back(
          core::obstacle_from_json(obstacles[i], r.file(), indexed("obstacles", i)));
      const std::string& name = s.obstacles.back().name;
      if (name == "table" || !names.insert(name).second) {
        r.fail(indexed("obstacles", i) + ".name",
               "obstacle name '" + name + "' is 'table' or already an object/obstacle name");
      }
    }
  }
  return s;
}

}  // namespace

Session load_session(const fs::path& path) {
  const Reader r(path.string());
  const Json j = core::read_json_file(path);
  Session s = read_session(r, j);
  s.base_directory = path.parent_path();
  return s;
}

void save_session(const Session& s, const fs::path& path) {
  Json j = Json::object();
  j["schema_version"] = kSessionSchemaVersion;
  j["name"] = s.name;
  j["task"] = s.task;
  j["rate_hz"] = s.rate_hz;
  j["max_gap_s"] = s.max_gap_s;
  j["contact_threshold_m"] = s.contact_threshold;
  if (s.start_s) j["start_s"] = *s.start_s;
  if (s.end_s) j["end_s"] = *s.end_s;
  j["trackers"] = Json::array();
  for (const TrackerSource& t : s.trackers) {
    j["trackers"].push_back(
        {{"name", t.name},
         {"format",
          t.format == TrackerSource::Format::kFastrakAscii ? "fastrak-ascii" : "liberty-csv"},
         {"file", t.file.generic_string()},
         {"unit", unit_name(t.unit)},
         {"X_WTracker", core::pose_to_json(t.X_WTracker)},
         {"clock_offset_s", t.clock_offset_s}});
  }
  j["hands"] = Json::array();
  for (const HandSource& h : s.hands) {
    Json hj = {{"side", core::to_string(h.hand.side)},
               {"hand_length_m", h.hand.hand_length},
               {"hand_breadth_m", h.hand.hand_breadth}};
    if (h.glove) {
      Json g = {{"format", h.glove->format == GloveSource::Format::kRaw ? "cyberglove-raw"
                                                                        : "cyberglove-export"},
                {"file", h.glove->file.generic_string()},
                {"clock_offset_s", h.glove->clock_offset_s}};
      if (h.glove->format == GloveSource::Format::kRaw) {
        g["calibration"] = h.glove->calibration.generic_string();
      }
      hj["glove"] = g;
    }
    if (!h.tracker.empty()) {
      hj["tracker"] = {{"name", h.tracker},
                       {"station", h.station},
                       {"X_SensorWrist", core::pose_to_json(h.X_SensorWrist)}};
    }
    if (h.tactile) {
      hj["tactile"] = {{"file", h.tactile->file.generic_string()},
                       {"calibration", h.tactile->calibration.generic_string()},
                       {"clock_offset_s", h.tactile->clock_offset_s}};
    }
    j["hands"].push_back(hj);
  }
  if (s.vision) {
    Json objects = Json::array();
    for (const TrackedObject& o : s.vision->objects) {
      objects.push_back({{"name", o.name}, {"object_id", o.object_id}, {"label", o.label}});
    }
    j["vision"] = {{"file", s.vision->file.generic_string()},
                   {"X_WCamera", core::pose_to_json(s.vision->X_WCamera)},
                   {"clock_offset_s", s.vision->clock_offset_s},
                   {"objects", objects}};
  }
  if (s.table) j["table"] = core::table_to_json(*s.table);
  j["obstacles"] = Json::array();
  for (const core::SceneObstacle& o : s.obstacles) {
    j["obstacles"].push_back(core::obstacle_to_json(o));
  }
  // Validate what is written by reading it back (a writer never produces a file the reader
  // rejects).
  read_session(Reader(path.string()), j);
  core::write_json_file_atomic(j, path);
}

}  // namespace dexpbd::capture
