// Demonstration files (docs/demonstration.md).
#include "dexpbd/capture/demonstration.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>

#include "dexpbd/core/error.hpp"
#include "dexpbd/core/se3.hpp"

namespace dexpbd::capture {

namespace fs = std::filesystem;
using core::Json;

const HandTrack* Demonstration::find_hand(const std::string& hand_name) const {
  for (const HandTrack& h : hands) {
    if (h.name == hand_name) return &h;
  }
  return nullptr;
}

const ObjectTrack* Demonstration::find_object(const std::string& object_name) const {
  for (const ObjectTrack& o : objects) {
    if (o.name == object_name) return &o;
  }
  return nullptr;
}

namespace {

constexpr std::size_t kNumJoints = 20;
// Tolerances of the rules in docs/demonstration.md.
constexpr double kTimelineTolerance = 1e-6;    // [s] deviation of a step from 1 / rate_hz
constexpr double kRotationTolerance = 1e-9;    // max |R^T R - I| entry in memory
constexpr double kQuaternionTolerance = 1e-6;  // | |q| - 1 | on disk
constexpr double kNormalTolerance = 1e-6;      // | |n| - 1 | of a contact normal

std::string indexed(const std::string& element, std::size_t i) {
  return element + "[" + std::to_string(i) + "]";
}

std::string member(const std::string& element, const std::string& key) {
  return element.empty() ? key : element + "." + key;
}

// ---------------------------------------------------------------- validation (in memory)

class Checker {
 public:
  explicit Checker(std::string where) : where_(std::move(where)) {}

  [[noreturn]] void fail(const std::string& element, const std::string& what) const {
    throw InputError(element.empty() ? where_ : where_ + ": " + element, what);
  }

  void finite(double x, const std::string& element) const {
    if (!std::isfinite(x)) fail(element, "expected a finite number");
  }

  template <typename Derived>
  void finite(const Eigen::MatrixBase<Derived>& m, const std::string& element) const {
    if (!m.allFinite()) fail(element, "expected finite numbers");
  }

  void pose(const Eigen::Isometry3d& X, const std::string& element) const {
    finite(X.matrix(), element);
    const Eigen::Matrix3d R = X.linear();
    const double error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (error > kRotationTolerance || R.determinant() <= 0.0) {
      std::ostringstream s;
      s << "rotation is not a proper orthonormal matrix (max |R^T R - I| = " << error
        << ", det = " << R.determinant() << ")";
      fail(element, s.str());
    }
  }

  // Flags: empty (stream not recorded) or one per sample, each 0 or 1.
  void flags(const std::vector<char>& valid, std::size_t n, const std::string& element) const {
    if (!valid.empty() && valid.size() != n) {
      fail(element, std::to_string(valid.size()) + " flags but t has " + std::to_string(n) +
                        " samples (expected " + std::to_string(n) + ", or none)");
    }
    for (std::size_t k = 0; k < valid.size(); ++k) {
      if (valid[k] != 0 && valid[k] != 1) {
        fail(indexed(element, k),
             "validity flag must be 0 or 1, got " + std::to_string(static_cast<int>(valid[k])));
      }
    }
  }

  template <typename T>
  void same_size(const std::vector<T>& values, const std::vector<char>& valid,
                 const std::string& element, const std::string& flags_name) const {
    if (values.size() != valid.size()) {
      fail(element, std::to_string(values.size()) + " entries but " + flags_name + " has " +
                        std::to_string(valid.size()));
    }
  }

  void vectors(const std::vector<Eigen::VectorXd>& values, const std::vector<char>& valid,
               std::size_t dimension, const std::string& element) const {
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (!valid[k]) continue;
      if (static_cast<std::size_t>(values[k].size()) != dimension) {
        fail(indexed(element, k), "expected " + std::to_string(dimension) + " numbers, got " +
                                      std::to_string(values[k].size()));
      }
      finite(values[k], indexed(element, k));
    }
  }

  void poses(const std::vector<Eigen::Isometry3d>& values, const std::vector<char>& valid,
             const std::string& element) const {
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (valid[k]) pose(values[k], indexed(element, k));
    }
  }

  void name(const std::string& value, const std::string& element) const {
    if (value.empty()) fail(element, "must not be empty");
  }

 private:
  std::string where_;
};

void validate_hand(const Checker& c, const HandTrack& h, std::size_t n, const std::string& e) {
  c.name(h.name, member(e, "name"));
  if (!(std::isfinite(h.hand.hand_length) && h.hand.hand_length > 0.0)) {
    c.fail(member(e, "hand.hand_length"), "expected a positive length [m]");
  }
  if (!(std::isfinite(h.hand.hand_breadth) && h.hand.hand_breadth > 0.0)) {
    c.fail(member(e, "hand.hand_breadth"), "expected a positive length [m]");
  }
  c.flags(h.q_valid, n, member(e, "q_valid"));
  c.same_size(h.q, h.q_valid, member(e, "q"), "q_valid");
  c.vectors(h.q, h.q_valid, kNumJoints, member(e, "q"));

  c.flags(h.wrist_valid, n, member(e, "wrist_valid"));
  c.same_size(h.X_WWrist, h.wrist_valid, member(e, "X_WWrist"), "wrist_valid");
  c.poses(h.X_WWrist, h.wrist_valid, member(e, "X_WWrist"));

  std::set<std::string> channels;
  for (std::size_t i = 0; i < h.force_channels.size(); ++i) {
    const std::string ei = indexed(member(e, "force_channels"), i);
    c.name(h.force_channels[i], ei);
    if (!channels.insert(h.force_channels[i]).second) {
      c.fail(ei, "duplicate channel '" + h.force_channels[i] + "'");
    }
  }
  c.flags(h.forces_valid, n, member(e, "forces_valid"));
  c.same_size(h.forces, h.forces_valid, member(e, "forces"), "forces_valid");
  c.vectors(h.forces, h.forces_valid, h.force_channels.size(), member(e, "forces"));

  for (const auto& [frame, values] : h.measured_frames) {
    const std::string ef = member(member(e, "measured_frames"), frame);
    c.name(frame, member(e, "measured_frames"));
    if (h.wrist_valid.size() != n) {
      c.fail(ef, "measured frames share wrist_valid, which has " +
                     std::to_string(h.wrist_valid.size()) + " flags (expected " +
                     std::to_string(n) + ")");
    }
    c.same_size(values, h.wrist_valid, ef, "wrist_valid");
    c.poses(values, h.wrist_valid, ef);
  }
}

void validate_object(const Checker& c, const ObjectTrack& o, std::size_t n, const std::string& e) {
  c.name(o.name, member(e, "name"));
  c.name(o.object_id, member(e, "object_id"));
  if (o.valid.size() != n) {
    c.fail(member(e, "valid"),
           std::to_string(o.valid.size()) + " flags but t has " + std::to_string(n) + " samples");
  }
  c.flags(o.valid, n, member(e, "valid"));
  c.same_size(o.X_WO, o.valid, member(e, "X_WO"), "valid");
  c.poses(o.X_WO, o.valid, member(e, "X_WO"));
  c.same_size(o.confidence, o.valid, member(e, "confidence"), "valid");
  for (std::size_t k = 0; k < o.confidence.size(); ++k) {
    const double x = o.confidence[k];
    if (!(std::isfinite(x) && x >= 0.0 && x <= 1.0)) {
      c.fail(indexed(member(e, "confidence"), k), "expected a number in [0, 1]");
    }
  }
}

void validate_contact(const Checker& c, const ContactSample& contact, std::size_t n,
                      int previous_sample, const std::string& e) {
  if (contact.sample < 0 || static_cast<std::size_t>(contact.sample) >= n) {
    c.fail(member(e, "sample"), "sample index " + std::to_string(contact.sample) + " outside [0, " +
                                    std::to_string(n) + ")");
  }
  if (contact.sample < previous_sample) {
    c.fail(member(e, "sample"), "contacts must be sorted by sample (" +
                                    std::to_string(contact.sample) + " after " +
                                    std::to_string(previous_sample) + ")");
  }
  c.name(contact.a, member(e, "a"));
  c.name(contact.b, member(e, "b"));
  c.finite(contact.distance, member(e, "distance"));
  c.finite(contact.p_WA, member(e, "p_WA"));
  c.finite(contact.p_WB, member(e, "p_WB"));
  c.finite(contact.nhat_BA_W, member(e, "nhat_BA_W"));
  if (std::abs(contact.nhat_BA_W.norm() - 1.0) > kNormalTolerance) {
    c.fail(member(e, "nhat_BA_W"), "expected a unit vector");
  }
}

void validate_source(const Checker& c, const SourceFile& s, const std::string& e) {
  c.name(s.device, member(e, "device"));
  c.name(s.path, member(e, "path"));
  const bool hex =
      s.sha256.size() == 64 && std::all_of(s.sha256.begin(), s.sha256.end(), [](char ch) {
        return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f');
      });
  if (!hex) c.fail(member(e, "sha256"), "expected 64 lower-case hex digits");
}

// ---------------------------------------------------------------- writing

using OrderedJson = nlohmann::ordered_json;

OrderedJson pose_array(const Eigen::Isometry3d& X) {
  Eigen::Quaterniond q(X.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;  // canonical sign: equal rotations write equal text
  const Eigen::Vector3d& p = X.translation();
  return OrderedJson::array({p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()});
}

OrderedJson numbers(const Eigen::VectorXd& v) {
  OrderedJson j = OrderedJson::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v(i));
  return j;
}

OrderedJson flags_json(const std::vector<char>& valid) {
  OrderedJson j = OrderedJson::array();
  for (char v : valid) j.push_back(static_cast<int>(v));
  return j;
}

OrderedJson vectors_json(const std::vector<Eigen::VectorXd>& values,
                         const std::vector<char>& valid) {
  OrderedJson j = OrderedJson::array();
  for (std::size_t k = 0; k < values.size(); ++k) {
    j.push_back(valid[k] ? numbers(values[k]) : OrderedJson(nullptr));
  }
  return j;
}

OrderedJson poses_json(const std::vector<Eigen::Isometry3d>& values,
                       const std::vector<char>& valid) {
  OrderedJson j = OrderedJson::array();
  for (std::size_t k = 0; k < values.size(); ++k) {
    j.push_back(valid[k] ? pose_array(values[k]) : OrderedJson(nullptr));
  }
  return j;
}

OrderedJson hand_json(const HandTrack& h) {
  OrderedJson frames = OrderedJson::object();
  for (const auto& [frame, values] : h.measured_frames) {
    frames[frame] = poses_json(values, h.wrist_valid);
  }
  return OrderedJson{{"name", h.name},
                     {"hand",
                      {{"side", core::to_string(h.hand.side)},
                       {"hand_length", h.hand.hand_length},
                       {"hand_breadth", h.hand.hand_breadth},
                       {"name_prefix", h.hand.name_prefix}}},
                     {"q_valid", flags_json(h.q_valid)},
                     {"q", vectors_json(h.q, h.q_valid)},
                     {"wrist_valid", flags_json(h.wrist_valid)},
                     {"X_WWrist", poses_json(h.X_WWrist, h.wrist_valid)},
                     {"force_channels", h.force_channels},
                     {"forces_valid", flags_json(h.forces_valid)},
                     {"forces", vectors_json(h.forces, h.forces_valid)},
                     {"measured_frames", frames}};
}

OrderedJson object_json(const ObjectTrack& o) {
  return OrderedJson{{"name", o.name},
                     {"object_id", o.object_id},
                     {"valid", flags_json(o.valid)},
                     {"X_WO", poses_json(o.X_WO, o.valid)},
                     {"confidence", o.confidence}};
}

OrderedJson contact_json(const ContactSample& c) {
  return OrderedJson{{"sample", c.sample},
                     {"a", c.a},
                     {"b", c.b},
                     {"distance", c.distance},
                     {"p_WA", numbers(c.p_WA)},
                     {"p_WB", numbers(c.p_WB)},
                     {"nhat_BA_W", numbers(c.nhat_BA_W)}};
}

OrderedJson demonstration_json(const Demonstration& d) {
  OrderedJson j;
  j["schema_version"] = kDemonstrationSchemaVersion;
  j["name"] = d.name;
  j["task"] = d.task;
  j["rate_hz"] = d.rate_hz;
  j["t"] = d.t;
  j["hands"] = OrderedJson::array();
  for (const HandTrack& h : d.hands) j["hands"].push_back(hand_json(h));
  j["objects"] = OrderedJson::array();
  for (const ObjectTrack& o : d.objects) j["objects"].push_back(object_json(o));
  if (d.table) {
    const Json X = core::pose_to_json(d.table->X_WT);
    const Eigen::Vector3d& s = d.table->size;
    j["table"] = OrderedJson{{"X_WT", X}, {"size", {s.x(), s.y(), s.z()}}};
  } else {
    j["table"] = nullptr;
  }
  j["obstacles"] = OrderedJson::array();
  for (const core::SceneObstacle& o : d.obstacles) {
    j["obstacles"].push_back(OrderedJson(core::obstacle_to_json(o)));
  }
  j["contacts"] = OrderedJson::array();
  for (const ContactSample& c : d.contacts) j["contacts"].push_back(contact_json(c));
  j["provenance"] = OrderedJson::array();
  for (const SourceFile& s : d.provenance) {
    j["provenance"].push_back(
        {{"device", s.device}, {"path", s.path}, {"sha256", s.sha256}, {"bytes", s.bytes}});
  }
  j["import_report"] = OrderedJson(d.import_report);
  return j;
}

bool is_leaf_array(const OrderedJson& j) {
  return std::all_of(j.begin(), j.end(), [](const OrderedJson& e) { return e.is_primitive(); });
}

// Pretty JSON with every array of scalars on one line, so a sample (a pose, 20 angles) is one
// line: the file stays readable and diffable and a third of the size of dump(2).
void write_compact(const OrderedJson& j, int indent, std::string& out) {
  const std::string pad(static_cast<std::size_t>(indent) + 2, ' ');
  if (j.is_array() && !j.empty() && !is_leaf_array(j)) {
    out += "[\n";
    for (std::size_t i = 0; i < j.size(); ++i) {
      out += pad;
      write_compact(j[i], indent + 2, out);
      out += i + 1 < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + "]";
  } else if (j.is_object() && !j.empty()) {
    out += "{\n";
    std::size_t i = 0;
    for (const auto& [key, value] : j.items()) {
      out += pad + OrderedJson(key).dump() + ": ";
      write_compact(value, indent + 2, out);
      out += ++i < j.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + "}";
  } else if (j.is_array()) {
    out += "[";
    for (std::size_t i = 0; i < j.size(); ++i) out += (i ? ", " : "") + j[i].dump();
    out += "]";
  } else {
    out += j.dump();
  }
}

// ---------------------------------------------------------------- reading

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& element, const std::string& what) const {
    throw InputError(element.empty() ? file_ : file_ + ": " + element, what);
  }

  void object(const Json& j, const std::string& element, const std::vector<std::string>& known,
              const std::vector<std::string>& required) const {
    if (!j.is_object()) fail(element, std::string("expected an object, got ") + j.type_name());
    for (const auto& [key, value] : j.items()) {
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      fail(element, "unknown key '" + key + "' (expected: " + list + ")");
    }
    for (const std::string& key : required) {
      if (!j.contains(key)) fail(element, "missing field '" + key + "'");
    }
  }

  const Json& array(const Json& parent, const std::string& element, const std::string& key) const {
    const Json& j = parent.at(key);
    if (!j.is_array()) {
      fail(member(element, key), std::string("expected an array, got ") + j.type_name());
    }
    return j;
  }

  std::string string(const Json& j, const std::string& element) const {
    if (!j.is_string()) fail(element, std::string("expected a string, got ") + j.type_name());
    return j.get<std::string>();
  }

  double number(const Json& j, const std::string& element) const {
    if (!j.is_number()) fail(element, std::string("expected a number, got ") + j.type_name());
    const double x = j.get<double>();
    if (!std::isfinite(x)) fail(element, "expected a finite number");
    return x;
  }

  std::int64_t integer(const Json& j, const std::string& element) const {
    if (!j.is_number_integer()) {
      fail(element, std::string("expected an integer, got ") + j.dump());
    }
    if (j.is_number_unsigned() && j.get<std::uint64_t>() > std::uint64_t{1} << 62) {
      fail(element, "integer out of range");
    }
    return j.get<std::int64_t>();
  }

  std::vector<char> flags(const Json& parent, const std::string& element,
                          const std::string& key) const {
    const Json& j = array(parent, element, key);
    std::vector<char> valid;
    valid.reserve(j.size());
    for (std::size_t k = 0; k < j.size(); ++k) {
      const std::string ek = indexed(member(element, key), k);
      if (!j[k].is_number_integer() || (j[k] != 0 && j[k] != 1)) {
        fail(ek, "validity flag must be 0 or 1, got " + j[k].dump());
      }
      valid.push_back(static_cast<char>(j[k].get<int>()));
    }
    return valid;
  }

  Eigen::VectorXd numbers(const Json& j, std::size_t size, const std::string& element) const {
    if (!j.is_array() || j.size() != size) {
      fail(element, "expected " + std::to_string(size) + " numbers, got " +
                        (j.is_array() ? std::to_string(j.size()) : std::string(j.type_name())));
    }
    Eigen::VectorXd v(static_cast<Eigen::Index>(size));
    for (std::size_t i = 0; i < size; ++i) {
      v(static_cast<Eigen::Index>(i)) = number(j[i], indexed(element, i));
    }
    return v;
  }

  // One sample of a stream: null exactly when its flag is 0.
  bool present(const Json& j, char valid, const std::string& element,
               const std::string& flag) const {
    if (valid && j.is_null()) fail(element, "null but " + flag + " is 1");
    if (!valid && !j.is_null()) fail(element, flag + " is 0, so the sample must be null");
    return valid != 0;
  }

  std::vector<Eigen::VectorXd> vectors(const Json& parent, const std::string& element,
                                       const std::string& key, const std::vector<char>& valid,
                                       const std::string& flags_key, std::size_t size) const {
    const Json& j = array(parent, element, key);
    const std::string e = member(element, key);
    if (j.size() != valid.size()) {
      fail(e, std::to_string(j.size()) + " samples but " + flags_key + " has " +
                  std::to_string(valid.size()));
    }
    std::vector<Eigen::VectorXd> values;
    values.reserve(j.size());
    for (std::size_t k = 0; k < j.size(); ++k) {
      const std::string ek = indexed(e, k);
      values.push_back(present(j[k], valid[k], ek, indexed(flags_key, k))
                           ? numbers(j[k], size, ek)
                           : Eigen::VectorXd::Zero(static_cast<Eigen::Index>(size)).eval());
    }
    return values;
  }

  Eigen::Isometry3d pose7(const Json& j, const std::string& element) const {
    const Eigen::VectorXd v = numbers(j, 7, element);
    const Eigen::Quaterniond q(v(3), v(4), v(5), v(6));
    if (std::abs(q.norm() - 1.0) > kQuaternionTolerance) {
      std::ostringstream s;
      s << "[x, y, z, qw, qx, qy, qz]: the quaternion must be a unit quaternion (norm " << q.norm()
        << ")";
      fail(element, s.str());
    }
    return core::make_pose(v.head<3>(), q.normalized());
  }

  std::vector<Eigen::Isometry3d> poses(const Json& j, const std::string& e,
                                       const std::vector<char>& valid,
                                       const std::string& flags_key) const {
    if (!j.is_array()) fail(e, std::string("expected an array, got ") + j.type_name());
    if (j.size() != valid.size()) {
      fail(e, std::to_string(j.size()) + " samples but " + flags_key + " has " +
                  std::to_string(valid.size()));
    }
    std::vector<Eigen::Isometry3d> values;
    values.reserve(j.size());
    for (std::size_t k = 0; k < j.size(); ++k) {
      const std::string ek = indexed(e, k);
      values.push_back(present(j[k], valid[k], ek, indexed(flags_key, k))
                           ? pose7(j[k], ek)
                           : Eigen::Isometry3d::Identity());
    }
    return values;
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

core::HumanHandParameters read_hand_parameters(const Reader& r, const Json& j,
                                               const std::string& e) {
  r.object(j, e, {"side", "hand_length", "hand_breadth", "name_prefix"},
           {"side", "hand_length", "hand_breadth", "name_prefix"});
  core::HumanHandParameters p;
  const std::string side = r.string(j["side"], member(e, "side"));
  if (side == "left") {
    p.side = core::HandSide::kLeft;
  } else if (side == "right") {
    p.side = core::HandSide::kRight;
  } else {
    r.fail(member(e, "side"), "expected \"left\" or \"right\", got \"" + side + "\"");
  }
  p.hand_length = r.number(j["hand_length"], member(e, "hand_length"));
  p.hand_breadth = r.number(j["hand_breadth"], member(e, "hand_breadth"));
  p.name_prefix = r.string(j["name_prefix"], member(e, "name_prefix"));
  return p;
}

HandTrack read_hand(const Reader& r, const Json& j, const std::string& e) {
  const std::vector<std::string> keys = {
      "name",     "hand",           "q_valid",      "q",      "wrist_valid",
      "X_WWrist", "force_channels", "forces_valid", "forces", "measured_frames"};
  r.object(j, e, keys, keys);
  HandTrack h;
  h.name = r.string(j["name"], member(e, "name"));
  h.hand = read_hand_parameters(r, j["hand"], member(e, "hand"));
  h.q_valid = r.flags(j, e, "q_valid");
  h.q = r.vectors(j, e, "q", h.q_valid, "q_valid", kNumJoints);
  h.wrist_valid = r.flags(j, e, "wrist_valid");
  h.X_WWrist = r.poses(j["X_WWrist"], member(e, "X_WWrist"), h.wrist_valid, "wrist_valid");
  const Json& channels = r.array(j, e, "force_channels");
  for (std::size_t i = 0; i < channels.size(); ++i) {
    h.force_channels.push_back(r.string(channels[i], indexed(member(e, "force_channels"), i)));
  }
  h.forces_valid = r.flags(j, e, "forces_valid");
  h.forces = r.vectors(j, e, "forces", h.forces_valid, "forces_valid", h.force_channels.size());
  const Json& frames = j["measured_frames"];
  if (!frames.is_object()) {
    r.fail(member(e, "measured_frames"),
           std::string("expected an object {frame name: poses}, got ") + frames.type_name());
  }
  for (const auto& [frame, values] : frames.items()) {
    h.measured_frames[frame] =
        r.poses(values, member(member(e, "measured_frames"), frame), h.wrist_valid, "wrist_valid");
  }
  return h;
}

ObjectTrack read_object(const Reader& r, const Json& j, const std::string& e) {
  const std::vector<std::string> keys = {"name", "object_id", "valid", "X_WO", "confidence"};
  r.object(j, e, keys, keys);
  ObjectTrack o;
  o.name = r.string(j["name"], member(e, "name"));
  o.object_id = r.string(j["object_id"], member(e, "object_id"));
  o.valid = r.flags(j, e, "valid");
  o.X_WO = r.poses(j["X_WO"], member(e, "X_WO"), o.valid, "valid");
  const Json& confidence = r.array(j, e, "confidence");
  for (std::size_t k = 0; k < confidence.size(); ++k) {
    o.confidence.push_back(r.number(confidence[k], indexed(member(e, "confidence"), k)));
  }
  return o;
}

ContactSample read_contact(const Reader& r, const Json& j, const std::string& e) {
  const std::vector<std::string> keys = {"sample", "a",    "b",        "distance",
                                         "p_WA",   "p_WB", "nhat_BA_W"};
  r.object(j, e, keys, keys);
  ContactSample c;
  const std::int64_t sample = r.integer(j["sample"], member(e, "sample"));
  if (sample < 0 || sample > std::int64_t{1} << 30) {
    r.fail(member(e, "sample"), "sample index out of range: " + std::to_string(sample));
  }
  c.sample = static_cast<int>(sample);
  c.a = r.string(j["a"], member(e, "a"));
  c.b = r.string(j["b"], member(e, "b"));
  c.distance = r.number(j["distance"], member(e, "distance"));
  c.p_WA = r.numbers(j["p_WA"], 3, member(e, "p_WA"));
  c.p_WB = r.numbers(j["p_WB"], 3, member(e, "p_WB"));
  c.nhat_BA_W = r.numbers(j["nhat_BA_W"], 3, member(e, "nhat_BA_W"));
  return c;
}

SourceFile read_source(const Reader& r, const Json& j, const std::string& e) {
  const std::vector<std::string> keys = {"device", "path", "sha256", "bytes"};
  r.object(j, e, keys, keys);
  SourceFile s;
  s.device = r.string(j["device"], member(e, "device"));
  s.path = r.string(j["path"], member(e, "path"));
  s.sha256 = r.string(j["sha256"], member(e, "sha256"));
  const std::int64_t bytes = r.integer(j["bytes"], member(e, "bytes"));
  if (bytes < 0) r.fail(member(e, "bytes"), "expected a size >= 0");
  s.bytes = static_cast<std::uint64_t>(bytes);
  return s;
}

core::SceneTable read_table(const Reader& r, const Json& j) {
  r.object(j, "table", {"X_WT", "size"}, {"X_WT", "size"});
  core::SceneTable table;
  table.X_WT = core::pose_from_json(j["X_WT"], r.file() + ": table.X_WT");
  table.size = r.numbers(j["size"], 3, "table.size");
  if (!(table.size.array() > 0.0).all()) {
    r.fail("table.size", "expected 3 positive numbers (full extents in metres)");
  }
  return table;
}

Demonstration read_demonstration(const Reader& r, const Json& j) {
  r.object(j, "",
           {"schema_version", "name", "task", "rate_hz", "t", "hands", "objects", "table",
            "obstacles", "contacts", "provenance", "import_report"},
           {"schema_version", "name", "task", "rate_hz", "t", "hands", "objects"});
  const Json& version = j["schema_version"];
  if (!version.is_number_integer() || version.get<std::int64_t>() != kDemonstrationSchemaVersion) {
    r.fail("schema_version", "unsupported schema_version " + version.dump() +
                                 " (this build reads " +
                                 std::to_string(kDemonstrationSchemaVersion) + ")");
  }
  Demonstration d;
  d.name = r.string(j["name"], "name");
  d.task = r.string(j["task"], "task");
  d.rate_hz = r.number(j["rate_hz"], "rate_hz");
  const Json& t = r.array(j, "", "t");
  d.t.reserve(t.size());
  for (std::size_t k = 0; k < t.size(); ++k) d.t.push_back(r.number(t[k], indexed("t", k)));
  const Json& hands = r.array(j, "", "hands");
  for (std::size_t i = 0; i < hands.size(); ++i) {
    d.hands.push_back(read_hand(r, hands[i], indexed("hands", i)));
  }
  const Json& objects = r.array(j, "", "objects");
  for (std::size_t i = 0; i < objects.size(); ++i) {
    d.objects.push_back(read_object(r, objects[i], indexed("objects", i)));
  }
  if (const auto it = j.find("table"); it != j.end() && !it->is_null()) {
    d.table = read_table(r, *it);
  }
  if (j.contains("obstacles")) {
    const Json& obstacles = r.array(j, "", "obstacles");
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      d.obstacles.push_back(
          core::obstacle_from_json(obstacles[i], r.file(), indexed("obstacles", i)));
    }
  }
  if (j.contains("contacts")) {
    const Json& contacts = r.array(j, "", "contacts");
    d.contacts.reserve(contacts.size());
    for (std::size_t i = 0; i < contacts.size(); ++i) {
      d.contacts.push_back(read_contact(r, contacts[i], indexed("contacts", i)));
    }
  }
  if (j.contains("provenance")) {
    const Json& provenance = r.array(j, "", "provenance");
    for (std::size_t i = 0; i < provenance.size(); ++i) {
      d.provenance.push_back(read_source(r, provenance[i], indexed("provenance", i)));
    }
  }
  if (const auto it = j.find("import_report"); it != j.end()) d.import_report = *it;
  return d;
}

struct Digest {
  std::string hex;
  std::uint64_t bytes = 0;
};

Digest digest_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open file for reading (checksum)");
  const std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> context(EVP_MD_CTX_new(),
                                                                        &EVP_MD_CTX_free);
  DEXPBD_DEMAND(context != nullptr, "EVP_MD_CTX_new failed");
  DEXPBD_DEMAND(EVP_DigestInit_ex(context.get(), EVP_sha256(), nullptr) == 1,
                "EVP_DigestInit_ex(sha256) failed");
  Digest digest;
  std::array<char, 1 << 16> buffer{};
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const std::streamsize got = in.gcount();
    if (got <= 0) break;
    DEXPBD_DEMAND(
        EVP_DigestUpdate(context.get(), buffer.data(), static_cast<std::size_t>(got)) == 1,
        "EVP_DigestUpdate failed");
    digest.bytes += static_cast<std::uint64_t>(got);
  }
  if (in.bad()) throw InputError(path.string(), "read error while computing the checksum");
  std::array<unsigned char, EVP_MAX_MD_SIZE> md{};
  unsigned int length = 0;
  DEXPBD_DEMAND(EVP_DigestFinal_ex(context.get(), md.data(), &length) == 1,
                "EVP_DigestFinal_ex failed");
  static constexpr char kHex[] = "0123456789abcdef";
  for (unsigned int i = 0; i < length; ++i) {
    digest.hex += kHex[md[i] >> 4];
    digest.hex += kHex[md[i] & 0xf];
  }
  return digest;
}

}  // namespace

void validate(const Demonstration& demo, const std::string& where) {
  const Checker c(where);
  if (demo.schema_version != kDemonstrationSchemaVersion) {
    c.fail("schema_version", "unsupported schema_version " + std::to_string(demo.schema_version) +
                                 " (this build writes " +
                                 std::to_string(kDemonstrationSchemaVersion) + ")");
  }
  c.name(demo.name, "name");
  if (!(std::isfinite(demo.rate_hz) && demo.rate_hz > 0.0)) {
    c.fail("rate_hz", "expected a positive rate [Hz]");
  }
  const std::size_t n = demo.t.size();
  for (std::size_t k = 0; k < n; ++k) {
    c.finite(demo.t[k], indexed("t", k));
    if (k > 0 && std::abs(demo.t[k] - demo.t[k - 1] - 1.0 / demo.rate_hz) > kTimelineTolerance) {
      std::ostringstream s;
      s.precision(17);
      s << "the timeline must be uniform at rate_hz (step " << demo.t[k] - demo.t[k - 1]
        << " s, expected " << 1.0 / demo.rate_hz << " s)";
      c.fail(indexed("t", k), s.str());
    }
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < demo.hands.size(); ++i) {
    validate_hand(c, demo.hands[i], n, indexed("hands", i));
    if (!names.insert(demo.hands[i].name).second) {
      c.fail(indexed("hands", i) + ".name", "duplicate hand name '" + demo.hands[i].name + "'");
    }
  }
  names.clear();
  for (std::size_t i = 0; i < demo.objects.size(); ++i) {
    validate_object(c, demo.objects[i], n, indexed("objects", i));
    if (!names.insert(demo.objects[i].name).second) {
      c.fail(indexed("objects", i) + ".name",
             "duplicate object name '" + demo.objects[i].name + "'");
    }
  }
  for (std::size_t i = 0; i < demo.obstacles.size(); ++i) {
    const core::SceneObstacle& o = demo.obstacles[i];
    c.pose(o.X_WO, indexed("obstacles", i) + ".X_WO");
    if (o.name.empty() || o.name == "table" || !names.insert(o.name).second) {
      c.fail(indexed("obstacles", i) + ".name",
             "obstacle name '" + o.name + "' is empty, 'table' or already an object/obstacle name");
    }
  }
  if (demo.table) {
    c.pose(demo.table->X_WT, "table.X_WT");
    if (!(demo.table->size.array() > 0.0).all() || !demo.table->size.allFinite()) {
      c.fail("table.size", "expected 3 positive numbers (full extents in metres)");
    }
  }
  int previous_sample = 0;
  for (std::size_t i = 0; i < demo.contacts.size(); ++i) {
    validate_contact(c, demo.contacts[i], n, previous_sample, indexed("contacts", i));
    previous_sample = demo.contacts[i].sample;
  }
  for (std::size_t i = 0; i < demo.provenance.size(); ++i) {
    validate_source(c, demo.provenance[i], indexed("provenance", i));
  }
  if (!demo.import_report.is_null() && !demo.import_report.is_object()) {
    c.fail("import_report",
           std::string("expected an object or null, got ") + demo.import_report.type_name());
  }
}

void save_demonstration(const Demonstration& demo, const fs::path& path) {
  validate(demo, path.string());
  std::string text;
  try {
    write_compact(demonstration_json(demo), 0, text);
  } catch (const nlohmann::json::type_error& e) {
    throw InputError(path.string(), std::string("cannot encode a string: ") + e.what());
  }
  text += "\n";
  core::write_text_file_atomic(text, path);
}

Demonstration load_demonstration(const fs::path& path) {
  const Json j = core::read_json_file(path);
  const Reader r(path.string());
  if (!j.is_object()) r.fail("", std::string("expected a JSON object, got ") + j.type_name());
  Demonstration d = read_demonstration(r, j);
  validate(d, path.string());
  return d;
}

std::string sha256_file(const fs::path& path) { return digest_file(path).hex; }

SourceFile describe_source_file(const std::string& device, const fs::path& path) {
  const Digest digest = digest_file(path);
  return SourceFile{device, path.string(), digest.hex, digest.bytes};
}

}  // namespace dexpbd::capture
